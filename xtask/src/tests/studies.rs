//! The synthetic stability studies (singularity, tunnelling, clusters, sticking) and the test
//! that the report draws them with their conclusions.

use serde_json::{json, Value};

use super::{names_of, readme_of, write_doc, write_sample, TempDir};
use crate::report;

/// One series of a synthetic study: (name, x label, y label, x log, y log, points).
type SeriesSpec<'a> = (&'a str, &'a str, &'a str, bool, bool, Vec<(f64, f64)>);

/// A study document as `atoms-bench study` writes it, with the given series.
fn study(name: &str, series: Vec<SeriesSpec<'_>>, parameters: Value) -> Value {
    json!({
        "schema_version": 1, "kind": "study", "study": name,
        "tool": {"name": "atoms-bench", "version": "0.1.0", "git_commit": "0123456789abcdef",
                 "git_dirty": false},
        "created_utc": "2025-01-02T00:00:00Z",
        "host": {"hostname": "box", "os": "linux", "arch": "x86_64", "cpu_threads": 2},
        "command_line": ["atoms-bench", "study", name],
        "adapter": {"index": 0, "name": "llvmpipe (LLVM 15.0.7, 256 bits)", "vendor": 65541,
                    "device": 0, "device_type": "Cpu", "driver": "llvmpipe",
                    "driver_info": "Mesa 23", "backend": "Vulkan"},
        "wgpu_version": "30.0.2",
        "description": format!("What the {name} study provoked."),
        "parameters": parameters,
        "series": series.into_iter().map(|(n, xl, yl, xlog, ylog, pts)| json!({
            "name": n, "x_label": xl, "y_label": yl, "x_log": xlog, "y_log": ylog,
            "points": pts.iter().map(|p| vec![p.0, p.1]).collect::<Vec<_>>()
        })).collect::<Vec<_>>(),
        "notes": [format!("A note of the {name} study.")],
        "some_future_field": 1
    })
}

/// The rotation against the projection near the singularity δ → 0.
fn singularity() -> Value {
    let deltas: Vec<f64> = (0..22).map(|k| 10f64.powf(-1.0 - k as f64 / 3.0)).collect();
    let rot = |scale: f64, cap: f64, last: f64| -> Vec<(f64, f64)> {
        deltas
            .iter()
            .enumerate()
            .map(|(k, &d)| (d, if k == 21 { last } else { (scale / d).min(cap) }))
            .collect()
    };
    let flat = |v: f64| -> Vec<(f64, f64)> { deltas.iter().map(|&d| (d, v)).collect() };
    let (dx, e1, e2) = (
        "δ = 1 + x_i",
        "largest relative speed error against f64",
        "median relative speed error against f64",
    );
    study(
        "singularity",
        vec![
            ("rotation", dx, e1, true, true, rot(2.5e-7, 0.9, 2e-4)),
            ("projection", dx, e1, true, true, flat(1.8e-7)),
            (
                "rotation, median",
                dx,
                e2,
                true,
                true,
                rot(4.5e-8, 0.5, 1.3e-4),
            ),
            ("projection, median", dx, e2, true, true, flat(4e-8)),
        ],
        json!({"seed": 1, "pairs_per_delta": 64}),
    )
}

/// Missed collisions against the step length, with a random and a zero impact parameter.
fn tunnelling() -> Value {
    let ratios: Vec<f64> = (0..16).map(|k| 0.1 + 0.26 * k as f64).collect();
    let random_b = |r: f64| {
        if r >= 2.0 {
            1.0 - std::f64::consts::PI / (2.0 * r)
        } else {
            0.06 * r * r * r / 3.0
        }
    };
    let head_on = |r: f64| (1.0 - 2.0 / r).max(0.0);
    let wobble = |k: usize| 0.01 * ((k * 7 % 5) as f64 - 2.0) / 2.0;
    let (tx, ty) = ("relative displacement per step s / 2r", "missed fraction");
    study(
        "tunnelling",
        vec![
            (
                "measured, random b",
                tx,
                ty,
                false,
                false,
                ratios
                    .iter()
                    .enumerate()
                    .map(|(k, &r)| {
                        (
                            r,
                            if k == 0 {
                                0.0
                            } else {
                                (random_b(r) + wobble(k)).max(0.0)
                            },
                        )
                    })
                    .collect(),
            ),
            (
                "expected, random b",
                tx,
                ty,
                false,
                false,
                ratios.iter().map(|&r| (r, random_b(r))).collect(),
            ),
            (
                "measured, head-on (b = 0)",
                tx,
                ty,
                false,
                false,
                ratios
                    .iter()
                    .enumerate()
                    .map(|(k, &r)| {
                        (
                            r,
                            if head_on(r) == 0.0 {
                                0.0
                            } else {
                                head_on(r) + wobble(k)
                            },
                        )
                    })
                    .collect(),
            ),
            (
                "expected, head-on (b = 0)",
                tx,
                ty,
                false,
                false,
                ratios.iter().map(|&r| (r, head_on(r))).collect(),
            ),
        ],
        json!({"seed": 1, "pairs": 1024, "head_on_pairs": 256}),
    )
}

/// Conservation, unresolved contacts and time against the density of contacts.
fn clusters() -> Value {
    let xs = [0.11, 0.36, 1.29, 4.69, 9.09];
    let along = |v: [f64; 5]| -> Vec<(f64, f64)> { xs.iter().copied().zip(v).collect() };
    let (cx, cc, cf, ct) = (
        "mean contacts per atom (2·pairs / N)",
        "relative change in one step",
        "fraction of contacts",
        "GPU time per call [ms]",
    );
    study(
        "clusters",
        vec![
            (
                "energy, sequential",
                cx,
                cc,
                true,
                true,
                along([1.5e-9, 2.8e-8, 9.8e-9, 2.9e-8, 1.8e-7]),
            ),
            (
                "energy, jacobi",
                cx,
                cc,
                true,
                true,
                along([1.9e-4, 4.3e-3, 4.6e-2, 0.63, 2.28]),
            ),
            (
                "energy, sequential, projection",
                cx,
                cc,
                true,
                true,
                along([7e-10, 2.4e-10, 7.9e-10, 2e-9, 3.2e-9]),
            ),
            (
                "momentum, sequential",
                cx,
                cc,
                true,
                true,
                along([3.4e-8, 2.6e-6, 2e-6, 3.9e-6, 2.3e-5]),
            ),
            (
                "momentum, jacobi",
                cx,
                cc,
                true,
                true,
                along([5e-8, 2.6e-6, 2e-6, 3.2e-6, 5.1e-2]),
            ),
            (
                "momentum, sequential, projection",
                cx,
                cc,
                true,
                true,
                along([2.9e-9, 1.6e-8, 2.2e-8, 5.4e-8, 9.4e-8]),
            ),
            (
                "unresolved, sequential",
                cx,
                cf,
                true,
                true,
                along([0.0, 0.019, 0.042, 0.21, 0.37]),
            ),
            (
                "unresolved, jacobi",
                cx,
                cf,
                true,
                true,
                along([0.013, 0.049, 0.12, 0.29, 0.37]),
            ),
            (
                "dropped by the contact capacity",
                cx,
                cf,
                true,
                true,
                along([0.0, 0.0, 0.0, 0.0, 3.1e-3]),
            ),
            (
                "sequential",
                cx,
                ct,
                true,
                true,
                along([80.0, 128.0, 118.0, 196.0, 159.0]),
            ),
            (
                "jacobi",
                cx,
                ct,
                true,
                true,
                along([105.0, 124.0, 123.0, 140.0, 166.0]),
            ),
            (
                "sequential, projection",
                cx,
                ct,
                true,
                true,
                along([40.0, 64.0, 59.0, 98.0, 79.5]),
            ),
            (
                "detection alone",
                cx,
                ct,
                true,
                true,
                along([114.0, 109.0, 115.0, 139.0, 117.0]),
            ),
        ],
        json!({"seed": 1, "n_atoms": 4096, "contact_capacity": 16, "densities": [0.37, 1.3, 4.6, 16.0, 29.8]}),
    )
}

/// Overlapping pairs over the steps, with and without the approach test.
fn sticking() -> Value {
    let steps: Vec<f64> = (0..300).map(f64::from).collect();
    let (sx, sy) = ("step", "overlapping pairs (centres closer than 2r)");
    study(
        "sticking",
        vec![
            (
                "with the approach test",
                sx,
                sy,
                false,
                false,
                steps
                    .iter()
                    .map(|&k| {
                        (
                            k,
                            (554.0 * (-k / 8.0).exp() + 35.0 + (k * 13.0 % 7.0)).round(),
                        )
                    })
                    .collect(),
            ),
            (
                "without the approach test",
                sx,
                sy,
                false,
                false,
                steps
                    .iter()
                    .map(|&k| (k, 589.0 - (k * 11.0 % 31.0)))
                    .collect(),
            ),
        ],
        json!({"seed": 1, "scene": "gas:n=2000,layout=random,density=2", "steps": 300}),
    )
}

/// Synthetic versions of the four studies, shaped like the lavapipe results.
pub(super) fn studies() -> Vec<(&'static str, Value)> {
    vec![
        ("singularity", singularity()),
        ("tunnelling", tunnelling()),
        ("clusters", clusters()),
        ("sticking", sticking()),
    ]
}

#[test]
fn studies_are_drawn_with_conclusions() {
    let tmp = TempDir::new("studies");
    write_sample(&tmp.data());
    let files = report::generate(&tmp.data(), &tmp.0).unwrap();
    let readme = readme_of(&files);
    let names = names_of(&files, &tmp.0);
    assert!(readme.contains("## Stability studies"), "{readme}");
    // The known studies come in the order, each with a section, figures and tables.
    let at = |t: &str| {
        readme
            .find(t)
            .unwrap_or_else(|| panic!("no {t:?} in {readme}"))
    };
    assert!(
        at("### The rotation near its singularity") < at("### Tunnelling")
            && at("### Tunnelling") < at("### Dense clusters")
            && at("### Dense clusters") < at("### Sticking")
    );
    for stem in ["study-tunnelling-lavapipe", "study-sticking-lavapipe"] {
        assert!(names.contains(&format!("figures/{stem}.svg")), "{names:?}");
        assert!(names.contains(&format!("figures/{stem}.png")), "{names:?}");
    }
    // Two y labels in the singularity study, three in the clusters study: one figure each.
    let count = |prefix: &str| {
        names
            .iter()
            .filter(|n| n.starts_with(prefix) && n.ends_with(".svg"))
            .count()
    };
    assert_eq!(count("figures/study-singularity-lavapipe-"), 2, "{names:?}");
    assert_eq!(count("figures/study-clusters-lavapipe-"), 3, "{names:?}");
    assert_eq!(
        count("figures/study-rotation"),
        0,
        "a study without series draws nothing"
    );
    assert!(readme.contains("This study file has no series with points: nothing to draw."));

    // Conclusions computed from the series.
    for needle in [
        "**The projection is the more accurate method at every δ measured** (22 of 22).",
        "The rotation's error exceeds 1e-3 at every δ from 2.15e-4 down to 2.15e-8; below that it falls again, to 2.00e-4 at δ = 1.00e-8",
        "The projection's error stays below 1e-6 at every δ: at most 1.80e-7",
        "the rotation's median error grows as δ^-1.00",
        "With a random impact parameter, the missed fraction reaches 0.597 at s/(2r) = 4 (expected 0.607).",
        "The rotation's worst error is 9.00e-1 at δ = 2.15e-7, 5.00e6 times the projection's there.",
        "With the test the count first falls below half its start at step 7; without it, never.",
        "Head-on pairs (b = 0) are never missed up to s/(2r) = 1.92; the first are missed at s/(2r) = 2.18",
        "15 of 16 points lie within 3 binomial standard deviations",
        "The sequential scheme conserves kinetic energy to 1.80e-7",
        "with the projection instead of the rotation, to 3.20e-9",
        "The Jacobi scheme changes it by 1.90e-4 at 0.110 contacts per atom and by 2.28e0 at 9.09",
        "The contact capacity (16 per atom) drops contacts from 9.09 contacts per atom on (3.10e-3 of the contacts there).",
        "159 ms (sequential), 166 ms (Jacobi), 79.5 ms (sequential, projection), 117 ms for detection alone",
        "The projection takes 0.500 times the rotation's time with the sequential scheme (median over 5 densities).",
        "At 1 of 5 densities (sequential) and 1 of 5 (Jacobi), detection + response is timed below detection alone, which it contains",
        "Both runs start with 589 overlapping pairs (step 0).",
        "At step 299:",
        "Points at or below 0 cannot be drawn on the log axis; the table lists them.",
        "Dashed lines with hollow markers: the model expectation.",
        "A note of the clusters study.",
        "parameters: contact_capacity = 16, densities = [0.370, 1.30, 4.60, 16, 29.8], n_atoms = 4096, seed = 1",
    ] {
        assert!(readme.contains(needle), "README lacks {needle:?}:\n{readme}");
    }
    // The sticking series (300 points) is summarised, the others tabulated in full.
    assert!(
        readme.contains("| series | points | step from | to | first y | min y | max y | last y |")
    );
    assert!(
        readme.contains("| 1.00e-8 | 2.00e-4 | 1.80e-7 |"),
        "{readme}"
    );

    // Only studies: the report still draws them.
    let only = TempDir::new("only-studies");
    for (name, doc) in studies() {
        write_doc(&only.data().join(format!("{name}.json")), doc);
    }
    let files = report::generate(&only.data(), &only.0).unwrap();
    let readme = readme_of(&files);
    assert!(readme.contains("No sweep data to draw yet."));
    assert!(readme
        .contains("### Sticking — llvmpipe (LLVM 15.0.7, 256 bits) (Vulkan) (`sticking.json`)"));
    assert!(files
        .iter()
        .any(|(p, _)| p.ends_with("figures/study-sticking.svg")));
}
