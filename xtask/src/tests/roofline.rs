//! The roofline on synthetic data: each kernel at its model's intensity with the rate its
//! throughput gives, against the calibrated compute roof and the vendor's bandwidth, and LJ
//! points left out where the scene's cutoff or periodic box breaks the instruction count.

use super::{point, readme_of, write_doc, TempDir};
use crate::report;

#[test]
fn kernels_sit_at_their_modelled_intensity_under_the_machines_roofs() {
    let tmp = TempDir::new("roofline");
    let n: u64 = 1 << 16;
    let pairs = (n * (n - 1) / 2) as f64;
    // 1e12 and 1.5e12 pair tests per second: 7e12 and 1.05e13 instructions per second.
    let mut points = vec![
        point("collision-v1", n, 256, "unchecked", pairs / 1e12),
        point("collision-v3", n, 256, "unchecked", pairs / 1.5e12),
        // Slower settings of v3 do not make a second mark.
        point("collision-v3", n, 64, "unchecked", pairs / 0.5e12),
    ];
    // lj-v1 on the gas at 1e12 interactions per second: 1.6e13 instructions per second, above
    // the calibrated roof; on the liquid (cutoff, periodic) faster still, but left out.
    let interactions = (n * (n - 1)) as f64;
    for (scene, rate) in [("gas", 1e12), ("lj-liquid", 4e12)] {
        let mut p = point("lj-v1", n, 256, "unchecked", interactions / rate);
        p["family"] = "lj".into();
        p["scene"] = format!("{scene}:n={n}").into();
        p["id"] = format!("lj-v1/{scene}:n={n}/wg=256/unchecked").into();
        p["work"] = serde_json::json!({"unit": "pair-interactions", "per_call": interactions,
                                       "per_s": rate});
        p["correctness"] = serde_json::json!({"metric": "force-scale-l2", "ok": true,
                                              "checked_atoms": 4096, "value": 1e-7});
        points.push(p);
    }
    let doc = super::analyses::sweep_doc("NVIDIA H100 80GB HBM3", "DiscreteGpu", points);
    write_doc(&tmp.data().join("h100-roofline.json"), doc);
    let files = report::generate(&tmp.data(), &tmp.0).unwrap();
    let text = readme_of(&files);
    // Attainable at 7/12 instructions per byte: 3.35e12 B/s x 0.583 = 1.95e12 (vendor's DRAM);
    // at 56, the calibrated 1.2e13. The vendor's roof at 56 is its 3.345e13 FMA/s.
    for row in [
        "| collision-v1 | wg=256 unchecked | 2^16 | 7.00 | 12.0 | 0.583 | 7.00e12 | 1.95e12 | 358.2% | 358.2% |",
        "| collision-v3 | wg=256 unchecked | 2^16 | 7.00 | 0.125 | 56.0 | 1.05e13 | 1.20e13 | 87.5% | 31.4% |",
        "| lj-v1 | wg=256 unchecked | 2^16 | 16.0 | 0.0625 | 256 | 1.60e13 | 1.20e13 | 133.3% | 47.8% |",
    ] {
        assert!(text.contains(row), "no {row:?} in\n{text}");
    }
    let roofline = &text[text.find("## Roofline").unwrap()..];
    let roofline = &roofline[..roofline.find("\n# ").unwrap_or(roofline.len())];
    assert_eq!(roofline.matches("| lj-v1 |").count(), 1, "{roofline}");
    assert!(
        text.contains("Compute roof 1.20e13 instr/s (calib-fma); memory roof 3.35e12 B/s (vendor)")
    );
    for part in [
        "The knee is at 3.58 instructions per byte.",
        "Left of it, bound by memory in the model: collision-v1 (358.2%); 1 of them above the memory roof",
        "Right of it, where the modelled reads do not limit: collision-v3 (87.5%)",
        "Above the compute roof: lj-v1 (133.3%); the calibration did not reach this card's rate",
    ] {
        assert!(text.contains(part), "no {part:?} in\n{text}");
    }
    assert!(files
        .iter()
        .any(|(p, _)| p.ends_with("figures/roofline-nvidia-h100-80gb-hbm3-vulkan.svg")));
}
