//! Peers (issue 14): programs outside atoms-bench that compute the same thing on the same card,
//! timed in the same device call as a sweep (`report/recipes/h100-one-call.sh`). Only ratios
//! are reported: a peer's time and the project's time at equal N, both from one machine in one
//! run. A peer with no sweep of its run is listed, without a ratio.
//!
//! A peer document (`report/data/peers/*.json`) is written by a script of `report/peers/`; its
//! points carry N, the peer's launch and build, and the median time of one call.

use std::fmt::Write as _;

use anyhow::{bail, Context, Result};
use serde::Deserialize;

use atoms_bench::bench::results::{Document as SweepDoc, Status};
use atoms_bench::kernels::KernelId;

use crate::stats::{cell, fmt_n, fmt_ratio, fmt_sci, fmt_time_ns};

/// The subdirectory of the data directory that holds peer documents.
pub const PEERS_DIR: &str = "peers";

/// How long after a sweep's last write a peer may have started and still count as the same
/// device call (one call runs at most ten minutes).
const SAME_RUN_S: i64 = 30 * 60;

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
    pub points: Vec<PeerPoint>,
}

#[derive(Debug, Clone, Deserialize)]
pub struct PeerPoint {
    pub n_atoms: u64,
    /// Threads per block.
    pub block: u32,
    /// The build: `default` or the compiler flags.
    pub flags: String,
    pub median_s: f64,
    pub calls: u64,
}

/// Parses a peer document; `file` names it in errors.
pub fn parse(file: &str, bytes: &[u8]) -> Result<PeerDoc> {
    let doc: PeerDoc = serde_json::from_slice(bytes)
        .with_context(|| format!("{file}: does not match the peer document format"))?;
    for (i, p) in doc.points.iter().enumerate() {
        if !(p.median_s.is_finite() && p.median_s > 0.0) || p.n_atoms < 2 {
            bail!(
                "{file}: points[{i}] has median_s {} at n_atoms {}: a peer point needs a \
                 positive time and at least 2 atoms",
                p.median_s,
                p.n_atoms
            );
        }
    }
    seconds_of(&doc.created_utc).with_context(|| format!("{file}: field `created_utc`"))?;
    Ok(doc)
}

/// Seconds since 1970 of a `YYYY-MM-DDTHH:MM:SSZ` time.
fn seconds_of(t: &str) -> Result<i64> {
    let b = t.as_bytes();
    let num = |r: std::ops::Range<usize>| -> Result<i64> {
        t.get(r)
            .and_then(|s| s.parse::<i64>().ok())
            .with_context(|| format!("`{t}` is not a time of the form YYYY-MM-DDTHH:MM:SSZ"))
    };
    if b.len() != 20 || b[4] != b'-' || b[7] != b'-' || b[10] != b'T' || b[19] != b'Z' {
        bail!("`{t}` is not a time of the form YYYY-MM-DDTHH:MM:SSZ");
    }
    let (y, m, d) = (num(0..4)?, num(5..7)?, num(8..10)?);
    let (hh, mm, ss) = (num(11..13)?, num(14..16)?, num(17..19)?);
    // Days from the civil date (proleptic Gregorian), March-based years.
    let y = if m <= 2 { y - 1 } else { y };
    let era = y.div_euclid(400);
    let yoe = y - era * 400;
    let doy = (153 * ((m + 9) % 12) + 2) / 5 + d - 1;
    let doe = yoe * 365 + yoe / 4 - yoe / 100 + doy;
    let days = era * 146_097 + doe - 719_468;
    Ok(days * 86_400 + hh * 3600 + mm * 60 + ss)
}

/// The sweep of the same device call: same host and card, written at most `SAME_RUN_S` before
/// the peer started (or while it ran). The latest such sweep with `kernel` points wins.
fn same_run<'a>(
    sweeps: &[(&'a str, &'a SweepDoc)],
    peer: &PeerDoc,
    kernel: KernelId,
) -> Option<(&'a str, &'a SweepDoc)> {
    let t = seconds_of(&peer.created_utc).ok()?;
    sweeps
        .iter()
        .copied()
        .filter(|(_, d)| {
            d.host.hostname == peer.hostname
                && d.adapter.name == peer.device
                && d.points.iter().any(|p| p.kernel == kernel.name())
        })
        .filter_map(|(f, d)| {
            let start = seconds_of(&d.created_utc).ok()?;
            let end = seconds_of(&d.updated_utc).ok()?;
            (t >= start && t <= end + SAME_RUN_S).then_some((end, f, d))
        })
        .max_by_key(|(end, _, _)| *end)
        .map(|(_, f, d)| (f, d))
}

/// The project's fastest ok `kernel` point at `n` in `doc`: (median ns, workgroup, checks).
fn fastest(doc: &SweepDoc, kernel: KernelId, n: u64) -> Option<(f64, u32, &str)> {
    doc.points
        .iter()
        .filter(|p| p.kernel == kernel.name() && p.n_atoms == n)
        .filter(|p| p.status == Status::Ok)
        .filter_map(|p| {
            let m = p.timing.as_ref()?.median_ns;
            (m > 0.0).then_some((m, p.workgroup, p.shader_checks.as_str()))
        })
        .min_by(|a, b| a.0.total_cmp(&b.0))
}

/// The kernel of the project that each peer is set against.
fn counterpart(peer: &str) -> Option<KernelId> {
    match peer {
        "cupy-lj-allpairs" => Some(KernelId::LjV1),
        _ => None,
    }
}

/// The peers section of the LJ page, each peer set against the sweeps of its run; nothing
/// when there are no peer documents.
pub fn write_section(s: &mut String, peers: &[(&str, &PeerDoc)], sweeps: &[(&str, &SweepDoc)]) {
    if peers.is_empty() {
        return;
    }
    s.push_str("### Against peers, on the same card in the same run\n\n");
    s.push_str(
        "A peer is a program outside atoms-bench that computes the same forces, timed in the \
         same device call as a sweep. Only the ratio of the two times at equal N is given: \
         `peer / atoms-bench` above 1 means atoms-bench is faster. Each side is at its fastest \
         measured launch (the peer's block size, the project's workgroup and shader checks).\n\n",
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
        let Some(kernel) = counterpart(&peer.peer) else {
            let _ = writeln!(
                s,
                "No kernel of atoms-bench is set against this peer, so no ratio is given.\n"
            );
            continue;
        };
        let Some((sweep_file, sweep)) = same_run(sweeps, peer, kernel) else {
            let _ = writeln!(
                s,
                "No sweep with `{}` points comes from the same run (same host and card, \
                 written within {} minutes before the peer started), so no ratio is given.\n",
                kernel.name(),
                SAME_RUN_S / 60
            );
            continue;
        };
        let _ = writeln!(
            s,
            "Set against `{}` of `{sweep_file}`.\n\n| N | peer build | peer block | peer time | \
             interactions/s | `{}` time | workgroup, checks | peer / atoms-bench |\n\
             |---|---|---|---|---|---|---|---|",
            kernel.name(),
            kernel.name()
        );
        let mut keys: Vec<(u64, &str)> = peer
            .points
            .iter()
            .map(|p| (p.n_atoms, p.flags.as_str()))
            .collect();
        keys.sort();
        keys.dedup();
        for (n, flags) in keys {
            let best = peer
                .points
                .iter()
                .filter(|p| p.n_atoms == n && p.flags == flags)
                .min_by(|a, b| a.median_s.total_cmp(&b.median_s))
                .expect("a key comes from a point");
            let peer_ns = best.median_s * 1e9;
            let rate = (n * (n - 1)) as f64 / best.median_s;
            let (ours, ratio) = match fastest(sweep, kernel, n) {
                Some((m, wg, checks)) => (
                    format!("{} | {wg}, {checks}", fmt_time_ns(m)),
                    fmt_ratio(peer_ns / m),
                ),
                None => ("not measured | —".into(), "—".into()),
            };
            let _ = writeln!(
                s,
                "| {} | {} | {} | {} ({} calls) | {} | {ours} | {ratio} |",
                fmt_n(n),
                cell(flags),
                best.block,
                fmt_time_ns(peer_ns),
                best.calls,
                fmt_sci(rate)
            );
        }
        s.push('\n');
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn times_are_read_as_seconds_since_1970() {
        assert_eq!(seconds_of("1970-01-01T00:00:00Z").unwrap(), 0);
        assert_eq!(seconds_of("2000-03-01T00:00:00Z").unwrap(), 951_868_800);
        assert_eq!(
            seconds_of("2026-12-14T05:49:36Z").unwrap()
                - seconds_of("2026-12-14T05:48:27Z").unwrap(),
            69
        );
        assert!(seconds_of("2026-12-14 05:49:36").is_err());
    }

    #[test]
    fn a_peer_point_without_a_positive_time_is_refused() {
        let doc = br#"{"peer":"p","created_utc":"2026-12-14T05:48:27Z","hostname":"vm",
            "device":"d","points":[{"n_atoms":1024,"block":128,"flags":"default",
            "median_s":0.0,"calls":5}]}"#;
        let e = format!("{:#}", parse("peers/p.json", doc).unwrap_err());
        assert!(e.contains("peers/p.json") && e.contains("points[0]"), "{e}");
    }
}
