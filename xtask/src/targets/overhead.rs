//! Issue 3: the sweep's own overhead at the largest N of each kernel, as a target row and as
//! the table below the targets.

use super::*;
use crate::stats::fmt_time_ns;

/// One kernel's overhead at its largest N.
pub(super) struct Overhead {
    kernel: String,
    n: u64,
    /// The overhead fraction.
    frac: f64,
    /// The GPU gap between consecutive calls and the host time per call, in ns, where the
    /// document has them.
    gap_ns: Option<f64>,
    host_ns: Option<f64>,
    /// The kernel's median time per call, in ns.
    median_ns: f64,
}

impl Overhead {
    /// The share of the kernel time the GPU spends between calls.
    fn gap_frac(&self) -> Option<f64> {
        self.gap_ns.map(|g| g / self.median_ns)
    }
}

/// Per machine: (kernel, largest N, overhead there) for every kernel with an overhead figure,
/// calibration and `auto` points aside; at the largest N the fastest point counts.
pub(super) fn overhead_table<'m>(report: &'m Report) -> Vec<(&'m Machine, Vec<Overhead>)> {
    let mut out = Vec::new();
    for m in &report.machines {
        let mut best: BTreeMap<String, &Row> = BTreeMap::new();
        for fam in report
            .families
            .keys()
            .filter(|f| f.as_str() != crate::calibration::FAMILY && f.as_str() != AUTO_FAMILY)
        {
            for r in report.machine_rows(fam, m) {
                let has = r
                    .point
                    .timing
                    .as_ref()
                    .is_some_and(|t| t.overhead_frac.is_finite());
                if !r.ok || !has {
                    continue;
                }
                match best.get(&r.point.kernel) {
                    Some(b) if b.n > r.n || (b.n == r.n && b.median() <= r.median()) => {}
                    _ => {
                        best.insert(r.point.kernel.clone(), r);
                    }
                }
            }
        }
        let mut rows: Vec<Overhead> = best
            .into_iter()
            .filter_map(|(kernel, r)| {
                let t = r.point.timing.as_ref()?;
                Some(Overhead {
                    kernel,
                    n: r.n,
                    frac: t.overhead_frac,
                    gap_ns: t.gap_ns,
                    host_ns: t.host_ns_per_call,
                    median_ns: t.median_ns,
                })
            })
            .collect();
        rows.sort_by(|a, b| crate::stats::natural_cmp(&a.kernel, &b.kernel));
        if !rows.is_empty() {
            out.push((m, rows));
        }
    }
    out
}

/// Issue 3: the sweep overhead at large N (the table is drawn below the targets).
pub(super) fn overhead(lines: &mut Vec<Line>, overheads: &[(&Machine, Vec<Overhead>)]) {
    let t = format!(
        "sweep overhead < {} of the kernel time at large N (issue 3)",
        fmt_pct(OVERHEAD_TARGET)
    );
    for (m, rows) in overheads {
        let worst = rows.iter().max_by(|a, b| a.frac.total_cmp(&b.frac));
        let over = rows.iter().filter(|x| x.frac >= OVERHEAD_TARGET).count();
        if let Some(w) = worst {
            // Where the document says how much of it the GPU spent between calls.
            let gap = match (w.gap_ns, w.gap_frac()) {
                (Some(ns), Some(g)) => format!(
                    "; of it, the GPU's gap between one call and the next, {} a call, is {} of \
                     the kernel time",
                    fmt_time_ns(ns),
                    fmt_pct(g)
                ),
                _ => String::new(),
            };
            lines.push(Line {
                target: t.clone(),
                device: m.label.clone(),
                measured: format!(
                    "largest, over {} kernel(s) at their largest N: {} ({} at N = {}){gap}",
                    rows.len(),
                    fmt_pct(w.frac),
                    w.kernel,
                    fmt_n(w.n)
                ),
                verdict: if over == 0 {
                    "met".into()
                } else {
                    format!("**missed** by {over} kernel(s)")
                },
            });
        }
    }
}

/// The table of each kernel's overhead at its largest N, folded under the targets.
pub(super) fn overhead_details(s: &mut String, overheads: &[(&Machine, Vec<Overhead>)]) {
    if overheads.is_empty() {
        return;
    }
    s.push_str(
        "<details><summary>Sweep overhead at the largest N of each kernel</summary>\n\n\
         `timing.overhead_frac`: the wall time of a point's sampling loop over the GPU time \
         it measured, minus one (the harness's own cost between calls). Documents from \
         7fb4b9f on also record where it goes: `gap_ns`, the median GPU time from one call's \
         end stamp to the next call's begin stamp in one submission (the barrier, the \
         timestamp writes and the launch between two passes, or a GPU waiting for the host), \
         and `host_ns_per_call`, the host's time to record and submit a call. A gap is part \
         of any back-to-back launch on the device; the rest of the overhead is the \
         harness's.\n\n\
         | device | kernel | largest N | overhead | GPU gap a call (of the kernel time) | host time a call | below 10%? |\n\
         | --- | --- | --- | --- | --- | --- | --- |\n",
    );
    for (m, rows) in overheads {
        for o in rows {
            let gap = match (o.gap_ns, o.gap_frac()) {
                (Some(g), Some(f)) => format!("{} ({})", fmt_time_ns(g), fmt_pct(f)),
                _ => "—".into(),
            };
            let host = o.host_ns.map_or("—".into(), fmt_time_ns);
            let _ = writeln!(
                s,
                "| {} | {} | {} | {} | {gap} | {host} | {} |",
                cell(&m.label),
                cell(&o.kernel),
                fmt_n(o.n),
                fmt_pct(o.frac),
                if o.frac < OVERHEAD_TARGET {
                    "yes"
                } else {
                    "**no**"
                }
            );
        }
    }
    s.push_str("\n</details>\n\n");
}
