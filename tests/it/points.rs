//! The sweep's points do not change under restructuring: the same sweeps as a document made
//! at an earlier commit (`tests/data/sweep-points-*.json`) give the same point ids, kernels,
//! families, statuses, work units, per-call work and bytes, `auto` choices and check verdicts. Timings
//! and error values are left out, since they depend on the machine.

use std::process::Command;

use serde_json::Value;

/// The fields compared: the point's identity, status, work and check verdict (`choice` only by
/// the kernel it names after "->").
fn reduce(p: &Value) -> serde_json::Map<String, Value> {
    let c = &p["correctness"];
    let w = &p["work"];
    let mut m = serde_json::Map::new();
    for (k, v) in [
        ("id", &p["id"]),
        ("kernel", &p["kernel"]),
        ("family", &p["family"]),
        ("n_atoms", &p["n_atoms"]),
        ("status", &p["status"]),
        ("reason", &p["reason"]),
        ("unit", &w["unit"]),
        ("per_call", &w["per_call"]),
        ("bytes_per_call", &w["bytes_per_call"]),
        ("metric", &c["metric"]),
        ("ok", &c["ok"]),
        ("checked_atoms", &c["checked_atoms"]),
        ("missing", &c["missing"]),
        ("extra", &c["extra"]),
        ("choice", &p["choice"]),
    ] {
        if !v.is_null() {
            m.insert(k.into(), v.clone());
        }
    }
    // A noisy point is an ok point whose timing stopped short of its target: timings are not
    // what this test compares (the document predates the status).
    if m.get("status").and_then(Value::as_str) == Some("noisy") {
        m.insert("status".into(), "ok".into());
        m.remove("reason");
    }
    m
}

fn picked(v: Option<&Value>) -> Option<String> {
    v.and_then(Value::as_str)
        .map(|s| s.rsplit("->").next().unwrap_or(s).trim().to_string())
}

#[test]
fn sweep_points_match_the_document_from_before_the_restructuring() {
    if crate::gpu().is_none() {
        return;
    }
    let _g = crate::gpu_lock();
    let path = concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/tests/data/sweep-points-751df63.json"
    );
    let before: Value = serde_json::from_str(&std::fs::read_to_string(path).unwrap()).unwrap();
    let common: Vec<&str> = before["common_args"]
        .as_array()
        .unwrap()
        .iter()
        .map(|v| v.as_str().unwrap())
        .collect();
    let dir = std::env::temp_dir().join(format!("atoms-bench-points-{}", std::process::id()));
    let mut compared = 0;
    for (i, sweep) in before["sweeps"].as_array().unwrap().iter().enumerate() {
        let args: Vec<&str> = sweep["args"]
            .as_array()
            .unwrap()
            .iter()
            .map(|v| v.as_str().unwrap())
            .collect();
        let out = dir.join(format!("sweep-{i}.json"));
        let run = Command::new(env!("CARGO_BIN_EXE_atoms-bench"))
            .arg("sweep")
            .args(&args)
            .args(&common)
            .arg("--out")
            .arg(&out)
            .output()
            .unwrap();
        // Exit 3 means some points failed, which the document records (and compares).
        assert!(
            matches!(run.status.code(), Some(0 | 3)),
            "sweep {args:?}: {}",
            String::from_utf8_lossy(&run.stderr)
        );
        let doc: Value = serde_json::from_str(&std::fs::read_to_string(&out).unwrap()).unwrap();
        let now: Vec<_> = doc["points"]
            .as_array()
            .unwrap()
            .iter()
            .filter(|p| p["family"] != "calibration")
            .map(reduce)
            .collect();
        let then = sweep["points"].as_array().unwrap();
        assert_eq!(now.len(), then.len(), "sweep {args:?}: point count");
        for (a, b) in now.iter().zip(then) {
            let id = &b["id"];
            // Every field `reduce` keeps, on both sides (`choice` by the kernel it picks).
            let b = b.as_object().unwrap();
            for k in a.keys().chain(b.keys()).filter(|k| *k != "choice") {
                assert_eq!(a.get(k), b.get(k), "sweep {args:?}, point {id}: field {k}");
            }
            assert_eq!(
                picked(a.get("choice")),
                picked(b.get("choice")),
                "point {id}: auto's pick"
            );
            compared += 1;
        }
    }
    assert!(compared >= 40, "only {compared} points compared");
    let _ = std::fs::remove_dir_all(&dir);
}
