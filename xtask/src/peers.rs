//! Peers (issue 14): programs outside atoms-bench that compute the same thing on the same card,
//! run in the same device call as atoms-bench. Only ratios are reported, of two times (or two
//! rates) measured on one machine in one call: a peer document names the atoms-bench documents
//! of its call (`beside`, set by the recipe), and the report sets it against those alone. A
//! peer that names none, or names documents the data lacks, is listed without a ratio.
//!
//! A peer document (`report/data/peers/*.json`) is written by a script of `report/peers/`. Its
//! points carry N and the median time of one call, and either the launch and build of an
//! all-pairs force call (set against the fastest all-pairs lj-v1 point of a sweep) or the steps
//! of a call of whole steps (set against run documents at the same N).

use std::fmt::Write as _;

use anyhow::{bail, Context, Result};
use serde::Deserialize;

use atoms_bench::bench::results::Document as SweepDoc;
use atoms_bench::kernels::KernelId;

use crate::stats::{cell, fmt_n, fmt_ratio, fmt_sci, fmt_time_ns};

/// The subdirectory of the data directory that holds peer documents.
pub const PEERS_DIR: &str = "peers";

/// A peer document, as `report/peers/*.py` writes it.
#[derive(Debug, Clone, Deserialize)]
pub struct PeerDoc {
    /// The peer's name (`cupy-lj-allpairs`).
    pub peer: String,
    pub created_utc: String,
    pub hostname: String,
    /// The card, as the peer's runtime names it.
    pub device: String,
    /// One line on what the peer computes.
    #[serde(default)]
    pub about: String,
    /// The atoms-bench documents of the same device call, as the report names them
    /// (`h100-lj.json`, `runs/h100-run-liquid-32k.json`).
    #[serde(default)]
    pub beside: Vec<String>,
    pub points: Vec<PeerPoint>,
}

#[derive(Debug, Clone, Deserialize)]
pub struct PeerPoint {
    pub n_atoms: u64,
    /// Absent where the size failed (`error` then says why).
    #[serde(default)]
    pub median_s: Option<f64>,
    #[serde(default)]
    pub calls: u64,
    /// An all-pairs force call: threads per block, and the build (`default` or the flags).
    #[serde(default)]
    pub block: Option<u32>,
    #[serde(default)]
    pub flags: Option<String>,
    /// A call of whole steps: how many, and the neighbour-list format where the peer has one.
    #[serde(default)]
    pub steps_per_call: Option<u32>,
    #[serde(default)]
    pub neighbour_format: Option<String>,
    #[serde(default)]
    pub error: Option<String>,
}

impl PeerPoint {
    /// The build or setting that tells this point apart from others at its N.
    fn setting(&self) -> String {
        let parts: Vec<String> = [
            self.flags.clone(),
            self.block.map(|b| format!("block {b}")),
            self.neighbour_format
                .as_ref()
                .map(|f| format!("{f} neighbour list")),
        ]
        .into_iter()
        .flatten()
        .collect();
        if parts.is_empty() {
            "—".into()
        } else {
            parts.join(", ")
        }
    }
}

/// Parses a peer document; `file` names it in errors.
pub fn parse(file: &str, bytes: &[u8]) -> Result<PeerDoc> {
    let doc: PeerDoc = serde_json::from_slice(bytes)
        .with_context(|| format!("{file}: does not match the peer document format"))?;
    for (i, p) in doc.points.iter().enumerate() {
        let timed = p.median_s.is_some_and(|m| m.is_finite() && m > 0.0);
        if p.n_atoms < 2 || (!timed && p.error.is_none()) {
            bail!(
                "{file}: points[{i}] (n_atoms {}) needs at least 2 atoms and a positive \
                 `median_s`, or an `error`",
                p.n_atoms
            );
        }
    }
    Ok(doc)
}

/// The kernels of atoms-bench that an all-pairs peer is set against: one thread per atom over
/// all N(N − 1) interactions, as the peer.
const ALL_PAIRS: [KernelId; 2] = [KernelId::LjV1, KernelId::LjV1x2];

/// The fastest ok point of `ALL_PAIRS` at `n` in `doc`: (median ns, its kernel and launch).
fn fastest(doc: &SweepDoc, n: u64) -> Option<(f64, String)> {
    doc.points
        .iter()
        .filter(|p| p.n_atoms == n && p.status.is_timed())
        .filter(|p| ALL_PAIRS.iter().any(|k| k.name() == p.kernel))
        .filter_map(|p| {
            let m = p.timing.as_ref()?.median_ns;
            let what = format!("{} wg={} {}", p.kernel, p.workgroup, p.shader_checks);
            (m > 0.0).then_some((m, what))
        })
        .min_by(|a, b| a.0.total_cmp(&b.0))
}

/// A run document of atoms-bench as a peer of whole steps needs it.
pub struct RunRate<'a> {
    pub file: &'a str,
    /// The adapter's name and the host's, to check that the run shared the peer's card.
    pub device: &'a str,
    pub hostname: &'a str,
    pub n_atoms: u64,
    pub atom_steps_per_s: f64,
    pub force_kernel: &'a str,
}

/// The peers section of the LJ page, each peer set against the documents of its call; nothing
/// when there are no peer documents.
pub fn write_section(
    s: &mut String,
    peers: &[(&str, &PeerDoc)],
    sweeps: &[(&str, &SweepDoc)],
    runs: &[RunRate],
) {
    if peers.is_empty() {
        return;
    }
    s.push_str("### Against peers, on the same card in the same call\n\n");
    s.push_str(
        "A peer is a program outside atoms-bench that computes the same thing, run in the same \
         device call as the atoms-bench documents it names. Only ratios are given: \
         `peer / atoms-bench` is the peer's time over atoms-bench's for the same work, so above \
         1 atoms-bench is faster. An all-pairs peer is set against the fastest lj-v1 or \
         lj-v1-x2 point at its N; a peer of whole steps against each run of its N. The peer times \
         with its own runtime's events or clock, atoms-bench with GPU timestamps (sweeps) or the \
         wall time of the steps (runs).\n\n",
    );
    for &(file, peer) in peers {
        let _ = writeln!(
            s,
            "**`{}`** (`{}`, {}, {}): {}\n",
            cell(&peer.peer),
            file,
            cell(&peer.device),
            peer.created_utc,
            cell(&peer.about)
        );
        let named: Vec<&str> = peer.beside.iter().map(String::as_str).collect();
        let same_card = |device: &str, host: &str| device == peer.device && host == peer.hostname;
        let beside_sweeps: Vec<&(&str, &SweepDoc)> = sweeps
            .iter()
            .filter(|(f, d)| named.contains(f) && same_card(&d.adapter.name, &d.host.hostname))
            .collect();
        let beside_runs: Vec<&RunRate> = runs
            .iter()
            .filter(|r| named.contains(&r.file) && same_card(r.device, r.hostname))
            .collect();
        if beside_sweeps.is_empty() && beside_runs.is_empty() {
            let why = if named.is_empty() {
                "it names no atoms-bench document of its call".to_string()
            } else {
                format!(
                    "the data has none of the documents it names ({}) from its card and host",
                    named.join(", ")
                )
            };
            let _ = writeln!(s, "No ratio: {why}.\n");
            continue;
        }
        s.push_str(
            "| N | peer setting | peer time per call | atoms-bench | its time per call | \
             peer / atoms-bench |\n|---|---|---|---|---|---|\n",
        );
        for p in &peer.points {
            let Some(median_s) = p.median_s else {
                let _ = writeln!(
                    s,
                    "| {} | {} | failed: {} | — | — | — |",
                    fmt_n(p.n_atoms),
                    cell(&p.setting()),
                    cell(p.error.as_deref().unwrap_or("no time"))
                );
                continue;
            };
            let peer_ns = median_s * 1e9;
            let head = format!(
                "| {} | {} | {} ({} calls) |",
                fmt_n(p.n_atoms),
                cell(&p.setting()),
                fmt_time_ns(peer_ns),
                p.calls
            );
            match p.steps_per_call {
                // Whole steps: the rates of the runs at this N, per step.
                Some(k) => {
                    let peer_rate = (p.n_atoms * k as u64) as f64 / median_s;
                    let mut any = false;
                    for r in beside_runs.iter().filter(|r| r.n_atoms == p.n_atoms) {
                        any = true;
                        let rate = r.atom_steps_per_s;
                        let ours_ns = (p.n_atoms * k as u64) as f64 / rate * 1e9;
                        let _ = writeln!(
                            s,
                            "{head} `{}` ({}, {} atom-steps/s against {}) | {} | {} |",
                            r.file,
                            r.force_kernel,
                            fmt_sci(rate),
                            fmt_sci(peer_rate),
                            fmt_time_ns(ours_ns),
                            fmt_ratio(peer_ns / ours_ns)
                        );
                    }
                    if !any {
                        let _ = writeln!(s, "{head} no run of this N | — | — |");
                    }
                }
                None => match beside_sweeps
                    .iter()
                    .filter_map(|(f, d)| Some((f, fastest(d, p.n_atoms)?)))
                    .min_by(|a, b| a.1 .0.total_cmp(&b.1 .0))
                {
                    Some((f, (m, what))) => {
                        let _ = writeln!(
                            s,
                            "{head} {what} (`{f}`) | {} | {} |",
                            fmt_time_ns(m),
                            fmt_ratio(peer_ns / m)
                        );
                    }
                    None => {
                        let _ = writeln!(s, "{head} no lj-v1 point of this N | — | — |");
                    }
                },
            }
        }
        s.push('\n');
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_peer_point_without_a_time_or_an_error_is_refused() {
        let doc = br#"{"peer":"p","created_utc":"2026-12-14T05:48:27Z","hostname":"vm",
            "device":"d","points":[{"n_atoms":1024,"block":128,"flags":"default",
            "median_s":0.0,"calls":5}]}"#;
        let e = format!("{:#}", parse("peers/p.json", doc).unwrap_err());
        assert!(e.contains("peers/p.json") && e.contains("points[0]"), "{e}");
        let failed = br#"{"peer":"p","created_utc":"t","hostname":"vm","device":"d",
            "points":[{"n_atoms":1048576,"error":"out of memory"}]}"#;
        assert!(parse("peers/p.json", failed).is_ok());
    }
}
