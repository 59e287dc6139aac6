//! The check of one point against its CPU twin on the same input.

use super::frames::TwinCache;
use super::point::PointError;
use super::{PointSpec, SweepConfig};
use crate::bench::results::Correctness;
use crate::cpu::{self, CpuState};
use crate::gpu::{GpuContext, GpuState, SoaState};
use crate::kernels::pipelines::{dispatch_once, DeviceState, PipelineKey, Pipelines};
use crate::kernels::{KernelId, Twin};
use crate::scene::{self, ATOM_RADIUS};

/// Sigma of the LJ kernels on scenes without LJ physics: a little more than 2 radii.
pub const DEFAULT_SWEEP_SIGMA: f64 = 0.42;

/// Runs of an atomics kernel compared bit by bit to measure its run-to-run non-determinism.
pub const NONDETERMINISM_RUNS: usize = 5;

/// f64 pair evaluations the LJ twin may spend per point: it checks the first
/// `min(check_cap, budget / N)` atoms against all N, so the check stays under a second.
pub const LJ_CHECK_BUDGET: u64 = 1 << 28;

/// Named tolerance of the LJ force check, on the error relative to the force scale
/// (`cpu::lj::scaled_force_error`). Summing K pair forces in f32 errs by about sqrt(K) ulps of
/// the scale for random rounding (6e-5 for K = 2^20 partners, no cutoff); a missing or wrong
/// pair errs by a sizeable fraction of the scale, so 1e-3 flags real bugs.
pub const LJ_SCALED_TOLERANCE: f64 = 1e-3;

/// The metric name results give the LJ force check.
pub const LJ_METRIC: &str = "force-scale-l2";

/// Force check of an LJ kernel: one call against the f64 all-pairs twin on a capped subset,
/// as the error relative to the force scale (the value), the plain relative L2 error and the
/// largest error on an atom (in the detail), plus, for the atomics kernels, the run-to-run
/// differences over NONDETERMINISM_RUNS calls.
pub(super) fn check_lj(
    ctx: &GpuContext,
    cfg: &SweepConfig,
    key: PipelineKey,
    pipelines: &mut Pipelines,
    state: &mut DeviceState,
    soa: &SoaState,
    sc: &scene::Scene,
) -> Result<Correctness, PointError> {
    let n = soa.n_atoms;
    let rows = (cfg.check_cap.min(LJ_CHECK_BUDGET / n.max(1) as u64).max(1) as usize).min(n);
    dispatch_once(ctx, pipelines, state, key)?;
    let first = state.read_force(ctx)?;
    let gpu = crate::sim::soa_to_aos(&first, n);
    let cfg_lj = crate::sim::lj_config(sc)
        .ok_or_else(|| PointError::Fail("scene has no LJ parameters".into()))?;
    let pos = soa.pos_aos();
    let twin = cpu::lj::twin_forces(&pos, &cfg_lj, rows);
    let scaled = cpu::lj::scaled_force_error(&gpu[..rows], &twin.force, &twin.scale);
    let (rel_l2, max_err) = cpu::lj::force_errors(&gpu[..rows], &twin.force);
    let mut detail = format!("forces of {rows} atoms vs the f64 all-pairs twin: error relative to the force scale {scaled:.3e}, relative L2 error {rel_l2:.3e}, largest error on an atom {max_err:.3e}");
    if key.kernel.accumulates_forces() {
        let mut differing = 0usize;
        let mut max_diff: f64 = 0.0;
        for _ in 1..NONDETERMINISM_RUNS {
            dispatch_once(ctx, pipelines, state, key)?;
            let again = state.read_force(ctx)?;
            for (a, b) in first.iter().zip(&again) {
                if a.to_bits() != b.to_bits() {
                    differing += 1;
                    max_diff = max_diff.max((a - b).abs() as f64);
                }
            }
        }
        let total = (NONDETERMINISM_RUNS - 1) * 3 * n;
        detail.push_str(&format!(
            "; over {NONDETERMINISM_RUNS} runs {differing} of {total} force components differed in their bits ({:.2}%), by at most {max_diff:.3e}",
            100.0 * differing as f64 / total.max(1) as f64
        ));
    }
    let ok = scaled <= LJ_SCALED_TOLERANCE;
    Ok(Correctness {
        metric: LJ_METRIC.into(),
        ok,
        checked_atoms: rows as u64,
        cap: if rows < n { Some(rows as u64) } else { None },
        missing: None,
        extra: None,
        ambiguous: None,
        value: Some(scaled),
        tolerance: Some(LJ_SCALED_TOLERANCE),
        detail: Some(detail),
    })
}

/// Runs the kernel once on the point's input and compares with its twin.
#[allow(clippy::too_many_arguments)]
pub(super) fn check_point(
    ctx: &GpuContext,
    cfg: &SweepConfig,
    spec: &PointSpec,
    key: PipelineKey,
    pipelines: &mut Pipelines,
    twins: &mut TwinCache,
    state: &mut DeviceState,
    soa: &SoaState,
    mut twin: CpuState,
    gravity: f64,
) -> Result<Correctness, PointError> {
    if spec.kernel == KernelId::LjKick {
        kick_field(ctx, state, &mut twin, soa.n_atoms);
    }
    dispatch_once(ctx, pipelines, state, key)?;
    if spec.kernel.is_detection() {
        check_pair_set(ctx, cfg, spec, twins, state, &twin, soa.n_atoms)
    } else {
        check_per_atom(ctx, cfg, key, state, twin, gravity, soa.n_atoms)
    }
}

/// The sweep's scenes carry no force: gives lj-kick a deterministic field to apply, on the GPU
/// and in the twin, so that the check compares real speed changes.
fn kick_field(ctx: &GpuContext, state: &GpuState, twin: &mut CpuState, n: usize) {
    let r = state.round_n as usize;
    let mut field = vec![0f32; 3 * r];
    for i in 0..n {
        for c in 0..3 {
            field[i + c * r] = 0.01 * ((3 * i + c) as f32 * 0.618).sin();
        }
    }
    ctx.queue
        .write_buffer(&state.force, 0, bytemuck::cast_slice(&field));
    twin.force = (0..n)
        .map(|i| [0, 1, 2].map(|c| field[i + c * r] as f64))
        .collect();
}

/// A detection kernel's pairs against the twin's pair set (all pairs up to the check cap, the
/// exhaustive grid above it), computed once per scene.
fn check_pair_set(
    ctx: &GpuContext,
    cfg: &SweepConfig,
    spec: &PointSpec,
    twins: &mut TwinCache,
    state: &GpuState,
    twin: &CpuState,
    n: usize,
) -> Result<Correctness, PointError> {
    let pairs = match state.read_pairs(ctx)? {
        Ok(p) => p,
        Err(count) => {
            return Ok(Correctness {
                metric: "pair-set".into(),
                ok: false,
                checked_atoms: 0,
                cap: None,
                missing: None,
                extra: None,
                ambiguous: None,
                value: None,
                tolerance: None,
                detail: Some(format!(
                    "pair list overflow: {count} pairs > capacity {}",
                    state.params.pair_capacity
                )),
            })
        }
    };
    let radius = ATOM_RADIUS as f32 as f64;
    let sets = twins
        .entry(spec.scene.clone())
        .or_insert_with(|| {
            std::sync::Arc::new(if (n as u64) <= cfg.check_cap {
                cpu::collision::colliding_pairs(&twin.pos, radius, usize::MAX)
            } else {
                cpu::collision::colliding_pairs_grid(&twin.pos, radius)
            })
        })
        .clone();
    let c = cpu::collision::check_pairs(&pairs, &sets, usize::MAX);
    Ok(Correctness {
            metric: "pair-set".into(),
            ok: c.ok(),
            checked_atoms: n as u64,
            cap: None,
            missing: Some(c.missing),
            extra: Some(c.extra),
            ambiguous: Some(c.ambiguous),
            value: Some(pairs.len() as f64),
            tolerance: None,
            detail: Some(format!(
                "{} pairs found; twin: {} certain + {} within the ambiguity band; missing {}, extra {}, duplicates {}",
                pairs.len(),
                sets.certain.len(),
                sets.ambiguous.len(),
                c.missing,
                c.extra,
                c.duplicates
            )),
        })
}

/// A per-atom kernel: one call against one twin call, on the first `check_cap` atoms.
fn check_per_atom(
    ctx: &GpuContext,
    cfg: &SweepConfig,
    key: PipelineKey,
    state: &GpuState,
    mut twin: CpuState,
    gravity: f64,
    n: usize,
) -> Result<Correctness, PointError> {
    let kernel = key.kernel;
    let cap = (cfg.check_cap as usize).min(n);
    let gpu = state.read_soa(ctx)?;
    let vbo = if twin.vbo.is_empty() {
        None
    } else {
        Some(state.read_vbo(ctx)?)
    };
    let f = |x: f64| x as f32 as f64;
    let p = &state.params;
    // The largest coordinate magnitude, as the GPU's f32 extents give it.
    let scale = p.min_ext[..3]
        .iter()
        .chain(&p.max_ext[..3])
        .fold(1.0f64, |m, &x| m.max((x as f64).abs()));
    match kernel.facts().twin {
        Twin::UpdatePosition => cpu::per_atom::update_position(&mut twin),
        Twin::Border => {
            // One evaluation: the per-atom check compares with a tolerance, and an atom on the
            // band's edge within f32 rounding is as rare as a wall at an exact coordinate.
            cpu::per_atom::border(
                &mut twin,
                [0, 1, 2].map(|c| p.min_ext[c] as f64),
                [0, 1, 2].map(|c| p.max_ext[c] as f64),
                f(ATOM_RADIUS),
                scale,
                cpu::Edge::AsComputed,
            );
        }
        Twin::Gravity => cpu::per_atom::gravity(&mut twin, f(gravity)),
        Twin::MoveVertices => cpu::per_atom::move_vertices(&mut twin),
        Twin::Eating => cpu::per_atom::eating(
            &mut twin,
            f(crate::sim::EATING_AMPLITUDE),
            crate::sim::EATING_PERIOD,
        ),
        // Without detection before it, no atom is flagged.
        Twin::Freeze => {}
        Twin::LjKick => cpu::lj::kick(&mut twin, p.kick as f64),
        Twin::Drift => {
            let periodic = (key.options & crate::gpu::shader::options::PERIODIC != 0).then(|| {
                (
                    [0, 1, 2].map(|c| p.min_ext[c] as f64),
                    [0, 1, 2].map(|c| p.box_len[c] as f64),
                )
            });
            cpu::lj::drift(&mut twin, p.dt as f64, periodic)
        }
        _ => {
            return Err(PointError::Fail(format!(
                "{} has no twin check",
                kernel.name()
            )))
        }
    }
    twin.pos.truncate(cap);
    twin.speed.truncate(cap);
    twin.vbo.truncate(cap * crate::mesh::VERTICES_PER_ATOM);
    let mut max_err: f64 = 0.0;
    for i in 0..cap {
        let (gp, gv) = (gpu.pos_of(i), gpu.speed_of(i));
        for c in 0..3 {
            max_err = max_err
                .max((gp[c] as f64 - twin.pos[i][c]).abs())
                .max((gv[c] as f64 - twin.speed[i][c]).abs());
        }
    }
    if let Some(v) = &vbo {
        for (k, t) in twin.vbo.iter().enumerate() {
            for c in 0..3 {
                max_err = max_err.max((v[3 * k + c] as f64 - t[c]).abs());
            }
        }
    }
    if gpu.pos.iter().chain(&gpu.speed).any(|x| !x.is_finite()) {
        max_err = f64::INFINITY;
    }
    let tol = crate::sim::step_tolerance(scale);
    Ok(Correctness {
        metric: "max-abs-err".into(),
        ok: max_err <= tol,
        checked_atoms: cap as u64,
        cap: if cap < n { Some(cfg.check_cap) } else { None },
        missing: None,
        extra: None,
        ambiguous: None,
        value: Some(max_err),
        tolerance: Some(tol),
        detail: Some(format!("max |gpu - twin| over positions, speeds{} of {cap} atoms = {max_err:.3e} (tolerance {tol:.2e})", if vbo.is_some() { " and vertices" } else { "" })),
    })
}
