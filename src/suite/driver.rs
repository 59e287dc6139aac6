//! Runs a suite's items, each as a process of the binary, and keeps its manifest
//! (`suite.json`), which `--resume` reads.

use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

use serde::{Deserialize, Serialize};

use super::plan::{self, Fit, Item, Profile};
use crate::bench::results::{self, Host, Tool, SCHEMA_VERSION};
use crate::gpu::AdapterRecord;

/// The manifest's file name inside the suite's folder.
pub const MANIFEST: &str = "suite.json";

/// How an item ended.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum ItemStatus {
    /// Not run yet (a suite cut short).
    Pending,
    /// Its process exited 0 and wrote its document.
    Done,
    /// Its process exited 3: a failed check or an unstable run; the document records which.
    CheckFailed,
    /// Its process failed otherwise, or wrote no document.
    Failed,
    /// Killed past its time limit.
    Timeout,
    /// Left out to keep the suite within its budget.
    OverBudget,
}

/// One item in the manifest: what was asked and how it ended.
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct ItemRecord {
    #[serde(flatten)]
    pub item: Item,
    pub status: ItemStatus,
    /// The exact arguments the process ran with.
    #[serde(default)]
    pub command: Vec<String>,
    #[serde(default)]
    pub exit_code: Option<i32>,
    #[serde(default)]
    pub wall_s: Option<f64>,
    /// Its stderr, in `logs/`.
    #[serde(default)]
    pub log: Option<String>,
    /// Why it did not end `done`, where the exit code does not say.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub reason: Option<String>,
}

/// `suite.json`: one build on one adapter, the budget, and every item.
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct Manifest {
    pub schema_version: u32,
    /// `suite`.
    pub kind: String,
    pub created_utc: String,
    pub updated_utc: String,
    pub tool: Tool,
    pub host: Host,
    pub adapter: AdapterRecord,
    /// The file prefix of the documents (`plan::device_slug`).
    pub device: String,
    pub profile: Profile,
    pub budget_min: f64,
    /// The sweeps' per-point budgets as a fraction of their full size.
    pub scale: f64,
    pub estimated_s: f64,
    pub items: Vec<ItemRecord>,
}

impl Manifest {
    pub fn load(path: &Path) -> Result<Self, String> {
        let text = std::fs::read_to_string(path).map_err(|e| format!("{}: {e}", path.display()))?;
        serde_json::from_str(&text)
            .map_err(|e| format!("{}: not a suite manifest: {e}", path.display()))
    }

    fn save(&mut self, dir: &Path) -> std::io::Result<()> {
        self.updated_utc = results::now_utc();
        let text = serde_json::to_string_pretty(self).map_err(std::io::Error::other)?;
        crate::io::write_atomic(&dir.join(MANIFEST), text.as_bytes())
    }
}

/// A new manifest for `adapter`, with every item of its profile fitted to `budget_min`.
pub fn new_manifest(adapter: &AdapterRecord, budget_min: f64) -> Manifest {
    let profile = Profile::for_device_type(&adapter.device_type);
    let device = plan::device_slug(&adapter.name);
    let items = plan::items(profile, &device);
    let Fit { scale, kept, est_s } = plan::fit(&items, budget_min * 60.0);
    let now = results::now_utc();
    Manifest {
        schema_version: SCHEMA_VERSION,
        kind: "suite".into(),
        created_utc: now.clone(),
        updated_utc: now,
        tool: results::tool(),
        host: results::host(),
        adapter: adapter.clone(),
        device,
        profile,
        budget_min,
        scale,
        estimated_s: est_s,
        items: items
            .into_iter()
            .enumerate()
            .map(|(i, item)| ItemRecord {
                item,
                status: if i < kept {
                    ItemStatus::Pending
                } else {
                    ItemStatus::OverBudget
                },
                command: Vec::new(),
                exit_code: None,
                wall_s: None,
                log: None,
                reason: None,
            })
            .collect(),
    }
}

/// Why a manifest cannot be resumed by this build on this adapter, if it cannot: a series must
/// come from one build on one device.
pub fn resume_conflict(old: &Manifest, adapter: &AdapterRecord) -> Option<String> {
    let tool = results::tool();
    if old.tool.git_commit != tool.git_commit || old.tool.git_dirty != tool.git_dirty {
        return Some(format!(
            "it was started by build {}, and this is {}: a series must come from one build",
            build_name(&old.tool),
            build_name(&tool),
        ));
    }
    if old.adapter.name != adapter.name || old.adapter.backend != adapter.backend {
        return Some(format!(
            "it was started on {} ({}), and this adapter is {} ({})",
            old.adapter.name, old.adapter.backend, adapter.name, adapter.backend
        ));
    }
    None
}

/// Runs every pending item of `manifest` in order, each as a process of `exe`, saving the
/// manifest after each; an item whose start would overrun the budget (wall time since
/// `started` plus its estimate) is marked over budget instead. Prints one line per item to
/// stderr.
pub fn run_items(
    exe: &Path,
    dir: &Path,
    manifest: &mut Manifest,
    started: Instant,
) -> std::io::Result<()> {
    let budget = Duration::from_secs_f64(manifest.budget_min * 60.0);
    let total = manifest.items.len();
    std::fs::create_dir_all(dir.join("logs"))?;
    for i in 0..total {
        if manifest.items[i].status != ItemStatus::Pending {
            continue;
        }
        let scale = manifest.scale;
        let est = manifest.items[i].item.est_at(scale);
        if started.elapsed() + Duration::from_secs_f64(est) > budget + budget / 10 {
            manifest.items[i].status = ItemStatus::OverBudget;
            eprintln!(
                "suite [{}/{total}] {}: left out, {:.0} s left of the budget and it needs about {est:.0} s",
                i + 1,
                manifest.items[i].item.name,
                budget.saturating_sub(started.elapsed()).as_secs_f64()
            );
            manifest.save(dir)?;
            continue;
        }
        let tool = manifest.tool.clone();
        let adapter_index = manifest.adapter.index;
        let record = &mut manifest.items[i];
        let command = record.item.command(scale, adapter_index, dir);
        let out = dir.join(&record.item.out);
        if let Some(parent) = out.parent() {
            std::fs::create_dir_all(parent)?;
        }
        // A document left by a process cut short is not this item's result.
        let _ = std::fs::remove_file(&out);
        let log = format!("logs/{}.log", record.item.name.replace('/', "_"));
        let t = Instant::now();
        let (code, timed_out) = run_one(exe, &command, &dir.join(&log), limit_for(est))?;
        record.command = command;
        record.wall_s = Some(t.elapsed().as_secs_f64());
        record.exit_code = code;
        record.log = Some(log.clone());
        record.status = match (timed_out, code) {
            (true, _) => ItemStatus::Timeout,
            (false, Some(0)) if out.is_file() => ItemStatus::Done,
            (false, Some(3)) if out.is_file() => ItemStatus::CheckFailed,
            _ => ItemStatus::Failed,
        };
        // A series is one build: a document that names another is not this suite's.
        if out.is_file() {
            if let Some(other) = foreign_build(&out, &tool) {
                record.status = ItemStatus::Failed;
                record.reason = Some(format!(
                    "written by build {other}, and the suite's is {}",
                    build_name(&tool)
                ));
            }
        }
        eprintln!(
            "suite [{}/{total}] {}: {} in {:.1} s{}",
            i + 1,
            record.item.name,
            status_word(record.status),
            record.wall_s.unwrap_or(0.0),
            if record.status == ItemStatus::Done {
                String::new()
            } else {
                format!(" (exit {code:?}; see {})", dir.join(&log).display())
            }
        );
        manifest.save(dir)?;
    }
    Ok(())
}

/// The build a document names, where it is not `tool`'s (every document records its `tool`).
fn foreign_build(path: &Path, tool: &Tool) -> Option<String> {
    let text = std::fs::read_to_string(path).ok()?;
    let v: serde_json::Value = serde_json::from_str(&text).ok()?;
    let t: Tool = serde_json::from_value(v.get("tool")?.clone()).ok()?;
    (t.git_commit != tool.git_commit || t.git_dirty != tool.git_dirty).then(|| build_name(&t))
}

fn build_name(t: &Tool) -> String {
    format!(
        "{}{}",
        t.git_commit.as_deref().unwrap_or("unknown"),
        if t.git_dirty == Some(true) {
            " (dirty)"
        } else {
            ""
        }
    )
}

pub fn status_word(s: ItemStatus) -> &'static str {
    match s {
        ItemStatus::Pending => "pending",
        ItemStatus::Done => "done",
        ItemStatus::CheckFailed => "check failed",
        ItemStatus::Failed => "failed",
        ItemStatus::Timeout => "timed out",
        ItemStatus::OverBudget => "over budget",
    }
}

/// An item's time limit: four times its estimate, and at least two minutes (a slower machine
/// than the estimates' is not a hang).
fn limit_for(est_s: f64) -> Duration {
    Duration::from_secs_f64((4.0 * est_s).max(120.0))
}

/// Runs one process with its stdout discarded and its stderr in `log`; kills it past `limit`.
/// Returns its exit code (None when killed by a signal) and whether it timed out.
fn run_one(
    exe: &Path,
    args: &[String],
    log: &PathBuf,
    limit: Duration,
) -> std::io::Result<(Option<i32>, bool)> {
    let err = std::fs::File::create(log)?;
    let mut child = Command::new(exe)
        .args(args)
        .stdin(Stdio::null())
        .stdout(Stdio::null())
        .stderr(err)
        .spawn()?;
    let t = Instant::now();
    loop {
        if let Some(status) = child.try_wait()? {
            return Ok((status.code(), false));
        }
        if t.elapsed() > limit {
            let _ = child.kill();
            let _ = child.wait();
            return Ok((None, true));
        }
        std::thread::sleep(Duration::from_millis(50));
    }
}
