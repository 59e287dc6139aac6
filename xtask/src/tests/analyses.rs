//! End-to-end tests of the analyses on synthetic data: Lennard-Jones (v1 against v2, atomics,
//! run-to-run differences, error growth), elastic against freeze, the grid against all pairs
//! with `auto` and phases, the performance targets, the compact calibration table, run
//! documents in `data/runs/`, and the sanity frames.

use std::path::{Path, PathBuf};

use serde_json::{json, Value};

use super::responses::{assert_elastic, response_points};
use super::{names_of, readme_of, write_doc, TempDir};
use crate::report;

/// A sweep point with 9 samples ±0.3% around `median_s`.
#[allow(clippy::too_many_arguments)]
pub(super) fn pt(
    kernel: &str,
    family: &str,
    scene: &str,
    n: u64,
    wg: u64,
    median_s: f64,
    unit: &str,
    per_call: f64,
) -> Value {
    let m = median_s * 1e9;
    let samples: Vec<f64> = (0..9)
        .map(|i| m * (1.0 + 0.001 * (i as f64 - 4.0)))
        .collect();
    let mad = m * 0.002;
    json!({
        "id": format!("{kernel}/{scene}/wg={wg}/unchecked"),
        "kernel": kernel, "family": family, "scene": scene, "n_atoms": n, "workgroup": wg,
        "shader_checks": "unchecked", "seed": 1, "status": "ok",
        "timing": {
            "method": "gpu-timestamp", "warmup": 3, "samples_ns": samples, "n_invalid": 0,
            "median_ns": m, "min_ns": m * 0.996, "mean_ns": m, "mad_ns": mad, "stdev_ns": mad,
            "rel_noise": 1.4826 * mad / (m * 3.0), "n_samples": 9, "wall_s": 0.2,
            "overhead_frac": 0.5e-3 / median_s
        },
        "work": {"unit": unit, "per_call": per_call, "per_s": per_call / median_s},
        "correctness": {"metric": "pair-set", "ok": true, "checked_atoms": n, "value": 10.0}
    })
}

pub(super) fn calib(median_s: f64) -> Value {
    let mut p = pt(
        "calib-fma",
        "calibration",
        "calibration",
        65536,
        256,
        median_s,
        "fma",
        2.68e8,
    );
    p["id"] = json!("calib-fma/calibration/wg=256/checked");
    p["shader_checks"] = json!("checked");
    p["correctness"] = Value::Null;
    p
}

pub(super) fn sweep_doc(adapter: &str, device_type: &str, points: Vec<Value>) -> Value {
    json!({
        "schema_version": 1, "kind": "sweep",
        "tool": {"name": "atoms-bench", "version": "0.1.0", "git_commit": "abc", "git_dirty": false},
        "created_utc": "2025-02-01T00:00:00Z",
        "host": {"hostname": "box", "os": "linux", "arch": "x86_64", "cpu_threads": 16},
        "command_line": ["atoms-bench", "sweep"],
        "adapter": {"name": adapter, "device_type": device_type, "backend": "Vulkan"},
        "wgpu_version": "30.0.2",
        "device_ceilings": {"fma_per_s": {"value": 1.2e13, "source": "calib-fma"}},
        "points": points
    })
}

pub(super) fn nn(n: u64) -> f64 {
    (n * (n - 1)) as f64
}

/// LJ on the gas without a cutoff: v2 is faster than v1 from 2^16 on, native beats CAS.
fn lj_points() -> Vec<Value> {
    let mut pts = vec![calib(21e-6)];
    for &n in &[4096u64, 65536, 262144] {
        let scene = format!("gas:n={n}");
        let specs = [
            ("lj-v1", nn(n) / 1.6e12, nn(n)),
            ("lj-v1-x2", nn(n) / 2.0e12, nn(n)),
            ("lj-v2-native", 30e-6 + nn(n) / 2.4e12, nn(n) / 2.0),
            ("lj-v2-cas", (30e-6 + nn(n) / 2.4e12) * 1.3, nn(n) / 2.0),
        ];
        for (k, t, work) in specs {
            let mut p = pt(k, "lj", &scene, n, 128, t, "pair-interactions", work);
            let v2 = k.starts_with("lj-v2");
            let err = if v2 {
                2e-7 * (n as f64 / 4096.0).powf(0.1)
            } else {
                1e-9 * n as f64
            };
            let mut detail = format!(
                "forces of {n} atoms vs the f64 all-pairs twin: error relative to the force scale {err:.3e}, relative L2 error {err:.3e}, \
                 largest error on an atom {:.3e}",
                err * 10.0
            );
            if v2 {
                detail.push_str(&format!(
                    "; over 5 runs 100 of {} force components differed in their bits (0.81%), \
                     by at most 4.768e-7",
                    3 * n
                ));
            }
            p["correctness"] = json!({"metric": "force-scale-l2", "ok": true, "checked_atoms": n,
                "value": err, "tolerance": 1e-3, "detail": detail});
            pts.push(p);
        }
    }
    pts
}

/// Collisions on the gas: v3 and v1; the grid with phases; auto at both ends.
fn grid_gas_points(auto_small: &str) -> Vec<Value> {
    let mut pts = vec![calib(21e-6)];
    for &n in &[4096u64, 65536, 1 << 20, 1 << 22] {
        let scene = format!("gas:n={n},layout=random");
        let pairs = nn(n) / 2.0;
        if n <= 1 << 20 {
            pts.push(pt(
                "collision-v3",
                "collision",
                &scene,
                n,
                256,
                10e-6 + pairs / 2.1e12,
                "pair-tests",
                pairs,
            ));
            pts.push(pt(
                "collision-v1",
                "collision",
                &scene,
                n,
                256,
                10e-6 + pairs / 0.9e12,
                "pair-tests",
                pairs,
            ));
        } else {
            pts.push(json!({
                "id": format!("collision-v3/{scene}/wg=256/unchecked"), "kernel": "collision-v3",
                "family": "collision", "scene": scene, "n_atoms": n, "workgroup": 256,
                "shader_checks": "unchecked", "seed": 1, "status": "skipped",
                "reason": "predicted 4.19 s per call exceeds --max-call-s 2"
            }));
        }
        let tg = 20e-6 + n as f64 / 3e9;
        let mut g = pt(
            "collision-grid",
            "grid",
            &scene,
            n,
            256,
            tg,
            "atom-steps",
            n as f64,
        );
        g["phases_ns"] = json!({"binning_ns": tg * 0.1e9, "sort_ns": tg * 0.3e9,
                                "search_ns": tg * 0.6e9, "total_ns": tg * 1.02e9});
        pts.push(g);
        if n == 4096 || n == 1 << 20 {
            let (k, fam, t, unit, work) = if n == 4096 {
                if auto_small == "collision-v3" {
                    (
                        "collision-v3",
                        "collision",
                        10e-6 + pairs / 2.1e12,
                        "pair-tests",
                        pairs,
                    )
                } else {
                    ("collision-grid", "grid", tg, "atom-steps", n as f64)
                }
            } else {
                ("collision-grid", "grid", tg, "atom-steps", n as f64)
            };
            let mut a = pt(k, fam, &scene, n, 256, t, unit, work);
            a["id"] = json!(format!("auto/{scene}/wg=256/unchecked"));
            a["choice"] = json!(format!("detection: N = {n}, model says -> {k}"));
            pts.push(a);
        }
    }
    pts
}

/// The LJ liquid: lj-v1-x2 (all pairs) against lj-cell, up to 4·64³ atoms.
fn grid_liquid_points() -> Vec<Value> {
    let mut pts = Vec::new();
    for &n in &[4000u64, 32000, 256000, 1048576] {
        let scene = format!("lj-liquid:n={n}");
        if n <= 32000 {
            let mut p = pt(
                "lj-v1-x2",
                "lj",
                &scene,
                n,
                128,
                nn(n) / 2.0e12,
                "pair-interactions",
                nn(n),
            );
            p["correctness"] = json!({"metric": "force-scale-l2", "ok": true, "value": 1e-6,
                "detail": "relative L2 error 1e-6, largest error on an atom 2e-5"});
            pts.push(p);
        }
        pts.push(pt(
            "lj-cell",
            "grid",
            &scene,
            n,
            128,
            10e-6 + n as f64 / 1.2e9,
            "atom-steps",
            n as f64,
        ));
    }
    pts
}

/// A PNG signature and IHDR chunk (enough for the report), plus an `acTL` chunk if animated.
fn png_header(w: u32, h: u32, frames: Option<u32>) -> Vec<u8> {
    let mut b = b"\x89PNG\r\n\x1a\n".to_vec();
    b.extend_from_slice(&13u32.to_be_bytes());
    b.extend_from_slice(b"IHDR");
    b.extend_from_slice(&w.to_be_bytes());
    b.extend_from_slice(&h.to_be_bytes());
    b.extend_from_slice(&[8, 6, 0, 0, 0, 0, 0, 0, 0]);
    if let Some(n) = frames {
        b.extend_from_slice(&8u32.to_be_bytes());
        b.extend_from_slice(b"acTL");
        b.extend_from_slice(&n.to_be_bytes());
        b.extend_from_slice(&[0; 8]);
    }
    b
}

/// A data directory with H100 and lavapipe files of every analysis, run documents and frames.
fn write_analyses_sample(root: &Path) {
    let data = root.join("data");
    let h100 = "NVIDIA H100 80GB HBM3";
    let lava = "llvmpipe (LLVM 15.0.7, 256 bits)";
    write_doc(
        &data.join("h100-lj.json"),
        sweep_doc(h100, "DiscreteGpu", lj_points()),
    );
    write_doc(
        &data.join("h100-grid-gas.json"),
        sweep_doc(h100, "DiscreteGpu", grid_gas_points("collision-v3")),
    );
    write_doc(
        &data.join("h100-grid-liquid.json"),
        sweep_doc(h100, "DiscreteGpu", grid_liquid_points()),
    );
    write_doc(
        &data.join("lavapipe-grid-gas.json"),
        sweep_doc(lava, "Cpu", grid_gas_points("collision-grid")),
    );
    write_doc(
        &data.join("lavapipe-response.json"),
        sweep_doc(lava, "Cpu", response_points()),
    );
    std::fs::create_dir_all(data.join("runs")).unwrap();
    write_doc(
        &data.join("runs/h100-run-liquid-1m.json"),
        json!({
            "command_line": ["atoms-bench", "run", "lj-liquid:n=1048576"],
            "scene": {"name": "lj-liquid:n=1048576", "n_atoms": 1048576},
            "adapter": {"name": h100, "backend": "Vulkan"},
            "kernels": ["lj-cell", "lj-kick", "drift"], "auto_choice": "forces: lj-cell",
            "steps": 200, "summary": {"checksum": "1"},
            "energy": {"relative_drift": -2.5e-6, "max_relative_deviation": 3e-6}
        }),
    );
    write_doc(
        &data.join("runs/h100-run-gas-4m.json"),
        json!({
            "scene": {"name": "gas:n=4194304", "n_atoms": 4194304},
            "adapter": {"name": h100, "backend": "Vulkan"},
            "kernels": ["collision-grid"], "steps": 200, "wall_s": 0.5,
            "summary": {}, "energy": {"relative_drift": 0.0}
        }),
    );
    write_doc(
        &data.join("runs/h100-verlet-1m.json"),
        json!({
            "scene": {"name": "lj-liquid:n=1048576", "n_atoms": 1048576},
            "adapter": {"name": h100, "backend": "Vulkan"},
            "kernels": ["lj-kick", "drift", "lj-verlet", "lj-kick"], "steps": 200,
            "wall_s": 0.5,
            "verlet": {"skin": 0.3, "rebuilds_during_steps": 20, "stats": {"builds": 21, "max_neighbours": 95}},
            "summary": {}, "energy": {"relative_drift": -1e-4}
        }),
    );
    for (file, kernel, wall, verlet) in [
        ("runs/h100-cell-32k.json", "lj-cell", 0.5, json!(null)),
        (
            "runs/h100-verlet-32k.json",
            "lj-verlet",
            0.4,
            json!({"skin": 0.3, "rebuilds_during_steps": 10, "stats": {"builds": 11, "max_neighbours": 95}}),
        ),
    ] {
        write_doc(
            &data.join(file),
            json!({
                "scene": {"name": "lj-liquid:n=32000", "n_atoms": 32000},
                "adapter": {"name": h100, "backend": "Vulkan"},
                "kernels": ["lj-kick", "drift", kernel, "lj-kick"], "steps": 100,
                "wall_s": wall, "verlet": verlet,
                "summary": {}, "energy": {"relative_drift": -1e-4}
            }),
        );
    }
    let frames = root.join("frames");
    std::fs::create_dir_all(&frames).unwrap();
    for (name, w, h, anim) in [
        ("lavapipe-bounce-step0.png", 480, 360, None),
        ("lavapipe-bounce-step60.png", 480, 360, None),
        ("h100-plan-step300.png", 480, 360, None),
        ("preview-bounce.png", 320, 240, Some(12)),
    ] {
        std::fs::write(frames.join(name), png_header(w, h, anim)).unwrap();
    }
    std::fs::write(frames.join("h100-render-log.txt"), b"not a frame").unwrap();
}

pub(super) fn assert_has(readme: &str, needles: &[&str]) {
    for n in needles {
        assert!(readme.contains(n), "README lacks {n:?}:\n{readme}");
    }
}

#[test]
fn analyses_are_computed_from_the_data() {
    let tmp = TempDir::new("analyses");
    write_analyses_sample(&tmp.0);
    let files = report::generate(&tmp.data(), &tmp.0).unwrap();
    let readme = readme_of(&files);
    // The 1e9 whole-step target is for N near 1M; a 32k liquid run meets the in.lj-size one.
    assert_has(
        &readme,
        &[
            "| whole steps of `runs/h100-verlet-32k.json` (issues 7, 14) | NVIDIA H100 80GB HBM3 (Vulkan) | 8.00e6 atom-steps/s (100 steps of N = 32000, lj-verlet) | **missed** (2.7% of 3.00e8) |",
            // The 1M target is lj-cell's: another force kernel near 1M gets no verdict.
            "| whole steps of `runs/h100-verlet-1m.json` (issues 7, 14) | NVIDIA H100 80GB HBM3 (Vulkan) | 4.19e8 atom-steps/s (200 steps of N = 2^20, lj-verlet) | — (the target is lj-cell's) |",
        ],
    );
    let names = names_of(&files, &tmp.0);
    assert_calibration_and_runs(&readme, &names);
    assert_lj(&readme);
    assert_elastic(&readme);
    assert_grid(&readme);
    assert_targets(&readme);
    assert_frames(&readme);
    assert_figures(&files, &readme, &names);
    assert_deterministic_and_checked(&tmp, &files);
}

fn assert_calibration_and_runs(readme: &str, names: &[String]) {
    // Calibration: one compact table, no family section; auto points: no generic section.
    assert_has(
        readme,
        &[
            "## Calibration\n",
            "| `h100-lj.json` | NVIDIA H100 80GB HBM3 (Vulkan) | calib-fma |",
        ],
    );
    assert!(!readme.contains("## Family `calibration`"), "{readme}");
    assert!(!readme.contains("## Family `auto`"), "{readme}");
    assert!(
        !names.iter().any(|n| n.starts_with("figures/calibration")),
        "{names:?}"
    );
    // Run documents are read from runs/, never as sweeps.
    let data_sets = &readme[..readme.find("## Performance targets").unwrap()];
    assert!(
        !data_sets.contains("| `runs/"),
        "run documents are not sweep devices"
    );
    assert_has(
        readme,
        &["Run documents (`atoms-bench run --json`, whole simulation steps; listed with the grid): `runs/h100-cell-32k.json`, `runs/h100-run-gas-4m.json`, `runs/h100-run-liquid-1m.json`, `runs/h100-verlet-1m.json`, `runs/h100-verlet-32k.json`."],
    );
}

fn assert_lj(readme: &str) {
    // Lennard-Jones: time at equal N, the atomics, run to run, error growth.
    assert_has(
        readme,
        &[
            "### Lennard-Jones: v1 against v2, the cost of the atomics, accuracy",
            "#### NVIDIA H100 80GB HBM3 (Vulkan), scene `gas` (`h100-lj.json`)",
            "**Does lj-v2 beat lj-v1? Only at N = 2^16 – 2^18.**",
            "lj-v2-native / lj-v2-cas (time) is 0.77 at every N: native is faster at N = 2^12 – 2^18.",
            "| lj-v2-native | wg=128 unchecked | 2^12 | 5 | 100 of 12288 | 0.8% | 4.77e-7 | 2.00e-6 |",
            "lj-v1 as N^1.00 (from 4.10e-6 at N = 2^12 to 2.62e-4 at N = 2^18)",
            "lj-v2-native as N^0.10",
            "consistent with the smaller exponent",
            "of the H100 target of 1.50e12 (met)",
            "#### NVIDIA H100 80GB HBM3 (Vulkan), scene `lj-liquid` (`h100-grid-liquid.json`)",
            "Only v1 kernels were measured here",
        ],
    );
}

fn assert_grid(readme: &str) {
    // Grid against all pairs: crossovers, auto at both ends, phases, whole steps.
    assert_has(
        readme,
        &[
            "## Grid cell lists against all pairs",
            "**Crossover:** between N = 2^12 and 2^16 (the grid is faster from N = 2^16 on",
            "All pairs was not measured above N = 2^20 (at N = 2^22: skipped — predicted 4.19 s per call exceeds --max-call-s 2); the grid goes on to N = 2^22.",
            "**auto picked the faster method at both ends of the sweep.** At the smallest N, 2^12, auto chose collision-v3 (all pairs) and all pairs was faster",
            "**auto did not pick the faster method at both ends of the sweep.** At the smallest N, 2^12, auto chose collision-grid (the grid) and all pairs was faster",
            "#### Scene `lj-liquid`",
            "**Crossover:** between N = 4000 and 32000",
            "The search phase takes the most time at every N measured. At the largest N, 4194304 (2^22), it takes 60.0% of the phase sum.",
            "| `runs/h100-run-liquid-1m.json` | NVIDIA H100 80GB HBM3 (Vulkan) | lj-liquid:n=1048576 | 2^20 | 200 | lj-cell → lj-kick → drift | forces: lj-cell | — | not recorded | — | -2.50e-6 |",
            "| `runs/h100-run-gas-4m.json` | NVIDIA H100 80GB HBM3 (Vulkan) | gas:n=4194304 | 2^22 | 200 | collision-grid | — | — | 0.500 s | 1.68e9 | 0.00e0 |",
            // lj-verlet against lj-cell over the same steps: 0.4 s against 0.5 s is 1.25x.
            "| NVIDIA H100 80GB HBM3 (Vulkan) | lj-liquid:n=32000 | 32000 | 100 | 6.40e6 | 8.00e6 | 1.25× | skin 0.300: 10 rebuilds (one per 10.0 steps), ≤ 95 neighbours | `runs/h100-cell-32k.json`, `runs/h100-verlet-32k.json` |",
            "lj-verlet was more than 5% faster than lj-cell in 1, more than 5% slower in 0, and within 5% in 0 of 1 comparisons",
            "1 of 5 document(s) record no wall time",
            // The cost model against the data: N/2 over all pairs / grid at the largest
            // common N, 740 tests per atom on the gas (2^20), 1146 on the liquid (32000).
            "The data imply a grid cost per atom, in all-pairs tests (N/2 over all pairs / grid), of",
            "740 at N = 2^20.",
            "1146 at N = 32000.",
            // With the models' candidate costs, the atom costs that match: 740 - 3 x 3.38 on the
            // gas (candidate cost 3), 1146 - 0.3 x 356 on the liquid (candidate cost 0.3).
            "With its candidate cost, the atom cost that matches N = 2^20 is 730 (the model's 3000).",
            "With its candidate cost, the atom cost that matches N = 32000 is 1039 (the model's 0).",
        ],
    );
}

fn assert_targets(readme: &str) {
    // A collision scene and an LJ scene are of two kinds: no line is fitted through them.
    assert!(!readme.contains("**The cost model fitted to this device**"));
    // Targets.
    assert_has(
        readme,
        &[
            "## Performance targets",
            "| lj-v1 without cutoff ≥ 1.50e12 pair interactions/s at N ≥ 2^18 (issue 5) | NVIDIA H100 80GB HBM3 (Vulkan) | 2.00e12 (lj-v1-x2 wg=128 unchecked at N = 2^18); lj-v1 itself: 1.60e12 (lj-v1 wg=128 unchecked at N = 2^18) | met (133.3% of the target) |",
            "| lj-cell on lj-liquid at N ≈ 2^20 ≥ 1.00e9 atom-steps/s (issue 7) | NVIDIA H100 80GB HBM3 (Vulkan) | 1.19e9 (lj-cell wg=128 unchecked at N = 2^20) | met (118.6% of the target) |",
            "| collision-grid on gas at N ≥ 2^22 ≥ 2.00e9 atom-steps/s (issue 7) | NVIDIA H100 80GB HBM3 (Vulkan) | 2.96e9 (collision-grid wg=256 unchecked at N = 2^22) | met (147.9% of the target) |",
            "|  | llvmpipe (LLVM 15.0.7, 256 bits) (Vulkan) | 2.96e9 (collision-grid wg=256 unchecked at N = 2^22) | — (an H100 target) |",
            "| whole steps of `runs/h100-run-gas-4m.json` (issues 7, 14) | NVIDIA H100 80GB HBM3 (Vulkan) | 1.68e9 atom-steps/s (200 steps of N = 2^22, collision-grid) | **missed** (83.9% of 2.00e9) |",
            "| whole steps of `runs/h100-run-liquid-1m.json` (issues 7, 14) | NVIDIA H100 80GB HBM3 (Vulkan) | no wall time in the document | — |",
            "| collision-v3, unchecked, ≥ 3.00e12 pair tests/s at N ≥ 2^18 (issue 14) | NVIDIA H100 80GB HBM3 (Vulkan) | 2.10e12",
            "| collision-v3 faster than v1 at every N ≥ 4096 (issue 3) | NVIDIA H100 80GB HBM3 (Vulkan) | faster beyond the noise at 3 of 3 N",
        ],
    );
}

fn assert_frames(readme: &str) {
    // Frames: grouped by scene, lavapipe before the H100, previews linked; non-PNG ignored.
    assert_has(
        readme,
        &[
            "## Sanity frames",
            "3 still frame(s) and 1 animated preview(s), from lavapipe, H100.",
            "### `bounce`\n\n**lavapipe**: step 0, step 60 (480 × 360).",
            "![lavapipe, bounce, step 60](frames/lavapipe-bounce-step60.png)",
            "Animated preview (APNG, 12 frames, 320 × 240): [`preview-bounce.png`](frames/preview-bounce.png)",
            "### `plan`\n\n**H100**: step 300 (480 × 360).",
        ],
    );
    assert!(!readme.contains("render-log"), "{readme}");
    assert!(readme.find("### `bounce`") < readme.find("### `plan`"));
}

fn assert_figures(files: &[(PathBuf, Vec<u8>)], readme: &str, names: &[String]) {
    // The analyses' figures exist and are linked.
    for stem in [
        "lj-accuracy-gas-nvidia-h100-80gb-hbm3-vulkan",
        "grid-atom-steps-nvidia-h100-80gb-hbm3-vulkan",
        "grid-atom-steps-llvmpipe-llvm-15-0-7-256-bits-vulkan",
        "grid-phases-collision-grid-gas-layout-random-nvidia-h100-80gb-hbm3-vulkan",
    ] {
        for ext in ["svg", "png"] {
            let name = format!("figures/{stem}.{ext}");
            assert!(names.contains(&name), "{name} not in {names:?}");
            assert!(readme.contains(&name), "README does not link {name}");
        }
    }
    let svg = |stem: &str| {
        let (_, b) = files
            .iter()
            .find(|(p, _)| p.ends_with(format!("figures/{stem}.svg")))
            .unwrap();
        String::from_utf8(b.clone()).unwrap()
    };
    let acc = svg("lj-accuracy-gas-nvidia-h100-80gb-hbm3-vulkan");
    assert!(acc.contains("force error / force scale, against f64") && acc.contains("lj-v2-cas"));
    let steps = svg("grid-atom-steps-nvidia-h100-80gb-hbm3-vulkan");
    assert!(steps.contains("target collision-grid,") && steps.contains("target lj-cell, liquid"));
    assert!(!svg("grid-atom-steps-llvmpipe-llvm-15-0-7-256-bits-vulkan").contains("target"));
    for link in readme.split("(figures/").skip(1) {
        let target = format!("figures/{}", &link[..link.find(')').unwrap()]);
        assert!(
            names.contains(&target),
            "README links {target}, not produced"
        );
    }
}

fn assert_deterministic_and_checked(tmp: &TempDir, files: &[(PathBuf, Vec<u8>)]) {
    // Deterministic, and the staleness check sees the frames.
    assert!(files == report::generate(&tmp.data(), &tmp.0).unwrap());
    report::write(&tmp.data(), &[], &tmp.0).unwrap();
    assert!(report::check(&tmp.data(), &[], &tmp.0).unwrap().is_empty());
    std::fs::write(
        tmp.0.join("frames/h100-huge-step0.png"),
        png_header(8, 8, None),
    )
    .unwrap();
    let problems = report::check(&tmp.data(), &[], &tmp.0).unwrap();
    assert_eq!(problems.len(), 1, "{problems:?}");
    assert!(problems[0].starts_with("differs:") && problems[0].ends_with("frames.md"));
}

#[test]
fn targets_without_h100_data_say_not_measured() {
    let tmp = TempDir::new("no-h100");
    write_doc(
        &tmp.data().join("lavapipe-response.json"),
        sweep_doc("llvmpipe (LLVM 15.0.7, 256 bits)", "Cpu", response_points()),
    );
    let files = report::generate(&tmp.data(), &tmp.0).unwrap();
    let readme = readme_of(&files);
    assert_has(
        &readme,
        &[
            "|  | H100 | not measured: no H100 or H200 data with collision-v3 unchecked at N ≥ 2^18 yet | — |",
            "| lj-v1 without cutoff ≥ 1.50e12 pair interactions/s at N ≥ 2^18 (issue 5) | H100 | not measured",
            "| collision-grid on gas at N ≥ 2^22 ≥ 2.00e9 atom-steps/s (issue 7) | H100 | not measured",
            "No frames yet",
        ],
    );
    // No grid points and no run documents: no grid section.
    assert!(!readme.contains("## Grid cell lists"), "{readme}");
}

/// Writes the analyses sample's report to `$XTASK_ANALYSES_SAMPLE_OUT` (to look at by eye).
#[test]
fn analyses_sample_out() {
    let Some(out) = std::env::var_os("XTASK_ANALYSES_SAMPLE_OUT") else {
        return;
    };
    let out = std::path::PathBuf::from(out);
    std::fs::create_dir_all(out.join("data")).unwrap();
    write_analyses_sample(&out);
    report::write(&out.join("data"), &[], &out).unwrap();
}
