//! The Markdown table a sweep prints when it ends: one row per point.

use crate::bench::results::{Document, Status};

/// The points of `doc` as a Markdown table, after a line naming the device.
pub fn markdown_table(doc: &Document) -> String {
    let mut s = format!(
        "Device: {} ({}, {})\n\n",
        doc.adapter.name, doc.adapter.backend, doc.adapter.driver_info
    );
    s.push_str("| kernel | N | wg | checks | median | ±MAD | samples | throughput | correctness | status |\n");
    s.push_str("| --- | ---: | ---: | --- | ---: | ---: | ---: | ---: | --- | --- |\n");
    for p in &doc.points {
        let (med, mad, n) = p
            .timing
            .as_ref()
            .map(|t| {
                (
                    fmt_time(t.median_ns),
                    fmt_time(1.4826 * t.mad_ns),
                    t.n_samples.to_string(),
                )
            })
            .unwrap_or(("-".into(), "-".into(), "-".into()));
        let thr = p
            .work
            .as_ref()
            .map(|w| format!("{:.3e} {}/s", w.per_s, w.unit))
            .unwrap_or("-".into());
        let corr = p
            .correctness
            .as_ref()
            .map(|c| {
                if c.metric == "pair-set" {
                    format!(
                        "{} (ambiguous {})",
                        if c.ok { "pairs equal" } else { "PAIRS DIFFER" },
                        c.ambiguous.unwrap_or(0)
                    )
                } else {
                    format!(
                        "{} {:.1e}",
                        if c.ok { "ok" } else { "FAIL" },
                        c.value.unwrap_or(f64::NAN)
                    )
                }
            })
            .unwrap_or("-".into());
        let status = match (&p.status, &p.reason) {
            (Status::Ok, _) => "ok".to_string(),
            (Status::Noisy, _) => "noisy".to_string(),
            (st, Some(r)) => format!("{st:?}: {r}"),
            (st, None) => format!("{st:?}"),
        };
        s.push_str(&format!(
            "| {} | {} | {} | {} | {} | {} | {} | {} | {} | {} |\n",
            p.kernel, p.n_atoms, p.workgroup, p.shader_checks, med, mad, n, thr, corr, status
        ));
    }
    s
}

fn fmt_time(ns: f64) -> String {
    if ns >= 1e9 {
        format!("{:.3} s", ns * 1e-9)
    } else if ns >= 1e6 {
        format!("{:.3} ms", ns * 1e-6)
    } else if ns >= 1e3 {
        format!("{:.2} µs", ns * 1e-3)
    } else {
        format!("{ns:.0} ns")
    }
}
