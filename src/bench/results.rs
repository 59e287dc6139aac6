//! The results document (docs/results-schema.md), written incrementally and atomically.

use std::path::{Path, PathBuf};

use serde::{Deserialize, Serialize};

use super::timing::{TimingMethod, TimingSettings};
use crate::gpu::AdapterRecord;

pub const SCHEMA_VERSION: u32 = 1;

#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct Document {
    pub schema_version: u32,
    #[serde(default = "default_kind")]
    pub kind: String,
    pub tool: Tool,
    pub created_utc: String,
    pub updated_utc: String,
    pub host: Host,
    pub command_line: Vec<String>,
    pub adapter: AdapterRecord,
    pub wgpu_version: String,
    pub settings: Settings,
    /// The device's ceilings keyed `<unit with '-' as '_'>_per_s` (`pair_tests_per_s`) or
    /// `gb_per_s`, from the sweep's calibration points.
    #[serde(default)]
    pub device_ceilings: std::collections::BTreeMap<String, Ceiling>,
    pub points: Vec<Point>,
}

/// A device ceiling and where it comes from.
#[derive(Clone, Debug, Serialize, Deserialize, PartialEq)]
pub struct Ceiling {
    pub value: f64,
    pub source: String,
}

fn default_kind() -> String {
    "sweep".into()
}

fn run_kind() -> String {
    "run".into()
}

#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct Tool {
    pub name: String,
    pub version: String,
    pub git_commit: Option<String>,
    pub git_dirty: Option<bool>,
}

#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct Host {
    pub hostname: String,
    pub os: String,
    pub arch: String,
    pub cpu_threads: usize,
    /// `nvidia-smi`'s view of the GPUs when the document was created (name, driver, clocks,
    /// power limit, temperature), one map per GPU; absent where there is no `nvidia-smi`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub nvidia_smi: Option<Vec<serde_json::Map<String, serde_json::Value>>>,
}

#[derive(Clone, Debug, Serialize, Deserialize, PartialEq)]
pub struct Settings {
    #[serde(flatten)]
    pub timing: TimingSettings,
    pub check_cap: u64,
    pub wall_clock: bool,
    /// The most cells per atom of collision-grid's and lj-cell's cell lists (`--cells-per-atom`,
    /// or the adapter's default; lj-verlet keeps 8; documents from before the flag read as the
    /// 8 they ran with).
    #[serde(default = "default_cells_per_atom")]
    pub cells_per_atom: f64,
}

fn default_cells_per_atom() -> f64 {
    crate::grid::MAX_CELLS_PER_ATOM
}

#[derive(Clone, Debug, Serialize, Deserialize, PartialEq)]
pub struct Point {
    pub id: String,
    pub kernel: String,
    pub family: crate::kernels::Family,
    pub scene: String,
    pub n_atoms: u64,
    pub workgroup: u32,
    pub shader_checks: String,
    pub seed: u64,
    pub status: Status,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub reason: Option<String>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub timing: Option<Timing>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub work: Option<Work>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub correctness: Option<Correctness>,
    /// For `--kernels auto` points: the kernel chosen and why.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub choice: Option<String>,
    /// For grid kernels: median GPU time of each phase (binning, sort, search) and their total.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub phases_ns: Option<crate::grid::PhaseTimes>,
    /// For points of several kernels (detection with a response): the plan timed again with
    /// stamps around every kernel, so that its span splits by kernel.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub kernels_ns: Option<KernelTimes>,
}

/// A point's plan timed kernel by kernel: `calls` calls after one warm-up, each kernel between
/// its own begin and end stamps. The span minus the sum of the kernels is the time between
/// passes (barriers, launches, the clears before detection), which no kernel owns.
#[derive(Clone, Debug, Serialize, Deserialize, PartialEq)]
pub struct KernelTimes {
    pub calls: u32,
    /// Median, over the calls, of the first kernel's begin to the last kernel's end.
    pub span_ns: f64,
    /// In plan order, each kernel once with the number of its passes in the plan.
    pub kernels: Vec<KernelTime>,
}

/// One kernel of a plan: its passes and the sum of their median GPU times.
#[derive(Clone, Debug, Serialize, Deserialize, PartialEq)]
pub struct KernelTime {
    pub kernel: String,
    pub passes: u32,
    pub median_ns: f64,
}

/// serde_json writes a NaN or an infinity as `null`; this reads it back as NaN, so the binary
/// reads every document it writes (a one-sample point has no `rel_noise`).
fn nan_if_null<'de, D: serde::Deserializer<'de>>(de: D) -> Result<f64, D::Error> {
    Ok(Option::<f64>::deserialize(de)?.unwrap_or(f64::NAN))
}

#[derive(Clone, Copy, Debug, Serialize, Deserialize, PartialEq, Eq)]
#[serde(rename_all = "kebab-case")]
pub enum Status {
    Ok,
    /// Timed, but short of its minimum samples or above its noise target.
    Noisy,
    Unstable,
    Skipped,
    Failed,
}

impl Status {
    pub fn as_str(self) -> &'static str {
        match self {
            Status::Ok => "ok",
            Status::Noisy => "noisy",
            Status::Unstable => "unstable",
            Status::Skipped => "skipped",
            Status::Failed => "failed",
        }
    }
}

impl Status {
    /// Whether the point holds a valid timing: `ok`, or `noisy` (timed, short of its target).
    pub fn is_timed(self) -> bool {
        matches!(self, Status::Ok | Status::Noisy)
    }
}

impl std::fmt::Display for Status {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.as_str())
    }
}

impl Point {
    /// Whether `--kernels auto` chose this point's kernel (its id starts with `auto/`).
    pub fn is_auto(&self) -> bool {
        self.id.starts_with("auto/")
    }

    /// The kernel this point timed (the detection kernel of `collision-v3+elastic-rotation`);
    /// `None` for a kernel this build does not have.
    pub fn kernel_id(&self) -> Option<crate::kernels::KernelId> {
        let name = self.kernel.split('+').next().unwrap_or_default();
        crate::kernels::KernelId::from_name(name)
    }
}

#[derive(Clone, Debug, Serialize, Deserialize, PartialEq)]
pub struct Timing {
    pub method: TimingMethod,
    pub warmup: u32,
    pub samples_ns: Vec<f64>,
    pub n_invalid: u32,
    pub median_ns: f64,
    pub min_ns: f64,
    pub mean_ns: f64,
    pub mad_ns: f64,
    #[serde(deserialize_with = "nan_if_null")]
    pub stdev_ns: f64,
    /// NaN (written as `null`) for a point of one sample.
    #[serde(deserialize_with = "nan_if_null")]
    pub rel_noise: f64,
    pub n_samples: usize,
    /// Wall time of the whole point: set-up, measurement and the twin check.
    pub wall_s: f64,
    /// Wall time of the sampling loop over the GPU time it measured, minus one: the harness's
    /// own overhead relative to the kernel time.
    #[serde(deserialize_with = "nan_if_null")]
    pub overhead_frac: f64,
    /// Where that overhead goes. The median GPU time between consecutive calls of one
    /// submission, from one call's end stamp to the next one's begin stamp (barriers,
    /// timestamp writes, the next call's preparation and launch, or a GPU waiting for the
    /// host), in ns; absent for wall-clock timing, batches of one call and older documents.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub gap_ns: Option<f64>,
    /// Host time spent recording and submitting the timed calls, per call, in ns: above the
    /// kernel time plus the gap, the host cannot keep the GPU fed.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub host_ns_per_call: Option<f64>,
}

#[derive(Clone, Debug, Serialize, Deserialize, PartialEq)]
pub struct Work {
    pub unit: String,
    pub per_call: f64,
    #[serde(deserialize_with = "nan_if_null")]
    pub per_s: f64,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub bytes_per_call: Option<f64>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub gb_per_s: Option<f64>,
}

#[derive(Clone, Debug, Serialize, Deserialize, PartialEq)]
pub struct Correctness {
    pub metric: String,
    pub ok: bool,
    pub checked_atoms: u64,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub cap: Option<u64>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub missing: Option<u64>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub extra: Option<u64>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub ambiguous: Option<u64>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub value: Option<f64>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub tolerance: Option<f64>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub detail: Option<String>,
}

/// A whole-run document (`atoms-bench run --json`); the report reads it from
/// `report/data/runs/`.
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct RunDocument {
    /// [`SCHEMA_VERSION`]; 0 in documents from before the field.
    #[serde(default)]
    pub schema_version: u32,
    /// `run`.
    #[serde(default = "run_kind")]
    pub kind: String,
    /// When the document was written; absent in documents from before the field.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub created_utc: Option<String>,
    pub tool: Tool,
    pub host: Host,
    pub command_line: Vec<String>,
    pub scene: RunScene,
    pub adapter: AdapterRecord,
    pub wgpu_version: String,
    pub kernels: Vec<String>,
    /// Why `--kernels auto` chose its kernels.
    pub auto_choice: Option<String>,
    pub steps: u32,
    pub status: Status,
    pub unstable_at_step: Option<u32>,
    /// Wall time of the steps (see `wall_s_means`); `None` when readbacks were added.
    pub wall_s: Option<f64>,
    /// The host's part of `wall_s`: from encoding the first batch of steps until the last batch
    /// is submitted. Near `wall_s`, the GPU waited for the host; well below it, the host ran
    /// ahead. Absent where `wall_s` is null and in documents from before it.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub host_s: Option<f64>,
    pub wall_s_means: String,
    pub wall_total_s: f64,
    pub atom_steps_per_s: Option<f64>,
    pub steps_per_submit: u32,
    /// Seconds spent just before the steps bringing the GPU to its loaded clock (`run
    /// --warmup-s`): calib-fma's calls, with its scratch state and pipeline made first; absent
    /// in documents from before it, whose steps started from whatever clock the GPU was at.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub clock_warmup_s: Option<f64>,
    /// The force kernel that also ended each step and started the next (`Simulation::
    /// fused_force`: one pass a step in place of the plan's four), or null where the steps ran
    /// the plan's kernels one by one (`run --unfused`, a plan that cannot fuse, one step per
    /// call as with --check, and documents from before the fusion).
    #[serde(default)]
    pub fused_step: Option<String>,
    pub verlet: Option<RunVerlet>,
    pub summary: crate::sim::Summary,
    pub energy: RunEnergy,
    pub check: Option<crate::sim::TwinCheck>,
    pub thermo: Vec<crate::sim::thermo::Thermo>,
}

#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct RunScene {
    pub name: String,
    pub origin: String,
    pub n_atoms: usize,
    pub seed: u64,
    pub physics: crate::scene::Physics,
}

/// The Verlet list of an `lj-verlet` run.
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct RunVerlet {
    pub skin: f64,
    /// Builds during the timed steps (`stats.builds` adds the first build).
    pub rebuilds_during_steps: u32,
    pub stats: crate::grid::verlet::VerletStats,
}

#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct RunEnergy {
    pub series: Vec<EnergySample>,
    /// (E_end - E_0) / |E_0|.
    pub relative_drift: f64,
    /// The largest |E - E_0| / |E_0| over the samples.
    pub max_relative_deviation: f64,
}

#[derive(Clone, Copy, Debug, Serialize, Deserialize)]
pub struct EnergySample {
    pub step: u32,
    pub kinetic: f64,
    pub potential: f64,
    pub total: f64,
}

#[derive(Debug, thiserror::Error)]
pub enum ResultsError {
    #[error("reading {path}: {source}")]
    Io {
        path: PathBuf,
        source: std::io::Error,
    },
    #[error("{path}: not a results document (line {line}, column {column}): {message}")]
    Parse {
        path: PathBuf,
        line: usize,
        column: usize,
        message: String,
    },
    #[error(
        "{path}: a {kind} document, where a sweep document (`atoms-bench sweep --out`) is needed"
    )]
    Kind { path: PathBuf, kind: String },
    #[error("{path}: schema version {found}, this build reads version {SCHEMA_VERSION}")]
    Version { path: PathBuf, found: u32 },
    #[error("{path}: point {point}: {field} = {value}: a duration must be finite and >= 0")]
    Invalid {
        path: PathBuf,
        point: String,
        field: &'static str,
        value: f64,
    },
}

impl Document {
    pub fn load(path: &Path) -> Result<Document, ResultsError> {
        let text = std::fs::read_to_string(path).map_err(|source| ResultsError::Io {
            path: path.into(),
            source,
        })?;
        Self::parse(path, &text)
    }

    /// Reads a document from its text; `path` names it in the errors.
    pub fn parse(path: &Path, text: &str) -> Result<Document, ResultsError> {
        // A run or study document is named as such, not reported as a sweep missing fields.
        #[derive(Deserialize)]
        struct Kind {
            #[serde(default)]
            kind: Option<String>,
            #[serde(default)]
            wall_s_means: Option<String>,
        }
        if let Ok(k) = serde_json::from_str::<Kind>(text) {
            let kind = k
                .kind
                .or(k.wall_s_means.map(|_| "run".to_string()))
                .unwrap_or_else(default_kind);
            if kind != "sweep" {
                return Err(ResultsError::Kind {
                    path: path.into(),
                    kind,
                });
            }
        }
        let doc: Document = serde_json::from_str(text).map_err(|e| ResultsError::Parse {
            path: path.into(),
            line: e.line(),
            column: e.column(),
            message: e.to_string(),
        })?;
        if doc.schema_version != SCHEMA_VERSION {
            return Err(ResultsError::Version {
                path: path.into(),
                found: doc.schema_version,
            });
        }
        doc.validate()
            .map_err(|(point, field, value)| ResultsError::Invalid {
                path: path.into(),
                point,
                field,
                value,
            })?;
        Ok(doc)
    }

    /// Every duration a comparison or the report reads is finite and not negative: a document
    /// edited by hand (or written by a broken build) is refused, not averaged in.
    fn validate(&self) -> Result<(), (String, &'static str, f64)> {
        for p in &self.points {
            let Some(t) = &p.timing else { continue };
            let fields = [
                ("median_ns", t.median_ns),
                ("min_ns", t.min_ns),
                ("mean_ns", t.mean_ns),
                ("mad_ns", t.mad_ns),
            ];
            let samples = t.samples_ns.iter().map(|&v| ("samples_ns", v));
            if let Some((field, value)) = fields
                .into_iter()
                .chain(samples)
                .find(|(_, v)| !(v.is_finite() && *v >= 0.0))
            {
                return Err((p.id.clone(), field, value));
            }
        }
        Ok(())
    }

    /// Rewrites the whole document atomically (temporary file, then rename).
    pub fn save(&mut self, path: &Path) -> std::io::Result<()> {
        self.updated_utc = now_utc();
        let text = serde_json::to_string_pretty(self).map_err(std::io::Error::other)?;
        crate::io::write_atomic(path, text.as_bytes())
    }
}

/// RFC 3339 UTC time from the system clock (no time-zone database needed).
pub fn now_utc() -> String {
    let secs = std::time::SystemTime::now()
        .duration_since(std::time::UNIX_EPOCH)
        .map(|d| d.as_secs() as i64)
        .unwrap_or(0);
    let days = secs.div_euclid(86_400);
    let rem = secs.rem_euclid(86_400);
    // Civil-from-days (Howard Hinnant's algorithm).
    let z = days + 719_468;
    let era = z.div_euclid(146_097);
    let doe = z.rem_euclid(146_097);
    let yoe = (doe - doe / 1460 + doe / 36_524 - doe / 146_096) / 365;
    let doy = doe - (365 * yoe + yoe / 4 - yoe / 100);
    let mp = (5 * doy + 2) / 153;
    let d = doy - (153 * mp + 2) / 5 + 1;
    let m = if mp < 10 { mp + 3 } else { mp - 9 };
    let y = yoe + era * 400 + if m <= 2 { 1 } else { 0 };
    format!(
        "{y:04}-{m:02}-{d:02}T{:02}:{:02}:{:02}Z",
        rem / 3600,
        rem % 3600 / 60,
        rem % 60
    )
}

pub fn host() -> Host {
    let hostname = std::fs::read_to_string("/etc/hostname")
        .ok()
        .map(|s| s.trim().to_string())
        .filter(|s| !s.is_empty())
        .or_else(|| std::env::var("HOSTNAME").ok())
        .unwrap_or_else(|| "unknown".into());
    Host {
        hostname,
        os: std::env::consts::OS.into(),
        arch: std::env::consts::ARCH.into(),
        cpu_threads: std::thread::available_parallelism()
            .map(|n| n.get())
            .unwrap_or(1),
        nvidia_smi: nvidia_smi(),
    }
}

/// The fields `nvidia-smi --query-gpu` reports for the provenance: clocks now and at most, so a
/// reader can tell a throttled or boosted card from the timings' context.
const NVIDIA_SMI_FIELDS: &str = "name,driver_version,pstate,clocks.sm,clocks.max.sm,clocks.mem,clocks.max.mem,power.limit,temperature.gpu";

fn nvidia_smi() -> Option<Vec<serde_json::Map<String, serde_json::Value>>> {
    let out = std::process::Command::new("nvidia-smi")
        .args([
            &format!("--query-gpu={NVIDIA_SMI_FIELDS}"),
            "--format=csv,noheader",
        ])
        .output()
        .ok()
        .filter(|o| o.status.success())?;
    let keys: Vec<&str> = NVIDIA_SMI_FIELDS.split(',').collect();
    let gpus: Vec<_> = String::from_utf8_lossy(&out.stdout)
        .lines()
        .filter(|l| !l.trim().is_empty())
        .map(|line| {
            keys.iter()
                .zip(line.split(','))
                .map(|(k, v)| (k.to_string(), serde_json::Value::from(v.trim())))
                .collect()
        })
        .collect();
    (!gpus.is_empty()).then_some(gpus)
}

/// The commit the binary runs from: the build-time value if any, else `git` in the cwd.
pub fn tool() -> Tool {
    let git = |args: &[&str]| {
        std::process::Command::new("git")
            .args(args)
            .output()
            .ok()
            .filter(|o| o.status.success())
            .map(|o| String::from_utf8_lossy(&o.stdout).trim().to_string())
    };
    let commit = option_env!("ATOMS_BENCH_GIT_COMMIT")
        .map(str::to_string)
        .or_else(|| git(&["rev-parse", "HEAD"]));
    // A build for another machine (the device recipes) names its commit and state at build time.
    let dirty = if option_env!("ATOMS_BENCH_GIT_COMMIT").is_some() {
        option_env!("ATOMS_BENCH_GIT_DIRTY").map(|d| d == "1" || d == "true")
    } else {
        git(&["status", "--porcelain", "--untracked-files=no"]).map(|s| !s.is_empty())
    };
    Tool {
        name: "atoms-bench".into(),
        version: env!("CARGO_PKG_VERSION").into(),
        git_commit: commit,
        git_dirty: dirty,
    }
}
