//! The Markdown table a sweep prints when it ends: one row per point, then what it answers.

use std::collections::BTreeMap;

use crate::bench::results::{Document, Point, Status};
use crate::kernels::Family;

/// The points of `doc` as a Markdown table, after a line naming the device.
pub fn markdown_table(doc: &Document) -> String {
    let mut s = format!(
        "Device: {} ({}, {})\n\n",
        doc.adapter.name, doc.adapter.backend, doc.adapter.driver_info
    );
    s.push_str("| kernel | N | wg | checks | median | ±1.4826 MAD | samples | throughput | correctness | status |\n");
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
    if doc.points.iter().any(|p| p.family == Family::Calibration) {
        s.push_str("\nThe calib-* rows are no kernels of the assignment: a sweep times them to measure this device's FMA rate (calib-fma; its N is its thread count) and copy bandwidth (calib-copy), the rates the report sets the kernels against.\n");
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

/// The lines under the table: per family, size, workgroup and checks mode with two kernels or
/// more, the fastest and every kernel's time over the first's; then what the adapter's class
/// means for tiles and atomics. One process a side: the ratios are readings, not verdicts.
pub fn conclusions(doc: &Document) -> String {
    let mut groups: BTreeMap<(String, u64, u32, String), Vec<&Point>> = BTreeMap::new();
    for p in &doc.points {
        if !p.status.is_timed() || p.timing.is_none() || p.family == Family::Calibration {
            continue;
        }
        let key = (
            p.family.to_string(),
            p.n_atoms,
            p.workgroup,
            p.shader_checks.clone(),
        );
        groups.entry(key).or_default().push(p);
    }
    let mut s = String::new();
    for ((family, n, wg, checks), ps) in &groups {
        if ps.len() < 2 {
            continue;
        }
        let t = |p: &Point| p.timing.as_ref().map_or(f64::NAN, |t| t.median_ns);
        let first = ps[0];
        let fastest = ps
            .iter()
            .min_by(|a, b| t(a).total_cmp(&t(b)))
            .expect("two points or more");
        let ratios: Vec<String> = ps[1..]
            .iter()
            .map(|p| {
                // Within this process, a ratio inside the two points' noise says nothing.
                let noise = rel_noise(first) + rel_noise(p);
                let r = t(p) / t(first);
                if (r - 1.0).abs() <= noise {
                    format!(
                        "{}/{} {r:.2} (within the noise, ±{noise:.2})",
                        short(p),
                        short(first)
                    )
                } else {
                    format!("{}/{} {r:.2} (±{noise:.2})", short(p), short(first))
                }
            })
            .collect();
        s.push_str(&format!(
            "- {family}, N = {n}, wg {wg}, {checks}: fastest {}; {}\n",
            fastest.kernel,
            ratios.join(", ")
        ));
    }
    if s.is_empty() {
        return s;
    }
    let class = match doc.adapter.device_type.as_str() {
        "Cpu" => "a CPU adapter: workgroup memory is ordinary memory, so tiles (collision-v3) save no loads and atomics (lj-v2) are locks; expect neither to pay as it does on a GPU",
        "IntegratedGpu" => "an integrated GPU: it shares the host's memory bandwidth; tiles pay where workgroup memory is faster than its cache",
        "DiscreteGpu" => "a discrete GPU: tiles in workgroup memory (collision-v3) and native f32 atomics (lj-v2-native) are what this adapter class is built for",
        _ => "an adapter of unknown class",
    };
    format!(
        "{s}- {} is {class}.\n- One process: these ratios are readings (the noise between processes is unknown). For verdicts, `atoms-bench ab` or `atoms-bench suite` repeats them in separate processes.\n",
        doc.adapter.name
    )
}

/// The kernel's short name in a ratio (`v3` for collision-v3).
fn short(p: &Point) -> String {
    p.kernel
        .rsplit_once('-')
        .filter(|(_, v)| v.starts_with('v'))
        .map_or(p.kernel.clone(), |(_, v)| v.to_string())
}

fn rel_noise(p: &Point) -> f64 {
    p.timing
        .as_ref()
        .map(|t| t.rel_noise)
        .filter(|r| r.is_finite())
        .unwrap_or(0.0)
}
