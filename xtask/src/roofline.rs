//! A roofline per machine: every kernel with a roofline model (`KernelId::roofline`: FP32 ALU
//! instructions and bytes requested from global memory per unit of work) at its fastest
//! measured point, against the machine's ceilings: the calibrated FMA rate (one instruction
//! per FMA) and copy bandwidth, and the vendor's peaks where the card is in the table.

use std::fmt::Write as _;

use plotters::style::RGBColor;

use crate::calibration::vendor_peak;
use crate::data::KernelId;
use crate::figures::{device_color, figure_link, Axis, Plot, Scale, Series, SeriesStyle, XY};
use crate::model::{Machine, Report, Row};
use crate::stats::{cell, fmt_n, fmt_pct, fmt_sci, fmt_sig, shorten};

/// One kernel on the roofline: its fastest row and where the model puts it.
pub struct Mark<'r, 'a> {
    pub row: &'r Row<'a>,
    pub intensity: f64,
    /// Achieved FP32 ALU instructions per second.
    pub rate: f64,
}

/// A machine's roofs, in instructions/s and bytes/s; each from the calibration or the vendor.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Roofs {
    pub compute: Option<(f64, &'static str)>,
    pub memory: Option<(f64, &'static str)>,
    /// The vendor's FP32 FMA and DRAM peaks, where the card is in the table.
    pub vendor: Option<(f64, f64)>,
}

impl Roofs {
    /// The attainable rate at `intensity` under both roofs, where both are known.
    pub fn attainable(&self, intensity: f64) -> Option<f64> {
        Some(self.compute?.0.min(self.memory?.0 * intensity))
    }

    /// The attainable rate at `intensity` under the vendor's peaks.
    pub fn vendor_attainable(&self, intensity: f64) -> Option<f64> {
        self.vendor.map(|(c, b)| c.min(b * intensity))
    }
}

/// Whether the model's instruction count holds for the row's scene: the LJ counts are for the
/// open box without cutoff (minimum images and the cutoff test add instructions).
fn model_holds(r: &Row) -> bool {
    let lj = matches!(
        KernelId::from_name(&r.point.kernel).map(KernelId::family),
        Some(atoms_bench::kernels::Family::Lj)
    );
    if !lj {
        return true;
    }
    atoms_bench::scene::load(&r.point.scene, r.point.seed).is_ok_and(|s| {
        s.physics.boundary != atoms_bench::scene::Boundary::Periodic
            && s.physics.lj.is_none_or(|l| l.cutoff.is_none())
    })
}

/// The fastest ok row of every kernel with a model on `m`, in kernel order.
pub fn marks<'r, 'a>(report: &'r Report<'a>, m: &Machine) -> Vec<Mark<'r, 'a>> {
    let mut best: Vec<Mark> = Vec::new();
    for fam in report.families.values() {
        for r in report.machine_rows(&fam.name, m) {
            let Some(kernel) = KernelId::from_name(&r.point.kernel) else {
                continue;
            };
            let (Some(model), Some(per_s)) = (kernel.roofline(r.variant.workgroup as u32), r.per_s)
            else {
                continue;
            };
            if !r.ok || !model_holds(r) {
                continue;
            }
            let mark = Mark {
                row: r,
                intensity: model.intensity(),
                rate: per_s * model.alu_per_unit,
            };
            match best
                .iter_mut()
                .find(|b| b.row.point.kernel == r.point.kernel)
            {
                Some(b) if b.rate >= mark.rate => {}
                Some(b) => *b = mark,
                None => best.push(mark),
            }
        }
    }
    best.sort_by_key(|b| KernelId::from_name(&b.row.point.kernel).map(|k| k as usize));
    best
}

/// The median over the machine's files of a ceiling, by its key in `device_ceilings`.
fn measured(report: &Report, m: &Machine, key: &str, scale: f64) -> Option<f64> {
    let values: Vec<f64> = m
        .devices
        .iter()
        .filter_map(|&d| report.devices[d].doc.device_ceilings.get(key))
        .map(|c| c.value * scale)
        .filter(|v| v.is_finite() && *v > 0.0)
        .collect();
    crate::stats::median(&values)
}

/// The measured roofs where the calibration ran, else the vendor's.
pub fn roofs(report: &Report, m: &Machine) -> Roofs {
    let vendor = vendor_peak(&m.label);
    Roofs {
        compute: measured(report, m, "fma_per_s", 1.0)
            .map(|v| (v, "calib-fma"))
            .or(vendor.map(|p| (p.fma_per_s, "vendor"))),
        memory: measured(report, m, "gb_per_s", 1e9)
            .map(|v| (v, "calib-copy"))
            .or(vendor.map(|p| (p.bytes_per_s, "vendor"))),
        vendor: vendor.map(|p| (p.fma_per_s, p.bytes_per_s)),
    }
}

/// The figure of one machine: the roofs as lines, one marker per kernel.
pub fn plot(m: &Machine, marks: &[Mark], roofs: &Roofs) -> Option<Plot> {
    if marks.len() < 2 {
        return None;
    }
    let lo = marks
        .iter()
        .map(|k| k.intensity)
        .fold(f64::INFINITY, f64::min)
        / 4.0;
    let hi = marks.iter().map(|k| k.intensity).fold(0.0, f64::max) * 4.0;
    let mut series: Vec<Series> = marks
        .iter()
        .enumerate()
        .map(|(i, k)| Series {
            label: format!("{} ({})", k.row.point.kernel, k.row.variant.settings()),
            style: SeriesStyle {
                color: device_color(i),
                dashed: false,
                hollow: false,
            },
            points: vec![XY::at(k.intensity, k.rate)],
        })
        .collect();
    let roof = |label: String, points: Vec<XY>, grey: u8| Series {
        label,
        style: SeriesStyle {
            color: RGBColor(grey, grey, grey),
            dashed: true,
            hollow: true,
        },
        points,
    };
    // Two roofs meet at the knee c / b; both are drawn across the markers' range.
    let two_roofs = |c: f64, b: f64| {
        let knee = c / b;
        let (x0, x1) = (lo.min(knee / 2.0), hi.max(knee * 2.0));
        vec![XY::at(x0, b * x0), XY::at(knee, c), XY::at(x1, c)]
    };
    if let (Some((c, cs)), Some((b, bs))) = (roofs.compute, roofs.memory) {
        series.push(roof(
            format!("roof: {cs} {} instr/s, {bs} {} B/s", fmt_sci(c), fmt_sci(b)),
            two_roofs(c, b),
            60,
        ));
    }
    if let Some((c, b)) = roofs.vendor {
        series.push(roof(
            format!("vendor's peaks: {} instr/s, {} B/s", fmt_sci(c), fmt_sci(b)),
            two_roofs(c, b),
            150,
        ));
    }
    Some(Plot {
        title: format!("Roofline — {}", shorten(&m.label, 60)),
        x: Axis::new(
            "FP32 instructions per byte requested from global memory",
            Scale::Log10,
        ),
        y: Axis::new("FP32 instructions / s", Scale::Log10),
        series,
        hlines: Vec::new(),
        notes: vec!["bytes before any cache: above the slope, reads hit L1/L2".into()],
    })
}

/// The figures to draw: (machine index, stem root, plot).
pub fn plots(report: &Report) -> Vec<(usize, String, Plot)> {
    report
        .machines
        .iter()
        .enumerate()
        .filter_map(|(i, m)| {
            let p = plot(m, &marks(report, m), &roofs(report, m))?;
            Some((i, format!("roofline-{}", m.slug), p))
        })
        .collect()
}

pub fn write_section(s: &mut String, report: &Report, figs: &crate::figures::FigureIndex) {
    let mut header = false;
    for (i, m) in report.machines.iter().enumerate() {
        let marks = marks(report, m);
        if marks.is_empty() {
            continue;
        }
        if !header {
            header = true;
            use atoms_bench::kernels::{LJ_PAIR_ALU, LJ_SYMMETRIC_PAIR_ALU, PAIR_TEST_ALU};
            let _ = write!(
                s,
                "## Roofline\n\n\
                 Each kernel with a cost model (`KernelId::roofline` in `src/kernels/facts.rs`) \
                 at its fastest measured point. The model counts FP32 ALU instructions per unit \
                 of work from the WGSL (an FMA is one instruction: {PAIR_TEST_ALU} per pair test, {LJ_PAIR_ALU} per LJ \
                 interaction without cutoff, {LJ_SYMMETRIC_PAIR_ALU} for the symmetric kernels, whose force factor \
                 is used twice) and the bytes a call requests from global memory by its access \
                 pattern: a position is 12 bytes; a tile pair of S atoms reads both tiles for \
                 S² pairs; a row kernel reads each tile of WG atoms once for its rows; the \
                 symmetric kernels also write both tiles' force sums back (an atomic add \
                 counted as a write); unstaged, each pair reads its partner. The bytes are \
                 counted before any cache, not read from DRAM counters, so a kernel can sit \
                 above the memory roof where its reads hit L1 or L2. LJ points count only in \
                 open scenes without cutoff, where the instruction count holds. Per-atom kernels, \
                 the grid and the responses have no model here: the per-atom family page gives \
                 their share of the copy bandwidth.\n\n"
            );
        }
        let roofs = roofs(report, m);
        let _ = writeln!(s, "### {}\n", m.label);
        if let Some(stem) = figs.roofline.get(&i) {
            figure_link(
                s,
                stem,
                &format!("roofline, {}", m.label),
                "Achieved instruction rate against modelled intensity, with the roofs.",
            );
        }
        let roof_text = |r: Option<(f64, &str)>, unit: &str| {
            r.map_or("not measured".to_string(), |(v, src)| {
                format!("{} {unit} ({src})", fmt_sci(v))
            })
        };
        let _ = writeln!(
            s,
            "Compute roof {}; memory roof {} (a measured roof is the median of the machine's \
             files' calibrations; *attainable* is the lower roof at the kernel's intensity).\n",
            roof_text(roofs.compute, "instr/s"),
            roof_text(roofs.memory, "B/s")
        );
        s.push_str(
            "| kernel | settings | N | instr / unit | bytes / unit | instr / byte | achieved instr / s | attainable | of attainable | of the vendor's roof |\n\
             | --- | --- | --- | --- | --- | --- | --- | --- | --- | --- |\n",
        );
        for k in &marks {
            let model = KernelId::from_name(&k.row.point.kernel)
                .and_then(|id| id.roofline(k.row.variant.workgroup as u32));
            let Some(model) = model else { continue };
            let att = roofs.attainable(k.intensity);
            let _ = writeln!(
                s,
                "| {} | {} | {} | {} | {} | {} | {} | {} | {} | {} |",
                cell(&k.row.point.kernel),
                k.row.variant.settings(),
                fmt_n(k.row.n),
                fmt_sig(model.alu_per_unit, 3),
                fmt_sig(model.bytes_per_unit, 3),
                fmt_sig(k.intensity, 3),
                fmt_sci(k.rate),
                att.map_or("—".into(), fmt_sci),
                att.map_or("—".into(), |a| fmt_pct(k.rate / a)),
                roofs
                    .vendor_attainable(k.intensity)
                    .map_or("—".into(), |a| fmt_pct(k.rate / a)),
            );
        }
        s.push('\n');
        s.push_str(&verdict(&marks, &roofs));
        s.push_str("\n\n");
    }
}

/// The roofs the verdict judges against: the vendor's peaks where the card is in the table
/// (the card's limits, which a short calibration may not reach), else the measured ones.
fn reference(roofs: &Roofs) -> Option<(f64, f64, &'static str)> {
    if let Some((c, b)) = roofs.vendor {
        return Some((c, b, "the vendor's peaks"));
    }
    Some((roofs.compute?.0, roofs.memory?.0, "the measured roofs"))
}

/// The verdict: which kernels the model puts left of the knee (bound by the bytes it counts)
/// and which right of it, each as a fraction of the attainable rate under the reference roofs.
pub fn verdict(marks: &[Mark], roofs: &Roofs) -> String {
    // The calibration's own mark is the reference, not a kernel to judge.
    let kernels: Vec<&Mark> = marks
        .iter()
        .filter(|k| {
            KernelId::from_name(&k.row.point.kernel)
                .is_some_and(|id| id.family() != atoms_bench::kernels::Family::Calibration)
        })
        .collect();
    let Some((c, b, which)) = reference(roofs) else {
        return match (roofs.compute, roofs.memory) {
            (Some((c, _)), None) => kernels
                .iter()
                .max_by(|x, y| x.rate.total_cmp(&y.rate))
                .map_or(String::new(), |k| {
                    format!(
                        "No memory roof is known, so only the compute roof applies: the \
                         fastest kernel, {}, reaches {} of it.",
                        k.row.point.kernel,
                        fmt_pct(k.rate / c)
                    )
                }),
            (None, Some(_)) => "No compute roof is known for this machine, so the kernels \
                                cannot be placed against a knee."
                .into(),
            _ => "No roof is known for this machine.".into(),
        };
    };
    let knee = c / b;
    let attainable = |k: &Mark| c.min(b * k.intensity);
    let names = |v: &[&&Mark]| {
        v.iter()
            .map(|k| {
                format!(
                    "{} ({})",
                    k.row.point.kernel,
                    fmt_pct(k.rate / attainable(k))
                )
            })
            .collect::<Vec<_>>()
            .join(", ")
    };
    let mut out = format!(
        "Against {which}, whose knee is at {} instructions per byte, as fractions of the \
         attainable rate.",
        fmt_sig(knee, 3)
    );
    if let (Some((v, _)), Some((measured, _))) = (roofs.vendor, roofs.compute) {
        if measured < 0.5 * v {
            let _ = write!(
                out,
                " (The calibration reached {} of the vendor's FP32 peak, so its roof is not \
                 the card's.)",
                fmt_pct(measured / v)
            );
        }
    }
    let (left, right): (Vec<&&Mark>, Vec<&&Mark>) =
        kernels.iter().partition(|k| k.intensity < knee);
    if !left.is_empty() {
        let above: Vec<&&Mark> = left
            .iter()
            .copied()
            .filter(|k| k.rate > attainable(k))
            .collect();
        let _ = write!(
            out,
            " Left of the knee, bound by memory in the model: {}.",
            names(&left)
        );
        if !above.is_empty() {
            let above: Vec<&str> = above.iter().map(|k| k.row.point.kernel.as_str()).collect();
            let _ = write!(
                out,
                " Above the memory roof: {}; their reads are served by the caches, so the \
                 bytes the model counts are not what limits them.",
                above.join(", ")
            );
        }
    }
    if !right.is_empty() {
        let _ = write!(
            out,
            " Right of the knee, where the counted bytes do not limit: {}. The model does not \
             say what keeps a kernel below the compute roof; it leaves out loop control, \
             workgroup-memory traffic, barriers and atomics.",
            names(&right)
        );
    }
    out
}
