//! Peers on synthetic data: a peer is set against the sweep of its own run (same host and card,
//! started while or soon after the sweep wrote), at equal N and each side's fastest launch; a
//! peer of another run gets no ratio.

use serde_json::json;

use super::{point, readme_of, write_doc, TempDir};
use crate::report;

const CARD: &str = "NVIDIA H100 80GB HBM3";

fn peer(created: &str) -> serde_json::Value {
    let p = |block: u32, flags: &str, median_s: f64| {
        json!({"n_atoms": 65536, "block": block, "flags": flags, "median_s": median_s,
               "calls": 40, "interactions_per_s": 0.0})
    };
    json!({"peer": "cupy-lj-allpairs", "created_utc": created, "hostname": "box",
           "about": "all pairs in CUDA", "device": CARD,
           "points": [p(128, "default", 4.0e-3), p(256, "default", 3.0e-3),
                      p(256, "-use_fast_math", 2.4e-3)]})
}

#[test]
fn a_peer_is_set_against_the_sweep_of_its_run_and_no_other() {
    let tmp = TempDir::new("peers");
    let n: u64 = 65536;
    let mut points = Vec::new();
    for (wg, median_s) in [(128, 2.5e-3), (256, 2.0e-3)] {
        let mut p = point("lj-v1", n, wg, "unchecked", median_s);
        p["family"] = "lj".into();
        p["id"] = format!("lj-v1/gas:n={n}/wg={wg}/unchecked").into();
        p["work"] = json!({"unit": "pair-interactions", "per_call": (n * (n - 1)) as f64,
                           "per_s": (n * (n - 1)) as f64 / median_s});
        points.push(p);
    }
    let mut doc = super::analyses::sweep_doc(CARD, "DiscreteGpu", points);
    doc["created_utc"] = "2026-12-21T14:00:00Z".into();
    doc["updated_utc"] = "2026-12-21T14:02:00Z".into();
    write_doc(&tmp.data().join("h100-lj.json"), doc);
    std::fs::create_dir_all(tmp.data().join("peers")).unwrap();
    // Same run: started eight minutes after the sweep's last write. Another run: a day later.
    for (name, created) in [
        ("same", "2026-12-21T14:10:00Z"),
        ("later", "2026-12-22T14:10:00Z"),
    ] {
        let path = tmp.data().join(format!("peers/h100-{name}.json"));
        std::fs::write(path, serde_json::to_vec(&peer(created)).unwrap()).unwrap();
    }
    let text = readme_of(&report::generate(&tmp.data(), &tmp.0).unwrap());
    let section = &text[text.find("### Against peers").expect("a peers section")..];
    // Each side at its fastest launch: the peer's 3.0 ms (block 256) and 2.4 ms (fast math)
    // against lj-v1's 2.0 ms at wg = 256.
    for row in [
        "| 2^16 | -use_fast_math | 256 | 2.40 ms (40 calls) | 1.79e12 | 2.00 ms | 256, unchecked | 1.20 |",
        "| 2^16 | default | 256 | 3.00 ms (40 calls) | 1.43e12 | 2.00 ms | 256, unchecked | 1.50 |",
    ] {
        assert_eq!(section.matches(row).count(), 1, "no {row:?} once in\n{section}");
    }
    let later = &section[section.find("`peers/h100-later.json`").unwrap()..];
    assert!(
        later.contains("No sweep with `lj-v1` points comes from the same run"),
        "{later}"
    );
    assert!(
        text.contains("Peer documents"),
        "the data sets list the peers"
    );
}

#[test]
fn a_malformed_peer_document_is_an_error_naming_it() {
    let tmp = TempDir::new("peers-bad");
    std::fs::create_dir_all(tmp.data().join("peers")).unwrap();
    let mut doc = peer("2026-12-21 14:10");
    doc["points"] = json!([]);
    std::fs::write(
        tmp.data().join("peers/bad.json"),
        serde_json::to_vec(&doc).unwrap(),
    )
    .unwrap();
    let e = format!("{:#}", report::generate(&tmp.data(), &tmp.0).unwrap_err());
    assert!(
        e.contains("peers/bad.json") && e.contains("created_utc"),
        "{e}"
    );
}
