//! Where a response step's time goes: the points timed kernel by kernel (`kernels_ns`), each
//! span split into detection, the contact-select rounds and the response kernel, and the
//! time between passes; contact recording is the detection pass of an elastic step over the
//! detection pass of the frozen step at the same N and settings (freeze records no contacts).

use super::*;
use crate::data::Point;

fn kernel_ns(p: &Point, kernel: &str) -> Option<(u32, f64)> {
    let k = p.kernels_ns.as_ref()?;
    k.kernels
        .iter()
        .find(|x| x.kernel == kernel)
        .map(|x| (x.passes, x.median_ns))
}

/// The detection pass of the frozen step at `r`'s detection kernel, N and settings (freeze
/// records no contacts).
fn frozen_detection(rows: &[&Row], r: &Row, det: &str) -> Option<f64> {
    rows.iter()
        .find(|f| {
            f.point.kernel == format!("{det}+{FREEZE}")
                && f.n == r.n
                && f.variant.workgroup == r.variant.workgroup
                && f.variant.checks == r.variant.checks
        })
        .and_then(|f| kernel_ns(f.point, det))
        .map(|x| x.1)
}

fn share(part: f64, span: f64) -> String {
    format!(
        "{} ({})",
        fmt_time_ns(part),
        crate::stats::fmt_pct(part / span)
    )
}

pub(super) fn write(s: &mut String, report: &Report) {
    let mut header = false;
    for m in &report.machines {
        let rows: Vec<&Row> = rows_with_device(report, FAMILY, &m.devices)
            .into_iter()
            .map(|(_, r)| r)
            .filter(|r| r.point.kernels_ns.is_some())
            .collect();
        if rows.is_empty() {
            continue;
        }
        if !header {
            header = true;
            s.push_str(
                "### Where a response step's time goes\n\n\
                 Each step of the table was timed again, kernel by kernel: 9 calls after a \
                 warm-up, with GPU timestamps around every kernel's pass. *span* is the median \
                 from the first kernel's begin to the last one's end; each kernel's column is the \
                 sum of the medians of its passes (the elastic step runs contact-select and the \
                 response once per matching round); *between* is the span minus the kernels: \
                 barriers, launches and the clears before detection. *recording* is what \
                 recording contacts costs detection: its pass in the elastic step over its pass \
                 in the frozen step, which records none, at the same N and settings. Shares are \
                 of the span.\n\n",
            );
        }
        let _ = writeln!(
            s,
            "#### {} ({})\n",
            m.label,
            crate::model::files_of(&report.devices, rows.iter().copied())
        );
        s.push_str(
            "| step | settings | N | span | detection | recording | contact-select | response | between |\n\
             | --- | --- | --- | --- | --- | --- | --- | --- | --- |\n",
        );
        for r in &rows {
            row(s, r, &rows);
        }
        s.push('\n');
        summary(s, &rows);
    }
}

/// At the largest N: what recording contacts adds to detection, and the share of the span
/// that the matching rounds and the response kernels take, over the elastic steps.
fn summary(s: &mut String, rows: &[&Row]) {
    let Some(n) = rows.iter().map(|r| r.n).max() else {
        return;
    };
    let (mut rec, mut rounds, mut passes) = (Vec::new(), Vec::new(), 0);
    for r in rows.iter().filter(|r| r.n == n) {
        let Some((det, resp)) = split_kernel(&r.point.kernel) else {
            continue;
        };
        let Some(kt) = r.point.kernels_ns.as_ref().filter(|_| resp != FREEZE) else {
            continue;
        };
        let (p, sel) = kernel_ns(r.point, KernelId::ContactSelect.name()).unwrap_or((0, 0.0));
        passes = passes.max(p);
        let rs = kernel_ns(r.point, resp).map_or(0.0, |x| x.1);
        rounds.push((sel + rs) / kt.span_ns);
        if let (Some((_, a)), Some(b)) = (kernel_ns(r.point, det), frozen_detection(rows, r, det)) {
            rec.push(a / b - 1.0);
        }
    }
    let pct = |v: &[f64]| {
        let lo = v.iter().copied().fold(f64::INFINITY, f64::min);
        let hi = v.iter().copied().fold(f64::NEG_INFINITY, f64::max);
        format!(
            "{}–{}",
            crate::stats::fmt_pct(lo),
            crate::stats::fmt_pct(hi)
        )
    };
    if rounds.is_empty() {
        return;
    }
    let _ = write!(
        s,
        "**Summary.** At N = {}, over the {} elastic steps, ",
        fmt_n(n),
        rounds.len()
    );
    if !rec.is_empty() {
        let _ = write!(
            s,
            "recording the contacts makes detection {} slower than in the frozen step, and ",
            pct(&rec)
        );
    }
    let small = rounds.iter().all(|r| *r < 0.2);
    let _ = writeln!(
        s,
        "the {passes} matching rounds of contact-select and the response take {} of the span{}.\n",
        pct(&rounds),
        if small {
            ": an elastic step costs about what its detection costs, contact recording included"
        } else {
            ""
        }
    );
}

fn row(s: &mut String, r: &Row, rows: &[&Row]) {
    let Some((det, resp)) = split_kernel(&r.point.kernel) else {
        return;
    };
    let Some(kt) = r.point.kernels_ns.as_ref() else {
        return;
    };
    let span = kt.span_ns;
    let d = kernel_ns(r.point, det);
    let sel = kernel_ns(r.point, KernelId::ContactSelect.name());
    let rs = kernel_ns(r.point, resp);
    let sum: f64 = kt.kernels.iter().map(|k| k.median_ns).sum();
    let recording = match (resp != FREEZE, d, frozen_detection(rows, r, det)) {
        (true, Some((_, a)), Some(b)) => fmt_time_ns(a - b),
        _ => "—".into(),
    };
    let passes = |x: Option<(u32, f64)>| match x {
        Some((p, t)) if p > 1 => format!("{} in {p} passes", share(t, span)),
        Some((_, t)) => share(t, span),
        None => "—".into(),
    };
    let _ = writeln!(
        s,
        "| {} | {} | {} | {} | {} | {} | {} | {} | {} |",
        cell(&r.point.kernel),
        r.variant.settings(),
        fmt_n(r.n),
        fmt_time_ns(span),
        passes(d),
        recording,
        passes(sel),
        passes(rs),
        share(span - sum, span),
    );
}
