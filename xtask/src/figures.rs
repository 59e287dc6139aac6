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

pub const WIDTH: u32 = 900;
pub const HEIGHT: u32 = 600;
const FONT: &str = "sans-serif";

static FONT_BYTES: &[u8] = include_bytes!("../assets/DejaVuSans.ttf");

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
/// workgroup size, and dashed lines with hollow markers for `checked` shaders.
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
            let checked = v.checks == "checked";
            out.insert(
                v.clone(),
                SeriesStyle {
                    color: shade(TAB10[ki % TAB10.len()], t),
                    dashed: checked,
                    hollow: checked,
                },
            );
        }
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
    if series.iter().any(|s| s.style.dashed) {
        notes.push("dashed, hollow: checked shaders".into());
    }
    Some(Plot {
        title: format!("{}: time per call — {}", fam.name, shorten(&dev.label, 60)),
        x: Axis {
            label: "atoms N".into(),
            scale: Scale::Log2,
        },
        y: Axis {
            label: "time per call [ms]".into(),
            scale: Scale::Log10,
        },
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
                .map(|r| XY {
                    x: r.n as f64,
                    y: r.per_s.unwrap_or(f64::NAN),
                    lo: None,
                    hi: None,
                })
                .collect(),
        });
    }
    if series.is_empty() {
        return None;
    }
    let mut hlines = Vec::new();
    let mut notes = vec!["throughput at the median time".into()];
    if series.iter().any(|s| s.style.dashed) {
        notes.push("dashed, hollow: checked shaders".into());
    }
    match dev.ceiling(unit) {
        Some(c) => hlines.push(HLine {
            label: format!("ceiling {}", fmt_sci(c.value())),
            y: c.value(),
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
        x: Axis {
            label: "atoms N".into(),
            scale: Scale::Log2,
        },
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
                .map(|r| XY {
                    x: r.n as f64,
                    y: r.per_s.unwrap_or(f64::NAN),
                    lo: None,
                    hi: None,
                })
                .collect(),
        });
        match dev.ceiling(unit) {
            Some(c) => hlines.push(HLine {
                label: format!(
                    "ceiling {}\n{}",
                    fmt_sci(c.value()),
                    shorten(&dev.label, 44)
                ),
                y: c.value(),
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
        x: Axis {
            label: "atoms N".into(),
            scale: Scale::Log2,
        },
        y: Axis {
            label: unit_per_s(unit),
            scale: Scale::Log10,
        },
        series,
        hlines,
        notes,
    })
}

// ---------------------------------------------------------------------------------------------
// Ticks

struct Tick {
    value: f64,
    label: String,
}

/// `c·10^e` as text: plain decimals for moderate magnitudes, else `1.5e12`.
fn fmt_dec_exp(mut c: i64, mut e: i32) -> String {
    if c == 0 {
        return "0".into();
    }
    while c % 10 == 0 {
        c /= 10;
        e += 1;
    }
    let neg = c < 0;
    let digits = c.unsigned_abs().to_string();
    let mag = e + digits.len() as i32 - 1;
    let body = if (-3..5).contains(&mag) {
        if e >= 0 {
            format!("{digits}{}", "0".repeat(e as usize))
        } else {
            let point = digits.len() as i32 + e;
            if point > 0 {
                format!(
                    "{}.{}",
                    &digits[..point as usize],
                    &digits[point as usize..]
                )
            } else {
                format!("0.{}{digits}", "0".repeat((-point) as usize))
            }
        }
    } else if digits.len() == 1 {
        format!("{digits}e{mag}")
    } else {
        format!("{}.{}e{mag}", &digits[..1], &digits[1..])
    };
    if neg {
        format!("-{body}")
    } else {
        body
    }
}

fn log2_ticks(lo: f64, hi: f64) -> (Vec<Tick>, Vec<f64>) {
    let (a, b) = (lo.log2().ceil() as i32, hi.log2().floor() as i32);
    if b - a < 1 {
        return log10_ticks(lo, hi);
    }
    let step = ((b - a + 1) as f64 / 11.0).ceil().max(1.0) as i32;
    let mut major = Vec::new();
    let mut minor = Vec::new();
    for k in a..=b {
        let v = 2f64.powi(k);
        if (k - a) % step == 0 {
            major.push(Tick {
                value: v,
                label: if (0..4).contains(&k) {
                    fmt_dec_exp(1 << k, 0)
                } else {
                    format!("2^{k}")
                },
            });
        } else {
            minor.push(v);
        }
    }
    (major, minor)
}

fn log10_ticks(lo: f64, hi: f64) -> (Vec<Tick>, Vec<f64>) {
    let (a, b) = (lo.log10().floor() as i32, hi.log10().ceil() as i32);
    let decades = (lo.log10().ceil() as i32..=hi.log10().floor() as i32).count();
    let mantissas: &[i64] = match decades {
        0 => &[1, 2, 3, 4, 5, 6, 7, 8, 9],
        1..=3 => &[1, 2, 5],
        _ => &[1],
    };
    let step = (decades as f64 / 9.0).ceil().max(1.0) as i32;
    let mut major = Vec::new();
    let mut minor = Vec::new();
    for e in a..=b {
        for m in 1..=9i64 {
            let v = m as f64 * 10f64.powi(e);
            if v < lo || v > hi {
                continue;
            }
            if mantissas.contains(&m) && (m != 1 || e.rem_euclid(step) == 0) {
                major.push(Tick {
                    value: v,
                    label: fmt_dec_exp(m, e),
                });
            } else if m == 1 || step == 1 {
                minor.push(v);
            }
        }
    }
    (major, minor)
}

fn linear_ticks(hi: f64) -> (Vec<Tick>, Vec<f64>) {
    let raw = hi / 6.0;
    let e = raw.log10().floor() as i32;
    let f = raw / 10f64.powi(e);
    let s: i64 = if f <= 1.0 {
        1
    } else if f <= 2.0 {
        2
    } else if f <= 5.0 {
        5
    } else {
        10
    };
    let step = s as f64 * 10f64.powi(e);
    let mut major = Vec::new();
    let mut minor = Vec::new();
    let mut k: i64 = 0;
    while (k as f64) * step <= hi * (1.0 + 1e-9) {
        major.push(Tick {
            value: (k * s) as f64 * 10f64.powi(e),
            label: fmt_dec_exp(k * s, e),
        });
        let mid = (k as f64 + 0.5) * step;
        if mid <= hi {
            minor.push(mid);
        }
        k += 1;
    }
    (major, minor)
}

/// Ticks of a linear axis over [lo, hi] with lo < 0 (study data may be signed; sweep data
/// never is, and keeps [`linear_ticks`]).
fn linear_ticks_signed(lo: f64, hi: f64) -> (Vec<Tick>, Vec<f64>) {
    let raw = (hi - lo) / 6.0;
    let e = raw.log10().floor() as i32;
    let f = raw / 10f64.powi(e);
    let s: i64 = if f <= 1.0 {
        1
    } else if f <= 2.0 {
        2
    } else if f <= 5.0 {
        5
    } else {
        10
    };
    let step = s as f64 * 10f64.powi(e);
    let mut major = Vec::new();
    let mut minor = Vec::new();
    let (k0, k1) = ((lo / step).ceil() as i64, (hi / step).floor() as i64);
    for k in k0..=k1 {
        major.push(Tick {
            value: (k * s) as f64 * 10f64.powi(e),
            label: fmt_dec_exp(k * s, e),
        });
        let mid = (k as f64 + 0.5) * step;
        if mid <= hi {
            minor.push(mid);
        }
    }
    (major, minor)
}

struct AxisMap {
    scale: Scale,
    range: (f64, f64),
    major: Vec<Tick>,
    minor: Vec<f64>,
}

impl AxisMap {
    fn new(scale: Scale, values: &[f64]) -> Self {
        let vals: Vec<f64> = values
            .iter()
            .copied()
            .filter(|v| v.is_finite() && (scale == Scale::Linear || *v > 0.0))
            .collect();
        let min = vals.iter().copied().fold(f64::INFINITY, f64::min);
        let max = vals.iter().copied().fold(f64::NEG_INFINITY, f64::max);
        let (min, max) = if vals.is_empty() {
            (1.0, 10.0)
        } else {
            (min, max)
        };
        match scale {
            Scale::Linear if min < 0.0 => {
                let lo = min * 1.08;
                let hi = if max > 0.0 { max * 1.08 } else { 0.0 };
                let (major, minor) = linear_ticks_signed(lo, hi);
                AxisMap {
                    scale,
                    range: (lo, hi),
                    major,
                    minor,
                }
            }
            Scale::Linear => {
                let hi = if max > 0.0 { max * 1.08 } else { 1.0 };
                let (major, minor) = linear_ticks(hi);
                AxisMap {
                    scale,
                    range: (0.0, hi),
                    major,
                    minor,
                }
            }
            Scale::Log2 | Scale::Log10 => {
                // Pad by a fraction of the span (in log space), at least a sixth of a decade.
                let (l0, l1) = (min.log10(), max.log10());
                let pad = ((l1 - l0) * 0.06).max(0.17);
                let (lo, hi) = (10f64.powf(l0 - pad), 10f64.powf(l1 + pad));
                let (major, minor) = if scale == Scale::Log2 {
                    log2_ticks(lo, hi)
                } else {
                    log10_ticks(lo, hi)
                };
                AxisMap {
                    scale,
                    range: (l0 - pad, l1 + pad),
                    major,
                    minor,
                }
            }
        }
    }

    fn t(&self, v: f64) -> f64 {
        match self.scale {
            Scale::Linear => v,
            _ => v.log10(),
        }
    }

    fn label(&self, tv: f64) -> String {
        self.major
            .iter()
            .min_by(|a, b| {
                (self.t(a.value) - tv)
                    .abs()
                    .total_cmp(&(self.t(b.value) - tv).abs())
            })
            .map(|t| t.label.clone())
            .unwrap_or_default()
    }

    fn coord(&self) -> TickedAxis {
        TickedAxis {
            range: self.range,
            major: self.major.iter().map(|t| self.t(t.value)).collect(),
            minor: self.minor.iter().map(|v| self.t(*v)).collect(),
        }
    }
}

/// A linear f64 axis (of data or of log10 data) with explicit major and minor ticks.
struct TickedAxis {
    range: (f64, f64),
    major: Vec<f64>,
    minor: Vec<f64>,
}

impl Ranged for TickedAxis {
    type FormatOption = DefaultFormatting;
    type ValueType = f64;

    fn map(&self, v: &f64, limit: (i32, i32)) -> i32 {
        let (a, b) = self.range;
        if b == a {
            return (limit.0 + limit.1) / 2;
        }
        let f = (v - a) / (b - a);
        let len = f64::from(limit.1 - limit.0);
        limit.0 + (len * f + if len >= 0.0 { 1e-3 } else { -1e-3 }).round() as i32
    }

    fn key_points<H: KeyPointHint>(&self, hint: H) -> Vec<f64> {
        if hint.weight().allow_light_points() {
            self.minor.clone()
        } else {
            self.major.clone()
        }
    }

    fn range(&self) -> std::ops::Range<f64> {
        self.range.0..self.range.1
    }
}

// ---------------------------------------------------------------------------------------------
// Rendering

/// Renders `plot` to SVG and PNG bytes.
pub fn render(stem: &str, plot: &Plot) -> Result<Figure> {
    register_fonts()?;
    let mut svg = String::new();
    {
        let root = SVGBackend::with_string(&mut svg, (WIDTH, HEIGHT)).into_drawing_area();
        draw(&root, plot).map_err(|e| anyhow!("drawing {stem}.svg: {e}"))?;
        root.present()
            .map_err(|e| anyhow!("drawing {stem}.svg: {e}"))?;
    }
    let mut rgb = vec![255u8; (WIDTH * HEIGHT * 3) as usize];
    {
        let root = BitMapBackend::with_buffer(&mut rgb, (WIDTH, HEIGHT)).into_drawing_area();
        draw(&root, plot).map_err(|e| anyhow!("drawing {stem}.png: {e}"))?;
        root.present()
            .map_err(|e| anyhow!("drawing {stem}.png: {e}"))?;
    }
    let mut png_bytes = Vec::new();
    {
        let mut enc = png::Encoder::new(&mut png_bytes, WIDTH, HEIGHT);
        enc.set_color(png::ColorType::Rgb);
        enc.set_depth(png::BitDepth::Eight);
        let mut w = enc
            .write_header()
            .map_err(|e| anyhow!("encoding {stem}.png: {e}"))?;
        w.write_image_data(&rgb)
            .map_err(|e| anyhow!("encoding {stem}.png: {e}"))?;
        w.finish()
            .map_err(|e| anyhow!("encoding {stem}.png: {e}"))?;
    }
    Ok(Figure {
        svg: svg.into_bytes(),
        png: png_bytes,
    })
}

type DrawResult<T> = std::result::Result<T, Box<dyn std::error::Error>>;

fn draw<DB: DrawingBackend>(root: &DrawingArea<DB, Shift>, plot: &Plot) -> DrawResult<()>
where
    DB::ErrorType: 'static,
{
    root.fill(&WHITE)?;
    let area = root.titled(&plot.title, (FONT, 20).into_font())?;

    // Legend strip on the right, as wide as its longest entry.
    let legend_font = TextStyle::from((FONT, 13).into_font());
    let note_font = TextStyle::from((FONT, 12).into_font()).color(&RGBColor(80, 80, 80));
    let mut legend_w: u32 = 150;
    for s in plot
        .series
        .iter()
        .map(|s| &s.label)
        .chain(plot.hlines.iter().map(|h| &h.label))
        .flat_map(|l| l.lines())
    {
        let (w, _) = area.estimate_text_size(s, &legend_font)?;
        legend_w = legend_w.max(w + 54);
    }
    for n in &plot.notes {
        let (w, _) = area.estimate_text_size(n, &note_font)?;
        legend_w = legend_w.max(w + 20);
    }
    let legend_w = legend_w.min(WIDTH / 2 - 20);
    let (plot_area, legend_area) = area.split_horizontally(WIDTH - legend_w);

    let x = AxisMap::new(
        plot.x.scale,
        &plot
            .series
            .iter()
            .flat_map(|s| s.points.iter().map(|p| p.x))
            .collect::<Vec<_>>(),
    );
    let mut yvals: Vec<f64> = plot
        .series
        .iter()
        .flat_map(|s| s.points.iter().flat_map(|p| [Some(p.y), p.lo, p.hi]))
        .flatten()
        .collect();
    yvals.extend(plot.hlines.iter().map(|h| h.y));
    let y = AxisMap::new(plot.y.scale, &yvals);

    let mut chart = ChartBuilder::on(&plot_area)
        .margin(12)
        .x_label_area_size(48)
        .y_label_area_size(72)
        .build_cartesian_2d(x.coord(), y.coord())?;
    let xl = |v: &f64| x.label(*v);
    let yl = |v: &f64| y.label(*v);
    chart
        .configure_mesh()
        .x_desc(plot.x.label.as_str())
        .y_desc(plot.y.label.as_str())
        .axis_desc_style((FONT, 16).into_font())
        .label_style((FONT, 13).into_font())
        .x_label_formatter(&xl)
        .y_label_formatter(&yl)
        .bold_line_style(RGBColor(205, 205, 205))
        .light_line_style(RGBColor(238, 238, 238))
        .draw()?;

    let (x0, x1) = x.range;
    for h in &plot.hlines {
        let yy = y.t(h.y);
        chart.draw_series(std::iter::once(DashedPathElement::new(
            vec![(x0, yy), (x1, yy)],
            9,
            6,
            h.color.stroke_width(2),
        )))?;
    }
    for s in &plot.series {
        let pts: Vec<(f64, f64)> = s.points.iter().map(|p| (x.t(p.x), y.t(p.y))).collect();
        let line = s.style.color.stroke_width(2);
        if s.style.dashed {
            chart.draw_series(std::iter::once(DashedPathElement::new(
                pts.clone(),
                7,
                4,
                line,
            )))?;
        } else {
            chart.draw_series(LineSeries::new(pts.clone(), line))?;
        }
        let whisker = s.style.color.stroke_width(1);
        for p in &s.points {
            let (Some(lo), Some(hi)) = (p.lo, p.hi) else {
                continue;
            };
            if plot.y.scale != Scale::Linear && lo <= 0.0 {
                continue;
            }
            let (xx, ylo, yhi) = (x.t(p.x), y.t(lo), y.t(hi));
            chart.draw_series(std::iter::once(PathElement::new(
                vec![(xx, ylo), (xx, yhi)],
                whisker,
            )))?;
            for end in [ylo, yhi] {
                chart.draw_series(std::iter::once(
                    EmptyElement::at((xx, end)) + PathElement::new(vec![(-4, 0), (4, 0)], whisker),
                ))?;
            }
        }
        let marker = if s.style.hollow {
            s.style.color.stroke_width(2)
        } else {
            s.style.color.filled()
        };
        // Long series (a study's time trace) get small markers, so that the line stays visible.
        let radius = if pts.len() > 80 { 2 } else { 4 };
        chart.draw_series(pts.iter().map(|p| Circle::new(*p, radius, marker)))?;
        if s.style.hollow {
            chart.draw_series(
                pts.iter()
                    .map(|p| Circle::new(*p, radius / 2, WHITE.filled())),
            )?;
        }
    }

    // The legend; a label's second and later lines go under its first, closer together.
    let extra_lines: usize = plot
        .series
        .iter()
        .map(|s| &s.label)
        .chain(plot.hlines.iter().map(|h| &h.label))
        .map(|l| l.lines().count().saturating_sub(1))
        .sum();
    let n_entries = (plot.series.len() + plot.hlines.len()) as i32;
    let avail = HEIGHT as i32 - 60 - 16 * plot.notes.len() as i32 - 20 - 15 * extra_lines as i32;
    let spacing = (avail / n_entries.max(1)).clamp(11, 21);
    let mut yy = 22;
    let text_style = legend_font.pos(Pos::new(HPos::Left, VPos::Center));
    let label = |yy: &mut i32, text: &str| -> DrawResult<()> {
        for (i, line) in text.lines().enumerate() {
            if i > 0 {
                *yy += 15;
            }
            legend_area.draw_text(line, &text_style, (44, *yy))?;
        }
        Ok(())
    };
    for s in &plot.series {
        let line = s.style.color.stroke_width(2);
        if s.style.dashed {
            legend_area.draw(&DashedPathElement::new(vec![(8, yy), (36, yy)], 6, 3, line))?;
        } else {
            legend_area.draw(&PathElement::new(vec![(8, yy), (36, yy)], line))?;
        }
        if s.style.hollow {
            legend_area.draw(&Circle::new((22, yy), 4, line))?;
            legend_area.draw(&Circle::new((22, yy), 2, WHITE.filled()))?;
        } else {
            legend_area.draw(&Circle::new((22, yy), 4, s.style.color.filled()))?;
        }
        label(&mut yy, &s.label)?;
        yy += spacing;
    }
    for h in &plot.hlines {
        legend_area.draw(&DashedPathElement::new(
            vec![(8, yy), (36, yy)],
            6,
            3,
            h.color.stroke_width(2),
        ))?;
        label(&mut yy, &h.label)?;
        yy += spacing;
    }
    yy += 10;
    let note_style = note_font.pos(Pos::new(HPos::Left, VPos::Center));
    for n in &plot.notes {
        legend_area.draw_text(n, &note_style, (8, yy))?;
        yy += 16;
    }
    Ok(())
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
