//! The sweep: the cartesian product of kernels x atom counts x workgroup sizes x shader-check
//! modes, each point timed on the GPU and checked against the CPU twin on the same input.

use std::path::PathBuf;
use std::time::Instant;

use super::results::{self, Correctness, Document, Point, Settings, Status, Timing, Work};
use super::timing::{self, TimingSettings};
use crate::cpu::{self, CpuState};
use crate::gpu::{GpuContext, GpuError, GpuState, SoaState, StateDesc};
use crate::kernels::pipelines::{dispatch_once, PassTimestamps, PipelineKey, Pipelines};
use crate::kernels::shader::ShaderChecks;
use crate::kernels::KernelId;
use crate::scene::{self, Response, ATOM_RADIUS};

/// FP32-pipe instructions one pair test costs at best: 3 subtractions, a multiply and two
/// FMAs for d^2, one compare, and about two for the shared-memory read and the loop once
/// unrolled. The pair-test ceiling is the measured FMA issue rate divided by this.
pub const PAIR_TEST_INSTRUCTIONS: f64 = 9.0;

#[derive(Clone, Debug)]
pub struct SweepConfig {
    pub kernels: Vec<KernelId>,
    /// Atom counts; empty means the scene's own size.
    pub atoms: Vec<u64>,
    pub scene: String,
    pub workgroups: Vec<u32>,
    pub checks: Vec<ShaderChecks>,
    pub seed: u64,
    pub timing: TimingSettings,
    /// Atom counts up to this are checked against the twin exhaustively; above it, the check
    /// covers the first `check_cap` atoms of each per-atom kernel (pair kernels use the grid
    /// twin, which is exhaustive at any N).
    pub check_cap: u64,
    pub wall_clock: bool,
    /// Points whose predicted time per call exceeds this are skipped, in seconds.
    pub max_call_s: f64,
    pub out: PathBuf,
    pub resume: bool,
    pub command_line: Vec<String>,
    /// Responses timed with the detection kernels (None: detection alone).
    pub responses: Vec<Response>,
    /// `--kernels auto` was given: add a point per size whose kernel the runner chooses.
    pub auto: bool,
}

/// One point of the product, before it runs.
#[derive(Clone, Debug)]
pub struct PointSpec {
    pub kernel: KernelId,
    pub scene: String,
    pub n_atoms: Option<u64>,
    pub workgroup: u32,
    pub checks: ShaderChecks,
    /// For detection kernels: the response timed together with the detection (None: detection alone).
    pub response: Response,
    /// `--kernels auto`: the kernel is chosen per point from the scene (all pairs or grid).
    pub auto: bool,
}

impl PointSpec {
    /// The kernel's name in results: `collision-v3`, or `collision-v3+elastic-rotation` when a
    /// response is timed with the detection.
    pub fn kernel_name(&self) -> String {
        match self.response {
            Response::None => self.kernel.name().to_string(),
            r => format!("{}+{}", self.kernel.name(), r),
        }
    }

    pub fn family(&self) -> &'static str {
        match self.response {
            Response::None => self.kernel.family(),
            _ => "collision-response",
        }
    }

    pub fn id(&self) -> String {
        let name = if self.auto {
            "auto".to_string()
        } else {
            self.kernel_name()
        };
        format!(
            "{}/{}/wg={}/{}",
            name, self.scene, self.workgroup, self.checks
        )
    }
}

/// The response kernels of one step after detection, as `sim::plan_with` orders them.
pub fn response_kernels(response: Response) -> Vec<KernelId> {
    let elastic = match response {
        Response::None => return Vec::new(),
        Response::Freeze => return vec![KernelId::Freeze],
        Response::ElasticRotation => KernelId::ElasticRotation,
        Response::ElasticProjection => KernelId::ElasticProjection,
    };
    (0..crate::sim::CONTACT_ROUNDS)
        .flat_map(|_| [KernelId::ContactSelect, elastic])
        .collect()
}

/// Expands the axes. Shader-check modes apply to kernels that allow unchecked modules; the
/// calibration reference is always first so that `compare` can normalise by it.
pub fn expand(cfg: &SweepConfig) -> Result<Vec<PointSpec>, scene::SceneError> {
    let calib = |kernel| PointSpec {
        kernel,
        scene: "calibration".into(),
        n_atoms: None,
        workgroup: 256,
        checks: ShaderChecks::Checked,
        response: Response::None,
        auto: false,
    };
    let mut out = vec![calib(KernelId::CalibFma)];
    if cfg.kernels.iter().any(|k| k.family() == "per-atom") {
        out.push(calib(KernelId::CalibCopy));
    }
    let sizes: Vec<Option<u64>> = if cfg.atoms.is_empty() {
        vec![None]
    } else {
        cfg.atoms.iter().map(|&n| Some(n)).collect()
    };
    for &kernel in cfg.kernels.iter().filter(|k| k.family() != "calibration") {
        for &wg in &cfg.workgroups {
            for &checks in &cfg.checks {
                if checks == ShaderChecks::Unchecked && !kernel.allows_unchecked() {
                    continue;
                }
                let responses: &[Response] = if kernel.is_detection() {
                    &cfg.responses
                } else {
                    &[Response::None]
                };
                for &response in responses {
                    for &n in &sizes {
                        let scene = match n {
                            Some(n) => scene::with_atom_count(&cfg.scene, n as usize)?,
                            None => cfg.scene.clone(),
                        };
                        out.push(PointSpec {
                            kernel,
                            scene,
                            n_atoms: n,
                            workgroup: wg,
                            checks,
                            response,
                            auto: false,
                        });
                    }
                }
            }
        }
    }
    if cfg.auto {
        for &wg in &cfg.workgroups {
            for &n in &sizes {
                let scene = match n {
                    Some(n) => scene::with_atom_count(&cfg.scene, n as usize)?,
                    None => cfg.scene.clone(),
                };
                out.push(PointSpec {
                    kernel: KernelId::CollisionV3,
                    scene,
                    n_atoms: n,
                    workgroup: wg,
                    checks: *cfg.checks.last().unwrap_or(&ShaderChecks::Checked),
                    response: Response::None,
                    auto: true,
                });
            }
        }
    }
    Ok(out)
}

pub fn new_document(ctx: &GpuContext, cfg: &SweepConfig) -> Document {
    let now = results::now_utc();
    Document {
        schema_version: results::SCHEMA_VERSION,
        kind: "sweep".into(),
        tool: results::tool(),
        created_utc: now.clone(),
        updated_utc: now,
        host: results::host(),
        command_line: cfg.command_line.clone(),
        adapter: ctx.record.clone(),
        wgpu_version: crate::WGPU_VERSION.into(),
        settings: Settings {
            timing: cfg.timing.clone(),
            check_cap: cfg.check_cap,
            wall_clock: cfg.wall_clock,
        },
        device_ceilings: Default::default(),
        points: Vec::new(),
    }
}

/// Work done by one call, in the kernel's unit, and its minimum DRAM traffic where the kernel
/// is memory bound.
pub fn work_of(kernel: KernelId, n: u64, threads: u64) -> (String, f64, Option<f64>) {
    let nf = n as f64;
    let vpa = crate::mesh::VERTICES_PER_ATOM as f64;
    match kernel {
        KernelId::CollisionV1 | KernelId::CollisionV2 | KernelId::CollisionV3 => {
            ("pair-tests".into(), nf * (nf - 1.0) / 2.0, None)
        }
        KernelId::UpdatePosition | KernelId::UpdatePositionAtom => {
            ("atom-steps".into(), nf, Some(36.0 * nf))
        }
        KernelId::Border => ("atom-steps".into(), nf, Some(36.0 * nf)),
        KernelId::Gravity => ("atom-steps".into(), nf, Some(8.0 * nf)),
        KernelId::Freeze => ("atom-steps".into(), nf, Some(4.0 * nf)),
        KernelId::ContactSelect | KernelId::ElasticRotation | KernelId::ElasticProjection => {
            ("atom-steps".into(), nf, None)
        }
        KernelId::LjV1 | KernelId::LjV1x2 => ("pair-interactions".into(), nf * (nf - 1.0), None),
        KernelId::LjV2Native | KernelId::LjV2Cas => {
            ("pair-interactions".into(), nf * (nf - 1.0) / 2.0, None)
        }
        KernelId::LjKick => ("atom-steps".into(), nf, Some(36.0 * nf)),
        KernelId::CollisionGrid | KernelId::LjCell | KernelId::LjVerlet => {
            ("atom-steps".into(), nf, None)
        }
        KernelId::Drift => ("atom-steps".into(), nf, Some(36.0 * nf)),
        KernelId::EnergyReduce => ("atom-steps".into(), nf, Some(16.0 * nf)),
        KernelId::MoveVertices => ("atom-steps".into(), nf, Some((24.0 * vpa + 12.0) * nf)),
        KernelId::Eating => ("atom-steps".into(), nf, Some(24.0 * vpa * nf / 2.0)),
        // 8 FMA chains x 4 lanes x 2 per iteration x 256 iterations.
        KernelId::CalibFma => ("fma".into(), threads as f64 * 4.0 * 4.0 * 256.0, None),
        KernelId::CalibCopy => (
            "bytes".into(),
            threads as f64 * 32.0,
            Some(threads as f64 * 32.0),
        ),
    }
}

/// Where `sweep --frames DIR` writes its sanity frames: the input of each scene and size
/// once (`..._first.png`) and the state each point's kernel left behind (`..._last.png`).
///
/// Frames are drawn on a device of their own: on lavapipe, timestamp queries of a device that
/// has rendered come back far too small (seen here: 24 us for a 23 ms detection), so the
/// timed device never renders. Each frame copies the state across through the host.
pub struct FrameSink {
    pub ctx: GpuContext,
    pub renderer: crate::render::Renderer,
    pub dir: std::path::PathBuf,
    pub seen: std::collections::HashSet<String>,
}

impl FrameSink {
    fn file_name(s: &str) -> String {
        s.chars()
            .map(|c| {
                if c.is_ascii_alphanumeric() || c == '-' || c == '.' {
                    c
                } else {
                    '_'
                }
            })
            .collect()
    }

    /// Renders `state` (points or spheres, chosen by N) with a legend naming what it shows.
    fn write(
        &mut self,
        ctx: &GpuContext,
        state: &GpuState,
        sc: &scene::Scene,
        what: &str,
        name: &str,
    ) -> Result<(), String> {
        let soa = state.read_soa(ctx).map_err(|e| e.to_string())?;
        let n = soa.n_atoms;
        let desc = StateDesc {
            min_ext: sc.min_ext,
            max_ext: sc.max_ext,
            radius: ATOM_RADIUS,
            gravity: 0.0,
            with_mesh: crate::render::RenderMode::auto(n as u32)
                == crate::render::RenderMode::Spheres,
            pair_capacity: 1,
            eating_amplitude: 0.0,
            eating_period: 1,
            scratch_bytes: 0,
        };
        let copy = GpuState::new(&self.ctx, &soa, &desc).map_err(|e| e.to_string())?;
        let ctx = &self.ctx;
        let state = &copy;
        let opts = crate::render::FrameOptions {
            width: 480,
            height: 360,
            mode: crate::render::RenderMode::auto_for(state),
            legend: vec![
                sc.name.clone(),
                format!("N={}", sc.n_atoms()),
                what.to_string(),
            ],
            ..Default::default()
        };
        let img = self
            .renderer
            .render(ctx, state, sc.min_ext, sc.max_ext, &opts)
            .map_err(|e| e.to_string())?;
        img.write_png(&self.dir.join(format!("{}.png", Self::file_name(name))))
            .map_err(|e| e.to_string())
    }
}

/// Twin pair sets by scene spec: every detection variant of a sweep runs on the same inputs,
/// so the (expensive at large N) twin runs once per scene.
pub type TwinCache = std::collections::HashMap<String, std::sync::Arc<cpu::collision::PairSets>>;

/// The record of a point that could not run, with why.
pub fn failed_point(cfg: &SweepConfig, spec: &PointSpec, reason: String) -> Point {
    Point {
        id: spec.id(),
        kernel: spec.kernel_name(),
        family: spec.family().into(),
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

enum PointError {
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
    let resolved;
    let spec = if spec.auto {
        let sc = scene::load(&spec.scene, cfg.seed).map_err(|e| PointError::Fail(e.to_string()))?;
        let (detection, force, why) = crate::sim::choose_auto(&sc, &ctx.record.device_type);
        let kernel = if sc.physics.lj.is_some_and(|l| l.cutoff.is_some()) {
            force
        } else {
            detection
        };
        point.kernel = kernel.name().into();
        point.family = kernel.family().into();
        point.choice = Some(why);
        resolved = PointSpec {
            kernel,
            auto: false,
            ..spec.clone()
        };
        &resolved
    } else {
        spec
    };
    let mut key = PipelineKey::new(spec.kernel, spec.workgroup, spec.checks);
    let mut state = if spec.kernel.family() == "calibration" {
        calibration_state(ctx, pipelines, key)?
    } else {
        let mut sc =
            scene::load(&spec.scene, cfg.seed).map_err(|e| PointError::Fail(e.to_string()))?;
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
        let (soa, twin) = crate::sim::initial_states(
            &sc,
            matches!(spec.kernel, KernelId::MoveVertices | KernelId::Eating),
        );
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
            pair_capacity: (4 * sc.n_atoms()).max(1024) as u32,
            eating_amplitude: crate::sim::EATING_AMPLITUDE,
            eating_period: crate::sim::EATING_PERIOD,
            scratch_bytes: 0,
        };
        let mut state = GpuState::new(ctx, &soa, &desc)?;
        let bits = crate::sim::apply_lj_params(&mut state.params, &sc);
        let bits = if matches!(
            spec.response,
            Response::ElasticRotation | Response::ElasticProjection
        ) {
            bits | crate::kernels::options::CONTACTS
        } else {
            bits
        };
        key.options = bits & spec.kernel.overrides().iter().fold(0, |m, (_, b)| m | b);
        pipelines.prepare(ctx, &state, key)?;
        point.correctness = Some(if spec.kernel.is_lj_force() {
            check_lj(ctx, cfg, key, pipelines, &mut state, &soa, &sc)?
        } else {
            check_point(
                ctx,
                cfg,
                spec,
                key,
                pipelines,
                twins,
                &mut state,
                &soa,
                twin,
                desc.gravity,
            )?
        });
        state.write_soa(ctx, &soa);
        if let Some(f) = frames.as_deref_mut() {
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
        frame_scene = Some(sc);
        state
    };
    state.set_params(ctx, spec.workgroup, 0);
    let is_detection = spec.kernel.is_detection();
    let response: Vec<PipelineKey> = response_kernels(spec.response)
        .into_iter()
        .map(|k| PipelineKey::new(k, spec.workgroup, ShaderChecks::Checked))
        .collect();
    for k in &response {
        pipelines.get(ctx, *k)?;
    }
    let measured = timing::measure(ctx, &cfg.timing, cfg.wall_clock, |enc, ts| {
        if is_detection {
            state.encode_clear_detection(enc);
        }
        if response.is_empty() {
            return pipelines.encode(ctx, enc, &state, key, ts);
        }
        // Detection then the response passes: the start stamp on the first pass, the end
        // stamp on the last.
        let first = ts.map(|t| PassTimestamps {
            begin: t.begin,
            end: None,
            ..t
        });
        pipelines.encode(ctx, enc, &state, key, first)?;
        for (i, k) in response.iter().enumerate() {
            let last = (i + 1 == response.len())
                .then(|| {
                    ts.map(|t| PassTimestamps {
                        begin: None,
                        end: t.end,
                        ..t
                    })
                })
                .flatten();
            pipelines.encode(ctx, enc, &state, *k, last)?;
        }
        Ok(())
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
            crate::grid::GridSearch::Collision
        } else {
            crate::grid::GridSearch::Lj(key.options & !crate::kernels::options::CUTOFF)
        };
        let (gp, grid) = pipelines.grid_for(ctx, &state, key)?;
        match crate::grid::measure_phases(ctx, gp, &state, grid, search, 5) {
            Ok(t) => point.phases_ns = Some(t),
            Err(e) => eprintln!("note: phases of {} not timed: {e}", spec.id()),
        }
    }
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
    });
    let threads = state.n_atoms as u64;
    if spec.kernel.family() == "calibration" {
        point.n_atoms = threads;
    }
    let (unit, per_call, bytes) = work_of(spec.kernel, point.n_atoms, threads);
    let secs = sum.median * 1e-9;
    point.work = Some(Work {
        unit,
        per_call,
        per_s: per_call / secs,
        bytes_per_call: bytes,
        gb_per_s: bytes.map(|b| b / secs * 1e-9),
    });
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
) -> Result<GpuState, PointError> {
    let max_threads = (ctx.caps.max_storage_buffer_binding_size.min(64 << 20) / 16) as u32;
    let probe = TimingSettings {
        warmup: 1,
        min_samples: 3,
        max_samples: 3,
        target_rel_noise: 1.0,
        budget_s: 0.2,
    };
    let mut threads = 1u32 << 16;
    loop {
        let mut state = GpuState::calibration(ctx, threads)?;
        state.set_params(ctx, key.workgroup, 0);
        pipelines.get(ctx, key)?;
        let m = timing::measure(ctx, &probe, false, |enc, ts| {
            pipelines.encode(ctx, enc, &state, key, ts)
        })?;
        let median_s = m.samples.summary().map(|s| s.median * 1e-9).unwrap_or(0.0);
        if median_s >= 1e-3 || threads >= max_threads {
            return Ok(state);
        }
        threads = (threads * 2).min(max_threads);
    }
}

/// Sigma of the LJ kernels on scenes without LJ physics: a little more than 2 radii.
pub const DEFAULT_SWEEP_SIGMA: f64 = 0.42;

/// Runs of an atomics kernel compared bit by bit to measure its run-to-run non-determinism.
pub const NONDETERMINISM_RUNS: usize = 5;

/// f64 pair evaluations the LJ twin may spend per point: it checks the first
/// `min(check_cap, budget / N)` atoms against all N, so the check stays under a second.
pub const LJ_CHECK_BUDGET: u64 = 1 << 28;

/// Named tolerance of the LJ force check: relative L2 error of f32 all-pairs sums. The error
/// of a sum of N terms grows like sqrt(N) ulps for random rounding, and the near-cancelling
/// sums of a dense liquid amplify it; 1e-3 flags real bugs (wrong pairs give O(1)).
pub const LJ_REL_L2_TOLERANCE: f64 = 1e-3;

/// Named tolerance of the largest force error relative to a pair's force scale 24 eps/sigma,
/// used where the net forces nearly vanish.
pub const LJ_ABS_TOLERANCE: f64 = 1e-4;

/// Force check of an LJ kernel: one call against the f64 all-pairs twin on a capped subset
/// (relative L2 error and the largest error on an atom), plus, for the atomics kernels, the
/// run-to-run differences over NONDETERMINISM_RUNS calls.
fn check_lj(
    ctx: &GpuContext,
    cfg: &SweepConfig,
    key: PipelineKey,
    pipelines: &mut Pipelines,
    state: &mut GpuState,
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
    let (reference, _) = cpu::lj::forces(&pos, &cfg_lj, rows);
    let (rel_l2, max_err) = cpu::lj::force_errors(&gpu[..rows], &reference);
    let mut detail = format!("forces of {rows} atoms vs the f64 all-pairs twin: relative L2 error {rel_l2:.3e}, largest error on an atom {max_err:.3e}");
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
    // A perfect lattice (lj-liquid at t = 0) has zero net forces, where a relative error is
    // meaningless: there the largest error must instead be small against one pair's force
    // scale 24 eps / sigma.
    let lj = sc.physics.lj.expect("checked above");
    let abs_tol = LJ_ABS_TOLERANCE * 24.0 * lj.epsilon / lj.sigma;
    let ok = rel_l2.is_finite() && (rel_l2 <= LJ_REL_L2_TOLERANCE || max_err <= abs_tol);
    Ok(Correctness {
        metric: "rel-l2".into(),
        ok,
        checked_atoms: rows as u64,
        cap: if rows < n { Some(rows as u64) } else { None },
        missing: None,
        extra: None,
        ambiguous: None,
        value: Some(rel_l2),
        tolerance: Some(LJ_REL_L2_TOLERANCE),
        detail: Some(detail),
    })
}

/// Runs the kernel once on the point's input and compares with its twin.
#[allow(clippy::too_many_arguments)]
fn check_point(
    ctx: &GpuContext,
    cfg: &SweepConfig,
    spec: &PointSpec,
    key: PipelineKey,
    pipelines: &mut Pipelines,
    twins: &mut TwinCache,
    state: &mut GpuState,
    soa: &SoaState,
    mut twin: CpuState,
    gravity: f64,
) -> Result<Correctness, PointError> {
    let n = soa.n_atoms;
    let kernel = spec.kernel;
    if kernel == KernelId::LjKick {
        // The sweep's scenes carry no force: give the kick a deterministic field to apply, so
        // that the check compares real speed changes.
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
    dispatch_once(ctx, pipelines, state, key)?;
    if kernel.is_detection() {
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
        return Ok(Correctness {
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
        });
    }
    // Per-atom kernels: one call against one twin call, on the first `check_cap` atoms.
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
    match kernel {
        KernelId::UpdatePosition | KernelId::UpdatePositionAtom => {
            cpu::per_atom::update_position(&mut twin)
        }
        KernelId::Border => {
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
        KernelId::Gravity => cpu::per_atom::gravity(&mut twin, f(gravity)),
        KernelId::MoveVertices => cpu::per_atom::move_vertices(&mut twin),
        KernelId::Eating => cpu::per_atom::eating(
            &mut twin,
            f(crate::sim::EATING_AMPLITUDE),
            crate::sim::EATING_PERIOD,
        ),
        KernelId::Freeze => {}
        KernelId::LjKick => cpu::lj::kick(&mut twin, p.kick as f64),
        KernelId::Drift => {
            let periodic = (key.options & crate::kernels::options::PERIODIC != 0).then(|| {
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

/// Fills the document's ceilings from its calibration points.
pub fn update_ceilings(doc: &mut Document) {
    let mut ceilings = serde_json::Map::new();
    for p in doc.points.iter().filter(|p| p.status == Status::Ok) {
        let Some(w) = &p.work else { continue };
        match p.kernel.as_str() {
            "calib-fma" => {
                ceilings.insert("fma_per_s".into(), serde_json::json!({ "value": w.per_s, "source": "measured by calib-fma in this sweep" }));
                ceilings.insert(
                    "pair_tests_per_s".into(),
                    serde_json::json!({ "value": w.per_s / PAIR_TEST_INSTRUCTIONS, "source": format!("calib-fma rate / {PAIR_TEST_INSTRUCTIONS} FP32 instructions per pair test") }),
                );
            }
            "calib-copy" => {
                if let Some(gb) = w.gb_per_s {
                    ceilings.insert("gb_per_s".into(), serde_json::json!({ "value": gb, "source": "measured by calib-copy in this sweep" }));
                }
            }
            _ => {}
        }
    }
    doc.device_ceilings = ceilings;
}

/// Predicts the time per call at `n` from a finished smaller point of the same variant.
pub fn predict(prev: &Point, kernel: KernelId, n: u64) -> Option<f64> {
    let t = prev.timing.as_ref()?.median_ns * 1e-9;
    let ratio = n as f64 / prev.n_atoms.max(1) as f64;
    let exp = if kernel.is_detection() { 2.0 } else { 1.0 };
    Some(t * ratio.powf(exp))
}
