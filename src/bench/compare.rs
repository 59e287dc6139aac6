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
