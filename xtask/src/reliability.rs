//! `cargo xtask reliability`: tries the bad inputs of `tests/data/bad-inputs.json` and the
//! faults of `tests/it/faults.rs` against a release build, reads the fuzz campaigns' logs and
//! the soak runs, and writes `report/data/reliability.json`; `report` renders it as
//! `report/reliability.md`. The tests assert the same contracts; this records what one build
//! did on one machine, for the report.

use std::path::{Path, PathBuf};
use std::process::{Child, Command, Output, Stdio};
use std::time::{Duration, Instant};

use anyhow::{bail, Context, Result};
use serde_json::{json, Value};

pub const DOC: &str = "reliability.json";
pub const PAGE: &str = "reliability.md";
/// Soak runs live beside the data, not in `runs/`: they are not timings.
pub const SOAK_DIR: &str = "soak";

fn text(o: &Output) -> String {
    format!(
        "{}{}",
        String::from_utf8_lossy(&o.stdout),
        String::from_utf8_lossy(&o.stderr)
    )
}

/// The first line that starts with "error", else the first line.
fn message(o: &Output) -> String {
    let t = text(o);
    t.lines()
        .find(|l| l.starts_with("error"))
        .or_else(|| t.lines().find(|l| !l.trim().is_empty()))
        .unwrap_or("")
        .to_string()
}

fn bad_inputs(bin: &Path, root: &Path, scratch: &Path) -> Result<Vec<Value>> {
    let table = std::fs::read_to_string(root.join("tests/data/bad-inputs.json"))?;
    let cases: Vec<Value> = serde_json::from_str(&table)?;
    let mut rows = Vec::new();
    for c in cases {
        let args: Vec<String> = c["args"]
            .as_array()
            .into_iter()
            .flatten()
            .filter_map(|a| a.as_str())
            .map(|a| a.replace("{dir}", &scratch.display().to_string()))
            .collect();
        let o = Command::new(bin).args(&args).current_dir(root).output()?;
        let err = String::from_utf8_lossy(&o.stderr).to_string();
        let named = c["expect"]
            .as_array()
            .into_iter()
            .flatten()
            .filter_map(|f| f.as_str())
            .all(|f| err.contains(f));
        rows.push(json!({
            "input": format!("atoms-bench {}", c["args"].as_array().into_iter().flatten().filter_map(|a| a.as_str()).collect::<Vec<_>>().join(" ")),
            "exit": o.status.code(),
            "message": message(&o),
            "ok": o.status.code() == Some(2) && named && !err.contains("XDG_RUNTIME_DIR"),
        }));
    }
    Ok(rows)
}

fn long_sweep(bin: &Path, out: &Path) -> Command {
    let mut c = Command::new(bin);
    c.args([
        "sweep",
        "--kernels",
        "collision-v1,v3",
        "--atoms",
        "256,512,1024",
        "--budget-s",
        "0.3",
        "--min-samples",
        "3",
        "--target-noise",
        "0.0001",
        "--out",
    ])
    .arg(out)
    .stdout(Stdio::null())
    .stderr(Stdio::null());
    c
}

fn points(path: &Path) -> Vec<Value> {
    std::fs::read_to_string(path)
        .ok()
        .and_then(|t| serde_json::from_str::<Value>(&t).ok())
        .and_then(|d| d["points"].as_array().cloned())
        .unwrap_or_default()
}

fn wait_for(mut done: impl FnMut() -> bool) -> bool {
    let t0 = Instant::now();
    while !done() {
        if t0.elapsed() > Duration::from_secs(600) {
            return false;
        }
        std::thread::sleep(Duration::from_millis(50));
    }
    true
}

fn kill(mut c: Child) {
    let _ = c.kill();
    let _ = c.wait();
}

fn row(fault: &str, ok: bool, result: String) -> Value {
    json!({ "fault": fault, "ok": ok, "result": result })
}

/// Each fault provoked against the binary, in order, as a row of the reliability document.
fn faults(bin: &Path, scratch: &Path) -> Result<Vec<Value>> {
    Ok(vec![
        kill_and_resume(bin, scratch)?,
        two_writers(bin, scratch)?,
        device_lost(bin, scratch)?,
        lj_blowup(bin, scratch)?,
        binding_limit(bin, scratch)?,
        lockstep_check(bin)?,
    ])
}

/// A sweep killed with SIGKILL once it has a point on disk, then resumed: every point kept.
fn kill_and_resume(bin: &Path, scratch: &Path) -> Result<Value> {
    let out = scratch.join("kill.json");
    let child = long_sweep(bin, &out).spawn()?;
    let started = wait_for(|| {
        points(&out)
            .iter()
            .filter(|p| p["kernel"] != crate::data::KernelId::CalibFma.name())
            .count()
            >= 1
    });
    kill(child);
    let before = points(&out);
    let o = long_sweep(bin, &out).arg("--resume").output()?;
    let after = points(&out);
    let kept = before.iter().all(|p| after.contains(p));
    Ok(row(
        "kill -9 in the middle of a sweep, then --resume",
        started && kept && o.status.success() && after.len() == 7,
        format!(
            "{} of 7 points on disk after the kill, all kept unchanged: {kept}; --resume exit {:?}, {} points",
            before.len(),
            o.status.code(),
            after.len()
        ),
    ))
}

/// A second sweep on the same output while the first holds its lock: refused with exit 2.
fn two_writers(bin: &Path, scratch: &Path) -> Result<Value> {
    let out = scratch.join("lock.json");
    let lock = PathBuf::from(format!("{}.lock", out.display()));
    let first = long_sweep(bin, &out).spawn()?;
    let locked = wait_for(|| std::fs::read_to_string(&lock).is_ok_and(|t| !t.trim().is_empty()));
    let second = long_sweep(bin, &out).stderr(Stdio::piped()).output()?;
    kill(first);
    Ok(row(
        "two sweeps writing the same --out at once",
        locked && second.status.code() == Some(2),
        format!(
            "second sweep: exit {:?}, {}",
            second.status.code(),
            message(&second)
        ),
    ))
}

/// The device lost after two points: the rest are marked failed and the document still parses.
fn device_lost(bin: &Path, scratch: &Path) -> Result<Value> {
    let out = scratch.join("lost.json");
    let o = long_sweep(bin, &out)
        .env("ATOMS_BENCH_FAULT", "lose-device-after=2")
        .stderr(Stdio::piped())
        .output()?;
    let pts = points(&out);
    let lost = pts
        .iter()
        .filter(|p| {
            p["reason"]
                .as_str()
                .is_some_and(|r| r.contains("device lost"))
        })
        .count();
    Ok(row(
        "device lost after 2 points (Device::destroy)",
        o.status.code() == Some(1) && pts.len() == 7 && lost == 5,
        format!(
            "exit {:?}; the document parses with {} points, {lost} marked failed: device lost",
            o.status.code(),
            pts.len()
        ),
    ))
}

/// An LJ liquid with a far too long step: the run stops as unstable with exit 3.
fn lj_blowup(bin: &Path, scratch: &Path) -> Result<Value> {
    let json_path = scratch.join("blowup.json");
    let o = Command::new(bin)
        .args([
            "run",
            "lj-liquid:cells=4,dt=0.2",
            "--steps",
            "200",
            "--lj-kernel",
            "lj-cell",
            "--json",
        ])
        .arg(&json_path)
        .output()?;
    let doc: Value = std::fs::read_to_string(&json_path)
        .ok()
        .and_then(|t| serde_json::from_str(&t).ok())
        .unwrap_or(Value::Null);
    Ok(row(
        "LJ liquid with dt = 0.2 (40 times the standard step)",
        o.status.code() == Some(3) && doc["status"] == "unstable" && doc["wall_s"].is_null(),
        format!(
            "exit {:?}; status {}, unstable at step {}, wall_s {}",
            o.status.code(),
            doc["status"],
            doc["unstable_at_step"],
            doc["wall_s"]
        ),
    ))
}

/// A sweep asking for more atoms than a storage binding holds: refused before measuring.
fn binding_limit(bin: &Path, scratch: &Path) -> Result<Value> {
    let o = Command::new(bin)
        .args([
            "sweep",
            "--kernels",
            "collision-v1",
            "--atoms",
            "2^10,2^30",
            "--out",
        ])
        .arg(scratch.join("limit.json"))
        .output()?;
    Ok(row(
        "2^30 atoms: beyond the storage binding limit",
        o.status.code() == Some(2) && !scratch.join("limit.json").exists(),
        format!(
            "exit {:?}, nothing measured: {}",
            o.status.code(),
            message(&o)
        ),
    ))
}

/// `run --check` with the right force kernel passes, with a wrong one fails with exit 3.
fn lockstep_check(bin: &Path) -> Result<Value> {
    let check = |fault: Option<&str>| -> Result<Output> {
        let mut c = Command::new(bin);
        c.args([
            "run",
            "lj-liquid:cells=10",
            "--steps",
            "100",
            "--lj-kernel",
            "lj-cell",
            "--check",
        ]);
        if let Some(f) = fault {
            c.env("ATOMS_BENCH_FAULT", f);
        }
        Ok(c.output()?)
    };
    let (good, bad) = (check(None)?, check(Some("lj-epsilon"))?);
    let lockstep = |o: &Output| {
        text(o)
            .lines()
            .find(|l| l.contains("lockstep"))
            .map(|l| l.trim().to_string())
            .unwrap_or_default()
    };
    Ok(row(
        "run --check on the 4000-atom liquid, right and wrong (epsilon +0.1%) force kernel",
        good.status.code() == Some(0) && bad.status.code() == Some(3),
        format!(
            "right: exit {:?} ({}); wrong: exit {:?} ({})",
            good.status.code(),
            lockstep(&good),
            bad.status.code(),
            lockstep(&bad)
        ),
    ))
}

fn fuzz(root: &Path) -> Result<Vec<Value>> {
    let mut rows = Vec::new();
    let mut logs: Vec<PathBuf> = std::fs::read_dir(root.join("fuzz/logs"))?
        .filter_map(|e| e.ok().map(|e| e.path()))
        .collect();
    logs.sort();
    for log in logs {
        let name = log
            .file_stem()
            .unwrap_or_default()
            .to_string_lossy()
            .to_string();
        let target = name.split('-').next().unwrap_or_default().to_string();
        let t = std::fs::read_to_string(&log)?;
        let done = t.lines().find(|l| l.starts_with("Done ")).unwrap_or("");
        let runs: Option<u64> = done.split_whitespace().nth(1).and_then(|n| n.parse().ok());
        let (mut files, mut bytes) = (0u64, 0u64);
        for e in std::fs::read_dir(root.join("fuzz/corpus").join(&target))?.flatten() {
            files += 1;
            bytes += e.metadata().map(|m| m.len()).unwrap_or(0);
        }
        let crashed = t.contains("ERROR:") || t.contains("crash-");
        rows.push(json!({
            "target": target, "log": format!("fuzz/logs/{}", log.file_name().unwrap_or_default().to_string_lossy()),
            "executions": runs, "libfuzzer": done, "crashes": crashed,
            "corpus_files": files, "corpus_bytes": bytes,
            "ok": runs.is_some_and(|r| r >= 1_000_000) && !crashed,
        }));
    }
    Ok(rows)
}

/// Measures everything with `bin` and writes the document into `data_dir`.
pub fn measure(bin: &Path, root: &Path, data_dir: &Path) -> Result<PathBuf> {
    if !bin.exists() {
        bail!(
            "{}: no such binary; build it with `cargo build --release`",
            bin.display()
        );
    }
    let scratch =
        std::env::temp_dir().join(format!("atoms-bench-reliability-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&scratch);
    std::fs::create_dir_all(&scratch)?;
    let git = |args: &[&str]| {
        Command::new("git")
            .args(args)
            .current_dir(root)
            .output()
            .ok()
            .map(|o| String::from_utf8_lossy(&o.stdout).trim().to_string())
    };
    let list = Command::new(bin).arg("list").output()?;
    let adapter = String::from_utf8_lossy(&list.stdout)
        .lines()
        .find(|l| l.trim_start().starts_with("[0]"))
        .unwrap_or("")
        .trim()
        .to_string();
    let doc = json!({
        "kind": "reliability",
        "git_commit": git(&["rev-parse", "HEAD"]),
        "git_dirty": git(&["status", "--porcelain", "--untracked-files=no"]).map(|s| !s.is_empty()),
        "adapter": adapter,
        "command_line": std::env::args().collect::<Vec<_>>(),
        "bad_inputs": bad_inputs(bin, root, &scratch)?,
        "faults": faults(bin, &scratch)?,
        "fuzz": fuzz(root)?,
    });
    // The scratch folder's path is this machine's, not the result's.
    let text = serde_json::to_string_pretty(&doc)?.replace(&scratch.display().to_string(), "$TMP");
    let path = data_dir.join(DOC);
    std::fs::write(&path, text + "\n").with_context(|| format!("writing {}", path.display()))?;
    Ok(path)
}

fn cell(s: &str) -> String {
    s.replace('|', "\\|").replace('\n', " ")
}

fn verdict(ok: bool) -> &'static str {
    if ok {
        "pass"
    } else {
        "**FAIL**"
    }
}

/// The bound on the largest relative energy error of a soak: the elastic gas conserves its
/// kinetic energy up to f32 rounding; the liquid's energy moves with the unshifted cutoff's
/// jumps (about 2e-3 in 100 steps from the lattice start), so its bound is wider.
pub fn soak_bound(scene: &str) -> f64 {
    if scene.starts_with("lj-liquid") {
        1e-2
    } else {
        1e-3
    }
}

/// The soak runs: steps, atoms that turned non-finite, and the energy against its bound.
fn soaks(data_dir: &Path) -> Result<String> {
    let mut s = String::new();
    let dir = data_dir.join(SOAK_DIR);
    let Ok(entries) = std::fs::read_dir(&dir) else {
        return Ok("No soak run is recorded yet.\n".into());
    };
    let mut files: Vec<PathBuf> = entries
        .flatten()
        .map(|e| e.path())
        .filter(|p| p.extension().is_some_and(|e| e == "json"))
        .collect();
    files.sort();
    s.push_str("| run | steps | atoms | non-finite at the end | largest \\|ΔE/E\\| | bound | verdict |\n| --- | ---: | ---: | ---: | ---: | ---: | --- |\n");
    for f in files {
        let d: Value = serde_json::from_str(&std::fs::read_to_string(&f)?)
            .with_context(|| format!("{}", f.display()))?;
        let dev = d["energy"]["max_relative_deviation"]
            .as_f64()
            .unwrap_or(f64::NAN);
        let scene = d["scene"]["name"].as_str().unwrap_or("");
        let bound = soak_bound(scene);
        let nf = d["summary"]["non_finite"].as_u64().unwrap_or(u64::MAX);
        let ok = nf == 0 && dev <= bound;
        s.push_str(&format!(
            "| `{}` | {} | {} | {nf} | {dev:.2e} | {bound:.0e} | {} |\n",
            cell(
                &d["command_line"]
                    .as_array()
                    .into_iter()
                    .flatten()
                    .skip(1)
                    .filter_map(|a| a.as_str())
                    .collect::<Vec<_>>()
                    .join(" ")
            ),
            d["steps"],
            d["scene"]["n_atoms"],
            verdict(ok)
        ));
    }
    Ok(s)
}

/// The page, or None when no reliability document exists.
pub fn page(data_dir: &Path) -> Result<Option<String>> {
    let path = data_dir.join(DOC);
    let Ok(t) = std::fs::read_to_string(&path) else {
        return Ok(None);
    };
    let d: Value = serde_json::from_str(&t).with_context(|| format!("{}", path.display()))?;
    let mut s = String::from("# Reliability\n\n<!-- generated by `cargo xtask report` from report/data/reliability.json and report/data/soak/; do not edit -->\n\n");
    s.push_str(&format!(
        "Measured by `{}` at commit {}{} on {}.\n\n",
        cell(
            &d["command_line"]
                .as_array()
                .into_iter()
                .flatten()
                .filter_map(|a| a.as_str())
                .collect::<Vec<_>>()
                .join(" ")
        ),
        d["git_commit"].as_str().unwrap_or("?"),
        if d["git_dirty"] == true {
            " (with uncommitted changes)"
        } else {
            ""
        },
        cell(d["adapter"].as_str().unwrap_or("?"))
    ));
    s.push_str("## Faults\n\n| fault | result | verdict |\n| --- | --- | --- |\n");
    for r in d["faults"].as_array().into_iter().flatten() {
        s.push_str(&format!(
            "| {} | {} | {} |\n",
            cell(r["fault"].as_str().unwrap_or("")),
            cell(r["result"].as_str().unwrap_or("")),
            verdict(r["ok"] == true)
        ));
    }
    s.push_str("\n## Bad inputs\n\nEach must exit 2 with a message naming the value and what is allowed (`tests/data/bad-inputs.json`).\n\n| input | exit | message | verdict |\n| --- | ---: | --- | --- |\n");
    for r in d["bad_inputs"].as_array().into_iter().flatten() {
        s.push_str(&format!(
            "| `{}` | {} | {} | {} |\n",
            cell(r["input"].as_str().unwrap_or("")),
            r["exit"],
            cell(r["message"].as_str().unwrap_or("")),
            verdict(r["ok"] == true)
        ));
    }
    s.push_str("\n## Fuzzing\n\n| target | executions | libFuzzer | corpus kept | verdict |\n| --- | ---: | --- | ---: | --- |\n");
    for r in d["fuzz"].as_array().into_iter().flatten() {
        s.push_str(&format!(
            "| `{}` | {} | `{}` ({}) | {} files, {} bytes | {} |\n",
            cell(r["target"].as_str().unwrap_or("")),
            r["executions"],
            cell(r["libfuzzer"].as_str().unwrap_or("")),
            cell(r["log"].as_str().unwrap_or("")),
            r["corpus_files"],
            r["corpus_bytes"],
            verdict(r["ok"] == true && r["crashes"] == false)
        ));
    }
    s.push_str("\n## Soak\n\nLong runs on lavapipe (`report/data/soak/`), the energy sampled every 1000 steps; the bound is `soak_bound` in `xtask/src/reliability.rs`: 1e-3 for the elastic gas, 1e-2 for the LJ liquid.\n\n");
    s.push_str(&soaks(data_dir)?);
    Ok(Some(s))
}
