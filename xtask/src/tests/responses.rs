//! The collision responses on synthetic data: detection timed with freeze and the elastic
//! responses against detection alone, and v3's steps split kernel by kernel (`kernels_ns`).

use serde_json::{json, Value};

use super::analyses::{assert_has, calib, nn, pt};

/// Detection alone and with each response, on lavapipe.
pub(super) fn response_points() -> Vec<Value> {
    let mut pts = vec![calib(15e-3)];
    for &n in &[1024u64, 4096] {
        let scene = format!("gas:n={n},layout=random");
        let pairs = nn(n) / 2.0;
        for (d, rate) in [
            ("collision-v1", 6e7),
            ("collision-v2", 8e7),
            ("collision-v3", 9e7),
        ] {
            let t = pairs / rate;
            pts.push(pt(d, "collision", &scene, n, 64, t, "pair-tests", pairs));
            for (r, f) in [
                ("freeze", 1.01),
                ("elastic-rotation", 1.30),
                ("elastic-projection", 1.20),
            ] {
                let mut p = pt(
                    &format!("{d}+{r}"),
                    "collision-response",
                    &scene,
                    n,
                    64,
                    t * f,
                    "pair-tests",
                    pairs,
                );
                // v3's steps timed kernel by kernel: recording contacts costs detection 0.1 t.
                if d == "collision-v3" && n == 4096 && r != "elastic-projection" {
                    let ns = t * 1e9;
                    p["kernels_ns"] = if r == "freeze" {
                        json!({"calls": 9, "span_ns": ns * 1.01, "kernels": [
                            {"kernel": d, "passes": 1, "median_ns": ns},
                            {"kernel": r, "passes": 1, "median_ns": ns * 0.005}]})
                    } else {
                        json!({"calls": 9, "span_ns": ns * 1.30, "kernels": [
                            {"kernel": d, "passes": 1, "median_ns": ns * 1.1},
                            {"kernel": "contact-select", "passes": 8, "median_ns": ns * 0.1},
                            {"kernel": r, "passes": 8, "median_ns": ns * 0.05}]})
                    };
                }
                pts.push(p);
            }
        }
    }
    pts
}

pub(super) fn assert_elastic(readme: &str) {
    // Elastic against freeze.
    assert_has(
        readme,
        &[
            "### Elastic against freeze",
            "| collision-v3 | wg=64 unchecked | 2^12 | 93.2 ms | 94.1 ms (≈1.01×) | 121 ms (1.30×) | 112 ms (1.20×) | 1.29 | 1.19 |",
            "detection + freeze takes 1.01× the time of detection alone (within the noise of detection alone at 6 of 6 points)",
            "detection + elastic-rotation takes 1.30× the time of detection alone (within the noise of detection alone at 0 of 6 points)",
            "Against detection + freeze: elastic-rotation 1.29×, elastic-projection 1.19×",
            "### Where a response step's time goes",
            "| collision-v3+freeze | wg=64 unchecked | 2^12 | 94.1 ms | 93.2 ms (99.0%) | — | — | 466 µs (0.5%) | 466 µs (0.5%) |",
            "| collision-v3+elastic-rotation | wg=64 unchecked | 2^12 | 121 ms | 103 ms (84.6%) | 9.32 ms | 9.32 ms (7.7%) in 8 passes | 4.66 ms (3.8%) in 8 passes | 4.66 ms (3.8%) |",
        ],
    );
}
