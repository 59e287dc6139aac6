//! `report/profiles.md` (issue 14): hardware counters behind the H100/H200 misses. Nsight
//! Compute cannot see a Vulkan dispatch, so each missed kernel was transcribed to CUDA
//! (`report/profiles/transcriptions.cu`) and profiled there; the recipe
//! (`report/recipes/h100-profiles.sh`) times each transcription with CUDA events and, in the
//! same device call, its WGSL original with `atoms-bench sweep`, so the page can show how far the
//! two agree before it reads the counters.
//!
//! Inputs, all under `report/data/`: `ncu/{dev}-ncu-cuda-{kernel}.csv` (ncu `--csv`, one
//! profiled launch), `profiles/{dev}-cuda-times.jsonl` (one line per timed transcription) and
//! `profiles/{dev}-*-beside-cuda.json` (the sweeps of the same call).

mod lj;
mod raw;

pub use raw::RawLaunch;
use raw::{stall_meaning, STALL_BOUND_SHARE};

use std::fmt::Write as _;
use std::path::Path;

use anyhow::{Context, Result};
use serde_json::Value;

use crate::stats::{cell, fmt_n, fmt_sig, fmt_time_ns};

/// The page's file name under `report/`.
pub const PAGE: &str = "profiles.md";

/// Issue slots busy from which a kernel counts as issue-bound, in percent.
const ISSUE_BOUND_PCT: f64 = 80.0;
/// DRAM throughput (of peak) from which a kernel counts as bandwidth-bound, in percent.
const DRAM_BOUND_PCT: f64 = 60.0;

/// Splits one CSV line of ncu's output (fields in double quotes, commas inside them).
pub fn csv_fields(line: &str) -> Vec<String> {
    let mut out = Vec::new();
    let mut cur = String::new();
    let mut quoted = false;
    for ch in line.chars() {
        match ch {
            '"' => quoted = !quoted,
            ',' if !quoted => out.push(std::mem::take(&mut cur)),
            c => cur.push(c),
        }
    }
    out.push(cur);
    out
}

/// The metrics of one profiled launch: (name, value, unit) in file order, first of each name.
pub struct Launch {
    pub kernel_name: String,
    metrics: Vec<(String, f64, String)>,
}

impl Launch {
    pub fn parse(text: &str) -> Option<Launch> {
        let mut lines = text.lines().filter(|l| l.starts_with('"'));
        let header = csv_fields(lines.next()?);
        let col = |name: &str| header.iter().position(|h| h == name);
        let (kn, mn, mu, mv) = (
            col("Kernel Name")?,
            col("Metric Name")?,
            col("Metric Unit")?,
            col("Metric Value")?,
        );
        let mut launch = Launch {
            kernel_name: String::new(),
            metrics: Vec::new(),
        };
        for l in lines {
            let f = csv_fields(l);
            if f.len() <= kn.max(mn).max(mu).max(mv) {
                continue;
            }
            if launch.kernel_name.is_empty() {
                launch.kernel_name = f[kn].clone();
            }
            let Ok(v) = f[mv].replace(',', "").parse::<f64>() else {
                continue;
            };
            if launch.get(&f[mn]).is_none() {
                launch.metrics.push((f[mn].clone(), v, f[mu].clone()));
            }
        }
        (!launch.metrics.is_empty()).then_some(launch)
    }

    pub fn get(&self, name: &str) -> Option<f64> {
        self.metrics
            .iter()
            .find(|(n, _, _)| n == name)
            .map(|(_, v, _)| *v)
    }
}

/// What binds a launch, from its counters: instruction issue, DRAM bandwidth, or (neither near
/// its peak) the latency of too few loads in flight.
/// With the raw page, a stall reason that takes most of the cycles between a warp's
/// instructions names the limit of a launch that is neither issue- nor DRAM-bound.
pub fn binding_limit(l: &Launch, raw: Option<&RawLaunch>) -> String {
    let issue = l.get("Issue Slots Busy").unwrap_or(f64::NAN);
    let dram = l.get("DRAM Throughput").unwrap_or(f64::NAN);
    let eligible = l.get("Eligible Warps Per Scheduler").unwrap_or(f64::NAN);
    let between = raw.and_then(|r| r.get("smsp__average_warp_latency_per_inst_issued.ratio"));
    let top = raw.and_then(|r| r.stalls().into_iter().next());
    let stall_bound = match (between, top.clone()) {
        (Some(b), Some((reason, c))) if c > STALL_BOUND_SHARE * b => Some((b, reason, c)),
        _ => None,
    };
    if issue >= ISSUE_BOUND_PCT {
        format!("instruction issue ({issue:.0}% of issue slots busy)")
    } else if dram >= DRAM_BOUND_PCT {
        format!("DRAM bandwidth ({dram:.0}% of peak)")
    } else if let Some((between, reason, cycles)) = stall_bound {
        format!(
            "waiting on {}: {reason} stalls take {cycles:.1} of the {between:.1} cycles between \
             a warp's instructions (issue at {issue:.0}%)",
            stall_meaning(&reason)
        )
    } else if let (Some(between), Some((reason, cycles)), false) = (
        between,
        top.clone(),
        top.as_ref().is_some_and(|(r, _)| r == "long_scoreboard"),
    ) {
        // The raw page shows no stall that dominates and no wait on loads: too few warps to
        // hide ordinary latencies.
        let occupancy = l
            .get("Achieved Occupancy")
            .map_or(String::new(), |o| format!(" at {o:.0}% occupancy"));
        format!(
            "latency with too few warps to hide it: issue at {issue:.0}%, {eligible:.2} eligible \
             warps per scheduler{occupancy}, and no stall over half of the {between:.1} cycles \
             between a warp's instructions (the largest, {reason}, {cycles:.1})"
        )
    } else {
        format!(
            "memory latency: DRAM at {dram:.0}% of peak and issue at {issue:.0}%, with \
             {eligible:.2} eligible warps per scheduler (too few loads in flight)"
        )
    }
}

/// A work unit's name in the singular, in words (`pair-tests` → `pair test`).
fn unit_one(unit: &str) -> String {
    let one = match unit.strip_suffix("ies") {
        Some(stem) => format!("{stem}y"),
        None => unit.strip_suffix('s').unwrap_or(unit).to_string(),
    };
    one.replace('-', " ")
}

/// One timed transcription (a line of `*-cuda-times.jsonl`).
#[derive(Clone)]
struct CudaTime {
    kernel: String,
    n: u64,
    median_us: f64,
    /// Work of one call (pair tests or atom steps), from the rate and the median.
    work: f64,
    unit: String,
    /// For the LJ transcriptions: the largest force difference from lj-v1's, over lj-v1's
    /// largest force (None where not written, or not finite).
    vs_v1: Option<f64>,
}

fn cuda_times(path: &Path) -> Result<Vec<CudaTime>> {
    let text = std::fs::read_to_string(path).with_context(|| format!("{}", path.display()))?;
    let mut out = Vec::new();
    for (i, line) in text
        .lines()
        .enumerate()
        .filter(|(_, l)| !l.trim().is_empty())
    {
        // Before 7c81d44 the transcriptions printed a NaN check as `-nan`, which JSON lacks.
        let line = line.replace(": -nan", ": null").replace(": nan", ": null");
        let v: Value = serde_json::from_str(&line)
            .with_context(|| format!("{} line {}", path.display(), i + 1))?;
        let median_us = v["median_us"].as_f64().unwrap_or(f64::NAN);
        out.push(CudaTime {
            kernel: v["kernel"].as_str().unwrap_or("?").to_string(),
            n: v["n"].as_u64().unwrap_or(0),
            median_us,
            work: v["per_s"].as_f64().unwrap_or(f64::NAN) * median_us * 1e-6,
            unit: v["unit"].as_str().unwrap_or("?").to_string(),
            vs_v1: v["max_diff_vs_lj_v1"].as_f64(),
        });
    }
    Ok(out)
}

/// The median time (ns) of the WGSL point that transcription `t` stands beside at `n` (the
/// unchecked one where there are both). A sweep named for a
/// transcription (`{dev}-{t}-beside-cuda.json`) holds the WGSL form that `t` transcribes, under
/// the longest kernel name that `t` starts with (`collision-v3` for `collision-v3-merged`);
/// the other sweeps are searched for a kernel named `t`.
fn wgsl_median(
    sweeps: &[(String, Value)],
    dev: &str,
    names: &[&str],
    t: &str,
    n: u64,
) -> Option<f64> {
    let named_for = |file: &str| {
        names
            .iter()
            .find(|k| file == format!("{dev}-{k}-beside-cuda.json"))
            .copied()
    };
    let own = sweeps.iter().find(|(f, _)| named_for(f) == Some(t));
    let kernel_of = |doc: &Value| -> Option<String> {
        let kernels = doc["points"]
            .as_array()?
            .iter()
            .filter_map(|p| p["kernel"].as_str());
        kernels
            .filter(|k| t == *k || t.starts_with(&format!("{k}-")))
            .max_by_key(|k| k.len())
            .map(str::to_string)
    };
    let candidates: Vec<(&Value, String)> = match own {
        Some((_, doc)) => kernel_of(doc).map(|k| (doc, k)).into_iter().collect(),
        None => sweeps
            .iter()
            .filter(|(f, _)| named_for(f).is_none())
            .map(|(_, d)| (d, t.to_string()))
            .collect(),
    };
    let mut best: Option<(f64, bool)> = None;
    for (doc, kernel) in candidates {
        for p in doc["points"].as_array().into_iter().flatten() {
            if p["kernel"] != kernel.as_str()
                || p["n_atoms"].as_u64() != Some(n)
                || p["status"] != "ok"
            {
                continue;
            }
            let Some(m) = p["timing"]["median_ns"].as_f64() else {
                continue;
            };
            let unchecked = p["shader_checks"] == "unchecked";
            if best.is_none_or(|b| unchecked && !b.1) {
                best = Some((m, unchecked));
            }
        }
    }
    best.map(|(m, _)| m)
}

fn sorted_files(dir: &Path, keep: impl Fn(&str) -> bool) -> Vec<(String, std::path::PathBuf)> {
    let mut v: Vec<_> = std::fs::read_dir(dir)
        .into_iter()
        .flatten()
        .flatten()
        .filter_map(|e| {
            let name = e.file_name().to_string_lossy().into_owned();
            keep(&name).then(|| (name, e.path()))
        })
        .collect();
    v.sort();
    v
}

/// WGSL / CUDA time within 1 ± this: the transcription's counters stand for the WGSL kernel.
const AGREE: f64 = 0.15;

/// Shared-memory atomics of a launch: (instructions per work unit, counted per thread; the
/// share of their wavefronts that were bank conflicts), where it ran any.
/// None where the page lacks the metrics; a conflict share of None where there were none.
fn shared_atomics(raw: &RawLaunch, work: f64) -> Option<(f64, Option<f64>)> {
    let inst = raw.get("smsp__inst_executed_op_shared_atom.sum")?;
    let waves = raw.get("l1tex__data_pipe_lsu_wavefronts_mem_shared_op_atom.sum")?;
    let conflicts = raw.get("l1tex__data_bank_conflicts_pipe_lsu_mem_shared_op_atom.sum")?;
    Some((inst * 32.0 / work, (waves > 0.0).then(|| conflicts / waves)))
}

type Waits<'a> = Vec<(
    &'a CudaTime,
    (f64, Vec<(String, f64)>),
    Option<(f64, Option<f64>)>,
)>;

/// The table of where the profiled warps wait, for the launches with a raw page.
fn write_waits(s: &mut String, waits: &Waits<'_>) {
    if waits.is_empty() {
        return;
    }
    let _ = writeln!(
        s,
        "\nWhere the warps wait (the raw page of a second profiled launch): the cycles between \
         a warp's instructions, and the stall reasons that fill them (cycles per instruction).\n\n\
         | kernel | N | cycles between instructions | largest stalls | shared-memory atomics per {} | bank conflicts among their wavefronts |\n\
         | --- | --- | --- | --- | --- | --- |",
        waits.first().map_or("unit".into(), |(r, _, _)| unit_one(&r.unit))
    );
    for (r, (between, stalls), atomics) in waits {
        let top: Vec<String> = stalls
            .iter()
            .take(3)
            .map(|(reason, c)| format!("{reason} {c:.1}"))
            .collect();
        let _ = writeln!(
            s,
            "| {} | {} | {:.1} | {} | {} | {} |",
            cell(&r.kernel),
            fmt_n(r.n),
            between,
            top.join(", "),
            atomics.map_or("—".into(), |(a, _)| fmt_sig(a, 3)),
            atomics
                .and_then(|(_, c)| c)
                .map_or("—".into(), |c| format!("{:.0}%", 100.0 * c)),
        );
    }
}

/// The page, or None where the data holds no transcription profile.
pub fn page(data_dir: &Path) -> Result<Option<String>> {
    let ncu_dir = data_dir.join("ncu");
    let prof_dir = data_dir.join("profiles");
    let times = sorted_files(&prof_dir, |n| n.ends_with("-cuda-times.jsonl"));
    if times.is_empty() {
        return Ok(None);
    }
    let mut s = String::from(
        "# Counters behind the misses\n\n<!-- Generated by `cargo xtask report` from \
         report/data/ncu/ and report/data/profiles/; do not edit by hand. -->\n\n\
         [← the report's summary](README.md)\n\n\
         Nsight Compute reads no counters of a Vulkan dispatch (\"No kernels were profiled\", \
         `data/ncu/h100-ncu-collision-v3-probe.csv`). Each kernel that missed a target is \
         therefore transcribed to CUDA line by line, with the same data layout, thread shape \
         and memory operations (`report/profiles/transcriptions.cu`), and profiled with \
         `ncu --clock-control none` (one launch, after 3 warm-up calls). \
         `report/recipes/h100-profiles.sh` (and `h100-lj-profiles.sh` for Lennard-Jones) times \
         each transcription with CUDA events after 0.2 s of warm-up and, in the same device \
         call, its WGSL original with `atoms-bench sweep`: the counters speak for the WGSL \
         kernel where the two times agree (WGSL / CUDA within 1 ± 0.15; a row outside says \
         so). *Instructions per unit* are the executed SASS instructions of the profiled \
         launch times 32 lanes, per pair test, pair interaction or atom step. *What binds*: issue slots busy \
         ≥ 80% is instruction issue; else DRAM throughput ≥ 60% of peak is bandwidth; else, \
         where the raw page was read, a stall reason over half of the cycles between a \
         warp's instructions, or (none such, and loads not the largest) too few warps to \
         hide latency; else the latency of too few loads in flight. Rows marked *CUDA only* are the changes the \
         counters suggest (gravity-x4, update-position-atom-loads-first), a variant of the \
         compiled loop (collision-v3-unrolled: nvcc free to unroll), or variants that split a \
         kernel's cost (lj-v2-no-j-sums, lj-v2-shared-add), measured beside the original. The WGSL times of large per-atom points vary between sweeps on the same \
         card and build, by more than the noise inside a point: \
         [`archive/probes/README.md`](archive/probes/README.md) has those runs.\n\n",
    );
    for (name, path) in &times {
        let dev = name.trim_end_matches("-cuda-times.jsonl");
        let rows = cuda_times(path)?;
        // A sweep belongs to the longest call prefix it starts with (`h200-` and `h200-merged-`
        // are two calls).
        let owner = |file: &str| {
            times
                .iter()
                .map(|(t, _)| t.trim_end_matches("-cuda-times.jsonl"))
                .filter(|d| file.starts_with(&format!("{d}-")))
                .max_by_key(|d| d.len())
        };
        let sweeps: Vec<(String, Value)> = sorted_files(&prof_dir, |n| {
            n.ends_with("-beside-cuda.json") && owner(n) == Some(dev)
        })
        .into_iter()
        .filter_map(|(n, p)| {
            let t = std::fs::read_to_string(&p).ok()?;
            Some((n, serde_json::from_str(&t).ok()?))
        })
        .collect();
        let device = sweeps
            .first()
            .and_then(|(_, d)| d["adapter"]["name"].as_str())
            .unwrap_or(dev)
            .to_string();
        let _ = writeln!(
            s,
            "## {} (`data/profiles/{name}`)\n\n\
             | kernel | N | CUDA median | WGSL median, same call | WGSL / CUDA | DRAM throughput | \
             issue slots busy | achieved occupancy | instructions per unit | what binds |\n\
             | --- | --- | --- | --- | --- | --- | --- | --- | --- | --- |",
            cell(&device)
        );
        let names: Vec<&str> = rows.iter().map(|r| r.kernel.as_str()).collect();
        let mut waits = Vec::new();
        // ncu profiled the smallest N of each kernel that was timed.
        for r in &rows {
            let smallest = rows
                .iter()
                .filter(|o| o.kernel == r.kernel)
                .map(|o| o.n)
                .min()
                == Some(r.n);
            // The profiled launch's files: ncu's details page, and its raw page.
            let read = |page: &str| {
                let file = ncu_dir.join(format!("{dev}-ncu-{page}-{}.csv", r.kernel));
                smallest
                    .then(|| std::fs::read_to_string(file).ok())
                    .flatten()
            };
            let ncu = read("cuda").and_then(|t| Launch::parse(&t));
            let raw = read("raw").and_then(|t| RawLaunch::parse(&t));
            if let Some(raw) = &raw {
                waits.push((r, raw.clone_stalls(), shared_atomics(raw, r.work)));
            }
            let wgsl = wgsl_median(&sweeps, dev, &names, &r.kernel, r.n);
            let pct = |m: &str| {
                ncu.as_ref()
                    .and_then(|l| l.get(m))
                    .map_or("—".to_string(), |v| format!("{v:.1}%"))
            };
            let per_unit = ncu
                .as_ref()
                .and_then(|l| l.get("Executed Instructions"))
                .map_or("—".to_string(), |i| {
                    format!(
                        "{} per {}",
                        fmt_sig(i * 32.0 / r.work, 3),
                        unit_one(&r.unit)
                    )
                });
            let cuda_only = wgsl.is_none();
            let ratio = wgsl.map(|m| m / (r.median_us * 1e3));
            let disagree = ratio.is_some_and(|x| (x - 1.0).abs() > AGREE);
            let limit = ncu.as_ref().map_or("—".into(), |l| {
                let limit = binding_limit(l, raw.as_ref());
                if disagree {
                    format!("{limit}; the times disagree, so this is the transcription's limit, not the WGSL kernel's")
                } else {
                    limit
                }
            });
            let _ = writeln!(
                s,
                "| {}{} | {} | {} | {} | {} | {} | {} | {} | {} | {} |",
                cell(&r.kernel),
                if cuda_only { " (CUDA only)" } else { "" },
                fmt_n(r.n),
                fmt_time_ns(r.median_us * 1e3),
                wgsl.map_or("—".into(), fmt_time_ns),
                ratio.map_or("—".into(), |x| format!("{x:.2}")),
                pct("DRAM Throughput"),
                pct("Issue Slots Busy"),
                pct("Achieved Occupancy"),
                per_unit,
                cell(&limit),
            );
        }
        write_waits(&mut s, &waits);
        let sass =
            std::fs::read_to_string(prof_dir.join(format!("{dev}-transcriptions.sass"))).ok();
        let wgsl = |k: &str, n| wgsl_median(&sweeps, dev, &names, k, n);
        if let Some(p) = lj::why_v2_loses(&rows, &waits, wgsl, sass.as_deref()) {
            let _ = write!(s, "\n{p}");
        }
        let files: Vec<&str> = sweeps.iter().map(|(n, _)| n.as_str()).collect();
        let _ = writeln!(
            s,
            "\nWGSL times from {} (same call).\n",
            files
                .iter()
                .map(|f| format!("`data/profiles/{f}`"))
                .collect::<Vec<_>>()
                .join(", ")
        );
    }
    Ok(Some(s))
}

#[cfg(test)]
mod tests {
    use super::*;

    const CSV: &str = "==PROF== Connected\n\
        \"ID\",\"Kernel Name\",\"Section Name\",\"Metric Name\",\"Metric Unit\",\"Metric Value\"\n\
        \"0\",\"gravity(float *)\",\"SOL\",\"DRAM Throughput\",\"%\",\"46.93\"\n\
        \"0\",\"gravity(float *)\",\"SOL\",\"Duration\",\"ns\",\"47,616\"\n\
        \"0\",\"gravity(float *)\",\"Sched\",\"Issue Slots Busy\",\"%\",\"19.01\"\n\
        \"0\",\"gravity(float *)\",\"Warp\",\"Eligible Warps Per Scheduler\",\"warp\",\"0.25\"\n";

    #[test]
    fn ncu_csv_values_with_thousands_separators_parse() {
        let l = Launch::parse(CSV).unwrap();
        assert_eq!(l.kernel_name, "gravity(float *)");
        assert_eq!(l.get("Duration"), Some(47616.0));
        assert_eq!(l.get("DRAM Throughput"), Some(46.93));
        assert!(
            binding_limit(&l, None).starts_with("memory latency"),
            "{}",
            binding_limit(&l, None)
        );
    }

    #[test]
    fn the_limit_follows_issue_then_dram() {
        let issue = CSV.replace("\"19.01\"", "\"98.2\"");
        assert!(
            binding_limit(&Launch::parse(&issue).unwrap(), None).starts_with("instruction issue")
        );
        let dram = CSV.replace("\"46.93\"", "\"74.8\"");
        assert!(binding_limit(&Launch::parse(&dram).unwrap(), None).starts_with("DRAM bandwidth"));
        assert!(Launch::parse("no csv here").is_none());
        assert_eq!(unit_one("pair-tests"), "pair test");
        assert_eq!(unit_one("vec4-copies"), "vec4 copy");
    }

    const RAW: &str = "==PROF== Connected\n\
        \"ID\",\"Kernel Name\",\"smsp__average_warp_latency_per_inst_issued.ratio\",\
        \"smsp__average_warps_issue_stalled_selected_per_issue_active.ratio\",\
        \"smsp__average_warps_issue_stalled_short_scoreboard_per_issue_active.ratio\",\
        \"smsp__average_warps_issue_stalled_wait_per_issue_active.ratio\",\
        \"smsp__inst_executed_op_shared_atom.sum\",\
        \"l1tex__data_pipe_lsu_wavefronts_mem_shared_op_atom.sum\",\
        \"l1tex__data_bank_conflicts_pipe_lsu_mem_shared_op_atom.sum\"\n\
        \"\",\"\",\"\",\"\",\"\",\"\",\"inst\",\"\",\"\"\n\
        \"0\",\"lj_v2\",\"40.11\",\"1.00\",\"32.44\",\"2.29\",\"201,769,696\",\"1,000\",\"390\"\n";

    #[test]
    fn the_raw_page_names_the_stall_that_binds() {
        let raw = RawLaunch::parse(RAW).unwrap();
        let stalls = raw.stalls();
        assert_eq!(stalls[0].0, "short_scoreboard");
        assert!(stalls.iter().all(|(r, _)| r != "selected"), "{stalls:?}");
        let (per_unit, conflicts) = shared_atomics(&raw, 201_769_696.0 * 32.0 / 3.0).unwrap();
        assert!((per_unit - 3.0).abs() < 1e-9 && (conflicts.unwrap() - 0.39).abs() < 1e-9);
        // Neither issue- nor DRAM-bound: the stall that takes most cycles binds.
        let l = Launch::parse(CSV).unwrap();
        let limit = binding_limit(&l, Some(&raw));
        assert!(
            limit.starts_with("waiting on the result of a shared-memory"),
            "{limit}"
        );
        // No stall over half the cycles: too few warps to hide ordinary latencies.
        let spread = RAW.replace("\"32.44\"", "\"12.0\"");
        let limit = binding_limit(&l, RawLaunch::parse(&spread).as_ref());
        assert!(limit.starts_with("latency with too few warps"), "{limit}");
        // Unless the largest is a wait on loads: then the loads in flight are too few.
        let loads = spread.replace("short_scoreboard", "long_scoreboard");
        let limit = binding_limit(&l, RawLaunch::parse(&loads).as_ref());
        assert!(limit.starts_with("memory latency"), "{limit}");
    }

    fn sweep(kernel: &str, median_ns: f64) -> Value {
        serde_json::json!({"points": [{"kernel": kernel, "n_atoms": 64, "status": "ok",
            "shader_checks": "unchecked", "timing": {"median_ns": median_ns}}]})
    }

    #[test]
    fn a_sweep_named_for_a_transcription_stands_beside_it_alone() {
        let sweeps = vec![
            (
                "d-collision-v3-beside-cuda.json".to_string(),
                sweep("collision-v3", 1.0),
            ),
            (
                "d-collision-v3-merged-beside-cuda.json".to_string(),
                sweep("collision-v3", 2.0),
            ),
            (
                "d-per-atom-beside-cuda.json".to_string(),
                sweep("gravity", 3.0),
            ),
        ];
        let names = [
            "collision-v3",
            "collision-v3-merged",
            "gravity",
            "gravity-x4",
        ];
        let at = |t: &str| wgsl_median(&sweeps, "d", &names, t, 64);
        assert_eq!(at("collision-v3"), Some(1.0));
        assert_eq!(at("collision-v3-merged"), Some(2.0));
        assert_eq!(at("gravity"), Some(3.0));
        // A variant with no sweep of its own has no WGSL twin.
        assert_eq!(at("gravity-x4"), None);
    }
}
