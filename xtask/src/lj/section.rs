//! The LJ section of one (machine, scene) group: the time table, v2 against v1, what the
//! atomics cost, run-to-run differences, the f32 error against N and the best throughput.

use std::fmt::Write as _;

use super::accuracy::{error_against_n, run_to_run};
use super::{
    best_of, has_cutoff, is_v1, is_v2, span, time_cell, v1_target_best, verdict_word, Group,
    V1_TARGET_MIN_N, V1_TARGET_PER_S,
};
use crate::collision::{compare, n_list, Verdict};
use crate::data::KernelId;
use crate::figures::FigureIndex;
use crate::model::{standings, Report, Row, Standing, Variant};
use crate::stats::{cell, fmt_n, fmt_n_long, fmt_pct, fmt_ratio, fmt_sci};

type Standings<'r, 'a> = Vec<Standing<'r, 'a, String>>;

/// The LJ kernels of a group, sorted, and the ones the comparisons single out.
struct Kernels {
    all: Vec<String>,
    v1: Vec<String>,
    v2: Vec<String>,
    /// lj-v1 itself, or the first v1 kernel.
    plain_v1: Option<String>,
    native: Option<String>,
    cas: Option<String>,
}

/// The comparisons the time table computes, for the paragraphs after it.
struct Duels {
    v12: Vec<(u64, f64, Verdict)>,
    plain12: Vec<(u64, f64, Verdict)>,
    nc: Vec<(u64, f64, Verdict)>,
    half: Vec<(u64, f64)>,
    all_ns: Vec<u64>,
}

pub(super) fn group_section(s: &mut String, report: &Report, g: &Group, figs: &FigureIndex) {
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
            "Speed against accuracy: time per call against the force error relative to the \
             force scale (f64 all-pairs twin), log-log, one marker per LJ variant, at the largest \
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
    let v1: Vec<String> = kernels.iter().filter(|k| is_v1(k)).cloned().collect();
    let k = Kernels {
        plain_v1: kernels
            .iter()
            .find(|k| k.as_str() == KernelId::LjV1.name())
            .or(v1.first())
            .cloned(),
        v2: kernels.iter().filter(|k| is_v2(k)).cloned().collect(),
        native: kernels.iter().find(|k| k.ends_with("native")).cloned(),
        cas: kernels.iter().find(|k| k.ends_with("cas")).cloned(),
        v1,
        all: kernels,
    };
    let d = time_table(s, g, &st, &k);
    v2_against_v1(s, &k, &d);
    atomics_cost(s, &k, &d);
    run_to_run(s, g);
    error_against_n(s, g, &st, &k.all);
    best_throughput(s, report, g);
}

/// The table of times per N and kernel, with the v2/v1 and native/cas columns.
fn time_table<'r, 'a>(
    s: &mut String,
    g: &Group<'r, 'a>,
    st: &Standings<'r, 'a>,
    k: &Kernels,
) -> Duels {
    let v1k: Vec<&String> = k.v1.iter().collect();
    let v2k: Vec<&String> = k.v2.iter().collect();
    let plain_v1 = k.plain_v1.as_ref();
    let native = k.native.as_ref();
    let cas = k.cas.as_ref();
    let kernels = &k.all;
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
    s.push_str("| N |");
    for k in kernels {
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
    for x in st {
        all_ns.push(x.n);
        let _ = write!(s, "| {} |", fmt_n(x.n));
        for k in kernels {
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

    Duels {
        v12,
        plain12,
        nc,
        half,
        all_ns,
    }
}

/// Does v2 beat v1?
fn v2_against_v1(s: &mut String, k: &Kernels, d: &Duels) {
    let v1k: Vec<&String> = k.v1.iter().collect();
    let plain_v1 = k.plain_v1.as_ref();
    let both = !k.v1.is_empty() && !k.v2.is_empty();
    let Duels {
        v12,
        plain12,
        all_ns,
        ..
    } = d;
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
        let faster = ns(v12, Verdict::Faster);
        let slower = ns(v12, Verdict::Slower);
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
                n_list(&faster, all_ns)
            )
        };
        let _ = write!(
            s,
            "{headline} Best v1 / best v2 (time) is {}",
            span(&ratios, fmt_ratio)
        );
        if !slower.is_empty() {
            let _ = write!(s, "; v2 is slower at N = {}", n_list(&slower, all_ns));
        }
        s.push('.');
        if let Some(k) = plain_v1.filter(|_| v1k.len() > 1 && !plain12.is_empty()) {
            let f: Vec<u64> = ns(plain12, Verdict::Faster);
            let r: Vec<(u64, f64)> = plain12.iter().map(|x| (x.0, x.1)).collect();
            let _ = write!(
                s,
                " Against {k} alone, {k} / best v2 is {}{}.",
                span(&r, fmt_ratio),
                if f.is_empty() {
                    format!(", and v2 is faster than {k} at no N")
                } else {
                    format!(", v2 faster at N = {}", n_list(&f, all_ns))
                }
            );
        }
        s.push_str("\n\n");
    }
}

/// What the atomics cost: native against cas, and v2 against half of v1.
fn atomics_cost(s: &mut String, k: &Kernels, d: &Duels) {
    let plain_v1 = k.plain_v1.as_ref();
    let Duels {
        nc, half, all_ns, ..
    } = d;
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
                    let _ = write!(s, "native is faster at N = {}", n_list(&nf, all_ns));
                }
                if !cf.is_empty() {
                    let _ = write!(
                        s,
                        "{}the compare-exchange loop is faster at N = {}",
                        if nf.is_empty() { "" } else { "; " },
                        n_list(&cf, all_ns)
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
                span(half, fmt_ratio)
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
                    n_list(&above, all_ns),
                    n_list(&below, all_ns)
                );
            }
        }
        s.push_str("\n\n");
    }
}

/// The best throughput, v2 in v1's units, and the H100 target.
fn best_throughput(s: &mut String, report: &Report, g: &Group) {
    let m = &report.machines[g.machine];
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
                    if m.is_target_card() {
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
            } else if m.is_target_card() {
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
