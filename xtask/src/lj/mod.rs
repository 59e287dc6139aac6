//! Lennard-Jones (issue 5): does lj-v2 (symmetric, N(N−1)/2 interactions, atomics) beat lj-v1
//! (all N(N−1) interactions), at which N, and what its atomics cost; how far apart repeated
//! runs of v2 are; how the f32 error grows with N; and a speed-against-accuracy figure.
//!
//! The two kernels count different numbers of interactions per call, so they are compared by
//! time per call at equal N, never by interactions per second. Everything is computed per
//! machine (adapter) and scene key, from every sweep file of that machine.

use std::collections::BTreeMap;
use std::fmt::Write as _;

use crate::collision::Verdict;
use crate::data::{FamilyId, KernelId};
use crate::figures::FigureIndex;
use crate::figures::{variant_styles, Axis, Plot, Scale, Series, XY};
use crate::model::{scene_key, Report, Row, Variant};
use crate::stats::{fmt_n, fmt_time_ns};

mod accuracy;
mod section;

/// The family name of the all-pairs LJ kernels.
pub const FAMILY: &str = FamilyId::Lj.name();
/// Issue 5's target for lj-v1 without a cutoff at N ≥ 2^18 on the H100.
pub const V1_TARGET_PER_S: f64 = 1.5e12;
pub const V1_TARGET_MIN_N: u64 = 1 << 18;

/// lj-v1 and its variants: one thread per atom over all pairs, no atomics.
pub fn is_v1(kernel: &str) -> bool {
    matches!(
        KernelId::from_name(kernel),
        Some(KernelId::LjV1 | KernelId::LjV1x2)
    )
}
/// lj-v2 with either kind of atomics: each pair once, both forces added.
pub fn is_v2(kernel: &str) -> bool {
    matches!(
        KernelId::from_name(kernel),
        Some(KernelId::LjV2Native | KernelId::LjV2Cas)
    )
}
/// Scenes whose LJ physics has a cutoff (the benchmark liquid, rc = 2.5σ); the sweep gives
/// every other scene LJ without a cutoff.
pub fn has_cutoff(scene_key: &str) -> bool {
    scene_key.starts_with("lj-liquid")
}

/// The LJ points of one machine on one scene key.
pub struct Group<'r, 'a> {
    pub machine: usize,
    pub scene: String,
    pub rows: Vec<&'r Row<'a>>,
}

/// Every (machine, scene key) with LJ points, machines in report order, scenes by name.
pub fn groups<'r, 'a>(report: &'r Report<'a>) -> Vec<Group<'r, 'a>> {
    let mut out = Vec::new();
    for (mi, m) in report.machines.iter().enumerate() {
        let mut by_scene: BTreeMap<String, Vec<&Row>> = BTreeMap::new();
        for r in report.machine_rows(FAMILY, m) {
            by_scene
                .entry(scene_key(&r.point.scene))
                .or_default()
                .push(r);
        }
        for (scene, rows) in by_scene {
            out.push(Group {
                machine: mi,
                scene,
                rows,
            });
        }
    }
    out
}

/// A point's force error against the f64 twin, relative to the force scale
/// (`atoms_bench::cpu::lj::scaled_force_error`), when it has one. Documents of the older
/// `rel-l2` metric have none: that figure was ill-conditioned where net forces cancel.
pub fn force_error(r: &Row) -> Option<f64> {
    let c = r.point.correctness.as_ref()?;
    if c.metric != atoms_bench::bench::sweep::LJ_METRIC {
        return None;
    }
    c.value.filter(|v| v.is_finite() && *v >= 0.0)
}

/// The number that follows `marker` in `text` (`… by at most 4.768e-7` → 4.768e-7).
fn number_after(text: &str, marker: &str) -> Option<f64> {
    let at = text.find(marker)? + marker.len();
    let num: String = text[at..]
        .chars()
        .take_while(|c| c.is_ascii_digit() || matches!(c, '.' | 'e' | 'E' | '-' | '+'))
        .collect();
    num.trim_end_matches(['.', 'e', 'E', '-', '+']).parse().ok()
}

/// The largest error on one atom, from an LJ check's detail: `largest error on an atom 3.700e-6`.
pub fn largest_atom_error(detail: &str) -> Option<f64> {
    number_after(detail, "largest error on an atom ")
}

/// How repeated runs of a kernel differed, from an LJ check's detail:
/// `over 5 runs 5608 of 49152 force components differed in their bits (11.41%), by at most 4.768e-7`.
#[derive(Debug, Clone, PartialEq)]
pub struct RunToRun {
    pub runs: u64,
    pub differed: u64,
    pub components: u64,
    /// Largest difference between runs; absent when no component differed.
    pub max_diff: Option<f64>,
}

impl RunToRun {
    pub fn share(&self) -> f64 {
        self.differed as f64 / self.components.max(1) as f64
    }
}

pub fn parse_run_to_run(detail: &str) -> Option<RunToRun> {
    let at = detail.find("over ")? + "over ".len();
    let words: Vec<&str> = detail[at..].split_whitespace().collect();
    let int = |w: &str| {
        w.trim_matches(|c: char| !c.is_ascii_digit())
            .parse::<u64>()
            .ok()
    };
    match words.as_slice() {
        [runs, "runs", k, "of", m, ..] => Some(RunToRun {
            runs: int(runs)?,
            differed: int(k)?,
            components: int(m)?,
            max_diff: number_after(detail, "by at most "),
        }),
        _ => None,
    }
}

/// Least-squares slope of ln y against ln x (the exponent p of y ∝ x^p), from ≥ 2 points.
pub fn growth_exponent(points: &[(f64, f64)]) -> Option<f64> {
    let pts: Vec<(f64, f64)> = points
        .iter()
        .filter(|(x, y)| *x > 0.0 && *y > 0.0)
        .map(|(x, y)| (x.ln(), y.ln()))
        .collect();
    if pts.len() < 2 {
        return None;
    }
    let n = pts.len() as f64;
    let mx = pts.iter().map(|p| p.0).sum::<f64>() / n;
    let my = pts.iter().map(|p| p.1).sum::<f64>() / n;
    let sxx: f64 = pts.iter().map(|p| (p.0 - mx).powi(2)).sum();
    let sxy: f64 = pts.iter().map(|p| (p.0 - mx) * (p.1 - my)).sum();
    (sxx > 0.0).then(|| sxy / sxx)
}

/// The N of the speed-against-accuracy figure: the largest N at which the most variants have
/// an ok point with an error figure.
fn scatter_n(rows: &[&Row]) -> Option<u64> {
    let mut count: BTreeMap<u64, Vec<&Variant>> = BTreeMap::new();
    for r in rows.iter().filter(|r| r.ok && force_error(r).is_some()) {
        let v = count.entry(r.n).or_default();
        if !v.contains(&&r.variant) {
            v.push(&r.variant);
        }
    }
    count
        .iter()
        .max_by(|a, b| a.1.len().cmp(&b.1.len()).then(a.0.cmp(b.0)))
        .map(|(n, _)| *n)
}

/// The fastest ok row of each variant at N (with an error figure).
fn rows_at<'r, 'a>(rows: &[&'r Row<'a>], n: u64) -> Vec<&'r Row<'a>> {
    let mut out: Vec<&Row> = Vec::new();
    for r in rows
        .iter()
        .filter(|r| r.ok && r.n == n && force_error(r).is_some())
    {
        match out.iter_mut().find(|o| o.variant == r.variant) {
            Some(o) if o.median() <= r.median() => {}
            Some(o) => *o = r,
            None => out.push(r),
        }
    }
    out.sort_by(|a, b| a.variant.cmp(&b.variant));
    out
}

/// The speed-against-accuracy figures, keyed (machine index, scene key).
pub fn plots(report: &Report) -> Vec<((usize, String), String, Plot)> {
    let Some(fam) = report.families.get(FAMILY) else {
        return Vec::new();
    };
    let styles = variant_styles(&fam.variants);
    let mut out = Vec::new();
    for g in groups(report) {
        let Some(n) = scatter_n(&g.rows) else {
            continue;
        };
        let at = rows_at(&g.rows, n);
        if at.len() < 2 {
            continue;
        }
        let m = &report.machines[g.machine];
        let series = at
            .iter()
            .map(|r| Series {
                label: r.variant.label(false),
                style: styles[&r.variant],
                points: vec![XY::at(
                    r.median() * 1e-6,
                    force_error(r).unwrap_or(f64::NAN),
                )],
            })
            .collect();
        let stem = format!("lj-accuracy-{}-{}", crate::stats::slugify(&g.scene), m.slug);
        out.push((
            (g.machine, g.scene.clone()),
            stem,
            Plot {
                title: format!(
                    "lj: speed against accuracy, N = {} — {}",
                    fmt_n(n),
                    crate::stats::shorten(&m.label, 48)
                ),
                x: Axis {
                    label: format!("time per call at N = {} [ms]", fmt_n(n)),
                    scale: Scale::Log10,
                },
                y: Axis::new("force error / force scale, against f64", Scale::Log10),
                series,
                hlines: Vec::new(),
                notes: vec![
                    "one marker per variant".into(),
                    "lower left: faster and more accurate".into(),
                    format!("scene {}", crate::stats::shorten(&g.scene, 30)),
                ],
            },
        ));
    }
    out
}

/// The best v1 throughput at N ≥ 2^18 without a cutoff on one machine, as
/// (pair interactions / s, row), for the targets.
pub fn v1_target_best<'r, 'a>(
    report: &'r Report<'a>,
    machine: usize,
) -> Option<(f64, &'r Row<'a>)> {
    groups(report)
        .into_iter()
        .filter(|g| g.machine == machine && !has_cutoff(&g.scene))
        .flat_map(|g| g.rows)
        .filter(|r| r.ok && is_v1(&r.point.kernel) && r.n >= V1_TARGET_MIN_N)
        .filter_map(|r| r.per_s.map(|p| (p, r)))
        .fold(None, |b: Option<(f64, &Row)>, x| match b {
            Some(b) if b.0 >= x.0 => Some(b),
            _ => Some(x),
        })
}

/// The fastest of `ks` at one standing.
fn best_of<'r, 'a>(
    x: &crate::model::Standing<'r, 'a, String>,
    ks: &[&String],
) -> Option<&'r Row<'a>> {
    ks.iter()
        .filter_map(|k| x.get(*k))
        .min_by(|a, b| a.median().total_cmp(&b.median()))
}

fn time_cell(r: Option<&Row>, show_settings: bool) -> String {
    match r {
        Some(r) if show_settings => {
            format!("{} ({})", fmt_time_ns(r.median()), r.variant.settings())
        }
        Some(r) => fmt_time_ns(r.median()),
        None => "—".into(),
    }
}

fn verdict_word(v: Verdict, faster: &str, slower: &str) -> String {
    match v {
        Verdict::Faster => faster.into(),
        Verdict::Slower => slower.into(),
        Verdict::Same => "within noise".into(),
    }
}

/// `a (N = x) … b (N = y)` over (N, value) pairs, or one value when they print the same.
fn span(vals: &[(u64, f64)], fmt: fn(f64) -> String) -> String {
    match vals {
        [] => "—".into(),
        [(n, v)] => format!("{} (N = {})", fmt(*v), fmt_n(*n)),
        _ => {
            let (first, last) = (vals[0], vals[vals.len() - 1]);
            let lo = vals.iter().map(|x| x.1).fold(f64::INFINITY, f64::min);
            let hi = vals.iter().map(|x| x.1).fold(f64::NEG_INFINITY, f64::max);
            let ends = format!(
                "{} at N = {} and {} at N = {}",
                fmt(first.1),
                fmt_n(first.0),
                fmt(last.1),
                fmt_n(last.0)
            );
            let ends_are_extremes = [fmt(first.1), fmt(last.1)].contains(&fmt(lo))
                && [fmt(first.1), fmt(last.1)].contains(&fmt(hi));
            if fmt(lo) == fmt(hi) {
                format!("{} at every N", fmt(lo))
            } else if ends_are_extremes {
                ends
            } else {
                format!("{ends} (between {} and {})", fmt(lo), fmt(hi))
            }
        }
    }
}

pub fn write_section(
    s: &mut String,
    report: &Report,
    _fam: &crate::model::Family,
    figs: &FigureIndex,
) {
    let groups = groups(report);
    if groups.is_empty() {
        return;
    }
    s.push_str("### Lennard-Jones: v1 against v2, the cost of the atomics, accuracy\n\n");
    let _ = writeln!(
        s,
        "lj-v1 computes all N(N − 1) interactions (one thread per atom, tiles in workgroup \
         memory; lj-v1-x2 also holds two atoms per thread); lj-v2 computes each of the N(N − 1)/2 \
         pairs once and adds its force to both atoms with atomics (`native`: f32 atomicAdd for \
         the global sums; `cas`: a compare-exchange loop on u32 bits). Their throughputs count \
         different interactions, so v1 and v2 are compared here by **time per call at equal \
         N**: each kernel at its fastest measured settings, a ratio above 1 meaning the second \
         is faster, and a difference counts only beyond the noise (as for collisions: {} × the \
         combined noise of the medians and at least {:.0}%).\n",
        crate::collision::NOISE_K,
        crate::collision::NOISE_FLOOR * 100.0
    );
    for g in &groups {
        section::group_section(s, report, g, figs);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn details_parse() {
        let d = "forces of 4096 atoms vs the f64 all-pairs twin: relative L2 error 3.048e-7, \
                 largest error on an atom 3.700e-6; over 5 runs 5608 of 49152 force components \
                 differed in their bits (11.41%), by at most 4.768e-7";
        assert_eq!(largest_atom_error(d), Some(3.7e-6));
        let r = parse_run_to_run(d).unwrap();
        assert_eq!(
            r,
            RunToRun {
                runs: 5,
                differed: 5608,
                components: 49152,
                max_diff: Some(4.768e-7)
            }
        );
        assert!((r.share() - 0.1141).abs() < 1e-4);
        let v1 = "forces of 256 atoms vs the f64 all-pairs twin: relative L2 error 2.927e-7, \
                  largest error on an atom 1.2e-6.";
        assert_eq!(largest_atom_error(v1), Some(1.2e-6));
        assert_eq!(parse_run_to_run(v1), None);
        let none = "…; over 3 runs 0 of 300 force components differed in their bits (0.00%)";
        let r = parse_run_to_run(none).unwrap();
        assert_eq!((r.differed, r.max_diff), (0, None));
    }

    #[test]
    fn exponent() {
        let pts: Vec<(f64, f64)> = [256.0, 1024.0, 4096.0]
            .iter()
            .map(|&n: &f64| (n, 1e-9 * n.powf(1.5)))
            .collect();
        assert!((growth_exponent(&pts).unwrap() - 1.5).abs() < 1e-9);
        assert_eq!(growth_exponent(&pts[..1]), None);
    }
}
