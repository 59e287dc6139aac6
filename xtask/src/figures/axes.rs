//! Axis ticks and the mapping of linear, log2 and log10 axes onto one coordinate type.

use super::*;

pub(super) struct Tick {
    pub(super) value: f64,
    pub(super) label: String,
}

/// `c·10^e` as text: plain decimals for moderate magnitudes, else `1.5e12`.
pub(super) fn fmt_dec_exp(mut c: i64, mut e: i32) -> String {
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

pub(super) fn log2_ticks(lo: f64, hi: f64) -> (Vec<Tick>, Vec<f64>) {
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

pub(super) fn log10_ticks(lo: f64, hi: f64) -> (Vec<Tick>, Vec<f64>) {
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

/// The step of a linear axis near `raw`: s · 10^e with s in 1, 2, 5, 10, and the step itself.
fn nice_step(raw: f64) -> (i64, i32, f64) {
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
    (s, e, s as f64 * 10f64.powi(e))
}

pub(super) fn linear_ticks(hi: f64) -> (Vec<Tick>, Vec<f64>) {
    let raw = hi / 6.0;
    let (s, e, step) = nice_step(raw);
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
pub(super) fn linear_ticks_signed(lo: f64, hi: f64) -> (Vec<Tick>, Vec<f64>) {
    let raw = (hi - lo) / 6.0;
    let (s, e, step) = nice_step(raw);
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

pub(super) struct AxisMap {
    scale: Scale,
    pub(super) range: (f64, f64),
    major: Vec<Tick>,
    minor: Vec<f64>,
}

impl AxisMap {
    pub(super) fn new(scale: Scale, values: &[f64]) -> Self {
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

    pub(super) fn t(&self, v: f64) -> f64 {
        match self.scale {
            Scale::Linear => v,
            _ => v.log10(),
        }
    }

    pub(super) fn label(&self, tv: f64) -> String {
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

    pub(super) fn coord(&self) -> TickedAxis {
        TickedAxis {
            range: self.range,
            major: self.major.iter().map(|t| self.t(t.value)).collect(),
            minor: self.minor.iter().map(|v| self.t(*v)).collect(),
        }
    }
}

/// A linear f64 axis (of data or of log10 data) with explicit major and minor ticks.
pub(super) struct TickedAxis {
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
