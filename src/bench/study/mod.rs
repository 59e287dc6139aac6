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
//!   such as `bench::study::lj`, write further names in the same format; the report draws them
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

mod clusters;
pub mod lj;
mod singularity;
mod sticking;
mod tunnelling;

pub use clusters::*;
pub use singularity::*;
pub use sticking::*;
pub use tunnelling::*;

use std::f64::consts::PI;
use std::fmt::Write as _;
use std::path::Path;

use serde::{Deserialize, Serialize};

use super::results::{self, Host, Tool, SCHEMA_VERSION};
use crate::gpu::{AdapterRecord, GpuContext};
use crate::kernels::KernelId;
use crate::scene::{self, Response, Scene, SceneError, SplitMix64};
use crate::sim::SimError;
use crate::vec3::V3;

/// The studies: four of elastic collisions (`ALL`, what `study all` runs) and two of
/// Lennard-Jones (`LJ`, in `lj`).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum StudyName {
    Singularity,
    Tunnelling,
    Clusters,
    Sticking,
    LjStability,
    LjAttraction,
}

impl StudyName {
    pub const ALL: [StudyName; 4] = [
        StudyName::Singularity,
        StudyName::Tunnelling,
        StudyName::Clusters,
        StudyName::Sticking,
    ];
    pub const LJ: [StudyName; 2] = [StudyName::LjStability, StudyName::LjAttraction];

    pub fn name(self) -> &'static str {
        match self {
            StudyName::Singularity => "singularity",
            StudyName::Tunnelling => "tunnelling",
            StudyName::Clusters => "clusters",
            StudyName::Sticking => "sticking",
            StudyName::LjStability => "lj-stability",
            StudyName::LjAttraction => "lj-attraction",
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
        let every = || StudyName::ALL.into_iter().chain(StudyName::LJ);
        every().find(|n| n.name() == s).ok_or_else(|| {
            let names: Vec<&str> = every().map(|n| n.name()).collect();
            format!("unknown study {s:?}: expected one of {}", names.join(", "))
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
    pub points: Vec<(f64, f64)>,
}

impl Series {
    /// y at exactly this x, if the series has a point there.
    pub fn y_at(&self, x: f64) -> Option<f64> {
        self.points.iter().find(|p| p.0 == x).map(|p| p.1)
    }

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
            self.points.push((x, y));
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
    /// The series called `name`, if the document has one.
    pub fn series(&self, name: &str) -> Option<&Series> {
        self.series.iter().find(|s| s.name == name)
    }

    /// A numeric parameter.
    pub fn parameter(&self, key: &str) -> Option<f64> {
        self.parameters.get(key).and_then(|v| v.as_f64())
    }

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
            let shown: Vec<&(f64, f64)> = if series.points.len() > 24 {
                let stride = series.points.len().div_ceil(12);
                let mut v: Vec<&(f64, f64)> = series.points.iter().step_by(stride).collect();
                if let Some(last) = series.points.last() {
                    if v.last() != Some(&last) {
                        v.push(last);
                    }
                }
                v
            } else {
                series.points.iter().collect()
            };
            // Column headers, and whole numbers (steps, counts) printed as such.
            let w = series.x_label.len().max(12);
            let _ = writeln!(s, "    {:>w$}  {:>12}", series.x_label, series.y_label);
            let cell = |v: f64| {
                if v.fract() == 0.0 && v.abs() < 1e9 {
                    format!("{v:.0}")
                } else {
                    format!("{v:.4e}")
                }
            };
            for p in shown {
                let _ = writeln!(s, "    {:>w$}  {:>12}", cell(p.0), cell(p.1));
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

/// Runs one study at its standard size; an LJ study takes `atoms` instead of its own size.
pub fn run_standard(
    ctx: &GpuContext,
    name: StudyName,
    seed: u64,
    atoms: Option<usize>,
) -> Result<StudyOutcome, StudyError> {
    let sim = |e: SimError| StudyError::Sim {
        study: name.name(),
        what: "the run".into(),
        source: Box::new(e),
    };
    Ok(match name {
        StudyName::LjStability => {
            lj::lj_stability(ctx, atoms.unwrap_or(864), 1.0, &lj::STABILITY_DTS, seed)
                .map_err(sim)?
        }
        StudyName::LjAttraction => {
            lj::lj_attraction(ctx, atoms.unwrap_or(1000), 3000, seed).map_err(sim)?
        }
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
