//! criterion benches: the CPU twins (how long a check costs), and GPU kernels timed by GPU
//! timestamps through `iter_custom` (criterion then sees GPU time, not host time).
//!
//! `cargo bench --bench kernels` runs them on the first adapter; set ATOMS_BENCH_ALLOW_NO_GPU=1
//! to skip the GPU group (loudly) on a machine without one.

use std::time::Duration;

use atoms_bench::bench::timing::{self, TimingSettings};
use atoms_bench::cpu;
use atoms_bench::gpu::shader::ShaderChecks;
use atoms_bench::gpu::{GpuContext, GpuState, SoaState, StateDesc};
use atoms_bench::kernels::pipelines::{DeviceState, PipelineKey, Pipelines};
use atoms_bench::kernels::KernelId;
use atoms_bench::scene;
use criterion::{criterion_group, criterion_main, BenchmarkId, Criterion};

fn gas(n: usize) -> Vec<[f64; 3]> {
    scene::load(&format!("gas:n={n},layout=random"), 1)
        .unwrap()
        .pos
}

fn cpu_twins(c: &mut Criterion) {
    let mut g = c.benchmark_group("cpu-twin");
    g.sample_size(10);
    for n in [512usize, 2048] {
        let pos = gas(n);
        g.bench_with_input(
            BenchmarkId::new("colliding-pairs-all", n),
            &pos,
            |b, pos| b.iter(|| cpu::collision::colliding_pairs(pos, 0.2, usize::MAX)),
        );
        g.bench_with_input(
            BenchmarkId::new("colliding-pairs-grid", n),
            &pos,
            |b, pos| b.iter(|| cpu::collision::colliding_pairs_grid(pos, 0.2)),
        );
        let cfg = cpu::lj::LjConfig {
            sigma: 0.42,
            epsilon: 1.0,
            cutoff: None,
            attraction_only: false,
            shift: false,
            periodic: None,
        };
        g.bench_with_input(BenchmarkId::new("lj-forces", n), &pos, |b, pos| {
            b.iter(|| cpu::lj::forces(pos, &cfg, usize::MAX))
        });
    }
    g.finish();
}

fn gpu_kernels(c: &mut Criterion) {
    let ctx = match GpuContext::new(None) {
        Ok(ctx) => ctx,
        Err(e) => {
            if std::env::var("ATOMS_BENCH_ALLOW_NO_GPU").is_ok_and(|v| v == "1") {
                eprintln!("SKIPPED GPU BENCHES: {e}");
                return;
            }
            panic!("no GPU adapter: {e} (set ATOMS_BENCH_ALLOW_NO_GPU=1 to skip)");
        }
    };
    let mut g = c.benchmark_group(format!("gpu-time/{}", ctx.record.name));
    g.sample_size(10);
    for kernel in [KernelId::CollisionV1, KernelId::CollisionV3] {
        let n = 2048;
        let pos = gas(n);
        let soa = SoaState::from_aos(&pos, &vec![[0.0; 3]; n]);
        let desc = StateDesc::plain([-1.0; 3], [100.0; 3], 0.2, 8 * n as u32);
        let mut state = DeviceState::new(GpuState::new(&ctx, &soa, &desc).unwrap());
        state.set_params(&ctx, 64, 0);
        let key = PipelineKey::new(kernel, 64, ShaderChecks::Checked);
        let mut pipelines = Pipelines::new();
        g.bench_function(BenchmarkId::new(kernel.name(), n), |b| {
            b.iter_custom(|iters| {
                // Exactly `iters` GPU samples; criterion gets their summed GPU time.
                let settings = TimingSettings {
                    warmup: 0,
                    warmup_s: 0.0,
                    warmup_settle_s: 0.0,
                    min_samples: iters as u32,
                    max_samples: iters as u32,
                    target_rel_noise: 0.0,
                    budget_s: 1e9,
                };
                let m = timing::measure(&ctx, &settings, false, |enc, ts| {
                    pipelines.encode_plan(&ctx, enc, &mut state, &[key], ts)
                })
                .unwrap();
                Duration::from_nanos(m.samples.as_slice().iter().sum::<f64>() as u64)
            })
        });
    }
    g.finish();
}

criterion_group!(benches, cpu_twins, gpu_kernels);
criterion_main!(benches);
