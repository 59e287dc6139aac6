//! docs/results-schema.md names every field that a sweep or run document holds: a field a
//! document writes and the page does not name (in backquotes) fails here.

use std::process::Command;

use serde_json::Value;

fn schema() -> String {
    std::fs::read_to_string(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/docs/results-schema.md"
    ))
    .unwrap()
}

/// The field names of `v` (at any depth) that `schema` does not name. The keys of
/// `device_ceilings` (units) and of `nvidia_smi` (the tool's own columns) are data, not fields.
fn undocumented(v: &Value, schema: &str) -> Vec<String> {
    fn walk(v: &Value, data_keys: bool, schema: &str, out: &mut Vec<String>) {
        match v {
            Value::Object(m) => {
                for (k, x) in m {
                    if !data_keys && !schema.contains(&format!("`{k}`")) && !out.contains(k) {
                        out.push(k.clone());
                    }
                    walk(
                        x,
                        matches!(k.as_str(), "device_ceilings" | "nvidia_smi"),
                        schema,
                        out,
                    );
                }
            }
            Value::Array(a) => a.iter().for_each(|x| walk(x, data_keys, schema, out)),
            _ => {}
        }
    }
    let mut out = Vec::new();
    walk(v, false, schema, &mut out);
    out
}

#[test]
fn a_planted_field_is_caught() {
    let doc: Value = serde_json::json!({
        "schema_version": 1,
        "points": [{ "id": "x", "timing": { "median_ns": 1.0, "planted_field": 2 } }],
        "device_ceilings": { "any_unit_per_s": { "value": 1.0, "source": "p" } },
    });
    assert_eq!(
        undocumented(&doc, &schema()),
        vec!["planted_field".to_string()]
    );
}

#[test]
fn every_field_of_a_sweep_and_a_run_document_is_documented() {
    if crate::gpu().is_none() {
        return;
    }
    let _g = crate::gpu_lock();
    let dir = std::env::temp_dir().join(format!("atoms-bench-schema-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let bin = || Command::new(env!("CARGO_BIN_EXE_atoms-bench"));
    let sweep = dir.join("sweep.json");
    let o = bin()
        .args([
            "sweep",
            "--kernels",
            "collision-v1,lj-v1",
            "--atoms",
            "256",
            "--budget-s",
            "0.05",
        ])
        .arg("--out")
        .arg(&sweep)
        .output()
        .unwrap();
    assert_eq!(
        o.status.code(),
        Some(0),
        "{}",
        String::from_utf8_lossy(&o.stderr)
    );
    let mut docs = vec![sweep];
    for (name, extra) in [
        ("run-verlet.json", &["--lj-kernel", "lj-verlet"][..]),
        ("run-check.json", &["--check", "--energy-every", "3"][..]),
    ] {
        let out = dir.join(name);
        let o = bin()
            .args(["run", "lj-liquid:n=500", "--steps", "6"])
            .args(extra)
            .arg("--json")
            .arg(&out)
            .output()
            .unwrap();
        assert_eq!(
            o.status.code(),
            Some(0),
            "{}",
            String::from_utf8_lossy(&o.stderr)
        );
        docs.push(out);
    }
    let schema = schema();
    for path in &docs {
        let doc: Value = serde_json::from_str(&std::fs::read_to_string(path).unwrap()).unwrap();
        let missing = undocumented(&doc, &schema);
        assert!(
            missing.is_empty(),
            "{}: fields docs/results-schema.md does not name: {missing:?}",
            path.display()
        );
    }
    let _ = std::fs::remove_dir_all(&dir);
}
