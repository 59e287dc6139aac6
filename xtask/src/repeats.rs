//! Repeated processes of one sweep. `repeats/NAME-rK.json` holds round K of the sweep whose
//! first round is `NAME.json` (`report/recipes/lavapipe.sh` writes them). The report pools the
//! rounds into the first round's points, so that a verdict rests on several processes: on
//! lavapipe the same point differs between processes by far more than the noise within one.

use std::collections::BTreeMap;

use anyhow::{bail, Result};

use crate::stats;
use atoms_bench::bench::results::{Document as SweepDoc, Tool};

/// The subdirectory of the data directory that holds the later rounds.
pub const REPEATS_DIR: &str = "repeats";

/// The later rounds pooled into one sweep file.
#[derive(Debug, Clone, Default)]
pub struct Rounds {
    /// The round files (`repeats/NAME-rK.json`) and the code that measured each.
    pub files: Vec<(String, Tool)>,
    /// Per point id: the median of each process where the point was ok (the first round and
    /// at least one later round), the first round's first.
    pub medians: BTreeMap<String, Vec<f64>>,
    /// Per point id: the relative noise of the median within each of those processes.
    pub within: BTreeMap<String, Vec<f64>>,
}

impl Rounds {
    /// How many processes measured the file's points (1 without rounds).
    pub fn processes(&self) -> usize {
        self.files.len() + 1
    }
}

/// `lavapipe-lj-r2.json` → (`lavapipe-lj.json`, 2).
pub fn base_of(repeat: &str) -> Option<(String, u32)> {
    let stem = repeat.strip_suffix(".json")?;
    let (base, k) = stem.rsplit_once("-r")?;
    let k: u32 = k.parse().ok().filter(|k| *k >= 2)?;
    Some((format!("{base}.json"), k))
}

/// The command line without the output file, which differs between rounds by design.
fn command_without_out(doc: &SweepDoc) -> Vec<String> {
    let mut out = Vec::new();
    let mut skip = false;
    for a in &doc.command_line {
        if skip {
            skip = false;
            continue;
        }
        if a == "--out" {
            skip = true;
            continue;
        }
        if a.starts_with("--out=") {
            continue;
        }
        out.push(a.clone());
    }
    out
}

/// A build as an error names it: its commit, and "(dirty)" for a modified tree.
fn build(tool: &atoms_bench::bench::results::Tool) -> String {
    let commit = tool.git_commit.as_deref().unwrap_or("an unrecorded commit");
    let dirty = if tool.git_dirty == Some(true) {
        " (dirty)"
    } else {
        ""
    };
    format!("{commit}{dirty}")
}

/// Pools the rounds (`(file, doc)`, in round order) into `base`: each point ok in the first
/// round and in every later round that has it (at least one) takes the median of its process
/// medians as its median, all processes' samples as its
/// samples, and as its relative noise the larger of the noise within the processes and the
/// spread between them (the standard error of a median of K values, 1.2533 sd / sqrt K, with
/// sd the 1.4826·MAD of the log medians). A round of another adapter, command or build (commit
/// and dirty state) is an error that names it.
pub fn pool(
    base_file: &str,
    base: &mut SweepDoc,
    rounds: Vec<(String, SweepDoc)>,
) -> Result<Rounds> {
    let mut out = Rounds::default();
    for (file, doc) in &rounds {
        if doc.adapter.name != base.adapter.name || doc.adapter.backend != base.adapter.backend {
            bail!(
                "{file}: measured on {} ({}), but {base_file}, whose round it is, on {} ({})",
                doc.adapter.name,
                doc.adapter.backend,
                base.adapter.name,
                base.adapter.backend
            );
        }
        if command_without_out(doc) != command_without_out(base) {
            bail!(
                "{file}: its command `{}` is not the command of {base_file} (`{}`) but for --out",
                doc.command_line.join(" "),
                base.command_line.join(" ")
            );
        }
        if (&doc.tool.git_commit, doc.tool.git_dirty)
            != (&base.tool.git_commit, base.tool.git_dirty)
        {
            bail!(
                "{file}: built from {}, but {base_file}, whose round it is, from {}: rounds of \
                 one sweep must come from one build",
                build(&doc.tool),
                build(&base.tool)
            );
        }
        out.files.push((file.clone(), doc.tool.clone()));
    }
    for p in base.points.iter_mut() {
        let Some(t) = p.timing.as_mut() else { continue };
        if !p.status.is_timed() {
            continue;
        }
        let mut medians = vec![t.median_ns];
        let mut within = vec![t.rel_noise];
        let mut samples = t.samples_ns.clone();
        let mut min_ns = t.min_ns;
        let mut unsteady = false;
        for (_, doc) in &rounds {
            // A round cut short (a device call that ran out) lacks its last points: those pool
            // over the rounds that have them. A point a round has but did not measure ok there
            // (unstable, failed) is not pooled at all, lest the quiet processes speak for it.
            let Some(q) = doc.points.iter().find(|q| q.id == p.id) else {
                continue;
            };
            let Some(qt) = q.timing.as_ref().filter(|_| q.status.is_timed()) else {
                unsteady = true;
                break;
            };
            medians.push(qt.median_ns);
            within.push(qt.rel_noise);
            samples.extend_from_slice(&qt.samples_ns);
            min_ns = min_ns.min(qt.min_ns);
        }
        if unsteady {
            continue;
        }
        if medians.len() < 2 {
            continue;
        }
        let k = medians.len() as f64;
        let Some(median) = stats::median(&medians) else {
            continue;
        };
        // Robust like the rest of the statistics: one process slowed by something beside it
        // moves neither the median of the medians nor the MAD of their logs.
        let logs: Vec<f64> = medians.iter().map(|m| m.ln()).collect();
        let sd = stats::MAD_TO_SIGMA * stats::mad(&logs).unwrap_or(0.0);
        let between = 1.2533 * sd / k.sqrt();
        let within_rms = (within
            .iter()
            .filter(|w| w.is_finite())
            .map(|w| w * w)
            .sum::<f64>()
            / k)
            .sqrt()
            / k.sqrt();
        t.median_ns = median;
        t.min_ns = min_ns;
        t.mad_ns = stats::mad(&samples).unwrap_or(t.mad_ns);
        t.n_samples = samples.len();
        t.samples_ns = samples;
        t.rel_noise = between.max(within_rms);
        if let Some(w) = p.work.as_mut() {
            w.per_s = w.per_call / (median * 1e-9);
        }
        out.medians.insert(p.id.clone(), medians);
        out.within.insert(p.id.clone(), within);
    }
    Ok(out)
}

/// One sentence on how far processes disagree against the noise within each: the median and
/// the largest spread of the process medians (largest over smallest, minus one), and the
/// median noise within a process.
pub fn drift_sentence(r: &Rounds) -> Option<String> {
    let spreads: Vec<f64> = r
        .medians
        .values()
        .filter_map(|m| {
            let lo = m.iter().copied().fold(f64::INFINITY, f64::min);
            let hi = m.iter().copied().fold(0.0f64, f64::max);
            (lo > 0.0).then(|| hi / lo - 1.0)
        })
        .collect();
    let within: Vec<f64> = r
        .within
        .values()
        .flatten()
        .copied()
        .filter(|w| w.is_finite())
        .collect();
    let (Some(med), Some(w)) = (stats::median(&spreads), stats::median(&within)) else {
        return None;
    };
    let max = spreads.iter().copied().fold(0.0f64, f64::max);
    let fewer = if r.medians.values().any(|m| m.len() < r.processes()) {
        " (fewer for the points a round cut short lacks)"
    } else {
        ""
    };
    Some(format!(
        "over its {} processes{fewer}, the medians of one point differ by {} (median over {} points; \
         at most {}), against a median noise of the median of {} within one process",
        r.processes(),
        stats::fmt_pct(med),
        spreads.len(),
        stats::fmt_pct(max),
        stats::fmt_pct(w)
    ))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn rounds_are_named_after_their_base() {
        assert_eq!(
            base_of("lavapipe-lj-r2.json"),
            Some(("lavapipe-lj.json".into(), 2))
        );
        assert_eq!(
            base_of("lavapipe-grid-gas-r3.json"),
            Some(("lavapipe-grid-gas.json".into(), 3))
        );
        assert_eq!(base_of("lavapipe-lj.json"), None);
        assert_eq!(base_of("lavapipe-lj-r1.json"), None);
        assert_eq!(base_of("lavapipe-lj-rx.json"), None);
    }
}
