//! The sweep: the cartesian product of kernels x atom counts x workgroup sizes x shader-check
//! modes, each point timed on the GPU and checked against the CPU twin on the same input.

mod check;
mod frames;
mod kernel_times;
mod point;

pub use check::{
    DEFAULT_SWEEP_SIGMA, LJ_CHECK_BUDGET, LJ_METRIC, LJ_SCALED_TOLERANCE, NONDETERMINISM_RUNS,
};
pub use frames::{FrameSink, TwinCache};
pub use point::{failed_point, run_point};

use std::path::PathBuf;

use super::results::{self, Ceiling, Document, Point, Settings};
use super::timing::TimingSettings;
use crate::gpu::shader::ShaderChecks;
use crate::gpu::GpuContext;
use crate::kernels::{Family, KernelId};
use crate::scene::{self, Response};

/// FP32-pipe instructions one pair test costs at best: the test's own arithmetic
/// ([`crate::kernels::PAIR_TEST_ALU`]: 3 subtractions, a multiply and two FMAs for d^2, one
/// compare), and about two for the shared-memory read and the loop once unrolled. The
/// pair-test ceiling is the measured FMA issue rate divided by this.
pub const PAIR_TEST_INSTRUCTIONS: f64 = crate::kernels::PAIR_TEST_ALU + 2.0;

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
    /// The most cells per atom of the grid kernels' cell lists.
    pub cells_per_atom: f64,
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

    /// Whether its state needs the per-atom contact lists: an elastic response, timed with the
    /// detection or alone.
    pub fn needs_contact_lists(&self) -> bool {
        matches!(
            self.response,
            Response::ElasticRotation | Response::ElasticProjection
        ) || self.kernel.reads_contact_lists()
    }

    /// Whether its state needs the sphere mesh (the vertex kernels), by the plans' rule.
    pub fn needs_mesh(&self) -> bool {
        crate::sim::needs_mesh(&[self.kernel])
    }

    pub fn family(&self) -> Family {
        match self.response {
            Response::None => self.kernel.family(),
            _ => Family::CollisionResponse,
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
    if cfg.kernels.iter().any(|k| k.family() == Family::PerAtom) {
        out.push(calib(KernelId::CalibCopy));
    }
    let sizes: Vec<Option<u64>> = if cfg.atoms.is_empty() {
        // A fixed scene (`--atoms scene`) is loaded once here, so that a missing file or a bad
        // line is refused before anything runs, not reported as a failed point.
        scene::load(&cfg.scene, cfg.seed)?;
        vec![None]
    } else {
        cfg.atoms.iter().map(|&n| Some(n)).collect()
    };
    for &kernel in cfg
        .kernels
        .iter()
        .filter(|k| k.family() != Family::Calibration)
    {
        for &wg in &cfg.workgroups {
            for &checks in &cfg.checks {
                if checks.is_trusted() && !kernel.allows_unchecked() {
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
            cells_per_atom: cfg.cells_per_atom,
        },
        device_ceilings: Default::default(),
        points: Vec::new(),
    }
}

/// Fills the document's ceilings from its calibration points.
pub fn update_ceilings(doc: &mut Document) {
    let mut ceilings = std::collections::BTreeMap::new();
    let ceiling = |value: f64, source: String| Ceiling { value, source };
    for p in doc.points.iter().filter(|p| p.status.is_timed()) {
        let Some(w) = &p.work else { continue };
        match p.kernel.as_str() {
            "calib-fma" => {
                ceilings.insert(
                    "fma_per_s".into(),
                    ceiling(w.per_s, "measured by calib-fma in this sweep".into()),
                );
                ceilings.insert(
                    "pair_tests_per_s".into(),
                    ceiling(
                        w.per_s / PAIR_TEST_INSTRUCTIONS,
                        format!("calib-fma rate / {PAIR_TEST_INSTRUCTIONS} FP32 instructions per pair test"),
                    ),
                );
            }
            "calib-copy" => {
                if let Some(gb) = w.gb_per_s {
                    ceilings.insert(
                        "gb_per_s".into(),
                        ceiling(gb, "measured by calib-copy in this sweep".into()),
                    );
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
