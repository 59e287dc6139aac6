//! The calibration kernels (`calib-fma`, `calib-copy`) run once in every sweep file to measure
//! the device's ceilings. Instead of a full family section per file, one compact table lists
//! each file's calibration points and the ceilings derived from them.

use std::fmt::Write as _;

use crate::model::{unit_per_s, Report};
use crate::stats::{cell, fmt_sci, fmt_time_ns};

/// The family name the sweep gives the calibration kernels.
pub const FAMILY: &str = crate::data::FamilyId::Calibration.name();

/// A vendor's published peak for a card, matched by a substring of the adapter name.
pub struct VendorPeak {
    pub name_contains: &'static str,
    /// FP32 fused multiply-adds per second (half the FP32 FLOP/s figure).
    pub fma_per_s: f64,
    /// DRAM bandwidth in bytes per second.
    pub bytes_per_s: f64,
    pub source: &'static str,
}

/// Published peaks, used only to put the measured ceilings in proportion (stated as the
/// vendor's numbers, never as measurements). Boost clock, dense FP32.
pub const VENDOR_PEAKS: &[VendorPeak] = &[
    VendorPeak {
        name_contains: "H100 80GB HBM3",
        fma_per_s: 33.45e12,
        bytes_per_s: 3.35e12,
        source: "NVIDIA H100 SXM5 datasheet: 66.9 TFLOP/s FP32, 3.35 TB/s HBM3",
    },
    VendorPeak {
        name_contains: "H200",
        fma_per_s: 33.5e12,
        bytes_per_s: 4.8e12,
        source: "NVIDIA H200 SXM datasheet: 67 TFLOP/s FP32, 4.8 TB/s HBM3e",
    },
];

pub fn vendor_peak(adapter: &str) -> Option<&'static VendorPeak> {
    VENDOR_PEAKS
        .iter()
        .find(|p| adapter.contains(p.name_contains))
}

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
            .filter(|(_, c)| c.value.is_finite())
            .map(|(k, c)| format!("`{k}` {}", fmt_sci(c.value)))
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
    vendor_section(s, report, fam);
}

/// The measured ceilings as fractions of the vendor's peak, for cards in `VENDOR_PEAKS`.
fn vendor_section(s: &mut String, report: &Report, fam: &crate::model::Family) {
    let mut lines = Vec::new();
    for df in &fam.per_device {
        let dev = &report.devices[df.device];
        let Some(peak) = vendor_peak(&dev.label) else {
            continue;
        };
        for r in df.rows.iter().filter(|r| r.ok) {
            let (Some(rate), Some(unit)) = (r.per_s, r.unit.as_deref()) else {
                continue;
            };
            let (vendor, what) = match unit {
                "fma" => (peak.fma_per_s, "FP32 FMA / s"),
                "bytes" => (peak.bytes_per_s, "DRAM bytes / s (read + written)"),
                _ => continue,
            };
            lines.push(format!(
                "| `{}` | {} | {} | {} | {} | {} | {} |",
                cell(dev.file),
                cell(&dev.label),
                cell(&r.point.kernel),
                what,
                fmt_sci(rate),
                fmt_sci(vendor),
                crate::stats::fmt_pct(rate / vendor)
            ));
        }
    }
    if lines.is_empty() {
        return;
    }
    s.push_str(
        "### Against the vendor's peak\n\n\
         The calibration measures what a simple kernel reaches through wgpu; the vendor's peak \
         (published, not measured here: sources below) says how much of the card that is. A low \
         fraction means the calibration kernel is not a good ceiling: fractions of it \
         above 100% in the family pages then say little.\n\n\
         | file | device | kernel | rate | measured | vendor's peak | fraction |\n\
         | --- | --- | --- | --- | --- | --- | --- |\n",
    );
    for l in lines {
        s.push_str(&l);
        s.push('\n');
    }
    s.push('\n');
    for p in VENDOR_PEAKS {
        let _ = writeln!(s, "- `{}`: {}.", p.name_contains, p.source);
    }
    s.push('\n');
}
