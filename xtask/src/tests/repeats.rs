//! Rounds of one sweep (`repeats/NAME-rK.json`) pooled into its points: the verdict rests on
//! the processes, not on the first one, and a round that is not of the same sweep is refused.

use serde_json::{json, Value};

use super::{point, readme_of, write_doc, TempDir};
use crate::report;

fn doc(points: Vec<Value>, command: &[&str]) -> Value {
    json!({
        "schema_version": 1, "kind": "sweep",
        "tool": {"name": "atoms-bench", "version": "0.1.0", "git_commit": "abc", "git_dirty": false},
        "created_utc": "2025-02-01T00:00:00Z",
        "host": {"hostname": "box", "os": "linux", "arch": "x86_64", "cpu_threads": 2},
        "command_line": command,
        "adapter": {"name": "llvmpipe (LLVM 15.0.7, 256 bits)", "device_type": "Cpu", "backend": "Vulkan"},
        "wgpu_version": "30.0.2",
        "points": points
    })
}

/// v1 and v2 at N = 4096 in three processes, as (v1, v2) median seconds.
fn write_rounds(data: &std::path::Path, rounds: &[(f64, f64)], out_of_round_3: &str) {
    std::fs::create_dir_all(data.join("repeats")).unwrap();
    for (k, (t1, t2)) in rounds.iter().enumerate() {
        let pts = vec![
            point("collision-v1", 4096, 64, "checked", *t1),
            point("collision-v2", 4096, 64, "checked", *t2),
        ];
        let (file, out) = match k {
            0 => ("lavapipe-collision.json".to_string(), "a.json"),
            2 => ("repeats/lavapipe-collision-r3.json".into(), out_of_round_3),
            _ => (
                format!("repeats/lavapipe-collision-r{}.json", k + 1),
                "b.json",
            ),
        };
        let cmd = [
            "atoms-bench",
            "sweep",
            "--kernels",
            "collision-v1,v2",
            "--out",
            out,
        ];
        write_doc(&data.join(file), doc(pts, &cmd));
    }
}

#[test]
fn a_lead_of_one_process_that_the_others_do_not_repeat_is_within_the_noise() {
    let tmp = TempDir::new("repeats");
    // The first process alone: v2 25% faster, with 0.15% noise. The others disagree.
    write_rounds(
        &tmp.data(),
        &[(10e-3, 8e-3), (8e-3, 10e-3), (10e-3, 9e-3)],
        "c.json",
    );
    let text = readme_of(&report::generate(&tmp.data(), &tmp.0).unwrap());
    // Pooled: median of the process medians, 10 ms against 9 ms, within the spread.
    let row = "| 2^12 | 10.0 ms (wg=64 checked) | 9.00 ms (wg=64 checked) | 1.11 | within noise |";
    assert!(text.contains(row), "no {row:?} in\n{text}");
    assert!(text.contains("3 processes: -20.0% / +0.0%"), "{text}");
    assert!(text.contains("pooled with its later rounds `repeats/lavapipe-collision-r2.json`, `repeats/lavapipe-collision-r3.json`"));

    // The same first process alone says v2 is faster.
    let alone = TempDir::new("repeats-alone");
    write_rounds(&alone.data(), &[(10e-3, 8e-3)], "c.json");
    let text = readme_of(&report::generate(&alone.data(), &alone.0).unwrap());
    assert!(text.contains("| 1.25 | v2 faster |"), "{text}");
}

#[test]
fn a_round_cut_short_pools_the_points_it_has_and_leaves_the_rest_to_the_others() {
    let tmp = TempDir::new("repeats-short");
    write_rounds(
        &tmp.data(),
        &[(10e-3, 8e-3), (8e-3, 10e-3), (10e-3, 9e-3)],
        "c.json",
    );
    // Round 3 ran out after its first point: v2 has rounds 1 and 2 alone.
    let r3 = tmp.data().join("repeats/lavapipe-collision-r3.json");
    let mut v: Value = serde_json::from_slice(&std::fs::read(&r3).unwrap()).unwrap();
    v["points"].as_array_mut().unwrap().truncate(1);
    std::fs::write(&r3, v.to_string()).unwrap();
    let text = readme_of(&report::generate(&tmp.data(), &tmp.0).unwrap());
    // v1 over three processes (8, 10, 10 ms), v2 over two (8 and 10 ms: 9 ms).
    let row = "| 2^12 | 10.0 ms (wg=64 checked) | 9.00 ms (wg=64 checked) | 1.11 | within noise |";
    assert!(text.contains(row), "no {row:?} in\n{text}");
    assert!(text.contains("3 processes: -20.0% / +0.0%"), "{text}");
    assert!(text.contains("2 processes: -11.1% / +11.1%"), "{text}");
    assert!(
        text.contains("(fewer for the points a round cut short lacks)"),
        "{text}"
    );

    // Round 3 has v2, but unstable: v2 is not pooled, lest the quiet rounds speak for it.
    let mut v: Value = serde_json::from_slice(&std::fs::read(&r3).unwrap()).unwrap();
    let mut v2 = v["points"][0].clone();
    v2["id"] = json!("collision-v2/gas:n=4096/wg=64/checked");
    v2["kernel"] = json!("collision-v2");
    v2["status"] = json!("unstable");
    v["points"].as_array_mut().unwrap().push(v2);
    std::fs::write(&r3, v.to_string()).unwrap();
    let text = readme_of(&report::generate(&tmp.data(), &tmp.0).unwrap());
    let row = "| 2^12 | 10.0 ms (wg=64 checked) | 8.00 ms (wg=64 checked) | 1.25 |";
    assert!(text.contains(row), "no {row:?} in\n{text}");
}

#[test]
fn a_round_of_another_command_or_build_or_without_its_sweep_is_refused() {
    let tmp = TempDir::new("repeats-bad");
    write_rounds(
        &tmp.data(),
        &[(1e-3, 1e-3), (1e-3, 1e-3), (1e-3, 1e-3)],
        "c.json",
    );
    // Round 3 of another command.
    let mut v: Value = serde_json::from_slice(
        &std::fs::read(tmp.data().join("repeats/lavapipe-collision-r3.json")).unwrap(),
    )
    .unwrap();
    v["command_line"] = json!(["atoms-bench", "sweep", "--kernels", "collision-v3"]);
    std::fs::write(
        tmp.data().join("repeats/lavapipe-collision-r3.json"),
        v.to_string(),
    )
    .unwrap();
    let e = format!("{:#}", report::generate(&tmp.data(), &tmp.0).unwrap_err());
    assert!(
        e.contains("repeats/lavapipe-collision-r3.json") && e.contains("not the command"),
        "{e}"
    );

    // Round 2 of the same command from another build.
    let tmp = TempDir::new("repeats-build");
    write_rounds(
        &tmp.data(),
        &[(1e-3, 1e-3), (1e-3, 1e-3), (1e-3, 1e-3)],
        "c.json",
    );
    let r2 = tmp.data().join("repeats/lavapipe-collision-r2.json");
    let mut v: Value = serde_json::from_slice(&std::fs::read(&r2).unwrap()).unwrap();
    v["tool"]["git_commit"] = json!("def");
    std::fs::write(&r2, v.to_string()).unwrap();
    let e = format!("{:#}", report::generate(&tmp.data(), &tmp.0).unwrap_err());
    assert!(
        e.contains("repeats/lavapipe-collision-r2.json") && e.contains("built from def"),
        "{e}"
    );

    let tmp = TempDir::new("repeats-orphan");
    std::fs::create_dir_all(tmp.data().join("repeats")).unwrap();
    let pts = vec![point("collision-v1", 4096, 64, "checked", 1e-3)];
    write_doc(
        &tmp.data().join("repeats/lavapipe-lj-r2.json"),
        doc(pts, &["atoms-bench"]),
    );
    let e = format!("{:#}", report::generate(&tmp.data(), &tmp.0).unwrap_err());
    assert!(
        e.contains("repeats/lavapipe-lj-r2.json") && e.contains("lavapipe-lj.json"),
        "{e}"
    );
}
