//! Comparing sweeps point by point. Two kinds of evidence: paired rounds (`compare_rounds`),
//! sweeps of both sides measured alternately on one machine, from which a sign test draws
//! verdicts; and one document a side (`compare`), whose ratios are indicative only, because
//! one process a side says nothing of how much a time moves between processes. Both report a
//! status or correctness that got worse, and points that only one side has.

use super::results::{Document, Point, Status};

/// The reference every time of a one-document comparison is divided by: the calib-fma point.
pub const REFERENCE_ID: &str = "calib-fma/calibration/wg=256/checked";

#[derive(Clone, Copy, Debug, PartialEq, Eq, serde::Serialize)]
#[serde(rename_all = "kebab-case")]
pub enum Verdict {
    Faster,
    Slower,
    Same,
    Ambiguous,
    /// One document a side: the ratio is an observation, not a verdict.
    Indicative,
    /// The status or the correctness check got worse (ok -> failed, say).
    Worse,
    /// The status or check changed without getting worse (failed -> ok, say).
    StatusChanged,
    /// In the base documents only: listed, never a failure (a kernel dropped or renamed).
    OnlyInBase,
    /// In the new documents only: listed, nothing to compare it with.
    OnlyInNew,
}

impl Verdict {
    /// The word of the verdict column.
    pub fn label(self) -> &'static str {
        match self {
            Verdict::Faster => "Faster",
            Verdict::Slower => "Slower",
            Verdict::Same => "Same",
            Verdict::Ambiguous => "Ambiguous",
            Verdict::Indicative => "indicative",
            Verdict::Worse => "Worse",
            Verdict::StatusChanged => "status changed",
            Verdict::OnlyInBase => "only in base",
            Verdict::OnlyInNew => "only in new",
        }
    }
}

#[derive(Clone, Debug, serde::Serialize)]
pub struct Row {
    pub id: String,
    /// New time over base time (a one-document comparison divides both by the reference).
    pub ratio: Option<f64>,
    /// The round-to-round spread of the log ratio (paired rounds only).
    pub noise: Option<f64>,
    pub verdict: Verdict,
    pub note: String,
}

impl Row {
    fn settled(id: &str, verdict: Verdict, note: String) -> Row {
        Row {
            id: id.to_string(),
            ratio: None,
            noise: None,
            verdict,
            note,
        }
    }
}

#[derive(Clone, Debug, serde::Serialize)]
pub struct Comparison {
    pub rows: Vec<Row>,
    /// The relative change below which no difference is a change; None for one document a
    /// side, which draws no verdict of speed.
    pub threshold: Option<f64>,
    pub reference_ratio: Option<f64>,
}

impl Comparison {
    /// A clear slowdown (paired rounds only) or a worse status or check fails the gate; a
    /// point on one side only does not.
    pub fn failed(&self) -> bool {
        self.rows
            .iter()
            .any(|r| matches!(r.verdict, Verdict::Slower | Verdict::Worse))
    }

    /// How many rows have `verdict`.
    pub fn count(&self, verdict: Verdict) -> usize {
        self.rows.iter().filter(|r| r.verdict == verdict).count()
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

/// Ok above skipped above failed and unstable: a move down is worse.
fn status_rank(s: Status) -> u8 {
    match s {
        Status::Ok | Status::Noisy => 2,
        Status::Skipped => 1,
        Status::Failed | Status::Unstable => 0,
    }
}

/// How a point's status and check moved from `b` to `n`: `Worse` when either got worse,
/// `StatusChanged` when they differ otherwise, None when they agree.
fn status_change(b: &Point, n: &Point) -> Option<(Verdict, String)> {
    let (cb, cn) = (correctness_ok(b), correctness_ok(n));
    // ok and noisy are both timings: noise is what the paired rounds weigh, not a status move.
    let same = b.status == n.status || (b.status.is_timed() && n.status.is_timed());
    if same && cb == cn {
        return None;
    }
    let worse = status_rank(n.status) < status_rank(b.status) || (cb && !cn);
    let detail = n
        .correctness
        .as_ref()
        .filter(|_| !cn)
        .and_then(|c| c.detail.clone())
        .or_else(|| n.reason.clone());
    let word = |ok: bool| if ok { "ok" } else { "failed" };
    let mut moves = Vec::new();
    if b.status != n.status {
        moves.push(format!("status {} -> {}", b.status, n.status));
    }
    if cb != cn {
        moves.push(format!("check {} -> {}", word(cb), word(cn)));
    }
    let mut note = moves.join(", ");
    if let Some(d) = detail.filter(|d| !d.is_empty()) {
        note.push_str(&format!(": {d}"));
    }
    let verdict = if worse {
        Verdict::Worse
    } else {
        Verdict::StatusChanged
    };
    Some((verdict, note))
}

/// The ids to compare, calibration kernels aside: those of every base round in order, then
/// those that only the new rounds have.
fn point_ids(base: &[Document], new: &[Document]) -> Vec<String> {
    let mut ids: Vec<String> = Vec::new();
    for d in base.iter().chain(new) {
        for p in d.points.iter().filter(|p| !p.kernel.starts_with("calib-")) {
            if !ids.contains(&p.id) {
                ids.push(p.id.clone());
            }
        }
    }
    ids
}

fn find<'a>(d: &'a Document, id: &str) -> Option<&'a Point> {
    d.points.iter().find(|p| p.id == id)
}

/// Point `id` in each round as (base, new), or the row that settles it without timings: a
/// status or check that got worse in some round (which wins over everything else), a point on
/// one side only or in only some rounds, a status that changed.
fn pairs_or_row<'a>(
    id: &str,
    base: &'a [Document],
    new: &'a [Document],
) -> Result<Vec<(&'a Point, &'a Point)>, Row> {
    let rounds = base.len().min(new.len());
    let round = |i: usize| {
        if rounds > 1 {
            format!("round {}: ", i + 1)
        } else {
            String::new()
        }
    };
    let (mut in_base, mut in_new) = (0, 0);
    let mut pairs = Vec::new();
    let mut changed = None;
    for i in 0..rounds {
        let (b, n) = (find(&base[i], id), find(&new[i], id));
        in_base += usize::from(b.is_some());
        in_new += usize::from(n.is_some());
        let (Some(b), Some(n)) = (b, n) else {
            continue;
        };
        match status_change(b, n) {
            Some((Verdict::Worse, note)) => {
                return Err(Row::settled(id, Verdict::Worse, round(i) + &note))
            }
            Some((_, note)) => {
                changed.get_or_insert(round(i) + &note);
            }
            None => {}
        }
        pairs.push((b, n));
    }
    let sides = if rounds > 1 {
        format!(" ({rounds} rounds)")
    } else {
        String::new()
    };
    if in_new == 0 {
        return Err(Row::settled(
            id,
            Verdict::OnlyInBase,
            format!("absent from new{sides}: not counted"),
        ));
    }
    if in_base == 0 {
        return Err(Row::settled(
            id,
            Verdict::OnlyInNew,
            format!("absent from base{sides}: nothing to compare with"),
        ));
    }
    if pairs.len() < rounds {
        return Err(Row::settled(
            id,
            Verdict::Ambiguous,
            format!("in {in_base} of {rounds} base rounds and {in_new} of {rounds} new rounds"),
        ));
    }
    if let Some(note) = changed {
        return Err(Row::settled(id, Verdict::StatusChanged, note));
    }
    Ok(pairs)
}

/// One document a side: each point's time over the base's, both divided by the calibration
/// kernel of their own sweep (so that a machine slower overall does not show), as an
/// `Indicative` ratio. No verdict of speed: the within-sweep noise (MAD) is not the noise
/// between two processes, which one process a side cannot measure. Status and checks are
/// compared as in paired rounds.
pub fn compare(base: &Document, new: &Document) -> Comparison {
    let (base, new) = (std::slice::from_ref(base), std::slice::from_ref(new));
    let reference = |d: &[Document]| find(&d[0], REFERENCE_ID).and_then(median_and_noise);
    let reference_ratio = match (reference(base), reference(new)) {
        (Some(b), Some(n)) if b.0 > 0.0 => Some(n.0 / b.0),
        _ => None,
    };
    let rows = point_ids(base, new)
        .iter()
        .map(|id| {
            let pairs = match pairs_or_row(id, base, new) {
                Ok(pairs) => pairs,
                Err(row) => return row,
            };
            let (b, n) = pairs[0];
            match (median_and_noise(b), median_and_noise(n)) {
                (Some((tb, _)), Some((tn, _))) if tb > 0.0 => {
                    let ratio = tn / tb / reference_ratio.unwrap_or(1.0);
                    Row {
                        id: id.clone(),
                        ratio: Some(ratio),
                        noise: None,
                        verdict: Verdict::Indicative,
                        note: format!("{:+.1}%, one process a side", 100.0 * (ratio - 1.0)),
                    }
                }
                _ => Row::settled(
                    id,
                    Verdict::Ambiguous,
                    format!("not timed on both sides (status {})", b.status),
                ),
            }
        })
        .collect();
    Comparison {
        rows,
        threshold: None,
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

/// Compares sweeps measured in paired rounds on one machine: `base[i]` and `new[i]` ran one
/// just after the other (A B, then B A, ...), so slow drift of the machine hits both sides of
/// a pair alike and no calibration kernel is needed. A point is `Slower` only when its median
/// ratio new/base is above `1 + threshold` and the new side was slower in enough rounds for a
/// one-sided sign test at `alpha` (a point that jumps between two speeds from process to
/// process cannot pass that test by chance). A status or check that got worse in any round is
/// `Worse`.
pub fn compare_rounds(
    base: &[Document],
    new: &[Document],
    threshold: f64,
    alpha: f64,
) -> Comparison {
    let rounds = base.len().min(new.len());
    let (base, new) = (&base[..rounds], &new[..rounds]);
    let mut rows = Vec::new();
    for id in point_ids(base, new) {
        let pairs = match pairs_or_row(&id, base, new) {
            Ok(pairs) => pairs,
            Err(row) => {
                rows.push(row);
                continue;
            }
        };
        let ratios: Vec<f64> = pairs
            .iter()
            .filter_map(|(b, n)| match (median_and_noise(b), median_and_noise(n)) {
                (Some((tb, _)), Some((tn, _))) if tb > 0.0 => Some(tn / tb),
                _ => None,
            })
            .collect();
        if ratios.len() < rounds {
            let status = pairs[0].0.status;
            let note = if ratios.is_empty() && !status.is_timed() {
                format!("{status} in every round on both sides")
            } else {
                format!("timed in {} of {rounds} rounds", ratios.len())
            };
            rows.push(Row::settled(&id, Verdict::Ambiguous, note));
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
        rows.push(Row {
            id,
            ratio: Some(ratio),
            noise: Some(spread),
            verdict,
            note,
        });
    }
    Comparison {
        rows,
        threshold: Some(threshold),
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
