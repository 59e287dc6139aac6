//! Serde model of the sweep result document (docs/results-schema.md, schema version 1) and of
//! the study document (`atoms-bench study`, format in `src/bench/study.rs`).
//!
//! Reading is lenient: every field has a default, so that absent or `null` optional fields and
//! unknown extra fields do not break the report. Only a document that is not JSON, or whose
//! fields have the wrong type, is an error, and the error names the file.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use anyhow::{bail, Context, Result};
use serde::{Deserialize, Deserializer};

/// `null` becomes the type's default, like an absent field (with `#[serde(default)]`).
fn null_default<'de, D, T>(de: D) -> Result<T, D::Error>
where
    D: Deserializer<'de>,
    T: Default + Deserialize<'de>,
{
    Ok(Option::<T>::deserialize(de)?.unwrap_or_default())
}

#[derive(Debug, Clone, Default, Deserialize)]
#[serde(default)]
pub struct SweepDoc {
    pub schema_version: Option<u64>,
    pub kind: Option<String>,
    #[serde(deserialize_with = "null_default")]
    pub tool: Tool,
    pub created_utc: Option<String>,
    pub updated_utc: Option<String>,
    #[serde(deserialize_with = "null_default")]
    pub host: Host,
    #[serde(deserialize_with = "null_default")]
    pub command_line: Vec<String>,
    #[serde(deserialize_with = "null_default")]
    pub adapter: Adapter,
    pub wgpu_version: Option<String>,
    #[serde(deserialize_with = "null_default")]
    pub settings: Settings,
    /// Optional device ceilings keyed `<unit with '-' as '_'>_per_s`, e.g. `pair_tests_per_s`.
    #[serde(deserialize_with = "null_default")]
    pub device_ceilings: BTreeMap<String, Ceiling>,
    #[serde(deserialize_with = "null_default")]
    pub points: Vec<Point>,
}

#[derive(Debug, Clone, Default, Deserialize)]
#[serde(default)]
pub struct Tool {
    pub name: Option<String>,
    pub version: Option<String>,
    pub git_commit: Option<String>,
    pub git_dirty: Option<bool>,
}

#[derive(Debug, Clone, Default, Deserialize)]
#[serde(default)]
pub struct Host {
    pub hostname: Option<String>,
    pub os: Option<String>,
    pub arch: Option<String>,
    pub cpu_threads: Option<u64>,
}

#[derive(Debug, Clone, Default, Deserialize)]
#[serde(default)]
pub struct Adapter {
    pub name: Option<String>,
    pub vendor: Option<u64>,
    pub device: Option<u64>,
    pub device_type: Option<String>,
    pub driver: Option<String>,
    pub driver_info: Option<String>,
    pub backend: Option<String>,
}

#[derive(Debug, Clone, Default, Deserialize)]
#[serde(default)]
pub struct Settings {
    pub warmup: Option<u64>,
    pub min_samples: Option<u64>,
    pub max_samples: Option<u64>,
    pub target_rel_noise: Option<f64>,
    pub budget_s: Option<f64>,
    pub check_cap: Option<u64>,
}

/// A device ceiling: `{"value": 3.7e12, "source": "..."}` or a bare number.
#[derive(Debug, Clone, Deserialize)]
#[serde(untagged)]
pub enum Ceiling {
    Full {
        value: f64,
        #[serde(default)]
        source: Option<String>,
    },
    Bare(f64),
}

impl Ceiling {
    pub fn value(&self) -> f64 {
        match self {
            Ceiling::Full { value, .. } => *value,
            Ceiling::Bare(v) => *v,
        }
    }
    pub fn source(&self) -> Option<&str> {
        match self {
            Ceiling::Full { source, .. } => source.as_deref(),
            Ceiling::Bare(_) => None,
        }
    }
}

#[derive(Debug, Clone, Default, Deserialize)]
#[serde(default)]
pub struct Point {
    #[serde(deserialize_with = "null_default")]
    pub id: String,
    #[serde(deserialize_with = "null_default")]
    pub kernel: String,
    #[serde(deserialize_with = "null_default")]
    pub family: String,
    #[serde(deserialize_with = "null_default")]
    pub scene: String,
    #[serde(deserialize_with = "null_default")]
    pub n_atoms: u64,
    #[serde(deserialize_with = "null_default")]
    pub workgroup: u64,
    #[serde(deserialize_with = "null_default")]
    pub shader_checks: String,
    pub seed: Option<u64>,
    #[serde(deserialize_with = "null_default")]
    pub status: String,
    pub reason: Option<String>,
    pub timing: Option<Timing>,
    pub work: Option<Work>,
    pub correctness: Option<Correctness>,
    /// For `auto` points (id `auto/...`): why the runner chose `kernel`.
    pub choice: Option<String>,
    /// For grid points: the phases timed apart.
    pub phases_ns: Option<Phases>,
}

impl Point {
    /// Whether `--kernels auto` chose this point's kernel.
    pub fn is_auto(&self) -> bool {
        self.id.starts_with("auto/")
    }
}

/// The phases of a grid kernel, each timed apart (so their total need not equal the median).
#[derive(Debug, Clone, Default, Deserialize)]
#[serde(default)]
pub struct Phases {
    pub binning_ns: Option<f64>,
    pub sort_ns: Option<f64>,
    pub search_ns: Option<f64>,
    pub force_ns: Option<f64>,
    pub total_ns: Option<f64>,
}

#[derive(Debug, Clone, Default, Deserialize)]
#[serde(default)]
pub struct Timing {
    pub method: Option<String>,
    pub warmup: Option<u64>,
    /// Samples in ns; `null` entries (NaN written by serde_json) are dropped.
    #[serde(deserialize_with = "lenient_f64_vec")]
    pub samples_ns: Vec<f64>,
    pub n_invalid: Option<u64>,
    pub median_ns: Option<f64>,
    pub min_ns: Option<f64>,
    pub mean_ns: Option<f64>,
    pub mad_ns: Option<f64>,
    pub stdev_ns: Option<f64>,
    pub rel_noise: Option<f64>,
    pub n_samples: Option<u64>,
    pub wall_s: Option<f64>,
    /// Wall time of the sampling loop over the GPU time it measured, minus one.
    pub overhead_frac: Option<f64>,
}

fn lenient_f64_vec<'de, D: Deserializer<'de>>(de: D) -> Result<Vec<f64>, D::Error> {
    let v: Option<Vec<Option<f64>>> = Option::deserialize(de)?;
    Ok(v.unwrap_or_default()
        .into_iter()
        .flatten()
        .filter(|x| x.is_finite())
        .collect())
}

#[derive(Debug, Clone, Default, Deserialize)]
#[serde(default)]
pub struct Work {
    pub unit: Option<String>,
    pub per_call: Option<f64>,
    pub per_s: Option<f64>,
    pub bytes_per_call: Option<f64>,
    pub gb_per_s: Option<f64>,
}

#[derive(Debug, Clone, Default, Deserialize)]
#[serde(default)]
pub struct Correctness {
    pub metric: Option<String>,
    pub ok: Option<bool>,
    pub checked_atoms: Option<u64>,
    pub cap: Option<u64>,
    pub missing: Option<u64>,
    pub extra: Option<u64>,
    pub ambiguous: Option<u64>,
    pub value: Option<f64>,
    pub tolerance: Option<f64>,
    /// Free text; for `rel-l2`, the largest error on an atom and the run-to-run differences.
    pub detail: Option<String>,
}

/// A stability study (`kind == "study"`, written by `atoms-bench study`; its format is the doc
/// comment of `src/bench/study.rs`). Read as leniently as a sweep.
#[derive(Debug, Clone, Default, Deserialize)]
#[serde(default)]
pub struct StudyDoc {
    pub schema_version: Option<u64>,
    /// `singularity`, `tunnelling`, `clusters`, `sticking`, or a study this report only
    /// summarises.
    #[serde(deserialize_with = "null_default")]
    pub study: String,
    #[serde(deserialize_with = "null_default")]
    pub tool: Tool,
    pub created_utc: Option<String>,
    #[serde(deserialize_with = "null_default")]
    pub host: Host,
    #[serde(deserialize_with = "null_default")]
    pub command_line: Vec<String>,
    #[serde(deserialize_with = "null_default")]
    pub adapter: Adapter,
    pub wgpu_version: Option<String>,
    #[serde(deserialize_with = "null_default")]
    pub description: String,
    /// The sizes and seed the study ran with; numbers, strings or lists.
    #[serde(deserialize_with = "null_default")]
    pub parameters: BTreeMap<String, serde_json::Value>,
    #[serde(deserialize_with = "null_default")]
    pub series: Vec<StudySeries>,
    #[serde(deserialize_with = "null_default")]
    pub notes: Vec<String>,
}

impl StudyDoc {
    /// The series called `name`, if the document has one.
    pub fn series(&self, name: &str) -> Option<&StudySeries> {
        self.series.iter().find(|s| s.name == name)
    }
    /// A numeric parameter.
    pub fn parameter(&self, key: &str) -> Option<f64> {
        self.parameters.get(key).and_then(|v| v.as_f64())
    }
}

#[derive(Debug, Clone, Default, Deserialize)]
#[serde(default)]
pub struct StudySeries {
    #[serde(deserialize_with = "null_default")]
    pub name: String,
    #[serde(deserialize_with = "null_default")]
    pub x_label: String,
    #[serde(deserialize_with = "null_default")]
    pub y_label: String,
    #[serde(deserialize_with = "null_default")]
    pub x_log: bool,
    #[serde(deserialize_with = "null_default")]
    pub y_log: bool,
    /// `[x, y]` pairs; a pair with a `null` or missing number is dropped.
    #[serde(deserialize_with = "lenient_points")]
    pub points: Vec<(f64, f64)>,
}

impl StudySeries {
    /// y at exactly this x, if the series has a point there.
    pub fn y_at(&self, x: f64) -> Option<f64> {
        self.points.iter().find(|p| p.0 == x).map(|p| p.1)
    }
}

fn lenient_points<'de, D: Deserializer<'de>>(de: D) -> Result<Vec<(f64, f64)>, D::Error> {
    let v: Option<Vec<Option<Vec<Option<f64>>>>> = Option::deserialize(de)?;
    Ok(v.unwrap_or_default()
        .into_iter()
        .flatten()
        .filter_map(|p| match p.as_slice() {
            [Some(x), Some(y)] if x.is_finite() && y.is_finite() => Some((*x, *y)),
            _ => None,
        })
        .collect())
}

/// A whole-run document (`atoms-bench run --json`, usually in `report/data/runs/`): no
/// `schema_version` and no `kind`; read as leniently as a sweep.
#[derive(Debug, Clone, Default, Deserialize)]
#[serde(default)]
pub struct RunDoc {
    #[serde(deserialize_with = "null_default")]
    pub tool: Tool,
    #[serde(deserialize_with = "null_default")]
    pub command_line: Vec<String>,
    #[serde(deserialize_with = "null_default")]
    pub scene: RunScene,
    #[serde(deserialize_with = "null_default")]
    pub adapter: Adapter,
    pub wgpu_version: Option<String>,
    #[serde(deserialize_with = "null_default")]
    pub kernels: Vec<String>,
    pub auto_choice: Option<String>,
    pub steps: Option<u64>,
    #[serde(deserialize_with = "null_default")]
    pub energy: RunEnergy,
    /// Wall time of the steps in seconds, when the document records one.
    #[serde(alias = "wall_time_s")]
    pub wall_s: Option<f64>,
    /// The Verlet list of an lj-verlet run: its skin and the GPU's counters.
    #[serde(deserialize_with = "null_default")]
    pub verlet: Option<RunVerlet>,
}

#[derive(Debug, Clone, Default, Deserialize)]
#[serde(default)]
pub struct RunVerlet {
    pub skin: Option<f64>,
    /// Builds during the timed steps (the documents' `stats.builds` adds the first build).
    pub rebuilds_during_steps: Option<u64>,
    #[serde(deserialize_with = "null_default")]
    pub stats: RunVerletStats,
}

#[derive(Debug, Clone, Default, Deserialize)]
#[serde(default)]
pub struct RunVerletStats {
    pub builds: Option<u64>,
    pub max_neighbours: Option<u64>,
}

#[derive(Debug, Clone, Default, Deserialize)]
#[serde(default)]
pub struct RunScene {
    pub name: Option<String>,
    pub origin: Option<String>,
    pub n_atoms: Option<u64>,
}

#[derive(Debug, Clone, Default, Deserialize)]
#[serde(default)]
pub struct RunEnergy {
    pub relative_drift: Option<f64>,
    pub max_relative_deviation: Option<f64>,
}

/// One file of `report/data/`.
#[derive(Debug, Clone)]
pub enum DataFile {
    /// A sweep document (no `kind` field, or `kind == "sweep"`).
    Sweep { file: String, doc: Box<SweepDoc> },
    /// A stability study (`kind == "study"`).
    Study { file: String, doc: Box<StudyDoc> },
    /// A run document (`atoms-bench run --json`): in `runs/`, or a document without `kind` and
    /// `points` that has `steps` and `summary`. `file` is relative to the data directory.
    Run { file: String, doc: Box<RunDoc> },
    /// A document of another kind; listed, not drawn yet.
    Other { file: String, kind: String },
}

/// Parses one data document; `file` is only used in error messages and the result.
pub fn parse(file: &str, bytes: &[u8]) -> Result<DataFile> {
    let value: serde_json::Value =
        serde_json::from_slice(bytes).with_context(|| format!("{file}: not valid JSON"))?;
    let Some(obj) = value.as_object() else {
        bail!("{file}: the top level is not a JSON object");
    };
    match obj.get("kind") {
        None | Some(serde_json::Value::Null)
            if !obj.contains_key("points")
                && obj.contains_key("steps")
                && obj.contains_key("summary") =>
        {
            return parse_run(file, value);
        }
        None | Some(serde_json::Value::Null) => {}
        Some(serde_json::Value::String(k)) if k == "sweep" => {}
        Some(serde_json::Value::String(k)) if k == "study" => {
            let doc: StudyDoc = serde_json::from_value(value)
                .with_context(|| format!("{file}: does not match the study document format"))?;
            return Ok(DataFile::Study {
                file: file.to_string(),
                doc: Box::new(doc),
            });
        }
        Some(serde_json::Value::String(k)) => {
            return Ok(DataFile::Other {
                file: file.to_string(),
                kind: k.clone(),
            })
        }
        Some(other) => bail!("{file}: field `kind` is not a string: {other}"),
    }
    let doc: SweepDoc = serde_json::from_value(value)
        .with_context(|| format!("{file}: does not match the sweep results schema"))?;
    Ok(DataFile::Sweep {
        file: file.to_string(),
        doc: Box::new(doc),
    })
}

/// Parses a run document (`atoms-bench run --json`).
pub fn parse_run(file: &str, value: serde_json::Value) -> Result<DataFile> {
    if !value.is_object() {
        bail!("{file}: the top level is not a JSON object");
    }
    let doc: RunDoc = serde_json::from_value(value)
        .with_context(|| format!("{file}: does not match the run document format"))?;
    Ok(DataFile::Run {
        file: file.to_string(),
        doc: Box::new(doc),
    })
}

/// The subdirectory of the data directory that holds run documents.
pub const RUNS_DIR: &str = "runs";

/// The `*.json` files directly in `dir`, sorted by file name. A missing directory is empty.
pub fn json_files(dir: &Path) -> Result<Vec<PathBuf>> {
    if !dir.exists() {
        return Ok(Vec::new());
    }
    let mut files = Vec::new();
    for entry in
        std::fs::read_dir(dir).with_context(|| format!("reading directory {}", dir.display()))?
    {
        let path = entry
            .with_context(|| format!("reading directory {}", dir.display()))?
            .path();
        if path.is_file() && path.extension().is_some_and(|e| e == "json") {
            files.push(path);
        }
    }
    files.sort_by(|a, b| a.file_name().cmp(&b.file_name()));
    Ok(files)
}

/// Reads and parses every `*.json` file of `dir`, sorted by file name, then the run documents
/// of `dir/runs/` (named `runs/FILE.json`). Other subdirectories are not read.
pub fn load_dir(dir: &Path) -> Result<Vec<DataFile>> {
    let mut out = Vec::new();
    for path in json_files(dir)? {
        let name = path
            .file_name()
            .map(|n| n.to_string_lossy().into_owned())
            .unwrap_or_default();
        let bytes = std::fs::read(&path).with_context(|| format!("reading {}", path.display()))?;
        out.push(parse(&name, &bytes).with_context(|| format!("in {}", dir.display()))?);
    }
    let runs = dir.join(RUNS_DIR);
    for path in json_files(&runs)? {
        let name = format!(
            "{RUNS_DIR}/{}",
            path.file_name()
                .map(|n| n.to_string_lossy().into_owned())
                .unwrap_or_default()
        );
        let bytes = std::fs::read(&path).with_context(|| format!("reading {}", path.display()))?;
        let value: serde_json::Value = serde_json::from_slice(&bytes)
            .with_context(|| format!("{name}: not valid JSON"))
            .with_context(|| format!("in {}", dir.display()))?;
        out.push(parse_run(&name, value).with_context(|| format!("in {}", dir.display()))?);
    }
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn lenient_parsing() {
        let doc = br#"{"schema_version":1,"future_field":{"x":1},"adapter":null,
            "points":[{"kernel":"collision-v1","family":"collision","n_atoms":1024,
            "status":"ok","timing":{"samples_ns":[1.0,null,2.0],"median_ns":null},
            "work":null,"correctness":{"ok":true,"new":3}}]}"#;
        let DataFile::Sweep { doc, .. } = parse("a.json", doc).unwrap() else {
            panic!("expected a sweep")
        };
        assert_eq!(doc.points.len(), 1);
        let t = doc.points[0].timing.as_ref().unwrap();
        assert_eq!(t.samples_ns, vec![1.0, 2.0]);
        assert!(t.median_ns.is_none());
    }

    #[test]
    fn errors_name_the_file() {
        let e = parse("broken.json", b"{\"points\": 3}").unwrap_err();
        assert!(format!("{e:#}").contains("broken.json"), "{e:#}");
        let e = parse("bad.json", b"{nope").unwrap_err();
        assert!(format!("{e:#}").contains("bad.json"), "{e:#}");
    }

    #[test]
    fn other_kinds_are_listed() {
        let f = parse("s.json", br#"{"kind":"lj-trace","whatever":[1]}"#).unwrap();
        assert!(matches!(f, DataFile::Other { ref kind, .. } if kind == "lj-trace"));
    }

    #[test]
    fn run_documents_are_recognised() {
        let doc = br#"{"command_line":["atoms-bench","run"],"scene":{"name":"gas","n_atoms":64},
            "adapter":{"name":"llvmpipe","backend":"Vulkan"},"kernels":["collision-grid"],
            "auto_choice":null,"steps":10,"summary":{"checksum":"x"},
            "energy":{"relative_drift":1e-7,"series":[]},"check":null}"#;
        let DataFile::Run { doc, .. } = parse("r.json", doc).unwrap() else {
            panic!("expected a run document")
        };
        assert_eq!(doc.scene.n_atoms, Some(64));
        assert_eq!(doc.steps, Some(10));
        assert_eq!(doc.wall_s, None);
        let with_wall = br#"{"steps":5,"summary":{},"wall_time_s":2.5}"#;
        let DataFile::Run { doc, .. } = parse("r.json", with_wall).unwrap() else {
            panic!("expected a run document")
        };
        assert_eq!(doc.wall_s, Some(2.5));
        // A sweep keeps being a sweep.
        let sweep = parse("s.json", br#"{"points":[],"steps":1,"summary":{}}"#).unwrap();
        assert!(matches!(sweep, DataFile::Sweep { .. }));
    }

    #[test]
    fn studies_parse_leniently() {
        let f = parse(
            "s.json",
            br#"{"kind":"study","study":"singularity","whatever":[1],"adapter":null,
                "series":[{"name":"rotation","x_log":true,"points":[[1e-1,2e-6],[null,3],[1e-2]]}]}"#,
        )
        .unwrap();
        let DataFile::Study { doc, .. } = f else {
            panic!("expected a study")
        };
        assert_eq!(doc.study, "singularity");
        assert_eq!(doc.series[0].points, vec![(1e-1, 2e-6)]);
        assert!(doc.series[0].x_log && !doc.series[0].y_log);
        let e = parse("bad.json", br#"{"kind":"study","series":3}"#).unwrap_err();
        assert!(format!("{e:#}").contains("bad.json"), "{e:#}");
    }
}
