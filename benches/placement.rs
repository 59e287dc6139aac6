//! Probe of the per-point spread on large states (report/archive/probes/README.md): are the slow
//! points a property of a set of buffers (where the driver placed them) or of the moment (a
//! state of the whole GPU)? K states of the same scene live side by side and one kernel is
//! timed on each in turn, for several rounds; then all are dropped and K fresh ones allocated,
//! and the rounds repeat. A state that stays slow while its neighbours stay fast, round after
//! round, points at placement; states that turn slow together point at the GPU.
//!
//! `cargo bench --bench placement` on the first adapter, with the environment variables
//! ATOMS_PLACEMENT_N (atoms, default 2^24), _KERNEL (default border), _STATES (4), _ROUNDS
//! (3), _SETS (2). One JSON line per measurement on stdout.

use std::time::Instant;

use atoms_bench::bench::stats::summarize;
use atoms_bench::bench::timing::{self, TimingSettings};
use atoms_bench::gpu::shader::ShaderChecks;
use atoms_bench::gpu::{GpuContext, GpuState, StateDesc};
use atoms_bench::kernels::pipelines::{DeviceState, PipelineKey, Pipelines};
use atoms_bench::kernels::KernelId;
use atoms_bench::scene;

fn env_or(name: &str, default: usize) -> usize {
    match std::env::var(name) {
        Ok(v) => v
            .parse()
            .unwrap_or_else(|_| panic!("{name}={v} is not a whole number")),
        Err(_) => default,
    }
}

fn main() {
    // `cargo bench` passes `--bench`; this probe takes no arguments.
    let n = env_or("ATOMS_PLACEMENT_N", 1 << 24);
    let states = env_or("ATOMS_PLACEMENT_STATES", 4);
    let rounds = env_or("ATOMS_PLACEMENT_ROUNDS", 3);
    let sets = env_or("ATOMS_PLACEMENT_SETS", 2);
    let name = std::env::var("ATOMS_PLACEMENT_KERNEL").unwrap_or_else(|_| "border".into());
    let kernel = KernelId::from_name(&name).unwrap_or_else(|| panic!("no kernel {name}"));
    let ctx = GpuContext::new(None).unwrap_or_else(|e| panic!("no GPU adapter: {e}"));
    let sc = scene::load(&format!("gas:n={n},layout=random"), 1).unwrap();
    let (soa, _) = atoms_bench::sim::initial_states(&sc, false);
    let desc = StateDesc {
        gravity: 0.005,
        ..StateDesc::plain(sc.min_ext, sc.max_ext, scene::ATOM_RADIUS, 1024)
    };
    let key = PipelineKey::new(kernel, 256, ShaderChecks::Checked);
    let mut pipelines = Pipelines::new();
    let settings = TimingSettings {
        warmup: 3,
        warmup_s: 0.1,
        warmup_settle_s: 0.0,
        min_samples: 30,
        max_samples: 30,
        target_rel_noise: 0.0,
        budget_s: 5.0,
    };
    let start = Instant::now();
    for set in 0..sets {
        let mut live: Vec<DeviceState> = (0..states)
            .map(|_| {
                let mut s = DeviceState::new(GpuState::new(&ctx, &soa, &desc).unwrap());
                s.set_params(&ctx, 256, 0);
                s
            })
            .collect();
        for round in 0..rounds {
            for (i, state) in live.iter_mut().enumerate() {
                let m = timing::measure(&ctx, &settings, false, |enc, ts| {
                    pipelines.encode_plan(&ctx, enc, state, &[key], ts)
                })
                .unwrap();
                let med = summarize(m.samples.as_slice()).map_or(f64::NAN, |s| s.median);
                let gap = summarize(&m.gaps_ns).map_or(f64::NAN, |s| s.median);
                println!(
                    "{{\"t_s\": {:.3}, \"kernel\": \"{name}\", \"n\": {n}, \"set\": {set}, \
                     \"round\": {round}, \"state\": {i}, \"median_ns\": {med}, \"gap_ns\": {gap}}}",
                    start.elapsed().as_secs_f64()
                );
            }
        }
        live.clear();
        ctx.wait().unwrap();
    }
}
