//! The performance targets of issues 3, 5, 7 and 14, measured against the data: one table, with
//! the sweep's own overhead at the largest N per kernel (issue 3) below it. Throughput targets
//! are set for the H100 and held to the H200 (the same chip): other devices show their figure
//! without a verdict, and a target with no H100 or H200 data says so.

use std::collections::BTreeMap;
use std::fmt::Write as _;

use crate::collision::{compare, n_list, Verdict};
use crate::data::{FamilyId, KernelId};
use crate::grid;
use crate::lj;
use crate::model::{standings, Machine, Report, Row, AUTO_FAMILY};
use crate::stats::{cell, fmt_n, fmt_pct, fmt_ratio, fmt_sci};

mod grid_rows;
mod overhead;

use grid_rows::*;
use overhead::*;

/// collision-v3 in a trusted (unchecked) module: about 70% of the FP32 issue ceiling of the
/// H100 for a 9-instruction pair test (issue 14).
const COLLISION: &str = FamilyId::Collision.name();
pub const V3_TARGET: f64 = 3.0e12;
/// The checked module against the unchecked one, at the same N (issue 14).
pub const V3_CHECKED_RATIO_TARGET: f64 = 0.9;
/// Whole velocity-Verlet steps of the in.lj-sized liquid, atom-steps/s (issue 14).
pub const LIQUID_32K_TARGET: f64 = 3e8;
pub const LIQUID_32K_N: u64 = 32_000;
/// Per-atom kernels against the copy bandwidth measured in the same sweep (issue 14).
pub const PER_ATOM_BANDWIDTH_TARGET: f64 = 0.8;
pub const V3_TARGET_MIN_N: u64 = 1 << 18;
pub const V3_VS_V1_MIN_N: u64 = 4096;
pub const OVERHEAD_TARGET: f64 = 0.10;

struct Line {
    target: String,
    device: String,
    measured: String,
    verdict: String,
}

impl Line {
    fn new(target: &str, device: &str, measured: String, verdict: String) -> Line {
        Line {
            target: target.into(),
            device: device.into(),
            measured,
            verdict,
        }
    }
}

fn throughput_verdict(m: &Machine, value: f64, target: f64) -> String {
    if !m.is_target_card() {
        "— (an H100 target)".into()
    } else if value >= target {
        format!("met ({} of the target)", fmt_pct(value / target))
    } else {
        format!("**missed** ({} of the target)", fmt_pct(value / target))
    }
}

/// The verdict of an H100 target that is met or not; other devices get none.
fn h100_verdict(m: &Machine, met: bool) -> String {
    match (m.is_target_card(), met) {
        (false, _) => "— (an H100 target)".into(),
        (true, true) => "met".into(),
        (true, false) => "**missed**".into(),
    }
}

fn no_h100(lines: &mut Vec<Line>, report: &Report, target: &str, from: usize, what: &str) {
    let has_h100 = lines[from..].iter().any(|l| {
        report
            .machines
            .iter()
            .any(|m| m.is_target_card() && m.label == l.device)
    });
    if !has_h100 {
        lines.push(Line {
            target: target.into(),
            device: "H100".into(),
            measured: format!("not measured: no H100 or H200 data with {what} yet"),
            verdict: "—".into(),
        });
    }
}

fn best_rate<'r, 'a>(rows: impl Iterator<Item = &'r Row<'a>>) -> Option<&'r Row<'a>>
where
    'a: 'r,
{
    rows.filter(|r| r.ok && r.per_s.is_some())
        .fold(None, |b: Option<&Row>, r| match b {
            Some(b) if b.per_s >= r.per_s => Some(b),
            _ => Some(r),
        })
}

fn at(r: &Row) -> String {
    let by_auto = if r.point.id.starts_with("auto/") {
        ", chosen by auto"
    } else {
        ""
    };
    format!("{} at N = {}{by_auto}", r.variant.label(false), fmt_n(r.n))
}

pub fn write_section(s: &mut String, report: &Report) {
    let mut lines: Vec<Line> = Vec::new();
    v3_unchecked(&mut lines, report);
    v3_faster_than_v1(&mut lines, report);
    let overheads = overhead_table(report);
    overhead(&mut lines, &overheads);
    lj_v1(&mut lines, report);
    lj_v2(&mut lines, report);
    grid_rates(&mut lines, report);
    whole_steps(&mut lines, report);
    crossover(&mut lines, report);
    if lines.is_empty() && overheads.is_empty() {
        return;
    }
    s.push_str("## Performance targets\n\n");
    s.push_str(
        "The targets of the issues, measured in the sweeps. The throughput targets are set for \
         the H100 and held to the H200 too (the same chip, GH100, with faster memory): other \
         devices show what they measured, without a verdict. Comparisons use \
         each kernel at its fastest settings and the noise test of the v2 question; the \
         pages listed above give the details.\n\n\
         | target | device | measured | verdict |\n| --- | --- | --- | --- |\n",
    );
    for (i, l) in lines.iter().enumerate() {
        // A target's name once, on the first of its rows.
        let repeat = i > 0 && lines[i - 1].target == l.target;
        let _ = writeln!(
            s,
            "| {} | {} | {} | {} |",
            if repeat {
                String::new()
            } else {
                cell(&l.target)
            },
            cell(&l.device),
            cell(&l.measured),
            cell(&on_h200(&l.device, &l.verdict))
        );
    }
    s.push('\n');
    overhead_details(s, &overheads);
}

/// A verdict on an H200 says so: its memory (HBM3e, 4.8 TB/s against the H100's 3.35) makes
/// the memory-bound targets easier than on the H100 they are set for.
fn on_h200(device: &str, verdict: &str) -> String {
    let judged = verdict.starts_with("met") || verdict.starts_with("**missed**");
    if judged && device.to_ascii_lowercase().contains("h200") {
        format!("{verdict}, on an H200 (the H100's target)")
    } else {
        verdict.to_string()
    }
}

/// collision-v3 unchecked at N ≥ 2^18, and the targets that compare with it.
fn v3_unchecked(lines: &mut Vec<Line>, report: &Report) {
    let t = format!(
        "collision-v3, unchecked, ≥ {} pair tests/s at N ≥ {} (issue 14)",
        fmt_sci(V3_TARGET),
        fmt_n(V3_TARGET_MIN_N)
    );
    let from = lines.len();
    for m in &report.machines {
        let rows: Vec<&Row> = report
            .machine_rows(COLLISION, m)
            .into_iter()
            .filter(|r| r.ok && r.is(KernelId::CollisionV3) && r.variant.checks == "unchecked")
            .collect();
        if rows.is_empty() {
            continue;
        }
        let (measured, verdict) =
            match best_rate(rows.iter().copied().filter(|r| r.n >= V3_TARGET_MIN_N)) {
                Some(b) => {
                    let v = b.per_s.unwrap_or(f64::NAN);
                    (
                        format!("{} ({})", fmt_sci(v), at(b)),
                        throughput_verdict(m, v, V3_TARGET),
                    )
                }
                None => not_reached(V3_TARGET_MIN_N, &rows),
            };
        lines.push(Line::new(&t, &m.label, measured, verdict));
    }
    no_h100(
        lines,
        report,
        &t,
        from,
        "collision-v3 unchecked at N ≥ 2^18",
    );
    checked_against_unchecked(lines, report);
    per_atom_bandwidth(lines, report);
}

/// Issue 3: collision-v3 faster than v1 at every N ≥ 4096.
fn v3_faster_than_v1(lines: &mut Vec<Line>, report: &Report) {
    let t = format!("collision-v3 faster than v1 at every N ≥ {V3_VS_V1_MIN_N} (issue 3)");
    let from = lines.len();
    for m in &report.machines {
        let rows = report.machine_rows(COLLISION, m);
        let st = standings(rows.iter().copied(), |r| r.point.kernel.clone());
        let (k1, k3) = (
            KernelId::CollisionV1.name().to_string(),
            KernelId::CollisionV3.name().to_string(),
        );
        let cmp: Vec<(u64, f64, Verdict)> = st
            .iter()
            .filter(|x| x.n >= V3_VS_V1_MIN_N)
            .filter_map(|x| {
                let c = compare(x.n, x.get(&k1)?, x.get(&k3)?);
                Some((x.n, c.ratio, c.verdict))
            })
            .collect();
        if cmp.is_empty() {
            if st
                .iter()
                .any(|x| x.get(&k1).is_some() && x.get(&k3).is_some())
            {
                lines.push(Line {
                    target: t.clone(),
                    device: m.label.clone(),
                    measured: format!("no N ≥ {V3_VS_V1_MIN_N} with both kernels"),
                    verdict: "—".into(),
                });
            }
            continue;
        }
        let ns: Vec<u64> = cmp.iter().map(|x| x.0).collect();
        let miss: Vec<u64> = cmp
            .iter()
            .filter(|x| x.2 != Verdict::Faster)
            .map(|x| x.0)
            .collect();
        let lo = cmp.iter().map(|x| x.1).fold(f64::INFINITY, f64::min);
        let hi = cmp.iter().map(|x| x.1).fold(f64::NEG_INFINITY, f64::max);
        lines.push(Line {
            target: t.clone(),
            device: m.label.clone(),
            measured: format!(
                "faster beyond the noise at {} of {} N (v1 / v3 {})",
                cmp.len() - miss.len(),
                cmp.len(),
                if fmt_ratio(lo) == fmt_ratio(hi) {
                    fmt_ratio(lo)
                } else {
                    format!("{}–{}", fmt_ratio(lo), fmt_ratio(hi))
                }
            ),
            verdict: if miss.is_empty() {
                "met".into()
            } else {
                format!("**missed** at N = {}", n_list(&miss, &ns))
            },
        });
    }
    no_h100(lines, report, &t, from, "collision-v1 and v3 at N ≥ 4096");
}

/// Issue 5: lj-v1 without a cutoff at N ≥ 2^18.
fn lj_v1(lines: &mut Vec<Line>, report: &Report) {
    let t = format!(
        "lj-v1 without cutoff ≥ {} pair interactions/s at N ≥ {} (issue 5)",
        fmt_sci(lj::V1_TARGET_PER_S),
        fmt_n(lj::V1_TARGET_MIN_N)
    );
    let from = lines.len();
    for (mi, m) in report.machines.iter().enumerate() {
        let v1: Vec<&Row> = lj::groups(report)
            .into_iter()
            .filter(|g| g.machine == mi && !lj::has_cutoff(&g.scene))
            .flat_map(|g| g.rows)
            .filter(|r| r.ok && lj::is_v1(&r.point.kernel))
            .collect();
        if v1.is_empty() {
            continue;
        }
        let (measured, verdict) = match lj::v1_target_best(report, mi) {
            Some((p, r)) => {
                let mut measured = format!("{} ({})", fmt_sci(p), at(r));
                if !r.is(KernelId::LjV1) {
                    // The best is another v1 kernel (lj-v1-x2): give lj-v1's own figure too.
                    if let Some(b) = best_rate(
                        v1.iter()
                            .copied()
                            .filter(|r| r.is(KernelId::LjV1) && r.n >= lj::V1_TARGET_MIN_N),
                    ) {
                        let _ = write!(
                            measured,
                            "; lj-v1 itself: {} ({})",
                            fmt_sci(b.per_s.unwrap_or(f64::NAN)),
                            at(b)
                        );
                    }
                }
                (measured, throughput_verdict(m, p, lj::V1_TARGET_PER_S))
            }
            None => not_reached(lj::V1_TARGET_MIN_N, &v1),
        };
        lines.push(Line::new(&t, &m.label, measured, verdict));
    }
    no_h100(lines, report, &t, from, "lj-v1 at N ≥ 2^18");
}

/// Issue 5: lj-v2 faster than lj-v1 at large N, or explained.
fn lj_v2(lines: &mut Vec<Line>, report: &Report) {
    let t = "lj-v2 faster than lj-v1 at large N, or explained (issue 5)".to_string();
    for g in lj::groups(report)
        .into_iter()
        .filter(|g| !lj::has_cutoff(&g.scene))
    {
        let st = standings(g.rows.iter().copied(), |r| r.point.kernel.clone());
        let last = st.iter().rev().find_map(|x| {
            let best = |f: fn(&str) -> bool| x.ranked.iter().find(|(k, _)| f(k)).map(|(_, r)| *r);
            Some((x.n, best(lj::is_v1)?, best(lj::is_v2)?))
        });
        if let Some((n, a, b)) = last {
            let c = compare(n, a, b);
            lines.push(Line {
                target: t.clone(),
                device: report.machines[g.machine].label.clone(),
                measured: format!(
                    "at the largest N with both, {}: best v1 / best v2 (time) = {}",
                    fmt_n(n),
                    fmt_ratio(c.ratio)
                ),
                verdict: match c.verdict {
                    Verdict::Faster => "met: v2 is faster".into(),
                    _ => "v2 is not faster: the LJ section, and the counters page's lj-v2 rows, say why".into(),
                },
            });
        }
    }
}

/// Issue 14: the checked collision-v3 at no less than 0.9 of the unchecked one, compared at
/// the largest N ≥ 2^18 that has both (each mode at its best workgroup).
fn checked_against_unchecked(lines: &mut Vec<Line>, report: &Report) {
    let t = format!(
        "collision-v3 checked ≥ {} × unchecked at N ≥ {} (issue 14)",
        V3_CHECKED_RATIO_TARGET,
        fmt_n(V3_TARGET_MIN_N)
    );
    let from = lines.len();
    for m in &report.machines {
        let rows: Vec<&Row> = report
            .machine_rows(COLLISION, m)
            .into_iter()
            .filter(|r| r.ok && r.is(KernelId::CollisionV3) && r.n >= V3_TARGET_MIN_N)
            .collect();
        // The modes are compared within one sweep file (one build, one process): the file and
        // N with both modes, preferring a file that also has bounds-only there, then larger N.
        let best = |dev: usize, n: u64, checks: &str| {
            best_rate(
                rows.iter()
                    .copied()
                    .filter(|r| r.device == dev && r.n == n && r.variant.checks == checks),
            )
        };
        let pick = rows
            .iter()
            .map(|r| (r.device, r.n))
            .filter(|&(d, n)| best(d, n, "checked").is_some() && best(d, n, "unchecked").is_some())
            .max_by_key(|&(d, n)| (best(d, n, "bounds-only").is_some(), n));
        let Some((dev, n)) = pick else { continue };
        let best = |n: u64, checks: &str| best(dev, n, checks);
        let (c, u) = (best(n, "checked").unwrap(), best(n, "unchecked").unwrap());
        let rate = |r: &Row| r.per_s.unwrap_or(f64::NAN);
        let ratio = rate(c) / rate(u);
        let verdict = h100_verdict(m, ratio >= V3_CHECKED_RATIO_TARGET);
        // Where the bounds checks were also timed alone, the split of the two checks' cost.
        let split = best(n, "bounds-only").map_or(String::new(), |b| {
            format!(
                "; bounds-only (bounds checks, no loop bounding) / unchecked = {} ({} pair \
                 tests/s); checked / bounds-only = {}",
                fmt_ratio(rate(b) / rate(u)),
                fmt_sci(rate(b)),
                fmt_ratio(rate(c) / rate(b))
            )
        });
        let spirv = crate::spirv::detection_loops()
            .ok()
            .map_or(String::new(), |all| {
                crate::spirv::v3_pair_loop(all).map_or(String::new(), |(t, c, b, u)| {
                    format!(
                        "; SPIR-V of the main pair loop in this commit's WGSL ({t} tests per \
                         iteration; checked/bounds-only/unchecked, and the issue-bound \
                         prediction): {c}/{b}/{u} instructions, {}",
                        fmt_ratio(u as f64 / c as f64)
                    )
                })
            });
        lines.push(Line {
            target: t.clone(),
            device: m.label.clone(),
            measured: format!(
                "checked / unchecked = {} at N = {} in `{}` ({} against {} pair tests/s){split}{spirv}",
                fmt_ratio(ratio),
                fmt_n(n),
                report.devices[dev].file,
                fmt_sci(rate(c)),
                fmt_sci(rate(u))
            ),
            verdict,
        });
    }
    no_h100(
        lines,
        report,
        &t,
        from,
        "both shader modes of collision-v3 at N ≥ 2^18",
    );
}

/// Issue 14: each per-atom kernel at its largest N, as a fraction of the copy bandwidth that
/// calib-copy measured in the same sweep file.
fn per_atom_bandwidth(lines: &mut Vec<Line>, report: &Report) {
    let t = format!(
        "per-atom kernels ≥ {} of the measured copy bandwidth (issue 14)",
        fmt_pct(PER_ATOM_BANDWIDTH_TARGET)
    );
    let from = lines.len();
    for m in &report.machines {
        let rows = report.machine_rows("per-atom", m);
        let mut worst: Option<(f64, &Row, f64)> = None;
        let mut kernels: BTreeMap<&str, &Row> = BTreeMap::new();
        for r in rows.iter().filter(|r| r.ok) {
            let gb = r.point.work.as_ref().and_then(|w| w.gb_per_s);
            if gb.is_none() {
                continue;
            }
            let e = kernels.entry(r.point.kernel.as_str()).or_insert(r);
            let better =
                r.n > e.n || (r.n == e.n && gb > e.point.work.as_ref().and_then(|w| w.gb_per_s));
            if better {
                *e = r;
            }
        }
        for r in kernels.values() {
            let ceiling = report.devices[r.device].doc.device_ceilings.get("gb_per_s");
            let Some(ceiling) = ceiling.filter(|c| c.value > 0.0) else {
                continue;
            };
            let gb = r
                .point
                .work
                .as_ref()
                .and_then(|w| w.gb_per_s)
                .unwrap_or(f64::NAN);
            let frac = gb / ceiling.value;
            if worst.is_none_or(|(w, _, _)| frac < w) {
                worst = Some((frac, r, gb));
            }
        }
        let Some((frac, r, gb)) = worst else { continue };
        let verdict = h100_verdict(m, frac >= PER_ATOM_BANDWIDTH_TARGET);
        lines.push(Line {
            target: t.clone(),
            device: m.label.clone(),
            measured: format!(
                "lowest of {} kernels at their largest N: {} ({} GB/s, {})",
                kernels.len(),
                fmt_pct(frac),
                crate::stats::fmt_sig(gb, 3),
                at(r)
            ),
            verdict,
        });
    }
    no_h100(lines, report, &t, from, "per-atom kernels and calib-copy");
}

/// The cells of a target no measured N reached: what was measured instead, and no verdict.
fn not_reached(min_n: u64, rows: &[&Row]) -> (String, String) {
    let largest = rows.iter().map(|r| r.n).max().unwrap_or(0);
    (
        format!(
            "no N ≥ {} measured (largest {})",
            fmt_n(min_n),
            fmt_n(largest)
        ),
        "—".into(),
    )
}

#[cfg(test)]
mod tests {
    use super::on_h200;

    #[test]
    fn a_verdict_on_an_h200_says_it_was_the_h100s_target() {
        let h200 = "NVIDIA H200 (Vulkan)";
        assert_eq!(
            on_h200(h200, "**missed** (71.8% of the target)"),
            "**missed** (71.8% of the target), on an H200 (the H100's target)"
        );
        assert_eq!(on_h200(h200, "met"), "met, on an H200 (the H100's target)");
        assert_eq!(on_h200(h200, "—"), "—");
        assert_eq!(on_h200("NVIDIA H100 80GB HBM3 (Vulkan)", "met"), "met");
    }
}
