//! Faults survived: a sweep killed with `kill -9` loses no finished point and `--resume`
//! completes it; a second writer of the same `--out` is refused; a lost device marks the rest
//! of a sweep failed and keeps the document valid; a run that blows up is `unstable`, untimed,
//! with its step; a size beyond the adapter's limits is refused before any allocation; a
//! deliberately wrong force kernel fails `run --check`. No verdict here depends on how fast
//! the machine is: waits poll for a state, with generous limits.

use std::path::{Path, PathBuf};
use std::process::{Child, Command, Output, Stdio};
use std::time::{Duration, Instant};

use serde_json::Value;

fn bin() -> Command {
    Command::new(env!("CARGO_BIN_EXE_atoms-bench"))
}

fn dir(tag: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("atoms-bench-faults-{}-{tag}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

/// The largest storage binding the adapter allows, in bytes.
fn binding_limit(ctx: &atoms_bench::gpu::GpuContext) -> u64 {
    ctx.caps
        .max_storage_buffer_binding_size
        .min(ctx.caps.max_buffer_size)
}

fn text(o: &Output) -> String {
    format!(
        "{}{}",
        String::from_utf8_lossy(&o.stdout),
        String::from_utf8_lossy(&o.stderr)
    )
}

fn points(path: &Path) -> Vec<Value> {
    let doc: Value = serde_json::from_str(&std::fs::read_to_string(path).unwrap()).unwrap();
    doc["points"].as_array().unwrap().clone()
}

/// A sweep of several slow-enough points (each takes its full budget on any device).
fn long_sweep(out: &Path) -> Command {
    let mut c = bin();
    c.args([
        "sweep",
        "--kernels",
        "collision-v1,v3",
        "--atoms",
        "256,512,1024",
        "--budget-s",
        "0.3",
        "--min-samples",
        "3",
        "--target-noise",
        "0.0001",
        "--out",
    ])
    .arg(out)
    .stdout(Stdio::null())
    .stderr(Stdio::null());
    c
}

/// Polls until `done()` or the limit (a limit, not a timing: it only bounds a hung test).
fn wait_for(what: &str, mut done: impl FnMut() -> bool) {
    let t0 = Instant::now();
    while !done() {
        assert!(
            t0.elapsed() < Duration::from_secs(600),
            "waited 600 s for {what}"
        );
        std::thread::sleep(Duration::from_millis(50));
    }
}

fn finished_points(out: &Path) -> usize {
    std::fs::read_to_string(out)
        .ok()
        .and_then(|t| serde_json::from_str::<Value>(&t).ok())
        .map_or(0, |d| {
            d["points"].as_array().map_or(0, |p| {
                p.iter().filter(|p| p["kernel"] != "calib-fma").count()
            })
        })
}

fn kill(mut child: Child) {
    let _ = child.kill(); // SIGKILL on Unix: no destructor, no lock clean-up
    let _ = child.wait();
}

#[test]
fn kill_9_mid_sweep_loses_no_point_and_resume_completes_it() {
    if crate::gpu().is_none() {
        return;
    }
    let out = dir("kill").join("sweep.json");
    let child = long_sweep(&out).spawn().unwrap();
    wait_for("the first finished point", || finished_points(&out) >= 1);
    kill(child);
    let before = points(&out);
    assert!(
        before.len() >= 2,
        "calibration and at least one point survive the kill"
    );
    let o = long_sweep(&out)
        .arg("--resume")
        .stderr(Stdio::piped())
        .output()
        .unwrap();
    assert_eq!(
        o.status.code(),
        Some(0),
        "the killed sweep's lock does not block: {}",
        text(&o)
    );
    let after = points(&out);
    assert_eq!(after.len(), 1 + 2 * 3, "calibration and every point");
    for p in &before {
        let q = after.iter().find(|q| q["id"] == p["id"]).unwrap();
        assert_eq!(p, q, "a point finished before the kill is kept as it was");
    }
}

#[test]
fn a_second_sweep_on_the_same_out_is_refused() {
    if crate::gpu().is_none() {
        return;
    }
    let out = dir("lock").join("sweep.json");
    let lock = PathBuf::from(format!("{}.lock", out.display()));
    let first = long_sweep(&out).spawn().unwrap();
    // The owner writes its pid once it holds the lock.
    wait_for("the first sweep's lock", || {
        std::fs::read_to_string(&lock).is_ok_and(|t| !t.trim().is_empty())
    });
    let second = long_sweep(&out).stderr(Stdio::piped()).output().unwrap();
    kill(first);
    assert_eq!(second.status.code(), Some(2), "{}", text(&second));
    assert!(
        text(&second).contains("being written by another process"),
        "{}",
        text(&second)
    );
}

#[test]
fn a_lost_device_marks_the_rest_failed_and_keeps_the_document_valid() {
    if crate::gpu().is_none() {
        return;
    }
    let out = dir("lost").join("sweep.json");
    let o = long_sweep(&out)
        .env(atoms_bench::fault::ENV, "lose-device-after=2")
        .stderr(Stdio::piped())
        .stdout(Stdio::piped())
        .output()
        .unwrap();
    assert_eq!(o.status.code(), Some(1), "{}", text(&o));
    assert!(text(&o).contains("device was lost"), "{}", text(&o));
    let doc = atoms_bench::bench::results::Document::load(&out).expect("still a valid document");
    assert_eq!(doc.points.len(), 1 + 2 * 3, "every point has a record");
    let lost: Vec<_> = doc
        .points
        .iter()
        .filter(|p| {
            p.reason
                .as_deref()
                .is_some_and(|r| r.contains("device lost"))
        })
        .collect();
    assert_eq!(
        lost.len(),
        7 - 2,
        "the points after the loss are failed: {:?}",
        doc.points
    );
    assert!(lost
        .iter()
        .all(|p| p.status == atoms_bench::bench::results::Status::Failed && p.timing.is_none()));
}

#[test]
fn a_run_that_blows_up_is_unstable_untimed_and_names_its_step() {
    if crate::gpu().is_none() {
        return;
    }
    let json = dir("blowup").join("run.json");
    let o = bin()
        .args([
            "run",
            "lj-liquid:cells=4,dt=0.2",
            "--steps",
            "200",
            "--lj-kernel",
            "lj-cell",
            "--json",
        ])
        .arg(&json)
        .output()
        .unwrap();
    assert_eq!(o.status.code(), Some(3), "{}", text(&o));
    assert!(
        text(&o).contains("UNSTABLE") && text(&o).contains("blew up at step"),
        "{}",
        text(&o)
    );
    let doc: Value = serde_json::from_str(&std::fs::read_to_string(&json).unwrap()).unwrap();
    assert_eq!(doc["status"], "unstable");
    let step = doc["unstable_at_step"].as_u64().unwrap();
    assert!((1..=200).contains(&step), "{step}");
    assert!(
        doc["wall_s"].is_null() && doc["atom_steps_per_s"].is_null(),
        "never timed"
    );

    // The same scene at the standard dt stays stable.
    let o = bin()
        .args([
            "run",
            "lj-liquid:cells=4",
            "--steps",
            "50",
            "--lj-kernel",
            "lj-cell",
        ])
        .output()
        .unwrap();
    assert_eq!(o.status.code(), Some(0), "{}", text(&o));
}

#[test]
fn a_size_beyond_the_adapters_limits_is_refused_before_anything_runs() {
    let Some(ctx) = crate::gpu() else { return };
    let limit = binding_limit(ctx);
    // The smallest power of two whose positions (3 x 4 bytes an atom) exceed the binding.
    let e = (limit / 12 + 1)
        .next_power_of_two()
        .trailing_zeros()
        .min(30);
    let out = dir("limit").join("sweep.json");
    let o = bin()
        .args([
            "sweep",
            "--kernels",
            "collision-v1",
            "--atoms",
            &format!("2^10,2^{e}"),
            "--out",
        ])
        .arg(&out)
        .output()
        .unwrap();
    assert_eq!(o.status.code(), Some(2), "{}", text(&o));
    for f in [
        "max_storage_buffer_binding_size",
        &format!("positions of {} atoms", 1u64 << e),
    ] {
        assert!(text(&o).contains(f), "lacks {f:?}: {}", text(&o));
    }
    assert!(
        !out.exists(),
        "nothing was measured, not even the 2^10 point"
    );
}

/// The checker without false alarms still catches a bug: the same liquid passes with the
/// right kernel and fails (exit 3) with a force kernel whose epsilon is 0.1% off.
#[test]
fn check_passes_the_liquid_and_catches_a_wrong_force_kernel() {
    if crate::gpu().is_none() {
        return;
    }
    for kernel in ["lj-cell", "lj-verlet"] {
        let run = |fault: Option<&str>| {
            let mut c = bin();
            c.args([
                "run",
                "lj-liquid:cells=10",
                "--steps",
                "20",
                "--lj-kernel",
                kernel,
                "--check",
            ]);
            if let Some(f) = fault {
                c.env(atoms_bench::fault::ENV, f);
            }
            c.output().unwrap()
        };
        let good = run(None);
        assert_eq!(good.status.code(), Some(0), "{kernel}: {}", text(&good));
        let bad = run(Some("lj-epsilon"));
        assert_eq!(
            bad.status.code(),
            Some(3),
            "{kernel} with a wrong epsilon: {}",
            text(&bad)
        );
        assert!(text(&bad).contains("DISAGREES"), "{}", text(&bad));
    }
}

/// The contact lists (16 u32 an atom) are the largest per-atom binding, and only the elastic
/// responses use them: a state without a response needs positions' room only, and an elastic
/// sweep point too large for its lists is refused by name before anything runs.
#[test]
fn only_elastic_states_need_room_for_contact_lists() {
    let Some(ctx) = crate::gpu() else { return };
    let limit = binding_limit(ctx);
    let capacity = atoms_bench::gpu::CONTACT_CAPACITY as u64;
    // The smallest power of two whose contact lists exceed the binding; its positions fit.
    let e = (limit / (4 * capacity) + 1)
        .next_power_of_two()
        .trailing_zeros();
    let n = 1u64 << e;
    assert!(
        12 * n <= limit,
        "positions of 2^{e} atoms fit in {limit} bytes"
    );
    atoms_bench::gpu::check_atoms_fit(ctx, n, false, false).unwrap();
    let err = atoms_bench::gpu::check_atoms_fit(ctx, n, false, true).unwrap_err();
    assert!(err.to_string().contains("contact lists"), "{err}");

    let out = dir("contacts").join("sweep.json");
    let o = bin()
        .args([
            "sweep",
            "--kernels",
            "collision-v3",
            "--response",
            "elastic-rotation",
        ])
        .args(["--atoms", &format!("2^{e}"), "--out"])
        .arg(&out)
        .output()
        .unwrap();
    assert_eq!(o.status.code(), Some(2), "{}", text(&o));
    let want = format!("contact lists of {n} atoms");
    assert!(text(&o).contains(&want), "lacks {want:?}: {}", text(&o));
    assert!(!out.exists());
}

/// A state made without contact lists refuses, by kernel name, the calls that would fill or
/// read them, rather than writing past its stub buffer.
#[test]
fn a_state_without_contact_lists_refuses_the_elastic_kernels() {
    use atoms_bench::gpu::shader::ShaderChecks;
    use atoms_bench::gpu::{GpuState, SoaState, StateDesc};
    use atoms_bench::kernels::pipelines::{dispatch_once, DeviceState, PipelineKey, Pipelines};
    use atoms_bench::kernels::KernelId;
    let _g = crate::gpu_lock();
    let Some(ctx) = crate::gpu() else { return };
    let soa = SoaState::from_aos(&[[1.0; 3], [1.3; 3]], &[[0.0; 3]; 2]);
    let desc = StateDesc::plain([0.0; 3], [4.0; 3], 0.25, 64);
    let mut state = DeviceState::new(GpuState::new(ctx, &soa, &desc).unwrap());
    let mut p = Pipelines::new();
    let detect = PipelineKey::new(KernelId::CollisionV3, 64, ShaderChecks::Checked);
    dispatch_once(ctx, &mut p, &mut state, detect).unwrap();
    let recording = PipelineKey {
        options: atoms_bench::gpu::shader::options::CONTACTS,
        ..detect
    };
    for key in [
        recording,
        PipelineKey::new(KernelId::ContactSelect, 64, ShaderChecks::Checked),
        PipelineKey::new(KernelId::ElasticRotation, 64, ShaderChecks::Checked),
    ] {
        let err = dispatch_once(ctx, &mut p, &mut state, key)
            .unwrap_err()
            .to_string();
        assert!(
            err.contains(key.kernel.name()) && err.contains("contact lists"),
            "{err}"
        );
    }
}

/// A fault value that names no fault (a typo) is refused with exit 2 before any work, rather
/// than ignored: a run must never pass for one with the fault injected. Needs no adapter.
#[test]
fn an_unknown_fault_value_exits_2_naming_it() {
    for (value, expect) in [
        ("lj-epsilom", "is not a known fault"),
        ("lose-device-after=two", "takes a point count"),
    ] {
        let o = bin()
            .args(["list"])
            .env(atoms_bench::fault::ENV, value)
            .output()
            .unwrap();
        let t = text(&o);
        assert_eq!(o.status.code(), Some(2), "{value}: {t}");
        assert!(t.contains(value) && t.contains(expect), "{value}: {t}");
        assert!(!t.contains("adapters"), "{value}: ran before refusing: {t}");
    }
    let known = bin()
        .args(["list"])
        .env(atoms_bench::fault::ENV, "lj-epsilon")
        .output()
        .unwrap();
    assert_ne!(known.status.code(), Some(2), "{}", text(&known));
}
