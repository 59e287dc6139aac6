//! The files of `report/data/`, read with the binary's own schema: the sweep document
//! (docs/results-schema.md), the study document and the run document are the types that
//! `atoms-bench` writes (`atoms_bench::bench::results` and `::study`), not copies of them. A
//! document those types refuse is an error that names the file; unknown extra fields are read
//! past.

use std::path::{Path, PathBuf};

use anyhow::{bail, Context, Result};

use crate::peers::PEERS_DIR;
use crate::repeats::{self, Rounds, REPEATS_DIR};
use crate::stats::cell;

pub use atoms_bench::bench::results::{
    Ceiling, Document as SweepDoc, Host, Point, RunDocument as RunDoc, Status, Tool,
};
pub use atoms_bench::bench::study::{Series as StudySeries, StudyDocument as StudyDoc, StudyName};
/// The registry's kernel ids and families (`FamilyId`: `model::Family` is the report's view of
/// one family's points).
pub use atoms_bench::kernels::{Family as FamilyId, KernelId};

/// One file of `report/data/`.
#[derive(Debug, Clone)]
pub enum DataFile {
    /// A sweep document (no `kind` field, or `kind == "sweep"`), with its later rounds
    /// (`repeats/`) pooled into its points.
    Sweep {
        file: String,
        doc: Box<SweepDoc>,
        rounds: Box<Rounds>,
    },
    /// A stability study (`kind == "study"`).
    Study { file: String, doc: Box<StudyDoc> },
    /// A run document (`atoms-bench run --json`): in `runs/`, or a document without `kind` and
    /// `points` that has `steps` and `summary`. `file` is relative to the data directory.
    Run { file: String, doc: Box<RunDoc> },
    /// A sweep of one builtin scene at its own size (in `scenes/`), for the page of what each
    /// scene needs; the families leave it out.
    Scene { file: String, doc: Box<SweepDoc> },
    /// A peer's timings (in `peers/`), from a script of `report/peers/` run beside a sweep.
    Peer {
        file: String,
        doc: Box<crate::peers::PeerDoc>,
    },
    /// A document of another kind; listed, not drawn yet.
    Other { file: String, kind: String },
}

impl DataFile {
    /// The document's name as the report gives it (relative to its data directory).
    pub fn name(&self) -> &str {
        match self {
            DataFile::Sweep { file, .. }
            | DataFile::Study { file, .. }
            | DataFile::Run { file, .. }
            | DataFile::Scene { file, .. }
            | DataFile::Peer { file, .. }
            | DataFile::Other { file, .. } => file,
        }
    }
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
    // Parsed again from the text, so that an error names its line and column.
    let text = std::str::from_utf8(bytes).with_context(|| format!("{file}: not UTF-8"))?;
    let doc = SweepDoc::parse(Path::new(file), text)
        .with_context(|| format!("{file}: does not match the sweep results schema"))?;
    Ok(DataFile::Sweep {
        file: file.to_string(),
        doc: Box::new(doc),
        rounds: Box::default(),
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
/// of `dir/runs/` (named `runs/FILE.json`), the per-scene sweeps of `dir/scenes/` and the peer
/// documents of `dir/peers/`. Other subdirectories are not read.
pub fn load_dir(dir: &Path) -> Result<Vec<DataFile>> {
    let here = |e: anyhow::Error| e.context(format!("in {}", dir.display()));
    let mut out = Vec::new();
    for (name, bytes) in documents(dir, None)? {
        out.push(parse(&name, &bytes).map_err(here)?);
    }
    pool_rounds(&mut out, documents(dir, Some(REPEATS_DIR))?).map_err(here)?;
    for (name, bytes) in documents(dir, Some(RUNS_DIR))? {
        let value: serde_json::Value = serde_json::from_slice(&bytes)
            .with_context(|| format!("{name}: not valid JSON"))
            .map_err(here)?;
        out.push(parse_run(&name, value).map_err(here)?);
    }
    for (name, bytes) in documents(dir, Some(SCENES_DIR))? {
        match parse(&name, &bytes).map_err(here)? {
            DataFile::Sweep { file, doc, .. } => out.push(DataFile::Scene { file, doc }),
            _ => bail!(
                "{name} in {}: a file of scenes/ must be a sweep",
                dir.display()
            ),
        }
    }
    for (name, bytes) in documents(dir, Some(PEERS_DIR))? {
        let doc = crate::peers::parse(&name, &bytes).map_err(here)?;
        out.push(DataFile::Peer {
            file: name,
            doc: Box::new(doc),
        });
    }
    Ok(out)
}

/// Pools the later rounds of `repeats/` (`NAME-rK.json`, K >= 2) into the sweeps `NAME.json`
/// of `files`. A round whose base is missing or is no sweep is an error that names it.
fn pool_rounds(files: &mut [DataFile], docs: Vec<(String, Vec<u8>)>) -> Result<()> {
    let mut by_base: std::collections::BTreeMap<String, Vec<(u32, String, SweepDoc)>> =
        Default::default();
    for (name, bytes) in docs {
        let file = name
            .strip_prefix(&format!("{REPEATS_DIR}/"))
            .unwrap_or(&name);
        let Some((base, k)) = repeats::base_of(file) else {
            bail!("{name}: a round must be named NAME-rK.json (K >= 2) after its sweep NAME.json");
        };
        let DataFile::Sweep { doc, .. } = parse(&name, &bytes)? else {
            bail!("{name}: a file of {REPEATS_DIR}/ must be a sweep");
        };
        by_base.entry(base).or_default().push((k, name, *doc));
    }
    for (base, mut rs) in by_base {
        rs.sort_by_key(|r| r.0);
        let target = files.iter_mut().find_map(|f| match f {
            DataFile::Sweep { file, doc, rounds } if *file == base => Some((doc, rounds)),
            _ => None,
        });
        let Some((doc, rounds)) = target else {
            bail!(
                "{}: its first round {base} is not a sweep of the data directory",
                rs[0].1
            );
        };
        let list = rs.into_iter().map(|(_, n, d)| (n, d)).collect();
        **rounds = repeats::pool(&base, doc, list)?;
    }
    Ok(())
}

/// The `*.json` files of `dir` (or of its subdirectory `sub`), named as the report names them
/// (`FILE.json`, `sub/FILE.json`), with their bytes.
fn documents(dir: &Path, sub: Option<&str>) -> Result<Vec<(String, Vec<u8>)>> {
    let folder = sub.map_or_else(|| dir.to_path_buf(), |s| dir.join(s));
    let mut out = Vec::new();
    for path in json_files(&folder)? {
        let file = path
            .file_name()
            .map(|n| n.to_string_lossy().into_owned())
            .unwrap_or_default();
        let name = sub.map_or_else(|| file.clone(), |s| format!("{s}/{file}"));
        let bytes = std::fs::read(&path).with_context(|| format!("reading {}", path.display()))?;
        out.push((name, bytes));
    }
    Ok(out)
}

/// The subdirectory of the data directory that holds the per-scene sweeps.
pub const SCENES_DIR: &str = "scenes";

/// The first 12 hex digits of a commit.
pub fn short_commit(c: &str) -> String {
    c.chars().take(12).collect()
}

/// The commit a document was measured at, as a table cell: `abcdef012345`, with "(dirty)"
/// for a modified tree, or `—` when none was recorded.
pub fn commit_cell(tool: &Tool) -> String {
    match (&tool.git_commit, tool.git_dirty) {
        (Some(c), Some(true)) => format!("`{}` (dirty)", cell(&short_commit(c))),
        (Some(c), _) => format!("`{}`", cell(&short_commit(c))),
        (None, _) => "—".into(),
    }
}

/// The host's name, OS and architecture, those that were recorded.
pub fn host_words(h: &Host) -> Vec<&str> {
    [&h.hostname, &h.os, &h.arch]
        .into_iter()
        .map(String::as_str)
        .filter(|x| !x.is_empty())
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    fn committed(rel: &str) -> Vec<u8> {
        let path = Path::new(env!("CARGO_MANIFEST_DIR"))
            .join("../report/data")
            .join(rel);
        std::fs::read(&path).unwrap_or_else(|e| panic!("{}: {e}", path.display()))
    }

    fn edited(rel: &str, edit: impl Fn(&mut serde_json::Value)) -> Vec<u8> {
        let mut v: serde_json::Value = serde_json::from_slice(&committed(rel)).unwrap();
        edit(&mut v);
        v.to_string().into_bytes()
    }

    #[test]
    fn sweeps_are_read_with_the_binary_schema() {
        // Unknown fields are read past; a one-sample point's null rel_noise is NaN.
        let bytes = edited("lavapipe-collision.json", |v| {
            v["a_future_field"] = serde_json::json!({"x": 1});
            v["points"][0]["timing"]["rel_noise"] = serde_json::Value::Null;
        });
        let DataFile::Sweep { doc, .. } = parse("a.json", &bytes).unwrap() else {
            panic!("expected a sweep")
        };
        assert!(doc.points[0].timing.as_ref().unwrap().rel_noise.is_nan());
        // What the binary would refuse, the report refuses, naming the file and the field.
        let bytes = edited("lavapipe-collision.json", |v| {
            v["adapter"] = serde_json::Value::Null
        });
        let e = format!("{:#}", parse("no-adapter.json", &bytes).unwrap_err());
        assert!(
            e.contains("no-adapter.json") && e.contains("adapter"),
            "{e}"
        );
        let bytes = edited("lavapipe-collision.json", |v| {
            v["points"][2]["timing"]["median_ns"] = serde_json::json!(-1.0)
        });
        let e = format!("{:#}", parse("negative.json", &bytes).unwrap_err());
        assert!(
            e.contains("negative.json") && e.contains("median_ns"),
            "{e}"
        );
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
        let rel = "runs/lavapipe-liquid-32k-lj-cell-r1.json";
        let DataFile::Run { doc, .. } = parse(rel, &committed(rel)).unwrap() else {
            panic!("expected a run document")
        };
        assert_eq!(doc.scene.n_atoms, 32_000);
        assert!(doc.steps > 0 && doc.wall_s.is_some());
        let e = parse("r.json", br#"{"steps":5,"summary":{}}"#).unwrap_err();
        assert!(format!("{e:#}").contains("r.json"), "{e:#}");
        // A sweep keeps being a sweep.
        let e = parse("s.json", br#"{"points":[],"steps":1,"summary":{}}"#).unwrap_err();
        assert!(format!("{e:#}").contains("sweep results schema"), "{e:#}");
    }

    #[test]
    fn studies_are_study_documents() {
        let rel = "study-singularity-lavapipe.json";
        let DataFile::Study { doc, .. } = parse(rel, &committed(rel)).unwrap() else {
            panic!("expected a study")
        };
        assert_eq!(doc.study.name(), "singularity");
        assert!(!doc.series.is_empty());
        let bytes = edited(rel, |v| v["series"] = serde_json::json!(3));
        let e = parse("bad.json", &bytes).unwrap_err();
        assert!(format!("{e:#}").contains("bad.json"), "{e:#}");
    }
}
