//! Figures: a small plot description (`Plot`) that the report's figure builders fill in, and a
//! renderer that draws it with plotters to SVG and PNG. Log axes are drawn as linear axes of
//! log10 of the data with explicit ticks, so that every figure uses one coordinate type.

use std::collections::BTreeMap;
use std::fmt::Write as _;
use std::sync::Once;

use anyhow::{anyhow, Result};
use plotters::coord::ranged1d::{DefaultFormatting, KeyPointHint, Ranged};
use plotters::coord::Shift;
use plotters::element::DashedPathElement;
use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, Pos, VPos};

use crate::model::{unit_per_s, Device, DeviceFamily, Family, Row, Variant};
use crate::stats::{fmt_sci, shorten};

mod axes;
mod render;

use axes::*;
pub use render::*;

pub const WIDTH: u32 = 900;
pub const HEIGHT: u32 = 600;
const FONT: &str = "sans-serif";

static FONT_BYTES: &[u8] = include_bytes!("../../assets/DejaVuSans.ttf");

/// The figure stems (file names under `figures/` without extension) that were drawn.
#[derive(Default)]
pub struct FigureIndex {
    /// (family, device index) → time figure.
    pub time: BTreeMap<(String, usize), String>,
    /// (family, device index, unit) → throughput figure.
    pub throughput: BTreeMap<(String, usize, String), String>,
    /// (family, unit) → across-devices figure.
    pub devices: BTreeMap<(String, String), String>,
    /// Study file → its figures, as (stem, the `y_label` the figure draws).
    pub studies: BTreeMap<String, Vec<(String, String)>>,
    /// (machine index, scene key) → LJ speed-against-accuracy figure.
    pub lj_accuracy: BTreeMap<(usize, String), String>,
    /// Work–precision diagram key → figure.
    pub precision: BTreeMap<String, String>,
    /// Machine index → grid atom-steps/s figure.
    pub grid_steps: BTreeMap<usize, String>,
    /// (machine index, scene key, grid kernel) → phases figure.
    pub grid_phases: BTreeMap<(usize, String, String), String>,
    /// Machine index → roofline figure.
    pub roofline: BTreeMap<usize, String>,
}

/// A figure as Markdown: the SVG, its caption, and a link to the PNG.
pub fn figure_link(s: &mut String, stem: &str, alt: &str, caption: &str) {
    let _ = writeln!(
        s,
        "![{alt}](figures/{stem}.svg)\n\n*{caption}* ([PNG](figures/{stem}.png))\n"
    );
}

/// Registers the embedded DejaVu Sans as plotters' `sans-serif`, so that text is laid out
/// (SVG) and rasterised (PNG) without fontconfig or system fonts.
pub fn register_fonts() -> Result<()> {
    static ONCE: Once = Once::new();
    let mut res = Ok(());
    ONCE.call_once(|| {
        if plotters::style::register_font(FONT, FontStyle::Normal, FONT_BYTES).is_err() {
            res = Err(anyhow!(
                "the embedded font DejaVuSans.ttf could not be loaded"
            ));
        }
    });
    res
}

#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Scale {
    /// Log axis with ticks at powers of two (atom counts).
    Log2,
    /// Log axis with ticks at powers of ten.
    Log10,
    /// Linear axis starting at zero.
    Linear,
}

pub struct Axis {
    pub label: String,
    pub scale: Scale,
}

#[derive(Debug, Clone, Copy)]
pub struct XY {
    pub x: f64,
    pub y: f64,
    /// Whisker ends, in data units.
    pub lo: Option<f64>,
    pub hi: Option<f64>,
}

impl XY {
    /// A point without whiskers.
    pub fn at(x: f64, y: f64) -> Self {
        Self {
            x,
            y,
            lo: None,
            hi: None,
        }
    }
}

impl Axis {
    pub fn new(label: &str, scale: Scale) -> Self {
        Self {
            label: label.into(),
            scale,
        }
    }

    /// The atom count N, on a log2 axis (the x axis of every size sweep).
    pub fn atoms() -> Self {
        Self::new("atoms N", Scale::Log2)
    }
}

#[derive(Debug, Clone, Copy)]
pub struct SeriesStyle {
    pub color: RGBColor,
    pub dashed: bool,
    pub hollow: bool,
}

pub struct Series {
    pub label: String,
    pub style: SeriesStyle,
    pub points: Vec<XY>,
}

pub struct HLine {
    pub label: String,
    pub y: f64,
    pub color: RGBColor,
}

pub struct Plot {
    pub title: String,
    pub x: Axis,
    pub y: Axis,
    pub series: Vec<Series>,
    pub hlines: Vec<HLine>,
    /// Short lines printed under the legend.
    pub notes: Vec<String>,
}

/// A rendered figure.
pub struct Figure {
    pub svg: Vec<u8>,
    pub png: Vec<u8>,
}

// ---------------------------------------------------------------------------------------------
// Figure builders

const TAB10: [(u8, u8, u8); 10] = [
    (31, 119, 180),
    (255, 127, 14),
    (44, 160, 44),
    (214, 39, 40),
    (148, 103, 189),
    (140, 86, 75),
    (227, 119, 194),
    (127, 127, 127),
    (188, 189, 34),
    (23, 190, 207),
];

fn shade(c: (u8, u8, u8), t: f64) -> RGBColor {
    // t < 0 darkens towards black, t > 0 lightens towards white.
    let f = |v: u8| -> u8 {
        let v = f64::from(v);
        let r = if t < 0.0 {
            v * (1.0 + t)
        } else {
            v + (255.0 - v) * t
        };
        r.round().clamp(0.0, 255.0) as u8
    };
    RGBColor(f(c.0), f(c.1), f(c.2))
}

/// Consistent styles for a family's variants on every device: a hue per kernel, a shade per
/// workgroup size, and dashed lines with hollow markers for `checked` shaders (filled markers:
/// `bounds-only`).
pub fn variant_styles(variants: &[Variant]) -> BTreeMap<Variant, SeriesStyle> {
    let mut kernels: Vec<&str> = Vec::new();
    for v in variants {
        if !kernels.contains(&v.kernel.as_str()) {
            kernels.push(&v.kernel);
        }
    }
    let mut out = BTreeMap::new();
    for (ki, k) in kernels.iter().enumerate() {
        let mut wgs: Vec<u64> = variants
            .iter()
            .filter(|v| v.kernel == *k)
            .map(|v| v.workgroup)
            .collect();
        wgs.sort();
        wgs.dedup();
        for v in variants.iter().filter(|v| v.kernel == *k) {
            let wi = wgs.iter().position(|w| *w == v.workgroup).unwrap_or(0);
            let t = if wgs.len() <= 1 {
                0.0
            } else {
                -0.35 + 0.75 * wi as f64 / (wgs.len() - 1) as f64
            };
            // Dashed: some of naga's checks kept; hollow: all of them (the default module).
            let checked = v.checks == "checked";
            out.insert(
                v.clone(),
                SeriesStyle {
                    color: shade(TAB10[ki % TAB10.len()], t),
                    dashed: v.checks != "unchecked",
                    hollow: checked,
                },
            );
        }
    }
    out
}

/// The legend notes for the shader modes that `series` draws dashed.
fn checks_notes(series: &[Series]) -> Vec<String> {
    let mut out = Vec::new();
    if series.iter().any(|s| s.style.dashed && s.style.hollow) {
        out.push("dashed, hollow: checked shaders".into());
    }
    if series.iter().any(|s| s.style.dashed && !s.style.hollow) {
        out.push("dashed, filled: bounds-only shaders".into());
    }
    out
}

pub fn device_color(i: usize) -> RGBColor {
    let c = TAB10[i % TAB10.len()];
    RGBColor(c.0, c.1, c.2)
}

fn one_per_n<'r, 'a>(rows: impl Iterator<Item = &'r Row<'a>>) -> Vec<&'r Row<'a>>
where
    'a: 'r,
{
    // Rows come sorted by (variant, N, seed, id): keep the first ok row of each N.
    let mut out: Vec<&Row> = Vec::new();
    for r in rows {
        if r.n == 0 || out.last().is_some_and(|l| l.n == r.n) {
            continue;
        }
        out.push(r);
    }
    out
}

/// Time per call against N with whiskers, one line per variant (ok points only).
pub fn time_plot(fam: &Family, dev: &Device, df: &DeviceFamily) -> Option<Plot> {
    let styles = variant_styles(&fam.variants);
    let mut series = Vec::new();
    for v in &fam.variants {
        let rows = one_per_n(df.ok_rows().filter(|r| &r.variant == v));
        if rows.is_empty() {
            continue;
        }
        let points = rows
            .iter()
            .map(|r| {
                let m = r.median();
                let (lo, hi) = match r.spread_ns {
                    Some(s) => {
                        let lo = (m - s).max(r.min_ns.unwrap_or(m * 0.01).min(m));
                        (Some(lo * 1e-6), Some((m + s) * 1e-6))
                    }
                    None => (None, None),
                };
                XY {
                    x: r.n as f64,
                    y: m * 1e-6,
                    lo,
                    hi,
                }
            })
            .collect();
        series.push(Series {
            label: v.label(fam.show_scene),
            style: styles[v],
            points,
        });
    }
    if series.is_empty() {
        return None;
    }
    let mut notes = vec![
        "points: median time per call".into(),
        "whiskers: median ± 1.4826·MAD".into(),
        "(lower end clamped at the fastest sample)".into(),
    ];
    notes.extend(checks_notes(&series));
    Some(Plot {
        title: format!("{}: time per call — {}", fam.name, shorten(&dev.label, 60)),
        x: Axis::atoms(),
        y: Axis::new("time per call [ms]", Scale::Log10),
        series,
        hlines: Vec::new(),
        notes,
    })
}

/// Throughput in `unit` against N, one line per variant, with the device ceiling if known.
pub fn throughput_plot(fam: &Family, dev: &Device, df: &DeviceFamily, unit: &str) -> Option<Plot> {
    let styles = variant_styles(&fam.variants);
    let mut series = Vec::new();
    for v in &fam.variants {
        let rows =
            one_per_n(df.ok_rows().filter(|r| {
                &r.variant == v && r.per_s.is_some() && r.unit.as_deref() == Some(unit)
            }));
        if rows.is_empty() {
            continue;
        }
        series.push(Series {
            label: v.label(fam.show_scene),
            style: styles[v],
            points: rows
                .iter()
                .map(|r| XY::at(r.n as f64, r.per_s.unwrap_or(f64::NAN)))
                .collect(),
        });
    }
    if series.is_empty() {
        return None;
    }
    let mut hlines = Vec::new();
    let mut notes = vec!["throughput at the median time".into()];
    notes.extend(checks_notes(&series));
    match dev.ceiling(unit) {
        Some(c) => hlines.push(HLine {
            label: format!("ceiling {}", fmt_sci(c.value)),
            y: c.value,
            color: RGBColor(60, 60, 60),
        }),
        None => notes.push("no device ceiling in the data".into()),
    }
    // A log axis once the rates span two decades, so that slow variants are not squashed
    // against zero under the fast ones.
    let ys = series
        .iter()
        .flat_map(|s| s.points.iter().map(|p| p.y))
        .filter(|y| y.is_finite() && *y > 0.0);
    let (lo, hi) = ys.fold((f64::INFINITY, 0.0f64), |(lo, hi), y| {
        (lo.min(y), hi.max(y))
    });
    let y_scale = if hi >= 100.0 * lo {
        Scale::Log10
    } else {
        Scale::Linear
    };
    Some(Plot {
        title: format!("{}: throughput — {}", fam.name, shorten(&dev.label, 60)),
        x: Axis::atoms(),
        y: Axis {
            label: unit_per_s(unit),
            scale: y_scale,
        },
        series,
        hlines,
        notes,
    })
}

/// For a device: the variant with the highest throughput (in `unit`) at any N.
pub fn best_variant<'f>(df: &'f DeviceFamily, unit: &str) -> Option<&'f Variant> {
    df.ok_rows()
        .filter(|r| r.unit.as_deref() == Some(unit) && r.per_s.is_some())
        .fold(None::<&Row>, |best, r| match best {
            Some(b) if b.per_s >= r.per_s => Some(b),
            _ => Some(r),
        })
        .map(|r| &r.variant)
}

/// Every device's best variant (highest peak throughput) on one log-log figure.
pub fn devices_plot(fam: &Family, devices: &[Device], unit: &str) -> Option<Plot> {
    let mut series = Vec::new();
    let mut hlines = Vec::new();
    let mut missing_ceiling = false;
    // One series per adapter, however many files measured it: the file whose best variant
    // reaches the highest throughput.
    let peak = |df: &DeviceFamily, v: &Variant| {
        df.ok_rows()
            .filter(|r| &r.variant == v && r.unit.as_deref() == Some(unit))
            .filter_map(|r| r.per_s)
            .fold(0.0f64, f64::max)
    };
    let mut per_adapter: Vec<(&str, &DeviceFamily, &Variant, f64)> = Vec::new();
    for df in &fam.per_device {
        let Some(best) = best_variant(df, unit) else {
            continue;
        };
        let p = peak(df, best);
        let label = devices[df.device].label.as_str();
        match per_adapter.iter_mut().find(|(l, ..)| *l == label) {
            Some(e) if e.3 >= p => {}
            Some(e) => *e = (label, df, best, p),
            None => per_adapter.push((label, df, best, p)),
        }
    }
    for (_, df, best, _) in per_adapter {
        let dev = &devices[df.device];
        let color = device_color(df.device);
        let rows = one_per_n(df.ok_rows().filter(|r| {
            &r.variant == best && r.per_s.is_some() && r.unit.as_deref() == Some(unit)
        }));
        series.push(Series {
            label: format!(
                "{}\n{}",
                shorten(&dev.label, 44),
                best.label(fam.show_scene)
            ),
            style: SeriesStyle {
                color,
                dashed: false,
                hollow: false,
            },
            points: rows
                .iter()
                .map(|r| XY::at(r.n as f64, r.per_s.unwrap_or(f64::NAN)))
                .collect(),
        });
        match dev.ceiling(unit) {
            Some(c) => hlines.push(HLine {
                label: format!("ceiling {}\n{}", fmt_sci(c.value), shorten(&dev.label, 44)),
                y: c.value,
                color,
            }),
            None => missing_ceiling = true,
        }
    }
    if series.is_empty() {
        return None;
    }
    let mut notes = vec![
        "each device: the variant with the".into(),
        "highest throughput at any N".into(),
        "(of all its files)".into(),
    ];
    if missing_ceiling {
        notes.push("dashed: ceilings given in the data".into());
        notes.push("(not every device has one)".into());
    } else {
        notes.push("dashed: device ceilings".into());
    }
    Some(Plot {
        title: format!("{}: best variant per device", fam.name),
        x: Axis::atoms(),
        y: Axis {
            label: unit_per_s(unit),
            scale: Scale::Log10,
        },
        series,
        hlines,
        notes,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn tick_labels() {
        assert_eq!(fmt_dec_exp(1, -3), "0.001");
        assert_eq!(fmt_dec_exp(15, 11), "1.5e12");
        assert_eq!(fmt_dec_exp(20, 0), "20");
        assert_eq!(fmt_dec_exp(5, 5), "5e5");
        assert_eq!(fmt_dec_exp(25, -2), "0.25");
        let (major, _) = log2_ticks(800.0, 300000.0);
        assert_eq!(major.first().map(|t| t.label.as_str()), Some("2^10"));
        let (major, _) = linear_ticks(4.0e12);
        assert!(major.iter().any(|t| t.label == "2e12"));
        let (major, _) = linear_ticks_signed(-1.3, 1.1);
        let labels: Vec<&str> = major.iter().map(|t| t.label.as_str()).collect();
        assert_eq!(labels, ["-1", "-0.5", "0", "0.5", "1"]);
    }
}
