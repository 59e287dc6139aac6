//! Peers on synthetic data: a peer is set against the atoms-bench documents that it names as
//! its device call's (`beside`), at equal N: an all-pairs peer against the fastest lj-v1 point
//! of the sweep, a whole-step peer against each run of its N. A peer naming no document, or
//! documents of another card, gets no ratio.

use serde_json::json;

use super::{point, readme_of, write_doc, TempDir};
use crate::report;

const CARD: &str = "NVIDIA H100 80GB HBM3";

fn write_peer(tmp: &TempDir, name: &str, doc: serde_json::Value) {
    std::fs::create_dir_all(tmp.data().join("peers")).unwrap();
    let path = tmp.data().join(format!("peers/{name}.json"));
    std::fs::write(path, serde_json::to_vec(&doc).unwrap()).unwrap();
}

fn all_pairs_peer(beside: &[&str]) -> serde_json::Value {
    let p = |block: u32, flags: &str, median_s: f64| {
        json!({"n_atoms": 65536, "block": block, "flags": flags, "median_s": median_s,
               "calls": 40})
    };
    json!({"peer": "cupy-lj-allpairs", "created_utc": "2026-12-21T14:10:00Z", "hostname": "box",
           "about": "all pairs in CUDA", "device": CARD, "beside": beside,
           "points": [p(256, "default", 3.0e-3), p(256, "-use_fast_math", 2.4e-3)]})
}

#[test]
fn a_peer_is_set_against_the_documents_of_its_call_and_no_other() {
    let tmp = TempDir::new("peers");
    let n: u64 = 65536;
    let mut points = Vec::new();
    for (kernel, wg, median_s) in [
        ("lj-v1", 128, 2.5e-3),
        ("lj-v1", 256, 2.0e-3),
        ("lj-v1-x2", 128, 2.2e-3),
    ] {
        let mut p = point(kernel, n, wg, "unchecked", median_s);
        p["family"] = "lj".into();
        p["id"] = format!("{kernel}/gas:n={n}/wg={wg}/unchecked").into();
        p["work"] = json!({"unit": "pair-interactions", "per_call": (n * (n - 1)) as f64,
                           "per_s": (n * (n - 1)) as f64 / median_s});
        points.push(p);
    }
    write_doc(
        &tmp.data().join("h100-lj.json"),
        super::analyses::sweep_doc(CARD, "DiscreteGpu", points.clone()),
    );
    // The same points on another card, which a peer naming it must not be set against.
    write_doc(
        &tmp.data().join("other-lj.json"),
        super::analyses::sweep_doc("Another GPU", "DiscreteGpu", points),
    );
    std::fs::create_dir_all(tmp.data().join("runs")).unwrap();
    write_doc(
        &tmp.data().join("runs/h100-liquid-32k.json"),
        json!({"scene": {"name": "lj-liquid:n=32000", "n_atoms": 32000},
               "host": {"hostname": "box"}, "adapter": {"name": CARD, "backend": "Vulkan"},
               "kernels": ["lj-cell", "lj-kick"], "steps": 1000, "wall_s": 0.1,
               "summary": {}, "energy": {"relative_drift": 0.0}}),
    );
    write_peer(&tmp, "h100-cupy", all_pairs_peer(&["h100-lj.json"]));
    write_peer(&tmp, "h100-cupy-unnamed", all_pairs_peer(&[]));
    write_peer(&tmp, "h100-cupy-other", all_pairs_peer(&["other-lj.json"]));
    // 100 steps of 32000 atoms in 16 ms: 2.0e8 atom-steps/s against the run's 3.2e8.
    write_peer(
        &tmp,
        "h100-jaxmd",
        json!({"peer": "jax-md-lj-liquid", "created_utc": "2026-12-21T14:12:00Z",
               "hostname": "box", "device": CARD, "beside": ["runs/h100-liquid-32k.json"],
               "points": [{"n_atoms": 32000, "steps_per_call": 100, "median_s": 0.016, "calls": 5},
                          {"n_atoms": 1048576, "error": "out of memory"}]}),
    );
    let text = readme_of(&report::generate(&tmp.data(), &tmp.0).unwrap());
    let section = &text[text.find("### Against peers").expect("a peers section")..];
    let part = |file: &str| {
        let at = section.find(&format!("`peers/{file}.json`")).unwrap();
        let rest = &section[at..];
        &rest[..rest[1..].find("**`").map_or(rest.len(), |e| e + 1)]
    };
    // Each all-pairs setting of the peer against lj-v1's fastest point, 2.0 ms at wg = 256.
    for row in [
        "| 2^16 | default, block 256 | 3.00 ms (40 calls) | lj-v1 wg=256 unchecked (`h100-lj.json`) | 2.00 ms | 1.50 |",
        "| 2^16 | -use_fast_math, block 256 | 2.40 ms (40 calls) | lj-v1 wg=256 unchecked (`h100-lj.json`) | 2.00 ms | 1.20 |",
    ] {
        assert!(part("h100-cupy").contains(row), "no {row:?} in\n{section}");
    }
    assert!(part("h100-cupy-unnamed").contains("No ratio: it names no atoms-bench document"));
    assert!(part("h100-cupy-other").contains("No ratio: the data has none of the documents"));
    let jax = part("h100-jaxmd");
    let row = "| 32000 | — | 16.0 ms (5 calls) | `runs/h100-liquid-32k.json` (lj-cell, 3.20e8 \
               atom-steps/s against 2.00e8) | 10.0 ms | 1.60 |";
    assert!(jax.contains(row), "no {row:?} in\n{jax}");
    assert!(
        jax.contains("| 2^20 | — | failed: out of memory |"),
        "{jax}"
    );
    assert!(
        text.contains("Peer documents"),
        "the data sets list the peers"
    );
}

#[test]
fn a_malformed_peer_document_is_an_error_naming_it() {
    let tmp = TempDir::new("peers-bad");
    let mut doc = all_pairs_peer(&[]);
    doc["points"][0]["median_s"] = json!(-1.0);
    write_peer(&tmp, "bad", doc);
    let e = format!("{:#}", report::generate(&tmp.data(), &tmp.0).unwrap_err());
    assert!(
        e.contains("peers/bad.json") && e.contains("points[0]"),
        "{e}"
    );
}
