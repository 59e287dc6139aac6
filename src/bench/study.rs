//! Stability studies of the collision responses (issue 4, section 6). Each study provokes one
//! known failure of a method on purpose, runs the real WGSL kernels on it, measures how large
//! the failure is, and records the measurement as a study document for the report.
//!
//! The four studies:
//!
//! * [`singularity`]: the assignment's rotation matrix M divides by 1 + x_i, which vanishes
//!   when the line of centres i points along −x. Pairs are placed with δ = 1 + x_i from 1e-1
//!   down to 1e-8, the detection and elastic kernels run once in f32, and the new speeds are
//!   compared with the f64 twin (`cpu::elastic`) evaluated on the same f32 inputs, for the
//!   rotation and for the projection method.
//! * [`tunnelling`]: detection only samples positions once per step, so two atoms whose
//!   relative displacement per step s is large can pass through each other between two
//!   samples. Pairs fly head-on along x at several s/(2r), with a random impact parameter and
//!   a random phase; a pair that was never frozen is a miss. The measured fraction is set
//!   against the uniform-phase expectation.
//! * [`clusters`]: the multi-contact schemes of `shaders/elastic_common.wgsl` in random gases
//!   of growing density: the conservation error of one step's response, the contacts left
//!   approaching, the contacts dropped by the per-atom capacity, and the GPU time.
//! * [`sticking`]: overlapping pairs over time in a dense gas, with and without the approach
//!   test, whose absence makes overlapping pairs exchange at every step and stay together.
//!
//! # The study document
//!
//! `atoms-bench study NAME` writes one JSON document per study (`out/study-NAME.json` by
//! default); `cargo xtask report` draws every file of `report/data/` whose `kind` is `study`.
//!
//! ```json
//! {
//!   "schema_version": 1,
//!   "kind": "study",
//!   "study": "singularity",
//!   "tool": { "name": "atoms-bench", "version": "0.1.0", "git_commit": "...", "git_dirty": false },
//!   "created_utc": "2025-01-01T00:00:00Z",
//!   "host": { "hostname": "...", "os": "linux", "arch": "x86_64", "cpu_threads": 2 },
//!   "command_line": ["atoms-bench", "study", "singularity"],
//!   "adapter": { "index": 0, "name": "llvmpipe (...)", "backend": "Vulkan", ... },
//!   "wgpu_version": "30.0.2",
//!   "description": "What was provoked and how it was measured (one paragraph).",
//!   "parameters": { "seed": 1, "pairs_per_delta": 64 },
//!   "series": [
//!     { "name": "rotation", "x_label": "...", "y_label": "...", "x_log": true, "y_log": true,
//!       "points": [[0.1, 2.4e-7], [0.046, 3.1e-7]] }
//!   ],
//!   "notes": ["Facts a reader needs to interpret the series."]
//! }
//! ```
//!
//! * `study` is one of `singularity`, `tunnelling`, `clusters`, `sticking` (other modules,
//!   such as `bench::study_lj`, write further names in the same format; the report draws them
//!   with generic summaries).
//! * `parameters` records the sizes and the seed the study ran with (numbers, strings or
//!   lists of numbers).
//! * Every point is `[x, y]` with both numbers finite; a value that cannot be measured is left
//!   out and a note says so. Zeros are kept: on a log axis the report lists them and does not
//!   draw them.
//! * Series with the same `y_label` share one figure in the report. A series whose name starts
//!   with `expected` is a model curve (drawn dashed), not a measurement.
//! * The report computes its conclusions from series it finds by name:
//!   - singularity: `rotation`, `projection` (x: δ = 1 + x_i, y: the largest relative speed
//!     error over the pairs of that δ) and `rotation, median`, `projection, median` (y: the
//!     median over those pairs);
//!   - tunnelling: `measured, random b`, `expected, random b`, `measured, head-on (b = 0)`,
//!     `expected, head-on (b = 0)` (x: s/(2r), y: missed fraction);
//!   - clusters: `energy, sequential`, `energy, jacobi`, `energy, sequential, projection`,
//!     `momentum, sequential`, `momentum, jacobi`, `momentum, sequential, projection`
//!     (relative change in one step; names without a method use the rotation),
//!     `unresolved, sequential`,
//!     `unresolved, jacobi`, `dropped by the contact capacity` (fraction of contacts),
//!     `sequential`, `jacobi`, `detection alone` (GPU time per call in ms); x: mean contacts
//!     per atom, 2·pairs/N;
//!   - sticking: `with the approach test`, `without the approach test` (x: step, y:
//!     overlapping pairs).

use std::f64::consts::PI;
use std::fmt::Write as _;
use std::path::Path;

use serde::{Deserialize, Serialize};
use wgpu::util::DeviceExt;

use super::results::{self, Host, Tool, SCHEMA_VERSION};
use super::stats::Summary;
use super::timing::{self, TimingMethod, TimingSettings};
use crate::cpu::elastic::{self, Method};
use crate::gpu::{AdapterRecord, GpuContext, GpuError, SoaState};
use crate::kernels::pipelines::{PassTimestamps, PipelineKey, Pipelines};
use crate::kernels::shader::ShaderChecks;
use crate::kernels::KernelId;
use crate::scene::{self, Response, Scene, SceneError, SplitMix64, ATOM_RADIUS};
use crate::sim::{self, ContactScheme, SimError, SimOptions, Simulation, CONTACT_ROUNDS};

/// The four studies.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum StudyName {
    Singularity,
    Tunnelling,
    Clusters,
    Sticking,
}

impl StudyName {
    pub const ALL: [StudyName; 4] = [
        StudyName::Singularity,
        StudyName::Tunnelling,
        StudyName::Clusters,
        StudyName::Sticking,
    ];

    pub fn name(self) -> &'static str {
        match self {
            StudyName::Singularity => "singularity",
            StudyName::Tunnelling => "tunnelling",
            StudyName::Clusters => "clusters",
            StudyName::Sticking => "sticking",
        }
    }
}

impl std::fmt::Display for StudyName {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.name())
    }
}

impl std::str::FromStr for StudyName {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, String> {
        StudyName::ALL
            .into_iter()
            .find(|n| n.name() == s)
            .ok_or_else(|| {
                format!(
                    "unknown study {s:?}: expected one of {}",
                    StudyName::ALL.map(|n| n.name()).join(", ")
                )
            })
    }
}

#[derive(Debug, thiserror::Error)]
pub enum StudyError {
    #[error("study {study}: bad parameters: {message}")]
    BadParams {
        study: &'static str,
        message: String,
    },
    #[error("study {study}: {what}: {source}")]
    Sim {
        study: &'static str,
        what: String,
        /// Boxed: simulation errors carry wgpu's large error types.
        #[source]
        source: Box<SimError>,
    },
    #[error("study {study}: building scene {spec}: {source}")]
    Scene {
        study: &'static str,
        spec: String,
        #[source]
        source: Box<SceneError>,
    },
    /// The set-up did not behave as the study assumes (for example a pair was not detected), so
    /// its numbers would not mean what they claim.
    #[error("study {study}: {message}")]
    Setup {
        study: &'static str,
        message: String,
    },
}

fn bad(study: StudyName, message: impl Into<String>) -> StudyError {
    StudyError::BadParams {
        study: study.name(),
        message: message.into(),
    }
}

/// Wraps a simulation or GPU error with the study and the step that failed.
fn sim_err<E: Into<SimError>>(
    study: StudyName,
    what: impl Into<String>,
) -> impl FnOnce(E) -> StudyError {
    let what = what.into();
    move |e| StudyError::Sim {
        study: study.name(),
        what,
        source: Box::new(e.into()),
    }
}

/// One curve of a study: `points` are `[x, y]` pairs, both finite.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Series {
    pub name: String,
    pub x_label: String,
    pub y_label: String,
    pub x_log: bool,
    pub y_log: bool,
    pub points: Vec<[f64; 2]>,
}

impl Series {
    fn new(name: &str, x_label: &str, y_label: &str, x_log: bool, y_log: bool) -> Self {
        Self {
            name: name.into(),
            x_label: x_label.into(),
            y_label: y_label.into(),
            x_log,
            y_log,
            points: Vec::new(),
        }
    }

    /// Adds a point; non-finite values are not JSON numbers and are left out (returns false).
    fn push(&mut self, x: f64, y: f64) -> bool {
        if x.is_finite() && y.is_finite() {
            self.points.push([x, y]);
            true
        } else {
            false
        }
    }
}

/// What a study measured, without the run's metadata.
#[derive(Clone, Debug, PartialEq)]
pub struct StudyOutcome {
    pub study: StudyName,
    pub description: String,
    pub parameters: serde_json::Map<String, serde_json::Value>,
    pub series: Vec<Series>,
    pub notes: Vec<String>,
}

/// The study document (see the module documentation).
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct StudyDocument {
    pub schema_version: u32,
    pub kind: String,
    pub study: StudyName,
    pub tool: Tool,
    pub created_utc: String,
    pub host: Host,
    pub command_line: Vec<String>,
    pub adapter: AdapterRecord,
    pub wgpu_version: String,
    pub description: String,
    pub parameters: serde_json::Map<String, serde_json::Value>,
    pub series: Vec<Series>,
    pub notes: Vec<String>,
}

impl StudyDocument {
    pub fn new(ctx: &GpuContext, outcome: StudyOutcome, command_line: Vec<String>) -> Self {
        Self {
            schema_version: SCHEMA_VERSION,
            kind: "study".into(),
            study: outcome.study,
            tool: results::tool(),
            created_utc: results::now_utc(),
            host: results::host(),
            command_line,
            adapter: ctx.record.clone(),
            wgpu_version: crate::WGPU_VERSION.into(),
            description: outcome.description,
            parameters: outcome.parameters,
            series: outcome.series,
            notes: outcome.notes,
        }
    }

    /// Writes the document atomically (temporary file, then rename).
    pub fn save(&self, path: &Path) -> std::io::Result<()> {
        let text = serde_json::to_string_pretty(self).map_err(std::io::Error::other)?;
        crate::io::write_atomic(path, text.as_bytes())
    }

    /// A plain-text table of every series, for the terminal.
    pub fn text_summary(&self) -> String {
        let mut s = format!(
            "study {} on {} ({})\n",
            self.study, self.adapter.name, self.adapter.backend
        );
        for series in &self.series {
            let _ = writeln!(
                s,
                "  {} — {} against {}:",
                series.name, series.y_label, series.x_label
            );
            let shown: Vec<&[f64; 2]> = if series.points.len() > 24 {
                let stride = series.points.len().div_ceil(12);
                let mut v: Vec<&[f64; 2]> = series.points.iter().step_by(stride).collect();
                if let Some(last) = series.points.last() {
                    if v.last() != Some(&last) {
                        v.push(last);
                    }
                }
                v
            } else {
                series.points.iter().collect()
            };
            for p in shown {
                let _ = writeln!(s, "    {:>12.4e}  {:>12.4e}", p[0], p[1]);
            }
        }
        for n in &self.notes {
            let _ = writeln!(s, "  note: {n}");
        }
        s
    }
}

fn param(
    map: &mut serde_json::Map<String, serde_json::Value>,
    key: &str,
    value: impl Into<serde_json::Value>,
) {
    map.insert(key.into(), value.into());
}

// ---------------------------------------------------------------------------------------------
// Small helpers

type V3 = [f64; 3];

fn sub(a: V3, b: V3) -> V3 {
    [a[0] - b[0], a[1] - b[1], a[2] - b[2]]
}
fn dot(a: V3, b: V3) -> f64 {
    a[0] * b[0] + a[1] * b[1] + a[2] * b[2]
}
fn norm(a: V3) -> f64 {
    dot(a, a).sqrt()
}
fn scale(a: V3, s: f64) -> V3 {
    [a[0] * s, a[1] * s, a[2] * s]
}
/// The value the GPU gets for `x`: rounded to f32 once, then widened back exactly.
fn f32r(x: f64) -> f64 {
    x as f32 as f64
}
fn f32r3(a: V3) -> V3 {
    a.map(f32r)
}
fn widen(a: [f32; 3]) -> V3 {
    a.map(|x| x as f64)
}

/// A direction uniform on the unit sphere.
fn random_unit(rng: &mut SplitMix64) -> V3 {
    let z = rng.uniform(-1.0, 1.0);
    let phi = rng.uniform(0.0, 2.0 * PI);
    let s = (1.0 - z * z).max(0.0).sqrt();
    [s * phi.cos(), s * phi.sin(), z]
}

/// The smallest m with m³ >= n.
fn cube_side(n: usize) -> usize {
    let mut m = (n as f64).cbrt().floor() as usize;
    while m * m * m < n {
        m += 1;
    }
    m.max(1)
}

/// The smallest m with m² >= n.
fn square_side(n: usize) -> usize {
    let mut m = (n as f64).sqrt().floor() as usize;
    while m * m < n {
        m += 1;
    }
    m.max(1)
}

/// Random-number streams of the studies, independent of the scenes' position and speed streams.
const STREAM_SINGULARITY: u64 = 101;
const STREAM_TUNNELLING: u64 = 102;

/// The most atoms a study scene may hold: enough for any sensible study, small enough that a
/// typing mistake cannot allocate gigabytes.
const MAX_STUDY_ATOMS: usize = 1 << 20;

/// A scene of hand-placed atoms in the box [0, l] (widened by the radius, as every `.conf`
/// box), written as `.conf` text and read back by the ordinary parser so that it gets the same
/// checks as a file. Rust prints f64 in shortest round-trip form, so nothing is rounded twice.
fn placed_scene(
    study: StudyName,
    l: V3,
    pos: &[V3],
    speed: &[V3],
    response: Response,
    seed: u64,
) -> Result<Scene, StudyError> {
    let mut text = format!("{}\n0 {} 0 {} 0 {}\n1\n", pos.len(), l[0], l[1], l[2]);
    for (p, v) in pos.iter().zip(speed) {
        let _ = writeln!(
            text,
            "{} {} {} {} {} {}",
            p[0], p[1], p[2], v[0], v[1], v[2]
        );
    }
    let name = format!("study-{}.conf", study.name());
    let mut scene = scene::parse_conf(&text, &name, seed).map_err(|source| StudyError::Scene {
        study: study.name(),
        spec: name.clone(),
        source: Box::new(source),
    })?;
    let mut physics = scene.physics;
    physics.response = response;
    physics.move_vertices = false;
    physics.gravity = 0.0;
    scene.set_physics(physics);
    Ok(scene)
}

fn kernel_of(response: Response) -> KernelId {
    match response {
        Response::ElasticProjection => KernelId::ElasticProjection,
        Response::Freeze => KernelId::Freeze,
        _ => KernelId::ElasticRotation,
    }
}

// ---------------------------------------------------------------------------------------------
// 1. The rotation near its singularity

/// Distance between the two centres of a singularity pair, in length units: less than 2r = 0.4,
/// so that the pair collides, and large enough that the direction is well resolved in f32.
pub const SINGULARITY_DISTANCE: f64 = 0.3;

#[derive(Clone, Debug, PartialEq)]
pub struct SingularityParams {
    /// Values of δ = 1 + x_i (dimensionless), the distance of the direction of centres i from −x.
    pub deltas: Vec<f64>,
    /// Pairs per δ, each with its own random azimuth around −x and random speeds.
    pub pairs_per_delta: usize,
    /// Typical speed, in length per step: each speed's magnitude is uniform in [0.5, 1.5] times it.
    pub speed: f64,
    pub seed: u64,
}

impl SingularityParams {
    /// δ from 1e-1 down to 1e-8, three values per decade, 64 pairs each: 2816 atoms.
    pub fn standard(seed: u64) -> Self {
        Self {
            deltas: log_range(1e-1, 1e-8, 3),
            pairs_per_delta: 64,
            speed: 0.03,
            seed,
        }
    }
}

/// Values from `from` to `to` (either order), `per_decade` per factor of ten, both ends included.
pub fn log_range(from: f64, to: f64, per_decade: usize) -> Vec<f64> {
    let (a, b) = (from.log10(), to.log10());
    let steps = ((b - a).abs() * per_decade as f64).round() as usize;
    (0..=steps)
        .map(|k| 10f64.powf(a + (b - a) * k as f64 / steps.max(1) as f64))
        .collect()
}

#[derive(Clone, Debug, PartialEq)]
pub struct SingularityPoint {
    /// The δ asked for.
    pub delta: f64,
    /// Geometric mean over the pairs of the δ actually given to the GPU (the f32-rounded
    /// centres shift it by a few percent at the smallest δ).
    pub delta_achieved: f64,
    pub delta_achieved_min: f64,
    pub delta_achieved_max: f64,
    /// Largest and median relative error of the rotation's new speeds against f64.
    pub rotation_max: f64,
    pub rotation_median: f64,
    pub projection_max: f64,
    pub projection_median: f64,
}

#[derive(Clone, Debug, PartialEq)]
pub struct SingularityResult {
    pub params: SingularityParams,
    pub points: Vec<SingularityPoint>,
}

/// Runs detection (collision-v3) and one Jacobi pass of the response on `scene` and returns
/// (initial f32 state, final f32 state).
fn one_response(
    ctx: &GpuContext,
    study: StudyName,
    scene: &Scene,
    response_kernel: KernelId,
    expected_pairs: &[(u32, u32)],
) -> Result<(SoaState, SoaState), StudyError> {
    let opts = SimOptions {
        detection: KernelId::CollisionV3,
        contact_scheme: ContactScheme::Jacobi,
        approach_test: true,
        ..SimOptions::default()
    };
    let mut simulation =
        Simulation::new(ctx, scene, opts).map_err(sim_err(study, "creating the simulation"))?;
    let before = simulation
        .state
        .read_soa(ctx)
        .map_err(sim_err(study, "reading the initial state"))?;
    simulation
        .run_kernels(&[KernelId::CollisionV3, response_kernel])
        .map_err(sim_err(
            study,
            format!("running collision-v3 + {}", response_kernel.name()),
        ))?;
    let after = simulation
        .state
        .read_soa(ctx)
        .map_err(sim_err(study, "reading the speeds back"))?;
    let pairs = simulation
        .state
        .read_pairs(ctx)
        .map_err(sim_err(study, "reading the pair list"))?;
    match pairs {
        Ok(p) if p == expected_pairs => {}
        Ok(p) => {
            return Err(StudyError::Setup {
                study: study.name(),
                message: format!("collision-v3 found {} pairs where the set-up placed {} isolated colliding pairs; the comparison would be meaningless", p.len(), expected_pairs.len()),
            })
        }
        Err(count) => return Err(StudyError::Setup { study: study.name(), message: format!("the pair list overflowed ({count} pairs)") }),
    }
    Ok((before, after))
}

fn median_of(v: &mut [f64]) -> f64 {
    if v.is_empty() {
        return f64::NAN;
    }
    v.sort_by(|a, b| a.total_cmp(b));
    let n = v.len();
    if n % 2 == 1 {
        v[n / 2]
    } else {
        0.5 * (v[n / 2 - 1] + v[n / 2])
    }
}

/// The rotation method near its singular direction, against the projection method.
///
/// Pair k of δ has centre A on a grid (exact in f32) and centre B = A + 0.3·i with
/// i = (−1 + δ, s cos φ, s sin φ), s = sqrt(δ(2 − δ)), φ random, rounded to f32; pairs are 1.5
/// apart so that each atom has exactly one contact. Speeds have random directions, are rounded
/// to f32, and are swapped if needed so that the pair approaches (by at least a fifth of the
/// typical speed along i, far from the approach test's threshold). The GPU runs collision-v3
/// and one Jacobi pass, so each pair exchanges exactly once; the f64 twin
/// (`cpu::elastic::*_exchange`) evaluates the same exchange on the same f32 inputs. A pair's
/// error is max(|v_A,gpu − v_A,f64|, |v_B,gpu − v_B,f64|) / sqrt(|v_A|² + |v_B|²): the speed
/// scale of the pair, which the exchange conserves.
pub fn singularity(
    ctx: &GpuContext,
    p: &SingularityParams,
) -> Result<SingularityResult, StudyError> {
    let study = StudyName::Singularity;
    if p.deltas.is_empty()
        || p.deltas
            .iter()
            .any(|d| !(d.is_finite() && *d > 0.0 && *d <= 1.0))
    {
        return Err(bad(
            study,
            format!("every δ must be in (0, 1]; got {:?}", p.deltas),
        ));
    }
    if p.pairs_per_delta == 0 || !(p.speed.is_finite() && p.speed > 0.0 && p.speed < 0.1) {
        return Err(bad(
            study,
            format!(
                "need pairs_per_delta >= 1 and 0 < speed < 0.1 (length per step), got {} and {}",
                p.pairs_per_delta, p.speed
            ),
        ));
    }
    let total = p
        .deltas
        .len()
        .checked_mul(p.pairs_per_delta)
        .filter(|t| 2 * t <= MAX_STUDY_ATOMS)
        .ok_or_else(|| bad(study, format!("at most {} atoms", MAX_STUDY_ATOMS)))?;
    let m = cube_side(total);
    let h = 1.5;
    let l = 2.0 + m as f64 * h + 1.0;
    let mut rng = SplitMix64::stream(p.seed, STREAM_SINGULARITY);
    let (mut pos, mut speed) = (Vec::with_capacity(2 * total), Vec::with_capacity(2 * total));
    for (di, &delta) in p.deltas.iter().enumerate() {
        for k in 0..p.pairs_per_delta {
            let site = di * p.pairs_per_delta + k;
            let ca = [
                2.0 + (site % m) as f64 * h,
                2.0 + ((site / m) % m) as f64 * h,
                2.0 + (site / (m * m)) as f64 * h,
            ];
            // s = sqrt(1 - x^2) with x = -1 + δ, written without the cancellation.
            let s = (delta * (2.0 - delta)).sqrt();
            let phi = rng.uniform(0.0, 2.0 * PI);
            let dir = [-1.0 + delta, s * phi.cos(), s * phi.sin()];
            let cb = f32r3([
                ca[0] + SINGULARITY_DISTANCE * dir[0],
                ca[1] + SINGULARITY_DISTANCE * dir[1],
                ca[2] + SINGULARITY_DISTANCE * dir[2],
            ]);
            let d = sub(cb, ca);
            let mut found = None;
            for _ in 0..1000 {
                let va = f32r3(scale(
                    random_unit(&mut rng),
                    p.speed * rng.uniform(0.5, 1.5),
                ));
                let vb = f32r3(scale(
                    random_unit(&mut rng),
                    p.speed * rng.uniform(0.5, 1.5),
                ));
                let rel = dot(sub(vb, va), d) / norm(d);
                if rel.abs() >= 0.2 * p.speed {
                    found = Some(if rel < 0.0 { (va, vb) } else { (vb, va) });
                    break;
                }
            }
            let Some((va, vb)) = found else {
                return Err(StudyError::Setup {
                    study: study.name(),
                    message: "could not draw approaching speeds".into(),
                });
            };
            pos.push(ca);
            pos.push(cb);
            speed.push(va);
            speed.push(vb);
        }
    }
    let expected: Vec<(u32, u32)> = (0..total as u32).map(|k| (2 * k, 2 * k + 1)).collect();
    let mut per_method = Vec::new();
    for (response, method) in [
        (Response::ElasticRotation, Method::Rotation),
        (Response::ElasticProjection, Method::Projection),
    ] {
        let scene = placed_scene(study, [l; 3], &pos, &speed, response, p.seed)?;
        let (before, after) = one_response(ctx, study, &scene, kernel_of(response), &expected)?;
        let mut errors = Vec::with_capacity(total);
        for k in 0..total {
            let (a, b) = (2 * k, 2 * k + 1);
            let (ca, cb) = (widen(before.pos_of(a)), widen(before.pos_of(b)));
            let (va, vb) = (widen(before.speed_of(a)), widen(before.speed_of(b)));
            let (ra, rb) = elastic::exchange(method, ca, cb, va, vb);
            let (ga, gb) = (widen(after.speed_of(a)), widen(after.speed_of(b)));
            let pair_scale = (dot(va, va) + dot(vb, vb)).sqrt();
            let e = norm(sub(ga, ra)).max(norm(sub(gb, rb))) / pair_scale;
            errors.push(if e.is_nan() { f64::INFINITY } else { e });
        }
        per_method.push((before, errors));
    }
    let before = &per_method[0].0;
    let mut points = Vec::new();
    for (di, &delta) in p.deltas.iter().enumerate() {
        let range = di * p.pairs_per_delta..(di + 1) * p.pairs_per_delta;
        let achieved: Vec<f64> = range
            .clone()
            .map(|k| {
                let d = sub(widen(before.pos_of(2 * k + 1)), widen(before.pos_of(2 * k)));
                let n = scale(d, 1.0 / norm(d));
                // 1 + x = (y² + z²) / (1 - x) for a unit vector, without the cancellation.
                (n[1] * n[1] + n[2] * n[2]) / (1.0 - n[0])
            })
            .collect();
        let geo = (achieved.iter().map(|x| x.ln()).sum::<f64>() / achieved.len() as f64).exp();
        let stats = |errs: &[f64]| {
            let mut v = errs[range.clone()].to_vec();
            let max = v.iter().copied().fold(0.0f64, f64::max);
            (max, median_of(&mut v))
        };
        let (rmax, rmed) = stats(&per_method[0].1);
        let (pmax, pmed) = stats(&per_method[1].1);
        points.push(SingularityPoint {
            delta,
            delta_achieved: geo,
            delta_achieved_min: achieved.iter().copied().fold(f64::INFINITY, f64::min),
            delta_achieved_max: achieved.iter().copied().fold(0.0, f64::max),
            rotation_max: rmax,
            rotation_median: rmed,
            projection_max: pmax,
            projection_median: pmed,
        });
    }
    Ok(SingularityResult {
        params: p.clone(),
        points,
    })
}

impl SingularityResult {
    pub fn outcome(&self) -> StudyOutcome {
        let p = &self.params;
        let x_label = "δ = 1 + x_i (distance of the line of centres from −x)";
        let y_label = "largest relative speed error against f64";
        let mut rot = Series::new("rotation", x_label, y_label, true, true);
        let mut proj = Series::new("projection", x_label, y_label, true, true);
        let y_median = "median relative speed error against f64";
        let mut rot_med = Series::new("rotation, median", x_label, y_median, true, true);
        let mut proj_med = Series::new("projection, median", x_label, y_median, true, true);
        let mut left_out = 0;
        for pt in &self.points {
            left_out += !rot.push(pt.delta_achieved, pt.rotation_max) as usize;
            left_out += !proj.push(pt.delta_achieved, pt.projection_max) as usize;
            left_out += !rot_med.push(pt.delta_achieved, pt.rotation_median) as usize;
            left_out += !proj_med.push(pt.delta_achieved, pt.projection_median) as usize;
        }
        let mut notes = vec![
            format!(
                "{} pairs per δ, {} values of δ from {:.1e} to {:.1e}; x is the geometric mean of the δ actually given to the GPU (from the f32 centres), which stays within [{:.3}, {:.3}] times the δ asked for.",
                p.pairs_per_delta,
                p.deltas.len(),
                p.deltas.first().copied().unwrap_or(f64::NAN),
                p.deltas.last().copied().unwrap_or(f64::NAN),
                self.points.iter().map(|q| q.delta_achieved_min / q.delta).fold(f64::INFINITY, f64::min),
                self.points.iter().map(|q| q.delta_achieved_max / q.delta).fold(0.0, f64::max),
            ),
            format!(
                "f32 resolves 1 + x_i near x_i = −1 only to 2^-24 ≈ {:.1e} (the spacing of f32 just below 1), so the rotation's 1/(1 + x_i) carries a relative error of about {:.0e}/δ, and 1 + x_i rounds to 0 (M falls back to the identity) once δ is below that spacing.",
                f32::EPSILON as f64 / 2.0,
                f32::EPSILON as f64 / 2.0
            ),
        ];
        if left_out > 0 {
            notes.push(format!("{left_out} points were not finite (NaN or infinite speeds) and are left out of the series."));
        }
        let mut parameters = serde_json::Map::new();
        param(&mut parameters, "seed", p.seed);
        param(&mut parameters, "pairs_per_delta", p.pairs_per_delta as u64);
        param(&mut parameters, "n_deltas", p.deltas.len() as u64);
        param(&mut parameters, "speed", p.speed);
        param(&mut parameters, "centre_distance", SINGULARITY_DISTANCE);
        param(&mut parameters, "detection", "collision-v3");
        param(&mut parameters, "contact_scheme", "jacobi");
        StudyOutcome {
            study: StudyName::Singularity,
            description: format!(
                "The assignment's rotation matrix divides by 1 + x_i, which vanishes when the line of centres i points along −x. Isolated colliding pairs (centres {SINGULARITY_DISTANCE} apart, approaching, speeds about {} per step in random directions) were placed with δ = 1 + x_i from {:.0e} down to {:.0e} and random azimuths around −x. The real kernels ran once in f32 on the GPU (collision-v3, then one Jacobi pass of elastic-rotation or elastic-projection, so every pair exchanges exactly once), and the new speeds were compared with the same exchange evaluated in f64 on the same f32 inputs. The error of a pair is the largest deviation of its two new speeds divided by the pair's speed scale sqrt(|v_A|² + |v_B|²); the series give the largest and the median error over the pairs of each δ.",
                p.speed,
                p.deltas.iter().copied().fold(0.0, f64::max),
                p.deltas.iter().copied().fold(f64::INFINITY, f64::min),
            ),
            parameters,
            series: vec![rot, proj, rot_med, proj_med],
            notes,
        }
    }
}

// ---------------------------------------------------------------------------------------------
// 2. Tunnelling

#[derive(Clone, Debug, PartialEq)]
pub struct TunnellingParams {
    /// Relative displacements per step in units of the contact distance 2r (s/(2r)).
    pub ratios: Vec<f64>,
    /// Pairs per ratio with an impact parameter b uniform in [0, 2r).
    pub pairs: usize,
    /// Pairs per ratio with b = 0, for which the miss threshold is sharp.
    pub head_on_pairs: usize,
    pub seed: u64,
}

impl TunnellingParams {
    /// s/(2r) = 0.1, 0.36, ..., 4.0 (16 values), 1024 random-b and 256 head-on pairs each.
    pub fn standard(seed: u64) -> Self {
        Self {
            ratios: (0..16).map(|k| 0.1 + 0.26 * k as f64).collect(),
            pairs: 1024,
            head_on_pairs: 256,
            seed,
        }
    }
}

#[derive(Clone, Debug, PartialEq)]
pub struct TunnellingPoint {
    /// s/(2r).
    pub ratio: f64,
    /// Steps run: enough for every pair to meet and pass.
    pub steps: u32,
    pub pairs: usize,
    pub missed: usize,
    /// Expected missed fraction for a uniform phase, averaged over b uniform in [0, 2r).
    pub expected: f64,
    pub head_on_pairs: usize,
    pub head_on_missed: usize,
    pub head_on_expected: f64,
    /// Pairs whose speeds are neither the initial ones nor zero (touched by something other
    /// than their own collision); the set-up makes this impossible, and it is checked.
    pub inconsistent: usize,
}

impl TunnellingPoint {
    pub fn missed_fraction(&self) -> f64 {
        self.missed as f64 / self.pairs.max(1) as f64
    }
    pub fn head_on_missed_fraction(&self) -> f64 {
        self.head_on_missed as f64 / self.head_on_pairs.max(1) as f64
    }
}

#[derive(Clone, Debug, PartialEq)]
pub struct TunnellingResult {
    pub params: TunnellingParams,
    pub points: Vec<TunnellingPoint>,
}

/// The probability that a pair with impact parameter b = β·2r, sampled once per step at a
/// uniformly random phase with relative displacement s = ratio·2r per step, is never seen
/// closer than 2r: the pair is inside the contact distance over a stretch of length
/// 2·sqrt(4r² − b²) of its relative path, so it is missed with probability
/// max(0, 1 − 2·sqrt(4r² − b²)/s) = max(0, 1 − 2·sqrt(1 − β²)/ratio).
pub fn miss_probability(ratio: f64, beta: f64) -> f64 {
    if ratio <= 0.0 {
        return 0.0;
    }
    (1.0 - 2.0 * (1.0 - beta * beta).max(0.0).sqrt() / ratio).max(0.0)
}

/// [`miss_probability`] averaged over β uniform in [0, 1), by the midpoint rule on 200 000
/// intervals (the integrand is continuous; its square-root edge costs accuracy near β = 1,
/// where the error is far below 1e-6).
pub fn expected_missed_fraction(ratio: f64) -> f64 {
    let n = 200_000;
    (0..n)
        .map(|k| miss_probability(ratio, (k as f64 + 0.5) / n as f64))
        .sum::<f64>()
        / n as f64
}

/// Head-on pairs fly along one line in the x direction, so pairs are spread over a grid in y
/// and z with this spacing, in length units: a row's impact offset is below 2r = 0.4, so pairs
/// of different rows stay more than 1.1 apart and never touch.
const TUNNEL_SPACING: f64 = 1.5;

/// Missed collisions against the displacement per step.
///
/// Per ratio, each pair starts with a relative x separation 2r + 0.01 + u·s (u uniform in
/// [0, 1): the random phase of the sampling lattice) and the two atoms move toward each other
/// at s/2 each along x; B is offset by b in y. The freeze response stops both atoms of every
/// detected pair. After enough steps for every pair to pass (the relative separation goes
/// below −2r), a pair whose speeds are still the initial ones was never detected: a miss.
pub fn tunnelling(ctx: &GpuContext, p: &TunnellingParams) -> Result<TunnellingResult, StudyError> {
    let study = StudyName::Tunnelling;
    if p.ratios.is_empty()
        || p.ratios
            .iter()
            .any(|r| !(r.is_finite() && *r > 0.0 && *r <= 20.0))
    {
        return Err(bad(
            study,
            format!("every s/(2r) must be in (0, 20]; got {:?}", p.ratios),
        ));
    }
    let q = p.pairs + p.head_on_pairs;
    if q == 0 || 2 * q > MAX_STUDY_ATOMS {
        return Err(bad(
            study,
            format!(
                "need between 1 and {} pairs per ratio, got {q}",
                MAX_STUDY_ATOMS / 2
            ),
        ));
    }
    let r = ATOM_RADIUS;
    let mut rng = SplitMix64::stream(p.seed, STREAM_TUNNELLING);
    let mut points = Vec::new();
    for &ratio in &p.ratios {
        let s = ratio * 2.0 * r;
        let d0 = 2.0 * r + 0.01;
        let steps = ((d0 + 2.0 * r) / s).ceil() as u32 + 2;
        // Each atom travels at most steps·s/2 from a start at most (d0 + s)/2 from the middle.
        let half = (d0 + s) / 2.0 + steps as f64 * s / 2.0 + 1.0;
        let xc = half + 0.5;
        let m = square_side(q);
        let side = 1.5 + m as f64 * TUNNEL_SPACING + 1.0;
        let (mut pos, mut speed) = (Vec::with_capacity(2 * q), Vec::with_capacity(2 * q));
        for k in 0..q {
            let b = if k < p.pairs {
                rng.uniform(0.0, 2.0 * r)
            } else {
                0.0
            };
            let x_rel = d0 + rng.next_f64() * s;
            let (y0, z0) = (
                1.5 + (k % m) as f64 * TUNNEL_SPACING,
                1.5 + (k / m) as f64 * TUNNEL_SPACING,
            );
            pos.push(f32r3([xc - x_rel / 2.0, y0, z0]));
            pos.push(f32r3([xc + x_rel / 2.0, y0 + b, z0]));
            speed.push(f32r3([s / 2.0, 0.0, 0.0]));
            speed.push(f32r3([-s / 2.0, 0.0, 0.0]));
        }
        let scene = placed_scene(
            study,
            [2.0 * xc, side, side],
            &pos,
            &speed,
            Response::Freeze,
            p.seed,
        )?;
        let opts = SimOptions {
            detection: KernelId::CollisionV3,
            ..SimOptions::default()
        };
        let mut simulation = Simulation::new(ctx, &scene, opts)
            .map_err(sim_err(study, "creating the simulation"))?;
        let before = simulation
            .state
            .read_soa(ctx)
            .map_err(sim_err(study, "reading the initial state"))?;
        simulation.run(steps).map_err(sim_err(
            study,
            format!("running {steps} steps at s/(2r) = {ratio}"),
        ))?;
        let after = simulation
            .state
            .read_soa(ctx)
            .map_err(sim_err(study, "reading the final state"))?;
        let (mut missed, mut head_on_missed, mut inconsistent, mut eligible, mut head_on) =
            (0, 0, 0, 0, 0);
        let contact = f32r(2.0 * r);
        for k in 0..q {
            let (a, b) = (2 * k, 2 * k + 1);
            // Pairs whose f32 offset reached 2r could not collide at all; none should exist.
            let offset = (before.pos_of(b)[1] as f64 - before.pos_of(a)[1] as f64).abs();
            if offset >= contact {
                continue;
            }
            let frozen = after.speed_of(a) == [0.0; 3] && after.speed_of(b) == [0.0; 3];
            let untouched =
                after.speed_of(a) == before.speed_of(a) && after.speed_of(b) == before.speed_of(b);
            let is_head_on = k >= p.pairs;
            if is_head_on {
                head_on += 1;
            } else {
                eligible += 1;
            }
            if untouched {
                if is_head_on {
                    head_on_missed += 1;
                } else {
                    missed += 1;
                }
            } else if !frozen {
                inconsistent += 1;
            }
        }
        if inconsistent > 0 {
            return Err(StudyError::Setup {
                study: study.name(),
                message: format!("at s/(2r) = {ratio}, {inconsistent} pairs ended neither frozen nor untouched: pairs interact with each other or with a wall"),
            });
        }
        points.push(TunnellingPoint {
            ratio,
            steps,
            pairs: eligible,
            missed,
            expected: expected_missed_fraction(ratio),
            head_on_pairs: head_on,
            head_on_missed,
            head_on_expected: miss_probability(ratio, 0.0),
            inconsistent,
        });
    }
    Ok(TunnellingResult {
        params: p.clone(),
        points,
    })
}

impl TunnellingResult {
    pub fn outcome(&self) -> StudyOutcome {
        let p = &self.params;
        let x_label = "relative displacement per step s / 2r";
        let y_label = "missed fraction";
        let mut measured = Series::new("measured, random b", x_label, y_label, false, false);
        let mut expected = Series::new("expected, random b", x_label, y_label, false, false);
        let mut head = Series::new("measured, head-on (b = 0)", x_label, y_label, false, false);
        let mut head_exp = Series::new("expected, head-on (b = 0)", x_label, y_label, false, false);
        for pt in &self.points {
            if pt.pairs > 0 {
                measured.push(pt.ratio, pt.missed_fraction());
                expected.push(pt.ratio, pt.expected);
            }
            if pt.head_on_pairs > 0 {
                head.push(pt.ratio, pt.head_on_missed_fraction());
                head_exp.push(pt.ratio, pt.head_on_expected);
            }
        }
        let mut notes = vec![
            format!(
                "{} random-b and {} head-on pairs per value of s/(2r); with n pairs the binomial standard deviation of a measured fraction f is sqrt(f(1 − f)/n), at most {:.3} for the random-b pairs.",
                p.pairs,
                p.head_on_pairs,
                0.5 / (p.pairs.max(1) as f64).sqrt()
            ),
            "A head-on pair is inside the contact distance over a stretch 4r of its relative path, so it cannot be missed while s < 4r (s/(2r) < 2); a grazing pair (b close to 2r) is inside over a vanishing stretch and can be missed at any speed.".to_string(),
        ];
        let worst = self
            .points
            .iter()
            .filter(|q| q.pairs > 0)
            .map(|q| (q.missed_fraction() - q.expected).abs())
            .fold(0.0f64, f64::max);
        notes.push(format!(
            "Largest |measured − expected| over the random-b points: {worst:.3}."
        ));
        let mut parameters = serde_json::Map::new();
        param(&mut parameters, "seed", p.seed);
        param(&mut parameters, "pairs", p.pairs as u64);
        param(&mut parameters, "head_on_pairs", p.head_on_pairs as u64);
        param(&mut parameters, "n_ratios", p.ratios.len() as u64);
        param(&mut parameters, "response", "freeze");
        param(&mut parameters, "detection", "collision-v3");
        StudyOutcome {
            study: StudyName::Tunnelling,
            description: "Detection samples positions once per step, so two atoms that move a large distance per step relative to each other can cross without ever being seen closer than 2r. Pairs flew head-on toward each other along x with a relative displacement s per step (each atom s/2), an impact parameter b (offset in y) uniform in [0, 2r) or exactly 0, and a uniformly random initial phase, each pair on its own line far from the others. The real step pipeline ran on the GPU (collision-v3, freeze, walls, position update) for enough steps for every pair to meet and pass. Every pair crosses within 2r in continuous time; a pair whose speeds were never zeroed by the freeze response was never detected and counts as a miss. The expectation for a uniform phase is max(0, 1 − 2·sqrt(4r² − b²)/s), averaged over b numerically.".into(),
            parameters,
            series: vec![measured, expected, head, head_exp],
            notes,
        }
    }
}

// ---------------------------------------------------------------------------------------------
// 3. Dense clusters

/// Volume of the sphere of radius 2r around an atom inside which another centre is a contact,
/// in cubic length units: a uniform gas of number density D has D times this many contacts per
/// atom on average.
pub fn contact_volume() -> f64 {
    4.0 / 3.0 * PI * (2.0 * ATOM_RADIUS).powi(3)
}

#[derive(Clone, Debug, PartialEq)]
pub struct ClustersParams {
    pub n_atoms: usize,
    /// Mean contacts per atom aimed at; the density of each gas is this over [`contact_volume`].
    pub contacts: Vec<f64>,
    pub seed: u64,
    /// GPU timing of detection + response, or None to skip it (tests).
    pub timing: Option<TimingSettings>,
}

impl ClustersParams {
    /// 4096 atoms, 8 densities from 0.1 to 8 mean contacts per atom, short timing budgets.
    pub fn standard(seed: u64) -> Self {
        Self {
            n_atoms: 4096,
            contacts: (0..8).map(|k| 0.1 * 80f64.powf(k as f64 / 7.0)).collect(),
            seed,
            timing: Some(TimingSettings {
                warmup: 2,
                min_samples: 5,
                max_samples: 200,
                target_rel_noise: 0.01,
                budget_s: 0.6,
            }),
        }
    }
}

/// The runs of every density: the two schemes with the assignment's rotation (timed), and the
/// sequential scheme with the projection, which separates the scheme's conservation error
/// from the method's rounding.
const CLUSTER_RUNS: [(ContactScheme, Method); 3] = [
    (ContactScheme::Sequential, Method::Rotation),
    (ContactScheme::Jacobi, Method::Rotation),
    (ContactScheme::Sequential, Method::Projection),
];

#[derive(Clone, Debug, PartialEq)]
pub struct ClusterPoint {
    pub scheme: ContactScheme,
    pub method: Method,
    /// Number density of the gas, atoms per cubic length unit.
    pub density: f64,
    pub n_atoms: usize,
    /// Colliding pairs found by detection (GPU pair list, or the f64 twin's set when the list
    /// overflowed).
    pub pairs: usize,
    pub pairs_from_twin: bool,
    /// 2·pairs / N.
    pub mean_contacts: f64,
    /// (E_after − E_before) / E_before of the total kinetic energy (signed).
    pub energy_change: f64,
    /// |p_after − p_before| / |p_before| of the total momentum.
    pub momentum_change: f64,
    /// Pairs still approaching after the response.
    pub unresolved: usize,
    /// Contacts dropped because an atom had more than the per-atom capacity.
    pub dropped_contacts: u64,
    /// Median GPU time of detection + response (ns), when timed.
    pub time_ns: Option<f64>,
    /// Relative noise of that median, 1.4826·MAD / (median·√n).
    pub time_rel_noise: Option<f64>,
}

#[derive(Clone, Debug, PartialEq)]
pub struct ClustersResult {
    pub params: ClustersParams,
    pub points: Vec<ClusterPoint>,
    /// Median GPU time of detection alone per density (ns) and its relative noise, when timed.
    pub detection_ns: Vec<(f64, Option<Summary>)>,
    pub timing_method: Option<TimingMethod>,
}

/// Median time of one call of `kernels` (detection first), in ns. Every call first restores the
/// speeds from `speed0` and clears the detection buffers (both outside the timed passes), so
/// each call resolves the same contacts as the measured step, not a state already resolved.
fn time_kernels(
    ctx: &GpuContext,
    settings: &TimingSettings,
    simulation: &Simulation<'_>,
    speed0: &wgpu::Buffer,
    kernels: &[KernelId],
) -> Result<(Option<Summary>, TimingMethod), GpuError> {
    let mut pipelines = Pipelines::new();
    let state = &simulation.state;
    let wg = simulation.opts.workgroup;
    let last = kernels.len().saturating_sub(1);
    let measured = timing::measure(ctx, settings, false, |enc, ts| {
        enc.copy_buffer_to_buffer(speed0, 0, &state.speed, 0, None);
        state.encode_clear_detection(enc);
        for (k, &kernel) in kernels.iter().enumerate() {
            // Middle passes get no timestamp writes at all: wgpu refuses writes with neither index.
            let t = ts.filter(|_| k == 0 || k == last).map(|t| PassTimestamps {
                query_set: t.query_set,
                begin: if k == 0 { t.begin } else { None },
                end: if k == last { t.end } else { None },
            });
            pipelines.encode(
                ctx,
                enc,
                state,
                PipelineKey::new(kernel, wg, ShaderChecks::Checked),
                t,
            )?;
        }
        Ok(())
    })?;
    Ok((measured.samples.summary(), measured.method))
}

/// Conservation error and cost of the multi-contact schemes as the contacts per atom grow.
///
/// For each density, `gas:n=N,layout=random,density=D` (uniform centres, overlaps allowed) gets
/// an elastic response; for each run (sequential and Jacobi with the rotation, sequential with
/// the projection) one step's detection and response run on the GPU (no walls, no position
/// update), and the read-back speeds give the change of total kinetic energy and momentum. Pairs of the detection's list that still approach after the
/// response are unresolved: the sequential scheme leaves the ones its fixed number of rounds
/// did not reach and those a later exchange of one of their atoms turned around (a contact is
/// resolved at most once per step); the Jacobi pass leaves those its simultaneous impulses did
/// not separate.
pub fn clusters(ctx: &GpuContext, p: &ClustersParams) -> Result<ClustersResult, StudyError> {
    let study = StudyName::Clusters;
    if p.n_atoms < 2 || p.n_atoms > MAX_STUDY_ATOMS {
        return Err(bad(
            study,
            format!(
                "n_atoms must be in 2..={MAX_STUDY_ATOMS}, got {}",
                p.n_atoms
            ),
        ));
    }
    if p.contacts.is_empty()
        || p.contacts
            .iter()
            .any(|c| !(c.is_finite() && *c > 0.0 && *c <= 20.0))
    {
        return Err(bad(
            study,
            format!(
                "mean contacts per atom must be in (0, 20]; got {:?}",
                p.contacts
            ),
        ));
    }
    let mut points = Vec::new();
    let mut detection_ns = Vec::new();
    let mut timing_method = None;
    for &target in &p.contacts {
        let density = target / contact_volume();
        let spec = format!("gas:n={},layout=random,density={density}", p.n_atoms);
        let base = scene::load(&spec, p.seed).map_err(|source| StudyError::Scene {
            study: study.name(),
            spec: spec.clone(),
            source: Box::new(source),
        })?;
        let mut det_time: Option<Summary> = None;
        for (scheme, method) in CLUSTER_RUNS {
            let mut scene = base.clone();
            let mut physics = scene.physics;
            physics.response = if method == Method::Rotation {
                Response::ElasticRotation
            } else {
                Response::ElasticProjection
            };
            physics.move_vertices = false;
            physics.gravity = 0.0;
            scene.set_physics(physics);
            let opts = SimOptions {
                detection: KernelId::CollisionV3,
                contact_scheme: scheme,
                approach_test: true,
                ..SimOptions::default()
            };
            let mut simulation = Simulation::new(ctx, &scene, opts)
                .map_err(sim_err(study, format!("creating the simulation of {spec}")))?;
            let kernels: Vec<KernelId> = simulation
                .kernels
                .iter()
                .copied()
                .filter(|k| matches!(k.family(), "collision" | "response"))
                .collect();
            let before = simulation
                .state
                .read_soa(ctx)
                .map_err(sim_err(study, "reading the initial state"))?;
            simulation.run_kernels(&kernels).map_err(sim_err(
                study,
                format!("running detection and response on {spec}"),
            ))?;
            let after = simulation
                .state
                .read_soa(ctx)
                .map_err(sim_err(study, "reading the speeds back"))?;
            let dropped = simulation
                .state
                .read_contact_overflow(ctx)
                .map_err(sim_err(study, "reading the contact overflow counter"))?
                as u64;
            let (pairs, from_twin) = match simulation
                .state
                .read_pairs(ctx)
                .map_err(sim_err(study, "reading the pair list"))?
            {
                Ok(pairs) => (pairs, false),
                Err(_) => {
                    let sets = crate::cpu::collision::colliding_pairs_grid(
                        &before.pos_aos(),
                        f32r(ATOM_RADIUS),
                    );
                    let mut all: Vec<(u32, u32)> =
                        sets.certain.into_iter().chain(sets.ambiguous).collect();
                    all.sort_unstable();
                    (all, true)
                }
            };
            let unresolved = pairs
                .iter()
                .filter(|&&(i, j)| {
                    let (i, j) = (i as usize, j as usize);
                    elastic::approaching(
                        widen(after.pos_of(i)),
                        widen(after.pos_of(j)),
                        widen(after.speed_of(i)),
                        widen(after.speed_of(j)),
                    )
                })
                .count();
            let (s0, s1) = (sim::summarize(&before, 0), sim::summarize(&after, 0));
            let timed = match (&p.timing, method) {
                (Some(settings), Method::Rotation) => {
                    let speed0 = ctx
                        .device
                        .create_buffer_init(&wgpu::util::BufferInitDescriptor {
                            label: Some("atoms:study:speed0"),
                            contents: bytemuck::cast_slice(&before.speed),
                            usage: wgpu::BufferUsages::COPY_SRC,
                        });
                    let (t, m) =
                        time_kernels(ctx, settings, &simulation, &speed0, &kernels).map_err(
                            sim_err(study, format!("timing {} on {spec}", scheme_name(scheme))),
                        )?;
                    timing_method = Some(m);
                    if scheme == ContactScheme::Sequential {
                        let detection: Vec<KernelId> = kernels
                            .iter()
                            .copied()
                            .filter(|k| k.is_detection())
                            .collect();
                        det_time = time_kernels(ctx, settings, &simulation, &speed0, &detection)
                            .map_err(sim_err(study, format!("timing detection on {spec}")))?
                            .0;
                    }
                    t
                }
                _ => None,
            };
            let (time_ns, time_rel_noise) = (timed.map(|t| t.median), timed.map(|t| t.rel_noise));
            points.push(ClusterPoint {
                scheme,
                method,
                density,
                n_atoms: p.n_atoms,
                pairs: pairs.len(),
                pairs_from_twin: from_twin,
                mean_contacts: 2.0 * pairs.len() as f64 / p.n_atoms as f64,
                energy_change: (s1.kinetic_energy - s0.kinetic_energy) / s0.kinetic_energy,
                momentum_change: norm(sub(s1.momentum, s0.momentum)) / norm(s0.momentum),
                unresolved,
                dropped_contacts: dropped,
                time_ns,
                time_rel_noise,
            });
        }
        detection_ns.push((density, det_time));
    }
    Ok(ClustersResult {
        params: p.clone(),
        points,
        detection_ns,
        timing_method,
    })
}

impl ClustersResult {
    /// The points of one run, in density order.
    pub fn of(&self, scheme: ContactScheme, method: Method) -> impl Iterator<Item = &ClusterPoint> {
        self.points
            .iter()
            .filter(move |q| q.scheme == scheme && q.method == method)
    }

    pub fn outcome(&self) -> StudyOutcome {
        let p = &self.params;
        let x_label = "mean contacts per atom (2·pairs / N)";
        let conservation = "relative change in one step";
        let fraction = "fraction of contacts";
        let time = "GPU time per call [ms]";
        let label = |scheme: ContactScheme, method: Method| match method {
            Method::Rotation => scheme_name(scheme).to_string(),
            Method::Projection => format!("{}, projection", scheme_name(scheme)),
        };
        let mut series = Vec::new();
        for (what, f) in [
            (
                "energy",
                (|q: &ClusterPoint| q.energy_change.abs()) as fn(&ClusterPoint) -> f64,
            ),
            ("momentum", |q: &ClusterPoint| q.momentum_change),
        ] {
            for (scheme, method) in CLUSTER_RUNS {
                let mut s = Series::new(
                    &format!("{what}, {}", label(scheme, method)),
                    x_label,
                    conservation,
                    true,
                    true,
                );
                for q in self.of(scheme, method) {
                    s.push(q.mean_contacts, f(q));
                }
                series.push(s);
            }
        }
        for scheme in [ContactScheme::Sequential, ContactScheme::Jacobi] {
            let mut s = Series::new(
                &format!("unresolved, {}", scheme_name(scheme)),
                x_label,
                fraction,
                true,
                true,
            );
            for q in self.of(scheme, Method::Rotation) {
                s.push(q.mean_contacts, q.unresolved as f64 / q.pairs.max(1) as f64);
            }
            series.push(s);
        }
        let mut dropped = Series::new(
            "dropped by the contact capacity",
            x_label,
            fraction,
            true,
            true,
        );
        for q in self.of(ContactScheme::Sequential, Method::Rotation) {
            dropped.push(
                q.mean_contacts,
                q.dropped_contacts as f64 / (2 * q.pairs).max(1) as f64,
            );
        }
        series.push(dropped);
        if self.points.iter().any(|q| q.time_ns.is_some()) {
            for scheme in [ContactScheme::Sequential, ContactScheme::Jacobi] {
                let mut s = Series::new(scheme_name(scheme), x_label, time, true, true);
                for q in self.of(scheme, Method::Rotation) {
                    if let Some(t) = q.time_ns {
                        s.push(q.mean_contacts, t * 1e-6);
                    }
                }
                series.push(s);
            }
            let mut det = Series::new("detection alone", x_label, time, true, true);
            for (q, (_, t)) in self
                .of(ContactScheme::Sequential, Method::Rotation)
                .zip(&self.detection_ns)
            {
                if let Some(t) = t {
                    det.push(q.mean_contacts, t.median * 1e-6);
                }
            }
            series.push(det);
        }
        let signs = |scheme: ContactScheme, method: Method| {
            let v: Vec<String> = self
                .of(scheme, method)
                .map(|q| format!("{:+.2e}", q.energy_change))
                .collect();
            v.join(", ")
        };
        let mut notes: Vec<String> = CLUSTER_RUNS
            .iter()
            .map(|&(s, m)| {
                format!(
                    "Signed energy change ΔE/E per density, {}: {}.",
                    label(s, m),
                    signs(s, m)
                )
            })
            .collect();
        notes.push(format!(
            "Series without a method name use the assignment's rotation. The sequential scheme runs {CONTACT_ROUNDS} matching rounds per step (contact-select + the elastic kernel each); the Jacobi scheme one elastic pass. Each atom keeps at most {} contacts; contacts beyond that are dropped and counted.",
            crate::gpu::CONTACT_CAPACITY
        ));
        if self.points.iter().any(|q| q.pairs_from_twin) {
            let at: Vec<String> = self
                .of(ContactScheme::Sequential, Method::Rotation)
                .filter(|q| q.pairs_from_twin)
                .map(|q| format!("{:.2}", q.mean_contacts))
                .collect();
            notes.push(format!("The GPU pair list (capacity 4N) overflowed at {} contacts per atom; there, pairs and unresolved contacts were counted on the f64 twin's pair set of the same f32 positions.", at.join(", ")));
        }
        let seq: Vec<&ClusterPoint> = self
            .of(ContactScheme::Sequential, Method::Rotation)
            .collect();
        let jac: Vec<&ClusterPoint> = self.of(ContactScheme::Jacobi, Method::Rotation).collect();
        let proj: Vec<&ClusterPoint> = self
            .of(ContactScheme::Sequential, Method::Projection)
            .collect();
        let dropped_at: Vec<String> = seq
            .iter()
            .zip(&jac)
            .filter(|(s, _)| s.dropped_contacts > 0)
            .map(|(s, j)| format!("{:.2} contacts per atom ({} dropped; momentum change {:.2e} Jacobi, {:.2e} sequential)", s.mean_contacts, s.dropped_contacts, j.momentum_change, s.momentum_change))
            .collect();
        if !dropped_at.is_empty() {
            notes.push(format!(
                "Contacts were dropped by the capacity at {}. The Jacobi pass sums, for each atom, the impulses of its own contact list only, so a contact dropped from one full list acts on the partner and not on the atom, and momentum is no longer conserved; the sequential scheme resolves a pair only when both atoms pick it, so a dropped contact is skipped on both sides. Which of an atom's contacts are dropped depends on the order in which the detection threads append them, so results at these densities are not reproducible bit for bit.",
                dropped_at.join("; ")
            ));
        }
        let max_of =
            |v: &[&ClusterPoint]| v.iter().map(|q| q.momentum_change).fold(0.0f64, f64::max);
        let (mr, mp) = (max_of(&seq), max_of(&proj));
        if mp > 0.0 && mr > 10.0 * mp {
            notes.push(format!(
                "With the sequential scheme the rotation's largest momentum change ({mr:.2e}) is {:.0} times the projection's ({mp:.2e}): among thousands of random pairs some lie close to −x, where the f32 rotation is inaccurate (see the singularity study), and an inaccurate M is not orthogonal, so the exchange gives the pair the momentum MᵀM(v_A + v_B) instead of v_A + v_B.",
                mr / mp
            ));
        }
        match (self.timing_method, &p.timing) {
            (Some(m), Some(t)) => notes.push(format!(
                "Times: median of at least {} calls ({}), each call detection (collision-v3) + the response kernels of one step, the speeds restored before each call outside the timed passes; the relative noise of the medians (1.4826·MAD/(median·√n)) is at most {:.1}%.",
                t.min_samples,
                match m {
                    TimingMethod::GpuTimestamp => "GPU timestamps around the passes",
                    TimingMethod::WallClock => "host wall clock around submit and wait: the adapter has no timestamps",
                },
                100.0 * self.points.iter().filter_map(|q| q.time_rel_noise).chain(self.detection_ns.iter().filter_map(|d| d.1.map(|t| t.rel_noise))).fold(0.0f64, f64::max)
            )),
            _ => notes.push("Not timed.".into()),
        }
        for s in &series {
            let zeros = s.points.iter().filter(|pt| pt[1] == 0.0).count();
            if zeros > 0 {
                notes.push(format!(
                    "`{}` is exactly 0 at {zeros} of its {} points.",
                    s.name,
                    s.points.len()
                ));
            }
        }
        let mut parameters = serde_json::Map::new();
        param(&mut parameters, "seed", p.seed);
        param(&mut parameters, "n_atoms", p.n_atoms as u64);
        param(
            &mut parameters,
            "densities",
            serde_json::Value::from(self.detection_ns.iter().map(|d| d.0).collect::<Vec<f64>>()),
        );
        param(&mut parameters, "contact_rounds", CONTACT_ROUNDS as u64);
        param(
            &mut parameters,
            "contact_capacity",
            crate::gpu::CONTACT_CAPACITY as u64,
        );
        param(&mut parameters, "detection", "collision-v3");
        let contacts = || self.points.iter().map(|q| q.mean_contacts);
        StudyOutcome {
            study: StudyName::Clusters,
            description: format!(
                "When an atom touches several others in one step, the contacts must be resolved without two threads writing one speed. The sequential scheme resolves them as a sequence of two-body collisions (matching rounds), which conserves kinetic energy; the Jacobi scheme applies every contact's impulse at once from the speeds at the start of the step, which conserves momentum pair by pair but not energy. Random gases of {} atoms (uniform centres, overlaps allowed) were generated at densities giving {:.2} to {:.2} contacts per atom on average. For each scheme, one step's detection (collision-v3) and elastic response (the assignment's rotation; the projection too for the sequential scheme) ran on the GPU, without walls or position update. Measured: the relative change of total kinetic energy and of total momentum, the fraction of contacts still approaching after the response, the fraction dropped by the per-atom contact capacity, and the GPU time of detection + response.",
                p.n_atoms,
                contacts().fold(f64::INFINITY, f64::min),
                contacts().fold(0.0, f64::max),
            ),
            parameters,
            series,
            notes,
        }
    }
}

fn scheme_name(s: ContactScheme) -> &'static str {
    match s {
        ContactScheme::Sequential => "sequential",
        ContactScheme::Jacobi => "jacobi",
    }
}

// ---------------------------------------------------------------------------------------------
// 4. Sticking

#[derive(Clone, Debug, PartialEq)]
pub struct StickingParams {
    /// A scene spec, normally a dense random gas.
    pub scene: String,
    pub steps: u32,
    /// Count the overlapping pairs every this many steps.
    pub every: u32,
    pub seed: u64,
}

impl StickingParams {
    /// 2000 atoms at density 2 (about 0.5 contacts per atom), 300 steps, counted every step.
    pub fn standard(seed: u64) -> Self {
        Self {
            scene: "gas:n=2000,layout=random,density=2".into(),
            steps: 300,
            every: 1,
            seed,
        }
    }
}

#[derive(Clone, Debug, PartialEq)]
pub struct StickingResult {
    pub params: StickingParams,
    pub n_atoms: usize,
    /// (step, overlapping pairs at the start of that step) with the approach test.
    pub with_test: Vec<(u32, u64)>,
    pub without_test: Vec<(u32, u64)>,
}

/// Overlapping pairs over time, with and without the approach test.
///
/// The scene runs with elastic-rotation and the sequential scheme, walls on. After each counted
/// step the GPU pair list (pairs closer than 2r at the start of that step) is read back; its
/// length is the number of overlapping pairs.
pub fn sticking(ctx: &GpuContext, p: &StickingParams) -> Result<StickingResult, StudyError> {
    let study = StudyName::Sticking;
    if p.steps == 0 || p.every == 0 || p.steps > 100_000 {
        return Err(bad(
            study,
            format!(
                "need 1 <= steps <= 100000 and every >= 1, got {} and {}",
                p.steps, p.every
            ),
        ));
    }
    let mut scene = scene::load(&p.scene, p.seed).map_err(|source| StudyError::Scene {
        study: study.name(),
        spec: p.scene.clone(),
        source: Box::new(source),
    })?;
    if scene.n_atoms() > MAX_STUDY_ATOMS {
        return Err(bad(
            study,
            format!(
                "{} has {} atoms, at most {MAX_STUDY_ATOMS}",
                p.scene,
                scene.n_atoms()
            ),
        ));
    }
    let mut physics = scene.physics;
    physics.response = Response::ElasticRotation;
    physics.move_vertices = false;
    physics.gravity = 0.0;
    physics.eating = false;
    scene.set_physics(physics);
    let mut runs = Vec::new();
    for approach_test in [true, false] {
        let opts = SimOptions {
            detection: KernelId::CollisionV3,
            contact_scheme: ContactScheme::Sequential,
            approach_test,
            ..SimOptions::default()
        };
        let mut simulation = Simulation::new(ctx, &scene, opts).map_err(sim_err(
            study,
            format!("creating the simulation of {}", p.scene),
        ))?;
        // Steps 0, every, 2·every, ... and the last one; the steps in between run in one batch.
        let mut targets: Vec<u32> = (0..p.steps).step_by(p.every as usize).collect();
        if targets.last() != Some(&(p.steps - 1)) {
            targets.push(p.steps - 1);
        }
        let mut counts = Vec::with_capacity(targets.len());
        let mut next = 0;
        for t in targets {
            simulation
                .run(t + 1 - next)
                .map_err(sim_err(study, format!("running steps {next} to {t}")))?;
            next = t + 1;
            let n = match simulation
                .state
                .read_pairs(ctx)
                .map_err(sim_err(study, "reading the pair list"))?
            {
                Ok(pairs) => pairs.len() as u64,
                Err(count) => count as u64,
            };
            counts.push((t, n));
        }
        runs.push(counts);
    }
    let without_test = runs.pop().unwrap_or_default();
    let with_test = runs.pop().unwrap_or_default();
    Ok(StickingResult {
        params: p.clone(),
        n_atoms: scene.n_atoms(),
        with_test,
        without_test,
    })
}

impl StickingResult {
    pub fn outcome(&self) -> StudyOutcome {
        let p = &self.params;
        let x_label = "step";
        let y_label = "overlapping pairs (centres closer than 2r)";
        let mut with = Series::new("with the approach test", x_label, y_label, false, false);
        let mut without = Series::new("without the approach test", x_label, y_label, false, false);
        for &(k, n) in &self.with_test {
            with.push(k as f64, n as f64);
        }
        for &(k, n) in &self.without_test {
            without.push(k as f64, n as f64);
        }
        let mut parameters = serde_json::Map::new();
        param(&mut parameters, "seed", p.seed);
        param(&mut parameters, "scene", p.scene.clone());
        param(&mut parameters, "n_atoms", self.n_atoms as u64);
        param(&mut parameters, "steps", p.steps as u64);
        param(&mut parameters, "every", p.every as u64);
        param(&mut parameters, "method", "elastic-rotation");
        param(&mut parameters, "contact_scheme", "sequential");
        StudyOutcome {
            study: StudyName::Sticking,
            description: format!(
                "Without the approach test, a pair that still overlaps after exchanging its normal speeds exchanges them back at the next step, and so on: the pair stays together. A random gas ({}, {} atoms, uniform centres, overlaps allowed) ran {} steps with walls, elastic-rotation and the sequential contact scheme, once with the approach test (a pair responds only while (V_B − V_A)·(C_B − C_A) < 0) and once without; the number of overlapping pairs (the length of the GPU's pair list, pairs closer than 2r) was read back every {} step(s).",
                p.scene,
                self.n_atoms,
                p.steps,
                p.every
            ),
            parameters,
            series: vec![with, without],
            notes: vec!["The count at step k is taken from positions at the start of step k (detection runs before the position update).".into()],
        }
    }
}

// ---------------------------------------------------------------------------------------------

/// Runs one study at its standard size.
pub fn run_standard(
    ctx: &GpuContext,
    name: StudyName,
    seed: u64,
) -> Result<StudyOutcome, StudyError> {
    Ok(match name {
        StudyName::Singularity => singularity(ctx, &SingularityParams::standard(seed))?.outcome(),
        StudyName::Tunnelling => tunnelling(ctx, &TunnellingParams::standard(seed))?.outcome(),
        StudyName::Clusters => clusters(ctx, &ClustersParams::standard(seed))?.outcome(),
        StudyName::Sticking => sticking(ctx, &StickingParams::standard(seed))?.outcome(),
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The closed form of the uniform-phase miss fraction averaged over b, against the
    /// numerical average the study uses.
    #[test]
    fn expected_missed_fraction_matches_the_closed_form() {
        let closed = |ratio: f64| -> f64 {
            if ratio >= 2.0 {
                return 1.0 - PI / (2.0 * ratio);
            }
            let b0 = (1.0 - ratio * ratio / 4.0).sqrt();
            let prim = |b: f64| (b * (1.0 - b * b).max(0.0).sqrt() + b.asin()) / 2.0;
            (1.0 - b0) - 2.0 / ratio * (prim(1.0) - prim(b0))
        };
        for ratio in [0.1, 0.5, 1.0, 1.7, 2.0, 3.0, 4.0] {
            let (a, b) = (expected_missed_fraction(ratio), closed(ratio));
            assert!(
                (a - b).abs() < 1e-6,
                "s/(2r) = {ratio}: numeric {a}, closed form {b}"
            );
        }
        assert_eq!(miss_probability(1.9, 0.0), 0.0);
        assert!((miss_probability(4.0, 0.0) - 0.5).abs() < 1e-15);
    }

    #[test]
    fn log_range_includes_both_ends() {
        let v = log_range(1e-1, 1e-8, 3);
        assert_eq!(v.len(), 22);
        assert!((v[0] - 1e-1).abs() < 1e-15 && (v[21] / 1e-8 - 1.0).abs() < 1e-12);
        assert_eq!(cube_side(27), 3);
        assert_eq!(cube_side(28), 4);
        assert_eq!(square_side(320), 18);
    }

    #[test]
    fn study_names_parse() {
        assert_eq!("clusters".parse::<StudyName>(), Ok(StudyName::Clusters));
        assert!("nope"
            .parse::<StudyName>()
            .unwrap_err()
            .contains("singularity"));
    }
}
