//! The CI regression gate on lavapipe (its own test binary, so that no other GPU test runs
//! beside it and disturbs its timings). A small sweep of every kernel family at small N, with
//! the same settings each time, is compared with the baseline committed in
//! `.ci/baseline-lavapipe.json`: a clear slowdown (beyond both the noise and the threshold,
//! after dividing by the calibration kernel timed in the same sweep) or any correctness failure
//! fails the test. `ATOMS_BENCH_BLESS=1` rewrites the baseline instead.

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

/// The two fixed sweeps: pair kernels at N where one call takes 10-60 ms on lavapipe, per-atom
/// kernels at an N where one call takes several milliseconds. Shorter calls are bimodal there
/// (collision-v1 at N = 512 took 0.8 ms in one run and 1.5 ms in the next): their drift would
/// drown any real change.
const SWEEPS: &[(&str, &str, &str)] = &[
    (
        ".ci/baseline-lavapipe-collision.json",
        "collision-v1,v2,v3",
        "2048,4096",
    ),
    (
        ".ci/baseline-lavapipe-per-atom.json",
        "update-position,border,gravity,freeze",
        "256k",
    ),
    (".ci/baseline-lavapipe-mesh.json", "move-vertices", "4k"),
];
/// Relative change a kernel may show before it can count as a slowdown: lavapipe runs on the
/// CI machine's two cores, and run-to-run drift of up to 40% was seen there on an idle
/// machine; a real regression of 2x (like the one this gate caught when detection started
/// filling contact lists it did not need: +60% to +145%) still fails.
const THRESHOLD: &str = "0.75";

fn bin() -> Command {
    Command::new(env!("CARGO_BIN_EXE_atoms-bench"))
}

fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

fn temp(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("atoms-bench-regression-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    dir.join(name)
}

fn show(o: &Output) -> String {
    format!(
        "stdout:\n{}\nstderr:\n{}",
        String::from_utf8_lossy(&o.stdout),
        String::from_utf8_lossy(&o.stderr)
    )
}

fn gpu_available() -> bool {
    match atoms_bench::gpu::GpuContext::new(None) {
        Ok(_) => true,
        Err(e) => {
            if std::env::var(atoms_bench::gpu::ALLOW_NO_GPU_ENV).is_ok_and(|v| v == "1") {
                eprintln!("SKIPPED REGRESSION GATE: no usable adapter ({e}); ATOMS_BENCH_ALLOW_NO_GPU=1 allows the skip");
                false
            } else {
                panic!("no GPU adapter: {e}. Install mesa-vulkan-drivers, or set ATOMS_BENCH_ALLOW_NO_GPU=1 to skip loudly");
            }
        }
    }
}

/// One fixed regression sweep: the same settings every time.
fn regression_sweep(kernels: &str, atoms: &str, out: &Path) -> Output {
    bin()
        .args([
            "sweep",
            "--kernels",
            kernels,
            "--atoms",
            atoms,
            "--workgroup",
            "64",
            "--budget-s",
            "1.0",
            "--target-noise",
            "0.01",
            "--seed",
            "1",
            "--out",
        ])
        .arg(out)
        .output()
        .unwrap()
}

fn compare(base: &Path, new: &Path) -> Output {
    bin()
        .args(["compare", "--threshold", THRESHOLD])
        .arg(base)
        .arg(new)
        .output()
        .unwrap()
}

#[test]
fn lavapipe_sweep_has_no_regression_against_the_baseline() {
    if !gpu_available() {
        return;
    }
    for (i, (baseline, kernels, atoms)) in SWEEPS.iter().enumerate() {
        let baseline = root().join(baseline);
        let new = temp(&format!("new-{i}.json"));
        let run = regression_sweep(kernels, atoms, &new);
        assert!(
            run.status.success(),
            "the regression sweep failed:\n{}",
            show(&run)
        );
        if std::env::var("ATOMS_BENCH_BLESS").is_ok_and(|v| v == "1") {
            std::fs::copy(&new, &baseline).unwrap();
            eprintln!("blessed {}", baseline.display());
            continue;
        }
        let adapter = atoms_bench::bench::results::Document::load(&new)
            .unwrap()
            .adapter
            .name;
        if !adapter.contains("llvmpipe") {
            eprintln!("NOTE: the baseline is for lavapipe and this adapter is {adapter}: timings are compared anyway, normalised by calib-fma");
        }
        let c = compare(&baseline, &new);
        println!("{}", show(&c));
        assert_eq!(
            c.status.code(),
            Some(0),
            "regression against {}:\n{}",
            baseline.display(),
            show(&c)
        );
    }
}

/// The gate can fail: a doctored copy of the baseline with one kernel twice as slow, and one
/// with a failed correctness check, must both give exit code 1.
#[test]
fn compare_exits_1_on_a_doctored_slowdown_and_on_worse_correctness() {
    let baseline = root().join(SWEEPS[0].0);
    let text = std::fs::read_to_string(&baseline).unwrap();
    let mut slow: serde_json::Value = serde_json::from_str(&text).unwrap();
    let mut doctored = 0;
    for p in slow["points"].as_array_mut().unwrap() {
        if p["kernel"] == "collision-v3" {
            let t = &mut p["timing"];
            for key in ["median_ns", "min_ns", "mean_ns", "mad_ns", "stdev_ns"] {
                t[key] = serde_json::json!(t[key].as_f64().unwrap() * 2.0);
            }
            let samples: Vec<f64> = t["samples_ns"]
                .as_array()
                .unwrap()
                .iter()
                .map(|x| x.as_f64().unwrap() * 2.0)
                .collect();
            t["samples_ns"] = serde_json::json!(samples);
            doctored += 1;
        }
    }
    assert!(doctored > 0);
    let slow_path = temp("slow.json");
    std::fs::write(&slow_path, serde_json::to_string(&slow).unwrap()).unwrap();
    let c = compare(&baseline, &slow_path);
    assert_eq!(
        c.status.code(),
        Some(1),
        "a 2x slowdown must fail the gate:\n{}",
        show(&c)
    );
    assert!(String::from_utf8_lossy(&c.stdout).contains("Slower"));

    let same = compare(&baseline, &baseline);
    assert_eq!(
        same.status.code(),
        Some(0),
        "a run equals itself:\n{}",
        show(&same)
    );

    let mut wrong: serde_json::Value = serde_json::from_str(&text).unwrap();
    for p in wrong["points"].as_array_mut().unwrap() {
        if p["kernel"] == "collision-v2" {
            p["correctness"]["ok"] = serde_json::json!(false);
        }
    }
    let wrong_path = temp("wrong.json");
    std::fs::write(&wrong_path, serde_json::to_string(&wrong).unwrap()).unwrap();
    let c = compare(&baseline, &wrong_path);
    assert_eq!(
        c.status.code(),
        Some(1),
        "worse correctness must fail the gate:\n{}",
        show(&c)
    );
    assert!(String::from_utf8_lossy(&c.stdout).contains("Worse"));
}
