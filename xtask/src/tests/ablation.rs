//! The v3/v1 ablation on synthetic data: the four corners at one setting give the four effects
//! with their verdicts, and a device without the two ablation kernels says it is not measured.

use super::{point, readme_of, write_doc, TempDir};
use crate::report;

fn doc(points: Vec<serde_json::Value>) -> serde_json::Value {
    super::analyses::sweep_doc("NVIDIA H100 80GB HBM3", "DiscreteGpu", points)
}

#[test]
fn the_ablation_splits_v1_over_v3_into_launch_and_tiles() {
    let tmp = TempDir::new("ablation");
    let n = 1 << 16;
    // The launch gives 5x, tiles give nothing at v1's launch and 2x at v3's.
    let times = [
        ("collision-v1", 10e-3),
        ("collision-v1-tiled", 10.02e-3),
        ("collision-v2", 10e-3),
        ("collision-v3-untiled", 2e-3),
        ("collision-v3", 1e-3),
    ];
    let mut points: Vec<_> = times
        .iter()
        .map(|(k, t)| point(k, n, 256, "unchecked", *t))
        .collect();
    // A point at another workgroup size is no corner: the four must share their settings.
    points.push(point("collision-v3", n, 64, "unchecked", 0.5e-3));
    write_doc(&tmp.data().join("h100-ablation.json"), doc(points));
    let text = readme_of(&report::generate(&tmp.data(), &tmp.0).unwrap());
    let row =
        "| 2^16 | wg=256 unchecked | 256 / 32896 | 10.00 | 1.00 (noise) | 2.00 | 5.00 | 10.02 |";
    assert!(text.contains(row), "no {row:?} in\n{text}");
    let sentence = "at N = 2^16 (wg=256 unchecked), v1 / v3 = 10.00: v3's launch without tiles: \
                    5.00× faster; tiles at v3's launch: 2.00× faster; tiles at v1's launch: \
                    within the noise (1.00); v3's launch with tiles: 10.02× faster.";
    assert!(text.contains(sentence), "no {sentence:?} in\n{text}");
    assert!(text.contains("the ablation below measures which of the two gives what"));
}

#[test]
fn without_the_ablation_kernels_the_cause_is_not_asserted() {
    let tmp = TempDir::new("no-ablation");
    let points = vec![
        point("collision-v1", 4096, 64, "checked", 4e-3),
        point("collision-v2", 4096, 64, "checked", 4e-3),
        point("collision-v3", 4096, 64, "checked", 1e-3),
    ];
    write_doc(&tmp.data().join("h100-collision.json"), doc(points));
    let text = readme_of(&report::generate(&tmp.data(), &tmp.0).unwrap());
    assert!(text.contains("Which of the two gives the difference is not measured on these devices"));
    assert!(!text.contains("What makes v3 faster than v1: the ablation"));
    assert!(!text.contains("stages tiles of positions in workgroup memory, so each position"));
}

/// The shader modes of collision-v3 are compared within one sweep file: a file with the three
/// modes is chosen over another build's file with two, and the split of the checks is printed.
#[test]
fn the_checks_are_compared_within_one_file_and_split_where_bounds_only_was_timed() {
    let tmp = TempDir::new("checks-split");
    let n: u64 = 1 << 18;
    let pairs = (n * (n - 1) / 2) as f64;
    let card = "NVIDIA H100 80GB HBM3";
    // Another build, 2 modes: checked 1.4e12, unchecked 2.15e12 (0.65).
    let old = vec![
        point("collision-v3", n, 256, "checked", pairs / 1.4e12),
        point("collision-v3", n, 256, "unchecked", pairs / 2.15e12),
    ];
    // The new build, 3 modes: checked 2.0e12, bounds-only 2.4e12, unchecked 2.5e12.
    let new = vec![
        point("collision-v3", n, 256, "checked", pairs / 2.0e12),
        point("collision-v3", n, 256, "bounds-only", pairs / 2.4e12),
        point("collision-v3", n, 256, "unchecked", pairs / 2.5e12),
    ];
    for (file, pts) in [("h100-a-tiles.json", old), ("h100-b-checks.json", new)] {
        let doc = super::analyses::sweep_doc(card, "DiscreteGpu", pts);
        write_doc(&tmp.data().join(file), doc);
    }
    let text = readme_of(&report::generate(&tmp.data(), &tmp.0).unwrap());
    let want = "checked / unchecked = 0.80 at N = 2^18 in `h100-b-checks.json` (2.00e12 against \
                2.50e12 pair tests/s); bounds-only (bounds checks, no loop bounding) / unchecked = \
                0.96 (2.40e12 pair tests/s); checked / bounds-only = 0.83";
    assert!(text.contains(want), "no {want:?} in\n{text}");
}
