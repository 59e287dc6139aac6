//! A family's page: per device its figures, rankings, peaks, points that were not ok, and every point.

use super::*;

pub(super) fn family_section(s: &mut String, report: &Report, fam: &Family, figs: &FigureIndex) {
    let _ = writeln!(s, "## Family `{}`\n", fam.name);
    for df in &fam.per_device {
        device_section(s, report, fam, df, figs);
    }
    let dev_figs: Vec<(&(String, String), &String)> = figs
        .devices
        .iter()
        .filter(|((f, _), _)| f == &fam.name)
        .collect();
    if !dev_figs.is_empty() {
        let _ = writeln!(s, "### `{}` across devices\n", fam.name);
        for ((_, unit), stem) in dev_figs {
            let mut cap = format!(
                "{} against N, log-log, for every device's best variant (the one with the \
                 highest throughput at any N):",
                unit_per_s(unit)
            );
            for df in &fam.per_device {
                let dev = &report.devices[df.device];
                if let Some(v) = crate::figures::best_variant(df, unit) {
                    let _ = write!(cap, " {} — {};", dev.label, v.label(fam.show_scene));
                }
            }
            cap.pop();
            cap.push_str(". Dashed lines: device ceilings, where the data gives one.");
            figure_link(s, stem, &format!("{} across devices", fam.name), &cap);
        }
    }
    if let Some(analysis) = analysis_for(&fam.name) {
        analysis(s, report, fam, figs);
    }
}

pub(super) fn device_section(
    s: &mut String,
    report: &Report,
    fam: &Family,
    df: &DeviceFamily,
    figs: &FigureIndex,
) {
    let dev = &report.devices[df.device];
    let _ = writeln!(s, "### `{}` on {} (`{}`)\n", fam.name, dev.label, dev.file);
    let n_ok = df.ok_rows().count();
    if n_ok == 0 {
        let _ = writeln!(
            s,
            "No point of this family has status `ok` on this device ({} points).\n",
            df.rows.len()
        );
    }
    if let Some(stem) = figs.time.get(&(fam.name.clone(), df.device)) {
        figure_link(
            s,
            stem,
            "time per call",
            "Median time per call against N, log-log, one line per variant; whiskers: median \
             ± 1.4826·MAD of the samples (lower end clamped at the fastest sample). Dashed \
             lines with hollow markers: checked shaders (dashed with filled markers, where \
             drawn: bounds-only, the bounds checks without the loop bounding).",
        );
    }
    for unit in df.units() {
        if let Some(stem) = figs
            .throughput
            .get(&(fam.name.clone(), df.device, unit.clone()))
        {
            let ceiling = match dev.ceiling(&unit) {
                Some(c) => format!(
                    "Dashed: the device ceiling, {} {} ({}).",
                    fmt_sci(c.value),
                    unit_per_s(&unit),
                    c.source.trim_end_matches('.')
                ),
                None => format!(
                    "No ceiling line: the data gives no `device_ceilings.{}` for this device.",
                    crate::model::ceiling_key(&unit)
                ),
            };
            figure_link(
                s,
                stem,
                "throughput",
                &format!(
                    "Throughput ({}) at the median time against N, log-x, one line per variant. {}",
                    unit_per_s(&unit),
                    ceiling
                ),
            );
        }
    }
    if n_ok > 0 {
        rankings(s, fam, df);
        peaks(s, fam, dev, df);
    }
    not_ok(s, df);
    let wrong: Vec<String> = df
        .rows
        .iter()
        .filter(|r| r.point.correctness.as_ref().is_some_and(|c| !c.ok))
        .map(|r| format!("{} at N = {}", r.variant.label(fam.show_scene), fmt_n(r.n)))
        .collect();
    if !wrong.is_empty() {
        let _ = writeln!(
            s,
            "**Correctness failures** against the CPU twin ({}): {}. Their times are still drawn \
             and ranked; do not trust them until the kernel is fixed.\n",
            wrong.len(),
            wrong.join("; ")
        );
    }
    points_table(s, fam, df);
}

pub(super) fn n_range(ns: &[u64]) -> String {
    match ns {
        [] => "—".into(),
        [a] => fmt_n(*a),
        [a, .., b] => format!("{} – {}", fmt_n(*a), fmt_n(*b)),
    }
}

pub(super) fn lead_text(lead: Option<(f64, f64)>) -> String {
    match lead {
        None => "— (no runner-up)".into(),
        Some((a, b)) if fmt_pct(a) == fmt_pct(b) => fmt_pct(a),
        Some((a, b)) => format!("{} – {}", fmt_pct(a), fmt_pct(b)),
    }
}

pub(super) fn crossover_list<K: Clone + PartialEq>(
    s: &mut String,
    st: &[Standing<'_, '_, K>],
    name: impl Fn(&K) -> String,
    what: &str,
) {
    let xs = crossovers(st);
    if xs.is_empty() {
        let _ = writeln!(
            s,
            "Crossovers between {what}: none — the same one is fastest at every N measured.\n"
        );
        return;
    }
    let _ = writeln!(
        s,
        "Crossovers between {what} (N where the fastest changes):\n"
    );
    for x in xs {
        let est = match x.estimate {
            Some(e) => format!(", the curves cross near N ≈ {}", round_sig2(e)),
            None => String::new(),
        };
        let _ = writeln!(
            s,
            "- between N = {} and {}: {} → {}{est}",
            fmt_n(x.n_before),
            fmt_n(x.n_after),
            name(&x.from),
            name(&x.to)
        );
    }
    s.push('\n');
}

pub(super) fn rankings(s: &mut String, fam: &Family, df: &DeviceFamily) {
    // Variant level.
    let st = standings(df.rows.iter(), |r| r.variant.clone());
    s.push_str(
        "**Fastest variant in each range of N** (lowest median time; the lead is how much \
         slower the runner-up is, so a lead within the noise means a near tie):\n\n\
         | N | fastest variant | median time | lead over runner-up |\n| --- | --- | --- | --- |\n",
    );
    for w in win_ranges(&st) {
        let times: Vec<String> = st
            .iter()
            .filter(|x| w.ns.contains(&x.n))
            .filter_map(|x| x.get(&w.key).map(|r| fmt_time_ns(r.median())))
            .collect();
        let time = match times.as_slice() {
            [] => "—".to_string(),
            [a] => a.clone(),
            [a, .., b] => format!("{a} – {b}"),
        };
        let _ = writeln!(
            s,
            "| {} | {} | {} | {} |",
            n_range(&w.ns),
            cell(&w.key.label(fam.show_scene)),
            time,
            lead_text(w.lead)
        );
    }
    s.push('\n');
    crossover_list(s, &st, |v| v.label(fam.show_scene), "variants");

    // Kernel level (each kernel at its best settings), when there are several kernels.
    let kst = standings(df.rows.iter(), |r| r.point.kernel.clone());
    let n_kernels = {
        let mut k: Vec<&str> = df.ok_rows().map(|r| r.point.kernel.as_str()).collect();
        k.sort();
        k.dedup();
        k.len()
    };
    let n_settings = df
        .ok_rows()
        .map(|r| &r.variant)
        .fold(Vec::new(), |mut v, x| {
            if !v.contains(&x) {
                v.push(x);
            }
            v
        });
    if n_kernels > 1 && n_settings.len() > n_kernels {
        s.push_str(
            "**Fastest kernel in each range of N** (each kernel at its best settings at that N):\n\n\
             | N | fastest kernel | lead over the next kernel |\n| --- | --- | --- |\n",
        );
        for w in win_ranges(&kst) {
            let _ = writeln!(
                s,
                "| {} | {} | {} |",
                n_range(&w.ns),
                cell(&w.key),
                lead_text(w.lead)
            );
        }
        s.push('\n');
        crossover_list(s, &kst, |k| k.clone(), "kernels");
    }
}

pub(super) fn peaks(s: &mut String, fam: &Family, dev: &Device, df: &DeviceFamily) {
    for unit in df.units() {
        let ceiling = dev.ceiling(&unit);
        let _ = writeln!(
            s,
            "**Peak throughput per kernel** ({}):\n",
            unit_per_s(&unit)
        );
        s.push_str("| kernel | peak | at N | variant |");
        if ceiling.is_some() {
            s.push_str(" of ceiling |\n| --- | --- | --- | --- | --- |\n");
        } else {
            s.push_str("\n| --- | --- | --- | --- |\n");
        }
        let mut kernels: Vec<&str> = df.ok_rows().map(|r| r.point.kernel.as_str()).collect();
        kernels.dedup();
        let mut best_all: Option<&Row> = None;
        for k in kernels {
            let best = df
                .ok_rows()
                .filter(|r| {
                    r.point.kernel == k && r.unit.as_deref() == Some(&unit) && r.per_s.is_some()
                })
                .fold(None::<&Row>, |b, r| match b {
                    Some(b) if b.per_s >= r.per_s => Some(b),
                    _ => Some(r),
                });
            let Some(b) = best else { continue };
            if best_all.is_none_or(|a| a.per_s < b.per_s) {
                best_all = Some(b);
            }
            let per_s = b.per_s.unwrap_or(f64::NAN);
            let _ = write!(
                s,
                "| {} | {} | {} | {} |",
                cell(k),
                fmt_sci(per_s),
                fmt_n(b.n),
                cell(&b.variant.settings())
            );
            match ceiling {
                Some(c) => {
                    let _ = writeln!(s, " {} |", fmt_pct(per_s / c.value));
                }
                None => s.push('\n'),
            }
        }
        s.push('\n');
        match (ceiling, best_all) {
            (Some(c), Some(b)) => {
                let per_s = b.per_s.unwrap_or(f64::NAN);
                let _ = writeln!(
                    s,
                    "Best fraction of the device ceiling: **{}** of {} {} ({}), by {} at N = {} \
                     ({} {}).\n",
                    fmt_pct(per_s / c.value),
                    fmt_sci(c.value),
                    unit_per_s(&unit),
                    c.source.trim_end_matches('.'),
                    b.variant.label(fam.show_scene),
                    fmt_n_long(b.n),
                    fmt_sci(per_s),
                    unit_per_s(&unit)
                );
                if per_s > c.value {
                    // A measured rate above the "ceiling" means the calibration did not reach
                    // the device's peak; say so rather than print an impossible fraction bare.
                    let _ = writeln!(
                        s,
                        "Above 100%: the calibration of this file did not reach the device's peak \
                         (see the calibration table for the threads it ran with), so its ceiling is \
                         a lower bound here, not a limit; later sweeps size the calibration until \
                         one call takes at least 1 ms.\n"
                    );
                }
            }
            (None, _) => {
                let _ = writeln!(
                    s,
                    "Fraction of the ceiling: unknown — the data gives no \
                     `device_ceilings.{}` for this device.\n",
                    crate::model::ceiling_key(&unit)
                );
            }
            _ => {}
        }
    }
}

pub(super) fn not_ok(s: &mut String, df: &DeviceFamily) {
    let bad: Vec<&Row> = df.rows.iter().filter(|r| !r.ok).collect();
    if bad.is_empty() {
        return;
    }
    let mut counts: Vec<(String, usize)> = Vec::new();
    for r in &bad {
        let st = status_word(r.point);
        match counts.iter_mut().find(|(k, _)| *k == st) {
            Some((_, c)) => *c += 1,
            None => counts.push((st, 1)),
        }
    }
    counts.sort();
    let list: Vec<String> = counts.iter().map(|(k, c)| format!("{c} {k}")).collect();
    let _ = writeln!(
        s,
        "Points not drawn: {} (see the status column below).\n",
        list.join(", ")
    );
}

pub(super) fn status_word(p: &Point) -> String {
    match p.status {
        Status::Ok => "ok without a time".into(),
        other => other.to_string(),
    }
}

pub(super) fn correctness_cell(p: &Point) -> String {
    let Some(c) = &p.correctness else {
        return "—".into();
    };
    let mut parts = Vec::new();
    match c.ok {
        true => parts.push("ok".to_string()),
        false => {
            let mut f = "**FAIL**".to_string();
            let mut d = Vec::new();
            if let Some(m) = c.missing.filter(|m| *m > 0) {
                d.push(format!("{m} missing"));
            }
            if let Some(e) = c.extra.filter(|e| *e > 0) {
                d.push(format!("{e} extra"));
            }
            if let (Some(v), Some(t)) = (c.value, c.tolerance) {
                d.push(format!("{} > {}", fmt_sci(v), fmt_sci(t)));
            }
            if !d.is_empty() {
                f.push_str(&format!(" ({})", d.join(", ")));
            }
            parts.push(f);
        }
    }
    if let Some(a) = c.ambiguous {
        parts.push(format!("{a} ambiguous"));
    }
    if c.checked_atoms < p.n_atoms {
        parts.push(format!("{} atoms checked", c.checked_atoms));
    }
    parts.join(", ")
}

pub(super) fn points_table(s: &mut String, fam: &Family, df: &DeviceFamily) {
    let _ = writeln!(
        s,
        "<details><summary>All {} points of this family on this device</summary>\n",
        df.rows.len()
    );
    s.push_str(
        "| kernel | variant | N | median time | 95% CI of the median | n | throughput | status | correctness |\n\
         | --- | --- | --- | --- | --- | --- | --- | --- | --- |\n",
    );
    for r in &df.rows {
        let p = r.point;
        let mut variant = r.variant.settings();
        if fam.show_scene {
            variant.push_str(&format!(" [{}]", r.variant.scene_kind));
        }
        let median = r.median_ns.map(fmt_time_ns).unwrap_or_else(|| "—".into());
        let spread = r.ci_cell();
        let n = r
            .n_samples
            .map(|n| n.to_string())
            .unwrap_or_else(|| "—".into());
        let thr = match (r.per_s, &r.unit) {
            (Some(v), Some(u)) => format!("{} {}", fmt_sci(v), unit_per_s(u)),
            (Some(v), None) => fmt_sci(v),
            _ => "—".into(),
        };
        let status = if r.ok {
            "ok".to_string()
        } else {
            let mut st = format!("**{}**", status_word(p));
            if let Some(reason) = p.reason.as_deref().filter(|x| !x.is_empty()) {
                st.push_str(": ");
                st.push_str(&shorten(reason, 100));
            }
            st
        };
        let _ = writeln!(
            s,
            "| {} | {} | {} | {} | {} | {} | {} | {} | {} |",
            cell(&p.kernel),
            cell(&variant),
            fmt_n(r.n),
            median,
            spread,
            n,
            thr,
            cell(&status),
            cell(&correctness_cell(p)),
        );
    }
    s.push_str("\n</details>\n\n");
}
