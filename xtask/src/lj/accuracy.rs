//! The accuracy paragraphs of an LJ group: how far repeated runs of the atomics kernels are
//! apart, and how the f32 error grows with N.

use std::collections::BTreeMap;
use std::fmt::Write as _;

use super::{
    force_error, growth_exponent, is_v1, is_v2, largest_atom_error, parse_run_to_run, Group,
    RunToRun,
};
use crate::model::{Row, Standing};
use crate::stats::{cell, fmt_n, fmt_pct, fmt_sci};

/// The largest error of a point's forces on one atom against f64, from its correctness detail.
fn atom_error(r: &Row) -> Option<f64> {
    r.point
        .correctness
        .as_ref()
        .and_then(|c| c.detail.as_deref())
        .and_then(largest_atom_error)
}

/// Run-to-run non-determinism of the atomics kernels.
pub(super) fn run_to_run(s: &mut String, g: &Group) {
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
    if nd.is_empty() {
        return;
    }
    let table = run_to_run_table(&nd);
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
        if let Some(a) = atom_error(r) {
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

/// The table of run-to-run differences, one row per repeated point.
fn run_to_run_table(nd: &[(&Row, RunToRun)]) -> String {
    let mut table = String::from(
        "| kernel | settings | N | runs | components that differed | share | largest difference | largest error on an atom vs f64 |\n\
         | --- | --- | --- | --- | --- | --- | --- | --- |\n",
    );
    for (r, d) in nd {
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
            atom_error(r).map(fmt_sci).unwrap_or_else(|| "—".into()),
        );
    }
    table
}

/// Each kernel's (N, error) points, as the error table lists them.
type ErrorSeries<'k> = BTreeMap<&'k String, Vec<(f64, f64)>>;

/// The f32 error against N, and points above their own tolerance.
pub(super) fn error_against_n(
    s: &mut String,
    g: &Group,
    st: &[Standing<String>],
    kernels: &[String],
) {
    let with_err: Vec<&String> = kernels
        .iter()
        .filter(|k| {
            g.rows
                .iter()
                .any(|r| r.ok && &r.point.kernel == *k && force_error(r).is_some())
        })
        .collect();
    if with_err.is_empty() {
        return;
    }
    let series = error_table(s, st, &with_err);
    error_growth(s, &with_err, &series);
}

/// The table of each kernel's error at its fastest settings per N; returns its points.
fn error_table<'k>(
    s: &mut String,
    st: &[Standing<String>],
    with_err: &[&'k String],
) -> ErrorSeries<'k> {
    s.push_str(
        "**f32 error against N** (the force error against the f64 all-pairs twin relative to \
         the force scale: the L2 norm of the errors over the L2 norm of each atom's sum of \
         pair-force magnitudes, which is what f32 rounding scales with; each kernel at its \
         fastest settings at that N):\n\n| N |",
    );
    for k in with_err {
        let _ = write!(s, " {} |", cell(k));
    }
    let _ = writeln!(s, "\n|{}", " --- |".repeat(with_err.len() + 1));
    let mut series: ErrorSeries = BTreeMap::new();
    for x in st {
        if !with_err
            .iter()
            .any(|k| x.get(*k).and_then(force_error).is_some())
        {
            continue;
        }
        let _ = write!(s, "| {} |", fmt_n(x.n));
        for k in with_err {
            match x.get(*k).and_then(force_error) {
                Some(e) => {
                    series.entry(*k).or_default().push((x.n as f64, e));
                    let _ = write!(s, " {} |", fmt_sci(e));
                }
                None => s.push_str(" — |"),
            }
        }
        s.push('\n');
    }
    series
}

/// The table's growth row (the least-squares exponent of each kernel's error), and the
/// paragraph on how the error scales with N.
fn error_growth(s: &mut String, with_err: &[&String], series: &ErrorSeries) {
    s.push_str("| growth (N^p, least squares) |");
    let mut exps: Vec<(&String, f64)> = Vec::new();
    for k in with_err {
        match series.get(*k).and_then(|v| growth_exponent(v)) {
            Some(p) => {
                exps.push((*k, p));
                let _ = write!(s, " N^{p:.2} |");
            }
            None => s.push_str(" — |"),
        }
    }
    s.push_str("\n\n");
    if exps.is_empty() {
        return;
    }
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
