//! The synthetic documents give the fields a test is about; [`complete`] fills in the rest as
//! `atoms-bench` writes it, so that the report reads them with the binary's own schema.

use std::path::Path;

use serde_json::{json, Value};

/// `over` laid on `base`: objects merge field by field, anything else replaces.
fn merge(base: &mut Value, over: Value) {
    match (base, over) {
        (Value::Object(b), Value::Object(o)) => {
            for (k, v) in o {
                merge(b.entry(k).or_insert(Value::Null), v);
            }
        }
        (b, o) => *b = o,
    }
}

fn laid_on(mut base: Value, over: Value) -> Value {
    merge(&mut base, over);
    base
}

fn provenance() -> Value {
    json!({
        "tool": {"name": "atoms-bench", "version": "0.1.0", "git_commit": null, "git_dirty": null},
        "created_utc": "2025-01-01T00:00:00Z",
        "host": {"hostname": "box", "os": "linux", "arch": "x86_64", "cpu_threads": 2},
        "command_line": [],
        "adapter": {"index": 0, "name": "", "vendor": 0, "device": 0, "device_type": "",
                    "driver": "", "driver_info": "", "backend": ""},
        "wgpu_version": "30.0.2",
    })
}

fn point(p: Value) -> Value {
    let n = p["n_atoms"].clone();
    let mut p = laid_on(json!({"seed": 1, "status": "ok"}), p);
    if p["timing"].is_object() {
        let median = p["timing"]["median_ns"].clone();
        let samples = p["timing"]["samples_ns"].as_array().map_or(1, Vec::len);
        let base = json!({
            "method": "gpu-timestamp", "warmup": 3, "samples_ns": [median], "n_invalid": 0,
            "min_ns": median, "mean_ns": median, "mad_ns": 0.0, "stdev_ns": 0.0,
            "rel_noise": null, "n_samples": samples, "wall_s": 0.0, "overhead_frac": null,
        });
        p["timing"] = laid_on(base, p["timing"].take());
    }
    if p["work"].is_object() {
        p["work"] = laid_on(
            json!({"unit": "", "per_call": 0.0, "per_s": null}),
            p["work"].take(),
        );
    }
    if p["correctness"].is_object() {
        let base = json!({"metric": "pair-set", "ok": true, "checked_atoms": n});
        p["correctness"] = laid_on(base, p["correctness"].take());
    }
    p
}

fn sweep(doc: Value) -> Value {
    let base = laid_on(
        provenance(),
        json!({
            "schema_version": 1, "kind": "sweep", "updated_utc": "2025-01-01T00:00:00Z",
            "settings": {"warmup": 3, "min_samples": 10, "max_samples": 200,
                         "target_rel_noise": 0.01, "budget_s": 2.0, "check_cap": 4096,
                         "wall_clock": false},
            "points": [],
        }),
    );
    let mut doc = laid_on(base, doc);
    if let Some(points) = doc["points"].as_array_mut() {
        for p in points {
            *p = point(p.take());
        }
    }
    doc
}

fn run(doc: Value) -> Value {
    let n = doc["scene"]["n_atoms"].clone();
    let steps = doc["steps"].clone();
    let base = laid_on(
        provenance(),
        json!({
            "scene": {"name": "", "origin": "", "n_atoms": n, "seed": 1, "physics": {}},
            "kernels": [], "auto_choice": null, "steps": steps, "status": "ok",
            "unstable_at_step": null, "wall_s": null, "wall_s_means": "", "wall_total_s": 0.0,
            "atom_steps_per_s": null, "steps_per_submit": 1, "verlet": null,
            "summary": {"n_atoms": n, "step": steps, "checksum": "0", "kinetic_energy": 0.0,
                        "momentum": [0.0, 0.0, 0.0], "bbox_min": [0.0, 0.0, 0.0],
                        "bbox_max": [0.0, 0.0, 0.0], "non_finite": 0},
            "energy": {"series": [], "relative_drift": 0.0, "max_relative_deviation": 0.0},
            "check": null, "thermo": [],
        }),
    );
    let mut doc = laid_on(base, doc);
    if doc["verlet"].is_object() {
        let base = json!({"skin": 0.0, "rebuilds_during_steps": 0,
            "stats": {"builds": 0, "cell_overflow": 0, "list_overflow": 0, "max_neighbours": 0,
                      "max_cell_atoms": 0, "cell_capacity": 0}});
        doc["verlet"] = laid_on(base, doc["verlet"].take());
    }
    doc
}

/// The whole document of a fixture written to `path`: a run document in a `runs/` directory, a
/// study (`kind` study), a sweep (with `points`); other kinds as given.
pub fn complete(path: &Path, doc: Value) -> Value {
    if path
        .parent()
        .and_then(Path::file_name)
        .is_some_and(|d| d == "runs")
    {
        run(doc)
    } else if doc["kind"] == "study" {
        let base = json!({"schema_version": 1, "description": "", "parameters": {},
                          "series": [], "notes": []});
        laid_on(laid_on(provenance(), base), doc)
    } else if doc.get("points").is_some() {
        sweep(doc)
    } else {
        doc
    }
}
