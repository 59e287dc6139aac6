//! When the grid pays (the all-pairs crossover model) and the grid's GPU phase timings.

use atoms_bench::bench::timing::{measure, TimingSettings};
use atoms_bench::gpu::shader::PassTimestamps;
use atoms_bench::gpu::shader::ShaderChecks;
use atoms_bench::gpu::{GpuContext, GpuError};
use atoms_bench::grid::{self, GridPipelines, GridSearch, GridState, Phase, PhaseTimestamps};
use atoms_bench::kernels::pipelines::{PipelineKey, Pipelines};
use atoms_bench::kernels::KernelId;
use atoms_bench::scene;

use crate::{gpu, gpu_lock};

use super::{jittered_liquid, lj_setup, scene_state, WG};

// ---- crossover ----

#[test]
fn recommendation_follows_n_density_and_range() {
    // Tiny scenes: all pairs. Large ones: the grid.
    use grid::Pairs::{Detection, Lj};
    assert!(!grid::recommended(Detection, 500, 0.8, 0.4));
    assert!(grid::recommended(Detection, 1 << 20, 0.8, 0.4));
    assert!(!grid::recommended(Lj, 100, 0.8442, 2.5));
    assert!(grid::recommended(Lj, 1 << 20, 0.8442, 2.5));
    // The H100's calibration (report/data/h100-grid-*.json): on the gas all pairs at 2^12 and
    // the grid at 2^16; on the liquid the grid at every N measured, from 256 (1.11x there).
    assert!(!grid::recommended(Detection, 4096, 0.8, 0.4));
    assert!(grid::recommended(Detection, 65536, 0.8, 0.4));
    for n in [256, 864, 2048, 4000] {
        assert!(grid::recommended(Lj, n, 0.8442, 2.5), "the liquid at {n}");
    }
    // A longer range needs more atoms before the grid pays.
    let crossover = |range: f64| {
        (8..30)
            .map(|k| 1usize << k)
            .find(|&n| grid::recommended(Lj, n, 0.8442, range))
            .unwrap()
    };
    assert!(crossover(2.5) < crossover(5.0));
    assert!(!grid::recommended(Lj, 1 << 20, 0.0, 2.5));
    // The lavapipe calibration: the gas from 256 atoms, the liquid from about 1000.
    let lp = grid::CrossoverModel::LAVAPIPE;
    assert!(lp.recommended(1024, 0.8, 0.4) && !lp.recommended(256, 0.8, 0.4));
    assert!(lp.recommended(1024, 0.8442, 2.5) && !lp.recommended(512, 0.8442, 2.5));
}

// ---- timing ----

#[test]
fn phase_timestamps_cover_the_call() {
    let Some(ctx) = gpu() else { return };
    if !ctx.caps.timestamps {
        eprintln!("SKIPPED: adapter has no timestamp queries");
        return;
    }
    let _g = gpu_lock();
    let s = scene::load("gas:n=3000,layout=random", 1).unwrap();
    let (state, _) = scene_state(ctx, &s);
    let grid = GridState::new(ctx, &state, 0.4, s.min_ext, s.max_ext, false).unwrap();
    let mut gp = GridPipelines::new(ctx, WG, ShaderChecks::Checked).unwrap();
    let t = grid::measure_phases(ctx, &mut gp, &state, &grid, GridSearch::Collision(0), 3).unwrap();
    assert!(
        t.binning_ns > 0.0 && t.sort_ns > 0.0 && t.search_ns > 0.0,
        "{t:?}"
    );
    assert!(t.total_ns >= t.binning_ns + t.search_ns, "{t:?}");
    assert_eq!(Phase::ALL.map(Phase::name), ["binning", "sort", "search"]);
    // The explicit form works too.
    let qs = ctx.device.create_query_set(&wgpu::QuerySetDescriptor {
        label: None,
        ty: wgpu::QueryType::Timestamp,
        count: 6,
    });
    let ts = PhaseTimestamps {
        query_set: &qs,
        phases: [(0, 1), (2, 3), (4, 5)],
    };
    let mut enc = ctx.device.create_command_encoder(&Default::default());
    state.encode_clear_detection(&mut enc);
    gp.encode_collision(ctx, &mut enc, &state, &grid, Some(&ts))
        .unwrap();
    ctx.queue.submit([enc.finish()]);
    ctx.wait().unwrap();
}

fn env_or<T: std::str::FromStr>(name: &str, default: T) -> T {
    std::env::var(name)
        .ok()
        .and_then(|v| v.parse().ok())
        .unwrap_or(default)
}

/// Median GPU time in ms of `encode` (timestamps around the whole call) via bench::timing.
fn measured_ms(
    ctx: &GpuContext,
    calls: u32,
    encode: impl FnMut(&mut wgpu::CommandEncoder, Option<PassTimestamps<'_>>) -> Result<(), GpuError>,
) -> f64 {
    let settings = TimingSettings {
        warmup: 1,
        warmup_s: 0.0,
        warmup_settle_s: 0.0,
        min_samples: calls,
        max_samples: calls,
        target_rel_noise: 0.0,
        budget_s: 30.0,
    };
    let m = measure(ctx, &settings, false, encode).unwrap();
    m.samples.summary().map_or(f64::NAN, |s| s.median * 1e-6)
}

/// Phase times of the random gas (at several cell widths and sizes) and of the LJ liquid,
/// printed, with the all-pairs kernels (collision-v3, lj-v1 with the cutoff) for comparison
/// when GRID_TIMING_ALL_PAIRS=1 (slow on lavapipe beyond a few thousand atoms). Knobs:
/// GRID_TIMING_NS (gas sizes, comma-separated; default 65536; 0 skips), GRID_TIMING_LJ_NS (liquid
/// sizes; default 32000; 0 skips), GRID_TIMING_CALLS, GRID_TIMING_WIDTHS (comma-separated; 0 = default).
/// `cargo test --test it grid_phase_timings -- --ignored --nocapture`
#[test]
#[ignore]
fn grid_phase_timings() {
    let Some(ctx) = gpu() else { return };
    let _g = gpu_lock();
    let calls: u32 = env_or("GRID_TIMING_CALLS", 5);
    let list = |name: &str, default: &str| -> Vec<f64> {
        std::env::var(name)
            .unwrap_or_else(|_| default.into())
            .split(',')
            .map(|w| w.trim().parse().expect("comma-separated numbers"))
            .collect()
    };
    let sizes = list("GRID_TIMING_NS", "65536");
    let widths = list("GRID_TIMING_WIDTHS", "0");
    let liquid_sizes = list("GRID_TIMING_LJ_NS", "32000");
    let all_pairs = std::env::var("GRID_TIMING_ALL_PAIRS").is_ok_and(|v| v == "1");
    eprintln!(
        "adapter: {} ({}), {calls} calls per point, medians of GPU timestamps",
        ctx.record.name, ctx.record.backend
    );
    let mut gp = GridPipelines::new(ctx, WG, ShaderChecks::Unchecked).unwrap();
    let mut p = Pipelines::new();
    let ms = |ns: f64| ns * 1e-6;
    for n in sizes.into_iter().map(|n| n as usize).filter(|&n| n > 0) {
        let s = scene::load(&format!("gas:n={n},layout=random"), 1).unwrap();
        let (mut state, _) = scene_state(ctx, &s);
        for &width in &widths {
            let grid = if width == 0.0 {
                GridState::new(ctx, &state, 0.4, s.min_ext, s.max_ext, false).unwrap()
            } else {
                GridState::with_width(ctx, &state, 0.4, width, s.min_ext, s.max_ext, false).unwrap()
            };
            let t =
                grid::measure_phases(ctx, &mut gp, &state, &grid, GridSearch::Collision(0), calls)
                    .unwrap();
            eprintln!(
                "gas n={n} collision grid {:?} width {:.3} ({:.2} cells/atom): binning {:.3} ms, sort {:.3} ms, search {:.3} ms, total {:.3} ms",
                grid.dims(),
                grid.cell_width()[0],
                grid.n_cells() as f64 / n as f64,
                ms(t.binning_ns),
                ms(t.sort_ns),
                ms(t.search_ns),
                ms(t.total_ns)
            );
        }
        if all_pairs {
            let grid = GridState::new(ctx, &state, 0.4, s.min_ext, s.max_ext, false).unwrap();
            let g = measured_ms(ctx, calls, |enc, ts| {
                state.encode_clear_detection(enc);
                gp.encode_spanned(ctx, enc, &state, &grid, GridSearch::Collision(0), ts)
            });
            let key = PipelineKey::new(KernelId::CollisionV3, 64, ShaderChecks::Unchecked);
            let v3 = measured_ms(ctx, calls, |enc, ts| {
                p.encode_plan(ctx, enc, &mut state, &[key], ts)
            });
            eprintln!(
                "gas n={n}: grid (default width) {g:.3} ms, collision-v3 {v3:.3} ms, ratio {:.1}",
                v3 / g
            );
        }
    }
    for liquid_n in liquid_sizes
        .into_iter()
        .map(|n| n as usize)
        .filter(|&n| n > 0)
    {
        let s = jittered_liquid(&format!("lj-liquid:n={liquid_n}"), 1);
        let mut r = lj_setup(ctx, &s, None);
        let t = grid::measure_phases(
            ctx,
            &mut gp,
            &r.state,
            &r.grid,
            GridSearch::Lj(r.options),
            calls,
        )
        .unwrap();
        eprintln!(
            "lj-liquid n={} grid {:?}: binning {:.3} ms, sort {:.3} ms, search {:.3} ms, total {:.3} ms",
            r.soa.n_atoms,
            r.grid.dims(),
            ms(t.binning_ns),
            ms(t.sort_ns),
            ms(t.search_ns),
            ms(t.total_ns)
        );
        if all_pairs {
            let mut key = PipelineKey::new(KernelId::LjV1, 64, ShaderChecks::Unchecked);
            key.options = r.options;
            let v1 = measured_ms(ctx, calls, |enc, ts| {
                p.encode(ctx, enc, &mut r.state, key, ts)
            });
            eprintln!(
                "lj-liquid n={}: lj-v1 with the cutoff {v1:.3} ms, ratio {:.1}",
                r.soa.n_atoms,
                v1 / ms(t.total_ns)
            );
        }
    }
}
