//! Lennard-Jones (issue 5): does lj-v2 (symmetric, N(N−1)/2 interactions, atomics) beat lj-v1
//! (all N(N−1) interactions), at which N, and what its atomics cost; how far apart repeated
//! runs of v2 are; how the f32 error grows with N; and a speed-against-accuracy figure.
//!
//! The two kernels count different numbers of interactions per call, so they are compared by
//! time per call at equal N, never by interactions per second. Everything is computed per
//! machine (adapter) and scene key, from every sweep file of that machine.

use std::collections::BTreeMap;
use std::fmt::Write as _;

use crate::collision::{compare, n_list, Verdict};
use crate::figures::FigureIndex;
use crate::figures::{variant_styles, Axis, Plot, Scale, Series, XY};
use crate::model::{scene_key, standings, Report, Row, Variant};
use crate::stats::{cell, fmt_n, fmt_n_long, fmt_pct, fmt_ratio, fmt_sci, fmt_time_ns};

/// The family name of the all-pairs LJ kernels.
pub const FAMILY: &str = "lj";
/// Issue 5's target for lj-v1 without a cutoff at N ≥ 2^18 on the H100.
pub const V1_TARGET_PER_S: f64 = 1.5e12;
pub const V1_TARGET_MIN_N: u64 = 1 << 18;

pub fn is_v1(kernel: &str) -> bool {
    kernel.starts_with("lj-v1")
}
pub fn is_v2(kernel: &str) -> bool {
    kernel.starts_with("lj-v2")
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

/// The relative L2 error of a point against the f64 twin, when it has one.
pub fn rel_l2(r: &Row) -> Option<f64> {
    let c = r.point.correctness.as_ref()?;
    if c.metric.as_deref() != Some("rel-l2") {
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

/// The largest error on one atom, from a rel-l2 detail: `largest error on an atom 3.700e-6`.
pub fn largest_atom_error(detail: &str) -> Option<f64> {
    number_after(detail, "largest error on an atom ")
}

/// How repeated runs of a kernel differed, from a rel-l2 detail:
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
    for r in rows.iter().filter(|r| r.ok && rel_l2(r).is_some()) {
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
        .filter(|r| r.ok && r.n == n && rel_l2(r).is_some())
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
                points: vec![XY {
                    x: r.median() * 1e-6,
                    y: rel_l2(r).unwrap_or(f64::NAN),
                    lo: None,
                    hi: None,
                }],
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
                y: Axis {
                    label: "relative L2 force error against f64".into(),
                    scale: Scale::Log10,
                },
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
        group_section(s, report, g, figs);
    }
}

fn group_section(s: &mut String, report: &Report, g: &Group, figs: &FigureIndex) {
    let m = &report.machines[g.machine];
    let _ = writeln!(
        s,
        "#### {}, scene `{}` ({})\n",
        m.label,
        g.scene,
        crate::model::files_of(&report.devices, g.rows.iter().copied())
    );
    if has_cutoff(&g.scene) {
        s.push_str(
            "This scene's LJ physics has a cutoff (the benchmark liquid); the all-pairs \
             kernels still visit every pair.\n\n",
        );
    }
    if let Some(stem) = figs.lj_accuracy.get(&(g.machine, g.scene.clone())) {
        crate::figures::figure_link(
            s,
            stem,
            "LJ speed against accuracy",
            "Speed against accuracy: time per call against the relative L2 error of the forces \
             against the f64 all-pairs twin, log-log, one marker per LJ variant, at the largest \
             N where the most variants were measured.",
        );
    }
    let st = standings(g.rows.iter().copied(), |r| r.point.kernel.clone());
    let mut kernels: Vec<String> = g
        .rows
        .iter()
        .filter(|r| r.ok)
        .map(|r| r.point.kernel.clone())
        .collect();
    kernels.sort_by(|a, b| crate::stats::natural_cmp(a, b));
    kernels.dedup();
    if kernels.is_empty() {
        s.push_str("No LJ point has status `ok` here.\n\n");
        return;
    }
    let several_settings = |k: &str| {
        let mut v: Vec<&Variant> = g
            .rows
            .iter()
            .filter(|r| r.ok && r.point.kernel == k)
            .map(|r| &r.variant)
            .collect();
        v.sort();
        v.dedup();
        v.len() > 1
    };
    let v1k: Vec<&String> = kernels.iter().filter(|k| is_v1(k)).collect();
    let v2k: Vec<&String> = kernels.iter().filter(|k| is_v2(k)).collect();
    let plain_v1 = kernels
        .iter()
        .find(|k| k.as_str() == "lj-v1")
        .or(v1k.first().copied());
    let native = kernels.iter().find(|k| k.ends_with("native"));
    let cas = kernels.iter().find(|k| k.ends_with("cas"));

    // The time table.
    s.push_str("| N |");
    for k in &kernels {
        let _ = write!(s, " {} |", cell(k));
    }
    let both = !v1k.is_empty() && !v2k.is_empty();
    if both {
        s.push_str(" best v1 / best v2 | v2 vs v1 |");
    }
    if native.is_some() && cas.is_some() {
        s.push_str(" native / cas | native vs cas |");
    }
    if both && plain_v1.is_some() {
        s.push_str(" v2 / (½ v1) |");
    }
    s.push('\n');
    let cols = kernels.len()
        + if both { 2 } else { 0 }
        + if native.is_some() && cas.is_some() {
            2
        } else {
            0
        }
        + usize::from(both && plain_v1.is_some());
    let _ = writeln!(s, "|{}", " --- |".repeat(cols + 1));

    let mut v12: Vec<(u64, f64, Verdict)> = Vec::new();
    let mut plain12: Vec<(u64, f64, Verdict)> = Vec::new();
    let mut nc: Vec<(u64, f64, Verdict)> = Vec::new();
    let mut half: Vec<(u64, f64)> = Vec::new();
    let mut all_ns = Vec::new();
    for x in &st {
        all_ns.push(x.n);
        let _ = write!(s, "| {} |", fmt_n(x.n));
        for k in &kernels {
            let _ = write!(s, " {} |", time_cell(x.get(k), several_settings(k)));
        }
        let b1 = best_of(x, &v1k);
        let b2 = best_of(x, &v2k);
        if both {
            match (b1, b2) {
                (Some(a), Some(b)) => {
                    let c = compare(x.n, a, b);
                    v12.push((x.n, c.ratio, c.verdict));
                    let _ = write!(
                        s,
                        " {} | {} |",
                        fmt_ratio(c.ratio),
                        verdict_word(c.verdict, "v2 faster", "v2 slower")
                    );
                }
                _ => s.push_str(" — | — |"),
            }
            if let (Some(p), Some(b)) = (plain_v1.and_then(|k| x.get(k)), b2) {
                let c = compare(x.n, p, b);
                plain12.push((x.n, c.ratio, c.verdict));
            }
        }
        if let (Some(nk), Some(ck)) = (native, cas) {
            match (x.get(nk), x.get(ck)) {
                (Some(a), Some(b)) => {
                    // compare(cas, native): "faster" means native is faster.
                    let c = compare(x.n, b, a);
                    nc.push((x.n, a.median() / b.median(), c.verdict));
                    let _ = write!(
                        s,
                        " {} | {} |",
                        fmt_ratio(a.median() / b.median()),
                        verdict_word(c.verdict, "native faster", "cas faster")
                    );
                }
                _ => s.push_str(" — | — |"),
            }
        }
        if both && plain_v1.is_some() {
            match (plain_v1.and_then(|k| x.get(k)), b2) {
                (Some(p), Some(b)) => {
                    let h = b.median() / (0.5 * p.median());
                    half.push((x.n, h));
                    let _ = write!(s, " {} |", fmt_ratio(h));
                }
                _ => s.push_str(" — |"),
            }
        }
        s.push('\n');
    }
    s.push('\n');

    // Does v2 beat v1?
    if !both {
        let _ = writeln!(
            s,
            "Only {} kernels were measured here, so v1 and v2 cannot be compared on this scene.\n",
            if v1k.is_empty() { "v2" } else { "v1" }
        );
    } else if v12.is_empty() {
        s.push_str("No N has ok points of both a v1 and a v2 kernel, so v1 and v2 cannot be compared yet.\n\n");
    } else {
        let ns = |v: &[(u64, f64, Verdict)], w: Verdict| -> Vec<u64> {
            v.iter().filter(|x| x.2 == w).map(|x| x.0).collect()
        };
        let faster = ns(&v12, Verdict::Faster);
        let slower = ns(&v12, Verdict::Slower);
        let ratios: Vec<(u64, f64)> = v12.iter().map(|x| (x.0, x.1)).collect();
        let headline = if faster.is_empty() && slower.is_empty() {
            "**Does lj-v2 beat lj-v1? Not measurably:** at every N the two are within the noise."
                .to_string()
        } else if faster.is_empty() {
            "**Does lj-v2 beat lj-v1? No:** at no N measured is the faster v2 kernel faster than \
             the faster v1 kernel beyond the noise."
                .to_string()
        } else if faster.len() == v12.len() {
            "**Does lj-v2 beat lj-v1? Yes**, at every N measured.".to_string()
        } else {
            format!(
                "**Does lj-v2 beat lj-v1? Only at N = {}.**",
                n_list(&faster, &all_ns)
            )
        };
        let _ = write!(
            s,
            "{headline} Best v1 / best v2 (time) is {}",
            span(&ratios, fmt_ratio)
        );
        if !slower.is_empty() {
            let _ = write!(s, "; v2 is slower at N = {}", n_list(&slower, &all_ns));
        }
        s.push('.');
        if let Some(k) = plain_v1.filter(|_| v1k.len() > 1 && !plain12.is_empty()) {
            let f: Vec<u64> = ns(&plain12, Verdict::Faster);
            let r: Vec<(u64, f64)> = plain12.iter().map(|x| (x.0, x.1)).collect();
            let _ = write!(
                s,
                " Against {k} alone, {k} / best v2 is {}{}.",
                span(&r, fmt_ratio),
                if f.is_empty() {
                    format!(", and v2 is faster than {k} at no N")
                } else {
                    format!(", v2 faster at N = {}", n_list(&f, &all_ns))
                }
            );
        }
        s.push_str("\n\n");
    }

    // What the atomics cost.
    if !nc.is_empty() || !half.is_empty() {
        s.push_str("**What the atomics cost.** ");
        if !nc.is_empty() {
            let r: Vec<(u64, f64)> = nc.iter().map(|x| (x.0, x.1)).collect();
            let nf: Vec<u64> = nc
                .iter()
                .filter(|x| x.2 == Verdict::Faster)
                .map(|x| x.0)
                .collect();
            let cf: Vec<u64> = nc
                .iter()
                .filter(|x| x.2 == Verdict::Slower)
                .map(|x| x.0)
                .collect();
            let _ = write!(
                s,
                "lj-v2-native / lj-v2-cas (time) is {}: ",
                span(&r, fmt_ratio)
            );
            if nf.is_empty() && cf.is_empty() {
                s.push_str(
                    "the native f32 atomics save nothing beyond the noise. Both kernels add each \
                     pair's force into workgroup memory with the same compare-exchange loop; \
                     they differ only in the per-workgroup additions to the global sums, a few \
                     per atom and tile instead of one per pair.",
                );
            } else {
                if !nf.is_empty() {
                    let _ = write!(s, "native is faster at N = {}", n_list(&nf, &all_ns));
                }
                if !cf.is_empty() {
                    let _ = write!(
                        s,
                        "{}the compare-exchange loop is faster at N = {}",
                        if nf.is_empty() { "" } else { "; " },
                        n_list(&cf, &all_ns)
                    );
                }
                s.push('.');
            }
            s.push(' ');
        }
        if !half.is_empty() {
            let k = plain_v1.map(|k| k.as_str()).unwrap_or("v1");
            let _ = write!(
                s,
                "v2 does half of {k}'s interactions, so if adding each force to two atoms were \
                 free it would take half of {k}'s time; the faster v2 kernel's time over that \
                 half is {}. ",
                span(&half, fmt_ratio)
            );
            let hi = half.iter().map(|x| x.1).fold(f64::NEG_INFINITY, f64::max);
            let lo = half.iter().map(|x| x.1).fold(f64::INFINITY, f64::min);
            let _ = write!(
                s,
                "So each of v2's interactions costs {}× one of {k}'s. ",
                if fmt_ratio(lo) == fmt_ratio(hi) {
                    fmt_ratio(lo)
                } else {
                    format!("{}–{}", fmt_ratio(lo), fmt_ratio(hi))
                }
            );
            let above: Vec<u64> = half.iter().filter(|x| x.1 > 2.0).map(|x| x.0).collect();
            let below: Vec<u64> = half.iter().filter(|x| x.1 <= 2.0).map(|x| x.0).collect();
            if below.is_empty() {
                let _ = write!(
                    s,
                    "More than twice at every N: the accumulation (a shared-memory \
                     compare-exchange per pair, global atomics per tile) costs more than the half \
                     of the force computations that the symmetry saves, so v2 is slower than {k}."
                );
            } else if above.is_empty() {
                let _ = write!(
                    s,
                    "At most twice at every N: the accumulation costs less than the half of the \
                     force computations that the symmetry saves."
                );
            } else {
                let _ = write!(
                    s,
                    "More than twice at N = {} (there the accumulation costs more than the \
                     computations the symmetry saves), at most twice at N = {}.",
                    n_list(&above, &all_ns),
                    n_list(&below, &all_ns)
                );
            }
        }
        s.push_str("\n\n");
    }

    // Run-to-run non-determinism.
    let mut nd: Vec<(&Row, RunToRun)> = g
        .rows
        .iter()
        .filter(|r| r.ok)
        .filter_map(|r| {
            let d = r.point.correctness.as_ref()?.detail.as_deref()?;
            Some((*r, parse_run_to_run(d)?))
        })
        .collect();
    nd.sort_by(|a, b| {
        crate::stats::natural_cmp(&a.0.point.kernel, &b.0.point.kernel)
            .then(a.0.n.cmp(&b.0.n))
            .then(a.0.variant.cmp(&b.0.variant))
    });
    if !nd.is_empty() {
        let mut table = String::from(
            "| kernel | settings | N | runs | components that differed | share | largest difference | largest error on an atom vs f64 |\n\
             | --- | --- | --- | --- | --- | --- | --- | --- |\n",
        );
        for (r, d) in &nd {
            let atom = r
                .point
                .correctness
                .as_ref()
                .and_then(|c| c.detail.as_deref())
                .and_then(largest_atom_error);
            let _ = writeln!(
                table,
                "| {} | {} | {} | {} | {} of {} | {} | {} | {} |",
                cell(&r.point.kernel),
                cell(&r.variant.settings()),
                fmt_n(r.n),
                d.runs,
                d.differed,
                d.components,
                fmt_pct(d.share()),
                d.max_diff.map(fmt_sci).unwrap_or_else(|| "—".into()),
                atom.map(fmt_sci).unwrap_or_else(|| "—".into()),
            );
        }
        let lo = nd.iter().map(|x| x.1.share()).fold(f64::INFINITY, f64::min);
        let hi = nd
            .iter()
            .map(|x| x.1.share())
            .fold(f64::NEG_INFINITY, f64::max);
        let worst = nd
            .iter()
            .filter_map(|(r, d)| d.max_diff.map(|m| (m, *r)))
            .fold(None::<(f64, &Row)>, |b, x| match b {
                Some(b) if b.0 >= x.0 => Some(b),
                _ => Some(x),
            });
        s.push_str(
            "**Run to run.** The atomics add in scheduling order, and float addition is not \
             associative, so v2's forces need not be bit-identical between runs; the sweep \
             repeats each v2 point and compares the runs (each point's correctness detail). ",
        );
        let _ = write!(
            s,
            "Between {} and {} of the force components differed in their bits",
            fmt_pct(lo),
            fmt_pct(hi)
        );
        if let Some((mx, r)) = worst {
            let _ = write!(
                s,
                "; the largest difference is {} ({} at N = {})",
                fmt_sci(mx),
                r.point.kernel,
                fmt_n(r.n)
            );
            if let Some(a) = r
                .point
                .correctness
                .as_ref()
                .and_then(|c| c.detail.as_deref())
                .and_then(largest_atom_error)
            {
                let _ = write!(
                    s,
                    ", {} the largest error of that point against f64 on an atom ({})",
                    if mx < a { "below" } else { "not below" },
                    fmt_sci(a)
                );
            }
        }
        s.push_str(". The v1 kernels sum in a fixed order and carry no run-to-run figure.\n\n");
        let _ = writeln!(
            s,
            "<details><summary>Run-to-run differences of the {} v2 points</summary>\n\n{table}\n</details>\n",
            nd.len()
        );
    }

    // Error against N.
    let with_err: Vec<&String> = kernels
        .iter()
        .filter(|k| {
            g.rows
                .iter()
                .any(|r| r.ok && &r.point.kernel == *k && rel_l2(r).is_some())
        })
        .collect();
    if !with_err.is_empty() {
        s.push_str(
            "**f32 error against N** (relative L2 error of the forces against the f64 all-pairs \
             twin, each kernel at its fastest settings at that N):\n\n| N |",
        );
        for k in &with_err {
            let _ = write!(s, " {} |", cell(k));
        }
        let _ = writeln!(s, "\n|{}", " --- |".repeat(with_err.len() + 1));
        let mut series: BTreeMap<&String, Vec<(f64, f64)>> = BTreeMap::new();
        for x in &st {
            if !with_err
                .iter()
                .any(|k| x.get(*k).and_then(rel_l2).is_some())
            {
                continue;
            }
            let _ = write!(s, "| {} |", fmt_n(x.n));
            for k in &with_err {
                match x.get(*k).and_then(rel_l2) {
                    Some(e) => {
                        series.entry(*k).or_default().push((x.n as f64, e));
                        let _ = write!(s, " {} |", fmt_sci(e));
                    }
                    None => s.push_str(" — |"),
                }
            }
            s.push('\n');
        }
        s.push_str("| growth (N^p, least squares) |");
        let mut exps: Vec<(&String, f64)> = Vec::new();
        for k in &with_err {
            match series.get(*k).and_then(|v| growth_exponent(v)) {
                Some(p) => {
                    exps.push((*k, p));
                    let _ = write!(s, " N^{p:.2} |");
                }
                None => s.push_str(" — |"),
            }
        }
        s.push_str("\n\n");
        if !exps.is_empty() {
            let parts: Vec<String> = exps
                .iter()
                .map(|(k, p)| {
                    let v = &series[*k];
                    format!(
                        "{k} as N^{p:.2} (from {} at N = {} to {} at N = {})",
                        fmt_sci(v[0].1),
                        fmt_n(v[0].0 as u64),
                        fmt_sci(v[v.len() - 1].1),
                        fmt_n(v[v.len() - 1].0 as u64)
                    )
                })
                .collect();
            let _ = write!(s, "How the error scales with N: {}.", parts.join("; "));
            let p1 = exps
                .iter()
                .filter(|(k, _)| is_v1(k))
                .map(|x| x.1)
                .fold(f64::NAN, f64::max);
            let p2 = exps
                .iter()
                .filter(|(k, _)| is_v2(k))
                .map(|x| x.1)
                .fold(f64::NAN, f64::max);
            if p1.is_finite() && p2.is_finite() && p1 > p2 + 0.2 {
                s.push_str(
                    " v1 adds the N − 1 forces on an atom one after another into one f32 sum, \
                     whose rounding error can grow in proportion to N; v2 sums each tile apart \
                     and then adds the tile sums, a blocked summation whose error grows more \
                     slowly, consistent with the smaller exponent.",
                );
            }
            s.push_str("\n\n");
        }
        // Points whose figure exceeds its own tolerance and are still marked ok.
        let odd: Vec<&Row> = g
            .rows
            .iter()
            .copied()
            .filter(|r| r.ok)
            .filter(|r| {
                let c = r.point.correctness.as_ref();
                let tol = c.and_then(|c| c.tolerance);
                c.and_then(|c| c.ok) == Some(true)
                    && matches!((rel_l2(r), tol), (Some(e), Some(t)) if e > t)
            })
            .collect();
        if !odd.is_empty() {
            let tol = odd
                .iter()
                .filter_map(|r| r.point.correctness.as_ref()?.tolerance)
                .fold(f64::NAN, f64::max);
            let atom = odd
                .iter()
                .filter_map(|r| {
                    largest_atom_error(r.point.correctness.as_ref()?.detail.as_deref()?)
                })
                .fold(f64::NAN, f64::max);
            let _ = writeln!(
                s,
                "{} of these points report a relative L2 error above their recorded tolerance \
                 ({}) and are still marked `ok`{}; the figures are shown as recorded.\n",
                odd.len(),
                fmt_sci(tol),
                if atom.is_finite() {
                    format!(
                        " (their largest error on an atom is at most {})",
                        fmt_sci(atom)
                    )
                } else {
                    String::new()
                }
            );
        }
    }

    // Best throughput.
    let best =
        g.rows
            .iter()
            .filter(|r| r.ok && r.per_s.is_some())
            .fold(None::<&Row>, |b, r| match b {
                Some(b) if b.per_s >= r.per_s => Some(b),
                _ => Some(*r),
            });
    if let Some(b) = best {
        let _ = write!(
            s,
            "**Best throughput:** {} pair interactions / s, by {} at N = {}.",
            fmt_sci(b.per_s.unwrap_or(f64::NAN)),
            b.variant.label(false),
            fmt_n_long(b.n)
        );
        let best2 = g
            .rows
            .iter()
            .filter(|r| r.ok && is_v2(&r.point.kernel) && r.per_s.is_some())
            .fold(None::<&Row>, |b, r| match b {
                Some(b) if b.per_s >= r.per_s => Some(b),
                _ => Some(*r),
            });
        if let Some(b2) = best2 {
            let nf = b2.n as f64;
            let _ = write!(
                s,
                " v2 counts each pair once: its best, {} by {} at N = {}, is {} in v1's units \
                 (N(N − 1) per call).",
                fmt_sci(b2.per_s.unwrap_or(f64::NAN)),
                b2.variant.label(false),
                fmt_n(b2.n),
                fmt_sci(nf * (nf - 1.0) / (b2.median() * 1e-9))
            );
        }
        if !has_cutoff(&g.scene) {
            if let Some((p, r)) = v1_target_best(report, g.machine) {
                let _ = write!(
                    s,
                    " At N ≥ {}: {} by {} at N = {}{}.",
                    fmt_n(V1_TARGET_MIN_N),
                    fmt_sci(p),
                    r.variant.label(false),
                    fmt_n(r.n),
                    if m.is_h100() {
                        format!(
                            ", {} of the H100 target of {} ({})",
                            fmt_pct(p / V1_TARGET_PER_S),
                            fmt_sci(V1_TARGET_PER_S),
                            if p >= V1_TARGET_PER_S {
                                "met"
                            } else {
                                "**missed**"
                            }
                        )
                    } else {
                        String::new()
                    }
                );
            } else if m.is_h100() {
                let _ = write!(
                    s,
                    " The H100 target ({} at N ≥ {}) is not measured: no v1 point at N ≥ {} here.",
                    fmt_sci(V1_TARGET_PER_S),
                    fmt_n(V1_TARGET_MIN_N),
                    fmt_n(V1_TARGET_MIN_N)
                );
            }
        }
        s.push_str(" All targets: [Performance targets](README.md#performance-targets).\n\n");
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
