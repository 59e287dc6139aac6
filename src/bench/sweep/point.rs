//! One sweep point: calibration, timing, and the record it leaves.

use std::time::Instant;

use super::check::{check_lj, check_point, DEFAULT_SWEEP_SIGMA};
use super::frames::{FrameSink, TwinCache};
use super::{response_kernels, PointSpec, SweepConfig};
use crate::bench::results::{Point, Status, Timing, Work};
use crate::bench::timing::{self, TimingSettings};
use crate::gpu::shader::ShaderChecks;
use crate::gpu::{GpuContext, GpuError, GpuState, StateDesc};
use crate::kernels::pipelines::{DeviceState, PipelineKey, Pipelines};
use crate::kernels::{Family, KernelId};
use crate::scene::{self, ATOM_RADIUS};

/// The record of a point that could not run, with why.
pub fn failed_point(cfg: &SweepConfig, spec: &PointSpec, reason: String) -> Point {
    Point {
        id: spec.id(),
        kernel: spec.kernel_name(),
        family: spec.family(),
        scene: spec.scene.clone(),
        n_atoms: spec.n_atoms.unwrap_or(0),
        workgroup: spec.workgroup,
        shader_checks: spec.checks.to_string(),
        seed: cfg.seed,
        status: Status::Failed,
        reason: Some(reason),
        timing: None,
        work: None,
        correctness: None,
        choice: None,
        phases_ns: None,
        kernels_ns: None,
    }
}

/// Runs one point to a finished record; failures become records too, never panics.
pub fn run_point(
    ctx: &GpuContext,
    cfg: &SweepConfig,
    spec: &PointSpec,
    pipelines: &mut Pipelines,
    twins: &mut TwinCache,
    frames: Option<&mut FrameSink>,
    predicted_s: Option<f64>,
) -> Point {
    let t0 = Instant::now();
    let mut point = failed_point(cfg, spec, String::new());
    point.status = Status::Ok;
    point.reason = None;
    if let Some(p) = predicted_s {
        if p > cfg.max_call_s {
            point.status = Status::Skipped;
            point.reason = Some(format!(
                "predicted {p:.2} s per call from the previous size exceeds --max-call-s {}",
                cfg.max_call_s
            ));
            return point;
        }
    }
    match run_point_inner(ctx, cfg, spec, pipelines, twins, frames, &mut point) {
        Ok(()) => {}
        Err(PointError::Skip(reason)) => {
            point.status = Status::Skipped;
            point.reason = Some(reason);
        }
        Err(PointError::Fail(reason)) => {
            point.status = Status::Failed;
            point.reason = Some(reason);
        }
    }
    if let Some(t) = &mut point.timing {
        t.wall_s = t0.elapsed().as_secs_f64();
    }
    point
}

pub(super) enum PointError {
    Skip(String),
    Fail(String),
}

impl From<GpuError> for PointError {
    fn from(e: GpuError) -> Self {
        match e {
            GpuError::Limit { .. } => PointError::Skip(e.to_string()),
            other => PointError::Fail(other.to_string()),
        }
    }
}

fn run_point_inner(
    ctx: &GpuContext,
    cfg: &SweepConfig,
    spec: &PointSpec,
    pipelines: &mut Pipelines,
    twins: &mut TwinCache,
    mut frames: Option<&mut FrameSink>,
    point: &mut Point,
) -> Result<(), PointError> {
    let mut frame_scene = None;
    // The scene is loaded once, for `auto`'s choice and for the state.
    let loaded = (spec.auto || spec.kernel.family() != Family::Calibration)
        .then(|| scene::load(&spec.scene, cfg.seed))
        .transpose()
        .map_err(|e| PointError::Fail(e.to_string()))?;
    let resolved = match &loaded {
        Some(sc) if spec.auto => Some(resolve_auto(ctx, spec, sc, point)),
        _ => None,
    };
    let spec = resolved.as_ref().unwrap_or(spec);
    let mut key = PipelineKey::new(spec.kernel, spec.workgroup, spec.checks);
    let mut state = if let Some(sc) = loaded {
        let (state, sc) = scene_state(
            ctx,
            cfg,
            spec,
            sc,
            pipelines,
            twins,
            frames.as_deref_mut(),
            point,
            &mut key,
        )?;
        frame_scene = Some(sc);
        state
    } else {
        calibration_state(ctx, pipelines, key)?
    };
    state.set_params(ctx, spec.workgroup, 0);
    let response: Vec<PipelineKey> = response_kernels(spec.response)
        .into_iter()
        .map(|k| PipelineKey::new(k, spec.workgroup, ShaderChecks::Checked))
        .collect();
    for k in &response {
        pipelines.get(ctx, *k)?;
    }
    // Detection then the response passes, timed as one span.
    let plan: Vec<PipelineKey> = std::iter::once(key).chain(response).collect();
    // The injected slowdown of `ATOMS_BENCH_FAULT=slow-collision-v3` repeats the detection
    // inside the span; the plan timed kernel by kernel below stays the real one.
    let repeats = crate::fault::timed_repeats(spec.kernel.name());
    let timed: Vec<PipelineKey> = std::iter::repeat_n(key, repeats)
        .chain(plan[1..].iter().copied())
        .collect();
    let measured = timing::measure(ctx, &cfg.timing, cfg.wall_clock, |enc, ts| {
        pipelines.encode_plan(ctx, enc, &mut state, &timed, ts)
    })?;
    if let (Some(f), Some(sc)) = (frames, &frame_scene) {
        let what = format!(
            "after {} calls of {}",
            cfg.timing.warmup as usize + measured.samples.len(),
            spec.kernel_name()
        );
        if let Err(e) = f.write(ctx, &state, sc, &what, &format!("{}_last", spec.id())) {
            eprintln!("warning: sanity frame of {} not written: {e}", spec.id());
        }
    }
    if spec.kernel.is_grid() {
        let search = if spec.kernel == KernelId::CollisionGrid {
            crate::grid::GridSearch::Collision(key.options)
        } else {
            crate::grid::GridSearch::Lj(key.options & !crate::gpu::shader::options::CUTOFF)
        };
        let (gp, atoms, grid) = pipelines.grid_for(ctx, &mut state, key)?;
        match crate::grid::measure_phases(ctx, gp, atoms, grid, search, 5) {
            Ok(t) => point.phases_ns = Some(t),
            Err(e) => eprintln!("note: phases of {} not timed: {e}", spec.id()),
        }
    }
    if plan.len() > 1 && ctx.caps.timestamps {
        match super::kernel_times::measure(ctx, pipelines, &mut state, &plan, KERNEL_TIME_CALLS) {
            Ok(t) => point.kernels_ns = Some(t),
            Err(e) => eprintln!("note: kernels of {} not timed apart: {e}", spec.id()),
        }
    }
    record(point, cfg, spec, state.n_atoms as u64, &measured)
}

/// Calls of a point's plan timed kernel by kernel, after its measurement.
const KERNEL_TIME_CALLS: u32 = 9;

/// `auto` resolved to the kernel it picks for the point's scene (recorded in the point).
fn resolve_auto(
    ctx: &GpuContext,
    spec: &PointSpec,
    sc: &scene::Scene,
    point: &mut Point,
) -> PointSpec {
    let (detection, force, why) = crate::sim::choose_auto(sc, &ctx.record.device_type);
    let kernel = if sc.physics.lj.is_some_and(|l| l.cutoff.is_some()) {
        force
    } else {
        detection
    };
    point.kernel = kernel.name().into();
    point.family = kernel.family();
    point.choice = Some(why);
    PointSpec {
        kernel,
        auto: false,
        ..spec.clone()
    }
}

/// The GPU state of a scene point, checked against its twin on the same input (the check is
/// recorded in the point), with the input's sanity frame; `key` gets the scene's options.
#[allow(clippy::too_many_arguments)]
fn scene_state(
    ctx: &GpuContext,
    cfg: &SweepConfig,
    spec: &PointSpec,
    mut sc: scene::Scene,
    pipelines: &mut Pipelines,
    twins: &mut TwinCache,
    frames: Option<&mut FrameSink>,
    point: &mut Point,
    key: &mut PipelineKey,
) -> Result<(DeviceState, scene::Scene), PointError> {
    point.n_atoms = sc.n_atoms() as u64;
    if spec.kernel.is_lj_force() && sc.physics.lj.is_none() {
        // A scene without LJ physics (the gas) gets the assignment's suggestion: sigma a
        // little more than two radii, no cutoff (the all-pairs benchmark case).
        let mut p = sc.physics;
        p.lj = Some(scene::LjParams {
            sigma: DEFAULT_SWEEP_SIGMA,
            epsilon: 1.0,
            cutoff: None,
            attraction_only: false,
            shift: false,
            mass: 1.0,
        });
        sc.set_physics(p);
    }
    let (soa, twin) = crate::sim::initial_states(&sc, spec.needs_mesh());
    let desc = StateDesc {
        min_ext: sc.min_ext,
        max_ext: sc.max_ext,
        radius: ATOM_RADIUS,
        gravity: if sc.physics.gravity != 0.0 {
            sc.physics.gravity
        } else {
            0.005
        },
        with_mesh: !twin.vbo.is_empty(),
        contact_lists: spec.needs_contact_lists(),
        pair_capacity: (4 * sc.n_atoms()).max(1024) as u32,
        eating_amplitude: crate::sim::EATING_AMPLITUDE,
        eating_period: crate::sim::EATING_PERIOD,
        scratch_bytes: 0,
    };
    let mut state = DeviceState::new(GpuState::new(ctx, &soa, &desc)?);
    state.set_cells_per_atom(Some(cfg.cells_per_atom));
    let bits = crate::sim::apply_lj_params(&mut state.params, &sc);
    let bits = if spec.needs_contact_lists() {
        bits | crate::gpu::shader::options::CONTACTS
    } else {
        bits
    };
    key.options = bits & spec.kernel.overrides().iter().fold(0, |m, (_, b)| m | b);
    pipelines.prepare(ctx, &mut state, *key)?;
    point.correctness = Some(if spec.kernel.is_lj_force() {
        check_lj(ctx, cfg, *key, pipelines, &mut state, &soa, &sc)?
    } else {
        check_point(
            ctx,
            cfg,
            spec,
            *key,
            pipelines,
            twins,
            &mut state,
            &soa,
            twin,
            desc.gravity,
        )?
    });
    state.write_soa(ctx, &soa);
    if let Some(f) = frames {
        if f.seen.insert(spec.scene.clone()) {
            if let Err(e) = f.write(
                ctx,
                &state,
                &sc,
                "input (first state)",
                &format!("{}_first", spec.scene),
            ) {
                eprintln!("warning: sanity frame of {} not written: {e}", spec.scene);
            }
        }
    }
    Ok((state, sc))
}

/// Fills the point's timing, work and status from the measurement.
fn record(
    point: &mut Point,
    cfg: &SweepConfig,
    spec: &PointSpec,
    threads: u64,
    measured: &timing::Measured,
) -> Result<(), PointError> {
    let Some(sum) = measured.samples.summary() else {
        return Err(PointError::Fail(format!(
            "no valid timing sample ({} invalid)",
            measured.n_invalid
        )));
    };
    let gpu_total_s = measured.samples.as_slice().iter().sum::<f64>() * 1e-9;
    point.timing = Some(Timing {
        method: measured.method,
        warmup: cfg.timing.warmup,
        samples_ns: measured.samples.as_slice().to_vec(),
        n_invalid: measured.n_invalid,
        median_ns: sum.median,
        min_ns: sum.min,
        mean_ns: sum.mean,
        mad_ns: sum.mad,
        stdev_ns: sum.stdev,
        rel_noise: sum.rel_noise,
        n_samples: sum.n,
        wall_s: 0.0,
        overhead_frac: measured.loop_wall_s / gpu_total_s.max(1e-12) - 1.0,
        gap_ns: crate::bench::stats::summarize(&measured.gaps_ns).map(|g| g.median),
        host_ns_per_call: measured.host_ns_per_call,
    });
    if spec.kernel.family() == Family::Calibration {
        point.n_atoms = threads;
    }
    let (unit, per_call, bytes) = spec.kernel.facts().work.per_call(point.n_atoms, threads);
    let secs = sum.median * 1e-9;
    point.work = Some(Work {
        unit: unit.to_string(),
        per_call,
        per_s: per_call / secs,
        bytes_per_call: bytes,
        gb_per_s: bytes.map(|b| b / secs * 1e-9),
    });
    // A point that stopped short of its samples or its noise target is timed but noisy: the
    // table and the document say so, rather than `ok`.
    let t = &cfg.timing;
    let short = (sum.n as u32) < t.min_samples.min(t.max_samples);
    // A NaN noise (one sample) counts as loud.
    let loud = sum.rel_noise.is_nan() || sum.rel_noise > t.target_rel_noise;
    if point.status == Status::Ok && (short || loud) {
        point.status = Status::Noisy;
        point.reason = Some(if short {
            format!(
                "{} samples, fewer than --min-samples {} (the point's budget ran out)",
                sum.n, t.min_samples
            )
        } else {
            format!(
                "relative noise {:.3} after {} samples, above --target-noise {}",
                sum.rel_noise, sum.n, t.target_rel_noise
            )
        });
    }
    if let Some(c) = &point.correctness {
        if !c.ok {
            point.status = if c.value.is_some_and(|v| !v.is_finite()) {
                Status::Unstable
            } else {
                Status::Failed
            };
            point.reason = Some(format!(
                "correctness: {}",
                c.detail.clone().unwrap_or_else(|| "check failed".into())
            ));
        }
    }
    Ok(())
}

/// Grows the calibration problem until one call takes at least 1 ms of GPU time (timed as
/// the sweep times kernels), so that launch overhead and low occupancy do not lower the
/// ceiling: a few thousand threads cannot fill a large GPU.
fn calibration_state(
    ctx: &GpuContext,
    pipelines: &mut Pipelines,
    key: PipelineKey,
) -> Result<DeviceState, PointError> {
    // Up to 1 GiB a buffer: at the former 64 MiB cap calib-copy took 37 µs on an H200, whose
    // ramp-up and drain then held it to 3.63 TB/s, below the 4.18 TB/s that
    // update-position-atom reached in the same sweep
    // (report/archive/probes/h200-per-atom-eb702fc-r1.json).
    let caps = &ctx.caps;
    let max_threads = (caps
        .max_storage_buffer_binding_size
        .min(caps.max_buffer_size)
        .min(1 << 30)
        / 16) as u32;
    // The probe warms the clock up too, so that the size it picks takes >= 1 ms at the loaded
    // clock, not at the idle one.
    let probe = TimingSettings {
        warmup: 1,
        warmup_s: 0.1,
        warmup_settle_s: 0.0,
        min_samples: 3,
        max_samples: 3,
        target_rel_noise: 1.0,
        budget_s: 0.2,
    };
    let mut threads = 1u32 << 16;
    loop {
        let mut state = DeviceState::new(GpuState::calibration(ctx, threads)?);
        state.set_params(ctx, key.workgroup, 0);
        pipelines.get(ctx, key)?;
        let m = timing::measure(ctx, &probe, false, |enc, ts| {
            pipelines.encode(ctx, enc, &mut state, key, ts)
        })?;
        let median_s = m.samples.summary().map(|s| s.median * 1e-9).unwrap_or(0.0);
        if median_s >= 1e-3 || threads >= max_threads {
            return Ok(state);
        }
        threads = (threads * 2).min(max_threads);
    }
}
