//! Comparing two sweeps point by point, aware of the noise. Each kernel's time is taken
//! relative to the calibration kernel timed in the same sweep, so a machine that is slower
//! overall raises no alarm; a slowdown of the kernel itself does.

use super::results::{Document, Point, Status};

/// The reference every time is divided by: the calib-fma point.
pub const REFERENCE_ID: &str = "calib-fma/calibration/wg=256/checked";

#[derive(Clone, Copy, Debug, PartialEq, Eq, serde::Serialize)]
#[serde(rename_all = "kebab-case")]
pub enum Verdict {
    Faster,
    Slower,
    Same,
    Ambiguous,
    /// Correctness got worse (or the point stopped being ok).
    Worse,
    Missing,
}

#[derive(Clone, Debug, serde::Serialize)]
pub struct Row {
    pub id: String,
    /// New normalised time over base normalised time.
    pub ratio: Option<f64>,
    /// Three combined standard errors, relative.
    pub noise: Option<f64>,
    pub verdict: Verdict,
    pub note: String,
}

#[derive(Clone, Debug, serde::Serialize)]
pub struct Comparison {
    pub rows: Vec<Row>,
    pub threshold: f64,
    pub reference_ratio: Option<f64>,
}

impl Comparison {
    /// A clear slowdown or a worse correctness figure fails the gate.
    pub fn failed(&self) -> bool {
        self.rows.iter().any(|r| {
            matches!(
                r.verdict,
                Verdict::Slower | Verdict::Worse | Verdict::Missing
            )
        })
    }
}

fn median_and_noise(p: &Point) -> Option<(f64, f64)> {
    let t = p.timing.as_ref()?;
    Some((
        t.median_ns,
        if t.rel_noise.is_finite() {
            t.rel_noise
        } else {
            1.0
        },
    ))
}

fn correctness_ok(p: &Point) -> bool {
    p.correctness.as_ref().is_none_or(|c| c.ok)
}

/// `threshold` is the relative change below which a difference is never called a change,
/// however small the noise (run-to-run drift of the device).
pub fn compare(base: &Document, new: &Document, threshold: f64) -> Comparison {
    let find = |d: &Document, id: &str| d.points.iter().find(|p| p.id == id).cloned();
    let refs = (
        find(base, REFERENCE_ID).and_then(|p| median_and_noise(&p)),
        find(new, REFERENCE_ID).and_then(|p| median_and_noise(&p)),
    );
    let reference_ratio = match refs {
        (Some(b), Some(n)) => Some(n.0 / b.0),
        _ => None,
    };
    let mut rows = Vec::new();
    for b in base
        .points
        .iter()
        .filter(|p| p.id != REFERENCE_ID && p.kernel != "calib-copy")
    {
        let Some(n) = find(new, &b.id) else {
            rows.push(Row {
                id: b.id.clone(),
                ratio: None,
                noise: None,
                verdict: Verdict::Missing,
                note: "absent from the new run".into(),
            });
            continue;
        };
        if b.status == Status::Ok && n.status != Status::Ok {
            rows.push(Row {
                id: b.id.clone(),
                ratio: None,
                noise: None,
                verdict: Verdict::Worse,
                note: format!(
                    "status {:?} -> {:?}: {}",
                    b.status,
                    n.status,
                    n.reason.clone().unwrap_or_default()
                ),
            });
            continue;
        }
        if correctness_ok(b) && !correctness_ok(&n) {
            let detail = n
                .correctness
                .as_ref()
                .and_then(|c| c.detail.clone())
                .unwrap_or_default();
            rows.push(Row {
                id: b.id.clone(),
                ratio: None,
                noise: None,
                verdict: Verdict::Worse,
                note: format!("correctness failed: {detail}"),
            });
            continue;
        }
        let (Some((tb, nb)), Some((tn, nn))) = (median_and_noise(b), median_and_noise(&n)) else {
            rows.push(Row {
                id: b.id.clone(),
                ratio: None,
                noise: None,
                verdict: Verdict::Ambiguous,
                note: "not timed in both runs".into(),
            });
            continue;
        };
        let (ref_ratio, ref_noise) = match refs {
            (Some(rb), Some(rn)) => (rn.0 / rb.0, rb.1.powi(2) + rn.1.powi(2)),
            _ => (1.0, 0.0),
        };
        let ratio = (tn / tb) / ref_ratio;
        let noise = 3.0 * (nb.powi(2) + nn.powi(2) + ref_noise).sqrt();
        let change = ratio - 1.0;
        let beyond_noise = change.abs() > noise;
        let beyond_threshold = change.abs() > threshold;
        let verdict = if beyond_noise && beyond_threshold {
            if change > 0.0 {
                Verdict::Slower
            } else {
                Verdict::Faster
            }
        } else if !beyond_noise && !beyond_threshold {
            Verdict::Same
        } else {
            Verdict::Ambiguous
        };
        rows.push(Row {
            id: b.id.clone(),
            ratio: Some(ratio),
            noise: Some(noise),
            verdict,
            note: format!(
                "{:+.1}% (noise ±{:.1}%, threshold {:.0}%)",
                100.0 * change,
                100.0 * noise,
                100.0 * threshold
            ),
        });
    }
    Comparison {
        rows,
        threshold,
        reference_ratio,
    }
}

/// The fewest paired rounds with which a sign test can reach `alpha`: with R rounds the
/// smallest one-sided p-value is 2^-R.
pub fn min_rounds(alpha: f64) -> usize {
    (1..=64)
        .find(|&r| 0.5f64.powi(r as i32) < alpha)
        .unwrap_or(64)
}

/// One-sided sign test: the probability that at least `k` of `r` fair coin flips land heads.
pub fn sign_test_p(k: usize, r: usize) -> f64 {
    let mut choose = 1.0f64;
    let mut tail = 0.0;
    for i in 0..=r {
        if i >= k {
            tail += choose;
        }
        choose = choose * (r - i) as f64 / (i + 1) as f64;
    }
    tail * 0.5f64.powi(r as i32)
}

/// Compares sweeps measured in paired rounds on one machine: `base[i]` ran just before
/// `new[i]` (A B A B ...), so slow drift of the machine hits both sides of a pair alike and
/// no calibration kernel is needed. A point is `Slower` only when its median ratio new/base is
/// above `1 + threshold` and the new side was slower in enough rounds for a one-sided sign
/// test at `alpha` (a point that jumps between two speeds from process to process cannot
/// pass that test by chance). Any change of status or correctness in any round is `Worse`.
pub fn compare_rounds(
    base: &[Document],
    new: &[Document],
    threshold: f64,
    alpha: f64,
) -> Comparison {
    let rounds = base.len().min(new.len());
    fn find<'a>(d: &'a Document, id: &str) -> Option<&'a Point> {
        d.points.iter().find(|p| p.id == id)
    }
    let mut rows = Vec::new();
    let row = |id: &str, ratio, noise, verdict, note: String| Row {
        id: id.to_string(),
        ratio,
        noise,
        verdict,
        note,
    };
    for b0 in base[0]
        .points
        .iter()
        .filter(|p| !p.kernel.starts_with("calib-"))
    {
        let id = b0.id.as_str();
        let mut ratios = Vec::new();
        let mut problem = None;
        for i in 0..rounds {
            let (Some(b), Some(n)) = (find(&base[i], id), find(&new[i], id)) else {
                problem = Some((Verdict::Missing, format!("absent from round {}", i + 1)));
                break;
            };
            if b.status != n.status || correctness_ok(b) != correctness_ok(n) {
                let detail = n
                    .correctness
                    .as_ref()
                    .and_then(|c| c.detail.clone())
                    .or_else(|| n.reason.clone())
                    .unwrap_or_default();
                problem = Some((
                    Verdict::Worse,
                    format!(
                        "round {}: status {:?} -> {:?}, correctness ok {} -> {}: {detail}",
                        i + 1,
                        b.status,
                        n.status,
                        correctness_ok(b),
                        correctness_ok(n)
                    ),
                ));
                break;
            }
            match (median_and_noise(b), median_and_noise(n)) {
                (Some((tb, _)), Some((tn, _))) if tb > 0.0 => ratios.push(tn / tb),
                _ => {}
            }
        }
        if let Some((verdict, note)) = problem {
            rows.push(row(id, None, None, verdict, note));
            continue;
        }
        if ratios.len() < rounds {
            let note = if ratios.is_empty() && b0.status != Status::Ok {
                format!("{:?} in every round on both sides", b0.status)
            } else {
                format!("timed in {} of {rounds} rounds", ratios.len())
            };
            rows.push(row(id, None, None, Verdict::Ambiguous, note));
            continue;
        }
        let mut logs: Vec<f64> = ratios.iter().map(|r| r.ln()).collect();
        logs.sort_by(f64::total_cmp);
        let med = super::stats::median(&logs);
        let mut dev: Vec<f64> = logs.iter().map(|l| (l - med).abs()).collect();
        dev.sort_by(f64::total_cmp);
        let spread = 1.4826 * super::stats::median(&dev);
        let slower = ratios.iter().filter(|&&r| r > 1.0).count();
        let faster = ratios.iter().filter(|&&r| r < 1.0).count();
        // Rounds with no difference at all carry no sign (the standard sign test drops them).
        let signed = slower + faster;
        let (p_slow, p_fast) = (sign_test_p(slower, signed), sign_test_p(faster, signed));
        let ratio = med.exp();
        let bound = (1.0 + threshold).ln();
        let verdict = if med > bound && p_slow < alpha {
            Verdict::Slower
        } else if med < -bound && p_fast < alpha {
            Verdict::Faster
        } else if med.abs() <= bound {
            Verdict::Same
        } else {
            Verdict::Ambiguous
        };
        let note = format!(
            "{:+.1}% median of {rounds} paired rounds; new slower in {slower} (sign test p = {:.3}), \
             faster in {faster} (p = {:.3}); round-to-round spread ±{:.1}%; threshold {:.0}%",
            100.0 * (ratio - 1.0),
            p_slow,
            p_fast,
            100.0 * spread,
            100.0 * threshold
        );
        rows.push(row(id, Some(ratio), Some(spread), verdict, note));
    }
    Comparison {
        rows,
        threshold,
        reference_ratio: None,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn sign_test_tails_are_binomial() {
        assert!((sign_test_p(6, 6) - 1.0 / 64.0).abs() < 1e-12);
        assert!((sign_test_p(5, 6) - 7.0 / 64.0).abs() < 1e-12);
        assert!((sign_test_p(0, 6) - 1.0).abs() < 1e-12);
        assert_eq!(min_rounds(0.05), 5);
    }
}
