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
    // lj-v2-native at 5e11 pairs per second: 1.1e13 instructions per second.
    let mut p = point("lj-v2-native", n, 256, "unchecked", pairs / 5e11);
    p["family"] = "lj".into();
    p["work"] = serde_json::json!({"unit": "pair-interactions", "per_call": pairs, "per_s": 5e11});
    p["correctness"] = serde_json::json!({"metric": "force-scale-l2", "ok": true,
                                          "checked_atoms": 4096, "value": 1e-7});
    points.push(p);
    let doc = super::analyses::sweep_doc("NVIDIA H100 80GB HBM3", "DiscreteGpu", points);
    write_doc(&tmp.data().join("h100-roofline.json"), doc);
    let files = report::generate(&tmp.data(), &tmp.0).unwrap();
    let text = readme_of(&files);
    // A position is 12 bytes: v1 reads one per test (7/12 instructions per byte); v3's tile pair
    // of 256 atoms reads 2 x 256 for 256² tests; lj-v1 one tile of 256 for 256 rows x 256;
    // lj-v2 also writes both tiles' sums. Attainable under the measured roofs: 3.35e12 B/s (the
    // vendor's DRAM, none was measured) x intensity, or the calibrated 1.2e13; the vendor's
    // roof is 3.345e13 instructions/s.
    for row in [
        "| collision-v1 | wg=256 unchecked | 2^16 | 7.00 | 12.0 | 0.583 | 7.00e12 | 1.95e12 | 358.2% | 358.2% |",
        "| collision-v3 | wg=256 unchecked | 2^16 | 7.00 | 0.0938 | 74.7 | 1.05e13 | 1.20e13 | 87.5% | 31.4% |",
        "| lj-v1 | wg=256 unchecked | 2^16 | 16.0 | 0.0469 | 341 | 1.60e13 | 1.20e13 | 133.3% | 47.8% |",
        "| lj-v2-native | wg=256 unchecked | 2^16 | 22.0 | 0.188 | 117 | 1.10e13 | 1.20e13 | 91.7% | 32.9% |",
    ] {
        assert!(text.contains(row), "no {row:?} in\n{text}");
    }
    let roofline = &text[text.find("## Roofline").unwrap()..];
    let roofline = &roofline[..roofline.find("\n# ").unwrap_or(roofline.len())];
    assert_eq!(roofline.matches("| lj-v1 |").count(), 1, "{roofline}");
    assert!(
        text.contains("Compute roof 1.20e13 instr/s (calib-fma); memory roof 3.35e12 B/s (vendor)")
    );
    // The verdict judges against the vendor's peaks, where the card is in the table.
    for part in [
        "Against the vendor's peaks, whose knee is at 9.99 instructions per byte",
        "(The calibration reached 35.9% of the vendor's FP32 peak, so its roof is not the card's.)",
        "Left of the knee, bound by memory in the model: collision-v1 (358.2%). Above the memory \
         roof: collision-v1; their reads are served by the caches",
        "Right of the knee, where the counted bytes do not limit: collision-v3 (31.4%), lj-v1 \
         (47.8%), lj-v2-native (32.9%).",
    ] {
        assert!(text.contains(part), "no {part:?} in\n{roofline}");
    }
    assert!(files
        .iter()
        .any(|(p, _)| p.ends_with("figures/roofline-nvidia-h100-80gb-hbm3-vulkan.svg")));
}

/// A card without a vendor's entry and without a measured bandwidth has only its compute roof:
/// the verdict says so and judges no kernel against a knee.
#[test]
fn without_a_memory_roof_only_the_compute_roof_is_used() {
    let tmp = TempDir::new("roofline-compute-only");
    let n: u64 = 1 << 12;
    let pairs = (n * (n - 1) / 2) as f64;
    let points = vec![
        point("collision-v1", n, 64, "checked", pairs / 1e9),
        point("collision-v3", n, 64, "checked", pairs / 3e9),
    ];
    let doc = super::analyses::sweep_doc("llvmpipe (LLVM 15.0.6, 256 bits)", "Cpu", points);
    write_doc(&tmp.data().join("lavapipe-roofline.json"), doc);
    let text = readme_of(&report::generate(&tmp.data(), &tmp.0).unwrap());
    assert!(text.contains("Compute roof 1.20e13 instr/s (calib-fma); memory roof not measured"));
    // 3e9 pair tests/s x 7 = 2.1e10 instructions/s of 1.2e13.
    let sentence = "No memory roof is known, so only the compute roof applies: the fastest \
                    kernel, collision-v3, reaches 0.2% of it.";
    assert!(text.contains(sentence), "no {sentence:?} in\n{text}");
    assert!(!text.contains("Left of the knee"));
}
