//! Small statistics and formatting helpers. Every number that reaches a report file goes
//! through one of the fixed-precision formatters here, so that output is deterministic.

use std::cmp::Ordering;

/// Scale factor from the MAD to a robust estimate of the standard deviation (normal data).
pub const MAD_TO_SIGMA: f64 = 1.4826;

pub fn median(values: &[f64]) -> Option<f64> {
    let mut v: Vec<f64> = values.iter().copied().filter(|x| x.is_finite()).collect();
    if v.is_empty() {
        return None;
    }
    v.sort_by(|a, b| a.total_cmp(b));
    let n = v.len();
    Some(if n % 2 == 1 {
        v[n / 2]
    } else {
        0.5 * (v[n / 2 - 1] + v[n / 2])
    })
}

/// Median absolute deviation from the median.
pub fn mad(values: &[f64]) -> Option<f64> {
    let m = median(values)?;
    let dev: Vec<f64> = values.iter().map(|x| (x - m).abs()).collect();
    median(&dev)
}

/// The fewest samples for which two order statistics cover the median with 95%: with n = 6
/// the smallest and the largest do so with probability 1 - 2 / 2^6 = 0.969.
pub const MIN_CI_SAMPLES: usize = 6;

/// A distribution-free 95% confidence interval of the median from order statistics: the
/// ranks n/2 -/+ 1.96 sqrt(n) / 2 of the sorted samples (the normal approximation to the
/// binomial, clamped to the extremes). `None` with fewer than [`MIN_CI_SAMPLES`] samples.
pub fn median_ci95(values: &[f64]) -> Option<(f64, f64)> {
    let mut v: Vec<f64> = values.iter().copied().filter(|x| x.is_finite()).collect();
    if v.len() < MIN_CI_SAMPLES {
        return None;
    }
    v.sort_by(|a, b| a.total_cmp(b));
    let n = v.len() as f64;
    let half = 1.96 * n.sqrt() / 2.0;
    // 1-based ranks j and k, as in the textbook interval [X(j), X(k)].
    let j = ((n / 2.0 - half).floor() as usize).max(1);
    let k = ((n / 2.0 + half).ceil() as usize + 1).min(v.len());
    Some((v[j - 1], v[k - 1]))
}

/// The interval of [`median_ci95`] relative to the median, as `-a% / +b% (n = N)`, or why
/// there is none.
pub fn fmt_ci(samples: &[f64], median: Option<f64>) -> String {
    match (median_ci95(samples), median) {
        (Some((lo, hi)), Some(m)) if m > 0.0 => format!(
            "-{} / +{} (n = {})",
            fmt_pct((m - lo).max(0.0) / m),
            fmt_pct((hi - m).max(0.0) / m),
            samples.len()
        ),
        _ => format!("n = {} < {MIN_CI_SAMPLES}: no interval", samples.len()),
    }
}

/// A finite, strictly positive value, or `None`.
pub fn positive(v: Option<f64>) -> Option<f64> {
    v.filter(|x| x.is_finite() && *x > 0.0)
}

/// Orders strings with embedded numbers naturally: `v2` < `v10`.
pub fn natural_cmp(a: &str, b: &str) -> Ordering {
    fn chunks(s: &str) -> Vec<(bool, &str)> {
        let mut out = Vec::new();
        let mut start = 0;
        let bytes = s.as_bytes();
        for i in 1..=bytes.len() {
            if i == bytes.len() || bytes[i].is_ascii_digit() != bytes[start].is_ascii_digit() {
                out.push((bytes[start].is_ascii_digit(), &s[start..i]));
                start = i;
            }
        }
        out
    }
    if a.is_empty() || b.is_empty() {
        return a.cmp(b);
    }
    let (ca, cb) = (chunks(a), chunks(b));
    for (x, y) in ca.iter().zip(cb.iter()) {
        let ord = match (x, y) {
            ((true, x), (true, y)) => {
                let (xt, yt) = (x.trim_start_matches('0'), y.trim_start_matches('0'));
                xt.len().cmp(&yt.len()).then_with(|| xt.cmp(yt))
            }
            ((_, x), (_, y)) => x.cmp(y),
        };
        if ord != Ordering::Equal {
            return ord;
        }
    }
    ca.len().cmp(&cb.len()).then_with(|| a.cmp(b))
}

/// Lower-case ASCII alphanumeric runs joined by `-`, at most 60 characters.
pub fn slugify(s: &str) -> String {
    let mut out = String::new();
    let mut dash = false;
    for c in s.chars() {
        if c.is_ascii_alphanumeric() {
            if dash && !out.is_empty() {
                out.push('-');
            }
            dash = false;
            out.push(c.to_ascii_lowercase());
        } else {
            dash = true;
        }
    }
    if out.len() > 60 {
        out.truncate(60);
        while out.ends_with('-') {
            out.pop();
        }
    }
    if out.is_empty() {
        out.push_str("unknown");
    }
    out
}

/// A duration given in ns, with 3 significant digits and a unit that fits: `12.3 µs`.
pub fn fmt_time_ns(ns: f64) -> String {
    if !ns.is_finite() {
        return "—".into();
    }
    let (v, unit) = if ns.abs() >= 1e9 {
        (ns / 1e9, "s")
    } else if ns.abs() >= 1e6 {
        (ns / 1e6, "ms")
    } else if ns.abs() >= 1e3 {
        (ns / 1e3, "µs")
    } else {
        (ns, "ns")
    };
    format!("{} {unit}", fmt_sig(v, 3))
}

/// `v` with `sig` significant digits in plain decimal notation (meant for |v| in 1e-3..1e6).
pub fn fmt_sig(v: f64, sig: i32) -> String {
    if v == 0.0 || !v.is_finite() {
        return if v == 0.0 { "0".into() } else { "—".into() };
    }
    let mag = v.abs().log10().floor() as i32;
    let decimals = (sig - 1 - mag).max(0) as usize;
    format!("{v:.decimals$}")
}

/// Scientific notation with 3 significant digits: `1.23e12`.
pub fn fmt_sci(v: f64) -> String {
    if !v.is_finite() {
        return "—".into();
    }
    format!("{v:.2e}")
}

/// A ratio with 2 decimals: `1.04`.
pub fn fmt_ratio(v: f64) -> String {
    if !v.is_finite() {
        return "—".into();
    }
    format!("{v:.2}")
}

/// A fraction as a percentage with one decimal: `54.1%`.
pub fn fmt_pct(v: f64) -> String {
    if !v.is_finite() {
        return "—".into();
    }
    format!("{:.1}%", v * 100.0)
}

/// An atom count: `2^k` when it is a power of two, else the integer.
pub fn fmt_n(n: u64) -> String {
    if n >= 16 && n.is_power_of_two() {
        format!("2^{}", n.trailing_zeros())
    } else {
        n.to_string()
    }
}

/// An atom count for prose: `65536 (2^16)`, or the plain integer.
pub fn fmt_n_long(n: u64) -> String {
    if n >= 16 && n.is_power_of_two() {
        format!("{n} (2^{})", n.trailing_zeros())
    } else {
        n.to_string()
    }
}

/// Rounds to 2 significant digits, for interpolated (approximate) atom counts.
pub fn round_sig2(x: f64) -> u64 {
    if !(x.is_finite() && x > 0.0) {
        return 0;
    }
    let mag = 10f64.powi(x.log10().floor() as i32 - 1);
    ((x / mag).round() * mag).round() as u64
}

/// Escapes text for a markdown table cell.
pub fn cell(s: &str) -> String {
    s.replace('|', "\\|").replace(['\n', '\r'], " ")
}

/// Shortens `s` to at most `max` characters, with an ellipsis.
pub fn shorten(s: &str, max: usize) -> String {
    if s.chars().count() <= max {
        s.to_string()
    } else {
        let mut t: String = s.chars().take(max.saturating_sub(1)).collect();
        t.push('…');
        t
    }
}

#[cfg(test)]
mod tests {

    #[test]
    fn median_interval_needs_six_samples_and_covers_the_median() {
        assert_eq!(median_ci95(&[1.0, 2.0, 3.0, 4.0, 5.0]), None);
        assert_eq!(
            median_ci95(&[6.0, 1.0, 5.0, 2.0, 4.0, 3.0]),
            Some((1.0, 6.0))
        );
        let v: Vec<f64> = (1..=100).map(f64::from).collect();
        assert_eq!(median_ci95(&v), Some((40.0, 61.0)));
        assert_eq!(fmt_ci(&[1.0], Some(1.0)), "n = 1 < 6: no interval");
    }

    use super::*;

    #[test]
    fn basics() {
        assert_eq!(median(&[3.0, 1.0, 2.0]), Some(2.0));
        assert_eq!(median(&[4.0, 1.0, 2.0, 3.0]), Some(2.5));
        assert_eq!(mad(&[1.0, 2.0, 3.0, 4.0, 100.0]), Some(1.0));
        assert_eq!(natural_cmp("collision-v2", "collision-v10"), Ordering::Less);
        assert_eq!(
            slugify("NVIDIA H100 80GB HBM3 (Vulkan)"),
            "nvidia-h100-80gb-hbm3-vulkan"
        );
        assert_eq!(fmt_time_ns(12345.0), "12.3 µs");
        assert_eq!(fmt_time_ns(2.5e9), "2.50 s");
        assert_eq!(fmt_sci(3.7e12), "3.70e12");
        assert_eq!(fmt_n(4096), "2^12");
        assert_eq!(round_sig2(5837.0), 5800);
    }
}
