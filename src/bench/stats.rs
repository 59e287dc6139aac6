//! Statistics over a validated sample set: only finite, positive durations get in.

/// Nanosecond samples, all finite and > 0.
#[derive(Clone, Debug, Default)]
pub struct Samples {
    ns: Vec<f64>,
}

impl Samples {
    /// Adds a sample; returns false (and keeps nothing) for a zero, negative or non-finite one.
    pub fn push(&mut self, ns: f64) -> bool {
        if ns.is_finite() && ns > 0.0 {
            self.ns.push(ns);
            true
        } else {
            false
        }
    }
    pub fn len(&self) -> usize {
        self.ns.len()
    }
    pub fn is_empty(&self) -> bool {
        self.ns.is_empty()
    }
    pub fn as_slice(&self) -> &[f64] {
        &self.ns
    }
    pub fn summary(&self) -> Option<Summary> {
        summarize(&self.ns)
    }
}

#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Summary {
    pub median: f64,
    pub min: f64,
    pub max: f64,
    pub mean: f64,
    pub mad: f64,
    pub stdev: f64,
    /// Relative noise of the median: 1.4826 * MAD / (median * sqrt(n)), the standard error of
    /// the median estimated robustly, relative to it.
    pub rel_noise: f64,
    pub n: usize,
}

pub fn median(sorted: &[f64]) -> f64 {
    let n = sorted.len();
    if n % 2 == 1 {
        sorted[n / 2]
    } else {
        0.5 * (sorted[n / 2 - 1] + sorted[n / 2])
    }
}

pub fn summarize(xs: &[f64]) -> Option<Summary> {
    if xs.is_empty() {
        return None;
    }
    let mut s = xs.to_vec();
    s.sort_by(|a, b| a.total_cmp(b));
    let med = median(&s);
    let mut dev: Vec<f64> = s.iter().map(|x| (x - med).abs()).collect();
    dev.sort_by(|a, b| a.total_cmp(b));
    let mad = median(&dev);
    let n = s.len();
    let mean = s.iter().sum::<f64>() / n as f64;
    let var = if n > 1 {
        s.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / (n - 1) as f64
    } else {
        0.0
    };
    let rel_noise = if n > 1 {
        1.4826 * mad / (med * (n as f64).sqrt())
    } else {
        f64::INFINITY
    };
    Some(Summary {
        median: med,
        min: s[0],
        max: s[n - 1],
        mean,
        mad,
        stdev: var.sqrt(),
        rel_noise,
        n,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn invalid_samples_are_refused() {
        let mut s = Samples::default();
        assert!(!s.push(0.0));
        assert!(!s.push(-5.0));
        assert!(!s.push(f64::NAN));
        assert!(!s.push(f64::INFINITY));
        assert!(s.push(3.0));
        assert_eq!(s.len(), 1);
    }

    #[test]
    fn summary_of_known_values() {
        let s = summarize(&[1.0, 2.0, 3.0, 4.0, 100.0]).unwrap();
        assert_eq!(s.median, 3.0);
        assert_eq!(s.min, 1.0);
        assert_eq!(s.max, 100.0);
        assert_eq!(s.mad, 1.0);
        assert_eq!(s.mean, 22.0);
        assert!((s.rel_noise - 1.4826 / (3.0 * 5f64.sqrt())).abs() < 1e-12);
    }
}
