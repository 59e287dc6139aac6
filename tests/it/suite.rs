//! `atoms-bench suite`: a folder of one build, its manifest, its budget and `--resume`.

use std::path::Path;
use std::process::Command;

use serde_json::Value;

fn bin() -> Command {
    Command::new(env!("CARGO_BIN_EXE_atoms-bench"))
}

fn manifest(dir: &Path) -> Value {
    serde_json::from_str(&std::fs::read_to_string(dir.join("suite.json")).unwrap()).unwrap()
}

#[test]
fn a_suite_fits_its_budget_records_every_item_and_resumes() {
    if crate::gpu().is_none() {
        return;
    }
    let _g = crate::gpu_lock();
    let dir = std::env::temp_dir().join(format!("atoms-bench-suite-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    // Half a minute: the first runs fit, the sweeps and studies are left out.
    let o = bin()
        .args(["suite", "--budget-min", "0.5", "--out"])
        .arg(&dir)
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(0), "{err}");
    let m = manifest(&dir);
    assert_eq!(m["kind"], "suite");
    let items = m["items"].as_array().unwrap();
    let done: Vec<&Value> = items.iter().filter(|i| i["status"] == "done").collect();
    let left = items
        .iter()
        .filter(|i| i["status"] == "over-budget")
        .count();
    assert!(
        !done.is_empty() && left > 0,
        "{} done, {left} left out: {err}",
        done.len()
    );
    // Every document done is there, from the suite's own build, and says so in one line.
    for i in &done {
        let out = dir.join(i["out"].as_str().unwrap());
        let doc: Value = serde_json::from_str(&std::fs::read_to_string(&out).unwrap()).unwrap();
        assert_eq!(doc["tool"], m["tool"], "{}", out.display());
        assert!(
            err.contains(i["name"].as_str().unwrap()),
            "no line for {}",
            i["name"]
        );
    }
    assert!(items.iter().all(|i| i["status"] != "pending"));
    // The folder is the suite's: a second start is refused, --resume goes on and keeps what
    // was done.
    let again = bin().args(["suite", "--out"]).arg(&dir).output().unwrap();
    assert_eq!(again.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&again.stderr).contains("--resume"));
    let resumed = bin()
        .args(["suite", "--resume", "--budget-min", "0.05", "--out"])
        .arg(&dir)
        .output()
        .unwrap();
    assert_eq!(
        resumed.status.code(),
        Some(0),
        "{}",
        String::from_utf8_lossy(&resumed.stderr)
    );
    let m2 = manifest(&dir);
    let done2 = m2["items"]
        .as_array()
        .unwrap()
        .iter()
        .filter(|i| i["status"] == "done")
        .count();
    assert!(
        done2 >= done.len(),
        "{done2} done after the resume, {} before",
        done.len()
    );
    let missing = bin()
        .args(["suite", "--resume", "--out"])
        .arg(dir.join("nowhere"))
        .output()
        .unwrap();
    assert_eq!(missing.status.code(), Some(2));
    let _ = std::fs::remove_dir_all(&dir);
}
