//! The calibration kernels (`calib-fma`, `calib-copy`) run once in every sweep file to measure
//! the device's ceilings. Instead of a full family section per file, one compact table lists
//! each file's calibration points and the ceilings derived from them.

use std::fmt::Write as _;

use crate::model::{unit_per_s, Report};
use crate::stats::{cell, fmt_sci, fmt_time_ns};

/// The family name the sweep gives the calibration kernels.
pub const FAMILY: &str = "calibration";

pub fn write_section(s: &mut String, report: &Report) {
    let Some(fam) = report.families.get(FAMILY) else {
        return;
    };
    s.push_str("## Calibration\n\n");
    s.push_str(
        "Every sweep file measures the device's ceilings with the calibration kernels before its \
         points (`device_ceilings` in the file; the throughput figures draw them as dashed \
         lines). One row per calibration point; the 95% CI of the median as in the tables below.\n\n\
         | file | device | kernel | settings | threads | median time | 95% CI of the median | n | rate | status | ceilings in the file |\n\
         | --- | --- | --- | --- | --- | --- | --- | --- | --- | --- | --- |\n",
    );
    for df in &fam.per_device {
        let dev = &report.devices[df.device];
        let ceilings: Vec<String> = dev
            .doc
            .device_ceilings
            .iter()
            .filter(|(_, c)| c.value().is_finite())
            .map(|(k, c)| format!("`{k}` {}", fmt_sci(c.value())))
            .collect();
        let ceilings = if ceilings.is_empty() {
            "—".to_string()
        } else {
            ceilings.join(", ")
        };
        for r in &df.rows {
            let spread = r.ci_cell();
            let rate = match (r.per_s, &r.unit) {
                (Some(v), Some(u)) => format!("{} {}", fmt_sci(v), unit_per_s(u)),
                _ => "—".into(),
            };
            let status = if r.ok {
                "ok".to_string()
            } else if r.point.status.is_empty() {
                "**without status**".to_string()
            } else {
                format!("**{}**", r.point.status)
            };
            let _ = writeln!(
                s,
                "| `{}` | {} | {} | {} | {} | {} | {} | {} | {} | {} | {} |",
                cell(dev.file),
                cell(&dev.label),
                cell(&r.point.kernel),
                cell(&r.variant.settings()),
                r.n,
                r.median_ns.map(fmt_time_ns).unwrap_or_else(|| "—".into()),
                spread,
                r.n_samples
                    .map(|n| n.to_string())
                    .unwrap_or_else(|| "—".into()),
                rate,
                status,
                cell(&ceilings),
            );
        }
    }
    s.push('\n');
}
