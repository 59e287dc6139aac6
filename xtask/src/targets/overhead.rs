//! Issue 3: the sweep's own overhead at the largest N of each kernel, as a target row and as
//! the table below the targets.

use super::*;

/// (kernel, largest N, overhead fraction there).
pub(super) type Overhead = (String, u64, f64);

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
            .map(|(k, r)| {
                let o = r
                    .point
                    .timing
                    .as_ref()
                    .map_or(f64::NAN, |t| t.overhead_frac);
                (k, r.n, o)
            })
            .collect();
        rows.sort_by(|a, b| crate::stats::natural_cmp(&a.0, &b.0));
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
        let worst = rows.iter().max_by(|a, b| a.2.total_cmp(&b.2));
        let over = rows.iter().filter(|x| x.2 >= OVERHEAD_TARGET).count();
        if let Some((k, n, o)) = worst {
            lines.push(Line {
                target: t.clone(),
                device: m.label.clone(),
                measured: format!(
                    "largest, over {} kernel(s) at their largest N: {} ({k} at N = {})",
                    rows.len(),
                    fmt_pct(*o),
                    fmt_n(*n)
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
         it measured, minus one (the harness's own cost between calls).\n\n\
         | device | kernel | largest N | overhead | below 10%? |\n| --- | --- | --- | --- | --- |\n",
    );
    for (m, rows) in overheads {
        for (k, n, o) in rows {
            let _ = writeln!(
                s,
                "| {} | {} | {} | {} | {} |",
                cell(&m.label),
                cell(k),
                fmt_n(*n),
                fmt_pct(*o),
                if *o < OVERHEAD_TARGET {
                    "yes"
                } else {
                    "**no**"
                }
            );
        }
    }
    s.push_str("\n</details>\n\n");
}
