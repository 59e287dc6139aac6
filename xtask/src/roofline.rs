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

    /// The intensity where the memory roof meets the compute roof.
    pub fn knee(&self) -> Option<f64> {
        Some(self.compute?.0 / self.memory?.0)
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
            s.push_str(
                "## Roofline\n\n\
                 Each kernel with a cost model (`KernelId::roofline` in `src/kernels/facts.rs`) \
                 at its fastest measured point. The model counts FP32 ALU instructions per unit \
                 of work from the WGSL (an FMA is one instruction: 7 per pair test, 16 per LJ \
                 interaction without cutoff, 19 for the symmetric kernels) and the bytes a call \
                 requests from global memory by its access pattern (a staged tile of S atoms \
                 serves S rows; unstaged, each pair reads its partner's 12 bytes). The bytes are \
                 counted before any cache, not read from DRAM counters, so a kernel can sit \
                 above the memory roof where its reads hit L1 or L2. LJ points count only in \
                 open scenes without cutoff, where the instruction count holds. Per-atom kernels, \
                 the grid and the responses have no model here: the per-atom family page gives \
                 their share of the copy bandwidth.\n\n",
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

/// One sentence: which kernels the model calls memory-bound and which compute-bound, and how
/// close each side comes to its roof.
pub fn verdict(marks: &[Mark], roofs: &Roofs) -> String {
    let Some(knee) = roofs.knee() else {
        let Some((c, _)) = roofs.compute else {
            return "No roof is known for this machine.".into();
        };
        let best = marks.iter().max_by(|a, b| a.rate.total_cmp(&b.rate));
        return best.map_or(String::new(), |b| {
            format!(
                "No memory roof is known, so only the compute roof applies: the fastest, {}, \
                 reaches {} of it.",
                b.row.point.kernel,
                fmt_pct(b.rate / c)
            )
        });
    };
    // The calibration's own mark is the reference, not a kernel to judge.
    let (left, right): (Vec<&Mark>, Vec<&Mark>) = marks
        .iter()
        .filter(|k| {
            KernelId::from_name(&k.row.point.kernel)
                .is_some_and(|id| id.family() != atoms_bench::kernels::Family::Calibration)
        })
        .partition(|k| k.intensity < knee);
    let names = |v: &[&Mark]| {
        v.iter()
            .map(|k| {
                format!(
                    "{} ({})",
                    k.row.point.kernel,
                    fmt_pct(k.rate / roofs.attainable(k.intensity).unwrap_or(f64::NAN))
                )
            })
            .collect::<Vec<_>>()
            .join(", ")
    };
    let mut out = format!(
        "Fractions of the attainable rate. The knee is at {} instructions per byte.",
        fmt_sig(knee, 3)
    );
    if !left.is_empty() {
        let above = left
            .iter()
            .filter(|k| k.rate > roofs.attainable(k.intensity).unwrap_or(f64::INFINITY))
            .count();
        let _ = write!(
            out,
            " Left of it, bound by memory in the model: {}{}.",
            names(&left),
            if above > 0 {
                format!(
                    "; {above} of them above the memory roof, so their partners' reads are served \
                     by the caches and the modelled bytes overstate the traffic that limits them"
                )
            } else {
                String::new()
            }
        );
    }
    let (under, over): (Vec<&Mark>, Vec<&Mark>) = right
        .iter()
        .partition(|k| k.rate <= roofs.attainable(k.intensity).unwrap_or(f64::INFINITY));
    if !under.is_empty() {
        let _ = write!(
            out,
            " Right of it, where the modelled reads do not limit: {}; what keeps these below \
             the compute roof is work the count leaves out (loop control, workgroup-memory \
             loads, barriers, atomics).",
            names(&under)
        );
    }
    if !over.is_empty() {
        let _ = write!(
            out,
            " Above the compute roof: {}; the calibration did not reach this card's rate, so \
             here its roof is a lower bound{}.",
            names(&over),
            if roofs.vendor.is_some() {
                " and the vendor's column gives the fraction of the card's peak"
            } else {
                ""
            }
        );
    }
    out
}
