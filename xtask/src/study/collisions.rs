//! Conclusions of the collision-response studies (singularity, tunnelling, clusters, sticking), computed from their series.

use super::*;

pub(super) fn singularity_conclusions(doc: &StudyDoc) -> Vec<String> {
    let (Some(rot), Some(proj)) = (pts(doc, "rotation"), pts(doc, "projection")) else {
        return Vec::new();
    };
    let mut out = Vec::new();
    let mut r = rot.to_vec();
    r.sort_by(|a, b| b.0.total_cmp(&a.0));
    let (x0, r0) = r[0];
    out.push(format!(
        "At the largest δ measured, {}, the rotation's largest error is {} and the projection's {}.",
        fmt_sci(x0),
        fmt_sci(r0),
        y_at(proj, x0).map(fmt_sci).unwrap_or_else(|| "not measured".into())
    ));
    let threshold = 1e-3;
    match r.iter().position(|p| p.1 > threshold) {
        Some(start) => {
            let mut end = start;
            while end + 1 < r.len() && r[end + 1].1 > threshold {
                end += 1;
            }
            let mut line = format!(
                "The rotation's error exceeds 1e-3 at every δ from {} down to {}",
                fmt_sci(r[start].0),
                fmt_sci(r[end].0)
            );
            if end + 1 < r.len() {
                let (xl, yl) = r[r.len() - 1];
                let _ = write!(
                    line,
                    "; below that it falls again, to {} at δ = {}: there 1 + x_i rounds to 0 in \
                     f32 and M falls back to the identity, which is nearly right so close to −x",
                    fmt_sci(yl),
                    fmt_sci(xl)
                );
            } else {
                line.push_str(" (the smallest δ measured)");
            }
            line.push('.');
            out.push(line);
        }
        None => out.push(format!(
            "The rotation's error stays below 1e-3 at every δ measured (at most {}).",
            fmt_sci(max_y(&r).1)
        )),
    }
    let (xp, yp) = max_y(&r);
    let pp = y_at(proj, xp);
    out.push(format!(
        "The rotation's worst error is {} at δ = {}{}.",
        fmt_sci(yp),
        fmt_sci(xp),
        pp.filter(|p| *p > 0.0)
            .map(|p| format!(", {} times the projection's there", times(yp / p)))
            .unwrap_or_default()
    ));
    let (xq, yq) = max_y(proj);
    out.push(format!(
        "The projection's error stays below {} at every δ: at most {} (at δ = {}).",
        decade_above(yq),
        fmt_sci(yq),
        fmt_sci(xq)
    ));
    let wins = r
        .iter()
        .filter(|(x, y)| y_at(proj, *x).is_some_and(|p| p <= *y))
        .count();
    if wins == r.len() {
        out.push(format!(
            "**The projection is the more accurate method at every δ measured** ({wins} of {}).",
            r.len()
        ));
    } else {
        out.push(format!(
            "The projection is at least as accurate as the rotation at {wins} of {} values of δ.",
            r.len()
        ));
    }
    if let (Some(rm), Some(pm)) = (pts(doc, "rotation, median"), pts(doc, "projection, median")) {
        let (x_peak, _) = max_y(rm);
        let fit: Vec<(f64, f64)> = rm
            .iter()
            .copied()
            .filter(|&(x, y)| x > x_peak && y < 0.1 && y_at(pm, x).is_some_and(|p| y > 10.0 * p))
            .collect();
        if let Some(slope) = log_slope(&fit) {
            let lo = fit.iter().map(|p| p.0).fold(f64::INFINITY, f64::min);
            let hi = fit.iter().map(|p| p.0).fold(0.0, f64::max);
            let mut line = format!(
                "Above the f32 floor, the rotation's median error grows as δ^{:.2} (least-squares \
                 fit over δ from {} to {})",
                slope,
                fmt_sci(hi),
                fmt_sci(lo)
            );
            if (-1.3..=-0.7).contains(&slope) {
                line.push_str(
                    ", as expected from a rounding error of 1 + x_i amplified by 1/(1 + x_i)",
                );
            }
            line.push('.');
            out.push(line);
        }
    }
    out
}

pub(super) fn tunnelling_conclusions(doc: &StudyDoc) -> Vec<String> {
    let mut out = Vec::new();
    if let (Some(m), Some(e)) = (
        pts(doc, "measured, random b"),
        pts(doc, "expected, random b"),
    ) {
        let m = sorted_by_x(m);
        out.extend(random_b_misses(&m, e));
        out.extend(expectation_deviation(doc, &m, e));
    }
    if let (Some(m), Some(e)) = (
        pts(doc, "measured, head-on (b = 0)"),
        pts(doc, "expected, head-on (b = 0)"),
    ) {
        out.push(head_on_misses(&sorted_by_x(m), e));
    }
    out
}

/// With a random impact parameter (`m` sorted by x): the missed fraction at the largest
/// s/(2r), and where the first pairs are missed.
fn random_b_misses(m: &[(f64, f64)], e: &[(f64, f64)]) -> Vec<String> {
    let mut out = Vec::new();
    let (xl, yl) = m[m.len() - 1];
    out.push(format!(
        "With a random impact parameter, the missed fraction reaches {} at s/(2r) = {} \
         (expected {}).",
        num(yl),
        num(xl),
        y_at(e, xl).map(num).unwrap_or_else(|| "—".into())
    ));
    match m.iter().position(|p| p.1 > 0.0) {
        Some(0) => out.push(format!(
            "Pairs are missed already at the smallest s/(2r) measured, {} ({}; expected {}): \
             grazing pairs, with b close to 2r, overlap over a vanishing stretch of their path.",
            num(m[0].0),
            num(m[0].1),
            y_at(e, m[0].0).map(num).unwrap_or_else(|| "—".into())
        )),
        Some(k) => out.push(format!(
            "No pair is missed up to s/(2r) = {}; the first misses appear at s/(2r) = {} ({}, \
             expected {}): grazing pairs, with b close to 2r, overlap over a vanishing stretch \
             of their path.",
            num(m[k - 1].0),
            num(m[k].0),
            num(m[k].1),
            y_at(e, m[k].0).map(num).unwrap_or_else(|| "—".into())
        )),
        None => out.push("No pair with a random impact parameter was missed.".into()),
    }
    out
}

/// The largest deviation of the random-b misses from the uniform-phase expectation, and how
/// many points lie within the binomial noise of it.
fn expectation_deviation(doc: &StudyDoc, m: &[(f64, f64)], e: &[(f64, f64)]) -> Option<String> {
    let dev = m
        .iter()
        .filter_map(|&(x, y)| y_at(e, x).map(|ey| (x, (y - ey).abs(), ey)))
        .fold((f64::NAN, -1.0, 0.0), |a, d| if d.1 > a.1 { d } else { a });
    if dev.1 < 0.0 {
        return None;
    }
    let mut line = format!(
        "The largest deviation from the uniform-phase expectation is {} (at s/(2r) = {})",
        num(dev.1),
        num(dev.0)
    );
    if let Some(n) = doc.parameter("pairs").filter(|n| *n >= 1.0) {
        let within = m
            .iter()
            .filter(|&&(x, y)| {
                y_at(e, x).is_some_and(|ey| {
                    (y - ey).abs() <= 3.0 * (ey * (1.0 - ey) / n).sqrt() + 1.0 / n
                })
            })
            .count();
        let _ = write!(
            line,
            "; {within} of {} points lie within 3 binomial standard deviations (+1/n) of \
             it, with {} pairs per point",
            m.len(),
            num(n)
        );
    }
    line.push('.');
    Some(line)
}

/// Where head-on pairs (`m` sorted by x) are first missed, against the expectation's zero range.
fn head_on_misses(m: &[(f64, f64)], e: &[(f64, f64)]) -> String {
    let zero_up_to = e
        .iter()
        .filter(|p| p.1 == 0.0)
        .map(|p| p.0)
        .fold(f64::NAN, f64::max);
    let first = m.iter().find(|p| p.1 > 0.0);
    let mut line = match first {
        Some(&(x, y)) => {
            let before = m
                .iter()
                .filter(|p| p.0 < x)
                .map(|p| p.0)
                .fold(f64::NAN, f64::max);
            let mut l = if before.is_finite() {
                format!(
                    "Head-on pairs (b = 0) are never missed up to s/(2r) = {}; the first are \
                     missed at s/(2r) = {} ({})",
                    num(before),
                    num(x),
                    num(y)
                )
            } else {
                format!(
                    "Head-on pairs (b = 0) are missed already at s/(2r) = {} ({})",
                    num(x),
                    num(y)
                )
            };
            let (xl, yl) = m[m.len() - 1];
            if xl != x {
                let _ = write!(
                    l,
                    " and {} at s/(2r) = {} (expected {})",
                    num(yl),
                    num(xl),
                    y_at(e, xl).map(num).unwrap_or_else(|| "—".into())
                );
            }
            l
        }
        None => format!(
            "No head-on pair (b = 0) was missed, up to s/(2r) = {}",
            num(m[m.len() - 1].0)
        ),
    };
    if zero_up_to.is_finite() {
        let _ = write!(
            line,
            "; the expectation is zero up to s/(2r) = {} of those measured (a head-on pair \
             overlaps over 4r of its relative path, so it cannot be missed while s < 4r)",
            num(zero_up_to)
        );
    }
    line.push('.');
    line
}

pub(super) fn clusters_conclusions(doc: &StudyDoc) -> Vec<String> {
    let mut out = Vec::new();
    let Some(es) = pts(doc, "energy, sequential") else {
        return out;
    };
    let xmin = es.iter().map(|p| p.0).fold(f64::INFINITY, f64::min);
    let xmax = es.iter().map(|p| p.0).fold(0.0, f64::max);
    out.push(sequential_energy(doc, es, xmin, xmax));
    out.extend(jacobi_energy(doc, es, xmin, xmax));
    out.extend(momentum_change(doc));
    out.extend(unresolved_contacts(doc, xmin, xmax));
    out.extend(capacity_drops(doc));
    out.extend(cluster_timing(doc, xmax));
    out
}

/// How well the sequential scheme conserves kinetic energy, with the rotation and the projection.
fn sequential_energy(doc: &StudyDoc, es: &[(f64, f64)], xmin: f64, xmax: f64) -> String {
    let mut line = format!(
        "The sequential scheme conserves kinetic energy to {} (largest |ΔE/E| of one step over \
         {} to {} contacts per atom)",
        fmt_sci(max_y(es).1),
        num(xmin),
        num(xmax)
    );
    if let Some(ep) = pts(doc, "energy, sequential, projection") {
        let _ = write!(
            line,
            "; with the projection instead of the rotation, to {}",
            fmt_sci(max_y(ep).1)
        );
    }
    line.push('.');
    line
}

/// How much the Jacobi scheme changes the kinetic energy at both ends of the densities, against
/// the sequential scheme.
fn jacobi_energy(doc: &StudyDoc, es: &[(f64, f64)], xmin: f64, xmax: f64) -> Option<String> {
    let ej = pts(doc, "energy, jacobi")?;
    let (lo, hi) = (y_at(ej, xmin)?, y_at(ej, xmax)?);
    let mut line = format!(
        "The Jacobi scheme changes it by {} at {} contacts per atom and by {} at {}",
        fmt_sci(lo),
        num(xmin),
        fmt_sci(hi),
        num(xmax)
    );
    if let Some(s) = y_at(es, xmax).filter(|s| *s > 0.0) {
        let _ = write!(
            line,
            ", {} times the sequential scheme's error there",
            times(hi / s)
        );
    }
    if let Some(p) = sorted_by_x(ej).iter().find(|p| p.1 > 1e-3) {
        let _ = write!(
            line,
            "; it exceeds 1e-3 from {} contacts per atom on",
            num(p.0)
        );
    }
    line.push('.');
    Some(line)
}

/// The largest change of total momentum of each scheme.
fn momentum_change(doc: &StudyDoc) -> Option<String> {
    let momentum: Vec<String> = [
        ("momentum, sequential", "sequential, rotation"),
        ("momentum, jacobi", "Jacobi, rotation"),
        ("momentum, sequential, projection", "sequential, projection"),
    ]
    .iter()
    .filter_map(|(name, what)| pts(doc, name).map(|p| format!("{} ({what})", fmt_sci(max_y(p).1))))
    .collect();
    (!momentum.is_empty())
        .then(|| format!("Total momentum changes by at most {}.", momentum.join(", ")))
}

/// The fraction of contacts still approaching after one step, at both ends of the densities.
fn unresolved_contacts(doc: &StudyDoc, xmin: f64, xmax: f64) -> Option<String> {
    let unresolved: Vec<String> = [
        ("unresolved, sequential", "sequential"),
        ("unresolved, jacobi", "Jacobi"),
    ]
    .iter()
    .filter_map(|(name, what)| {
        let p = pts(doc, name)?;
        Some(format!(
            "{} at {} and {} at {} contacts per atom ({what})",
            num(y_at(p, xmin)?),
            num(xmin),
            num(y_at(p, xmax)?),
            num(xmax)
        ))
    })
    .collect();
    (!unresolved.is_empty()).then(|| {
        format!(
            "Fraction of the contacts still approaching after one step's response: {}.",
            unresolved.join("; ")
        )
    })
}

/// From which density the contact capacity drops contacts, if ever.
fn capacity_drops(doc: &StudyDoc) -> Option<String> {
    let d = sorted_by_x(pts(doc, "dropped by the contact capacity")?);
    let cap = doc
        .parameter("contact_capacity")
        .map(|c| format!(" ({} per atom)", num(c)))
        .unwrap_or_default();
    Some(match d.iter().find(|p| p.1 > 0.0) {
        Some(&(x, y)) => {
            let (xl, yl) = d[d.len() - 1];
            format!(
                "The contact capacity{cap} drops contacts from {} contacts per atom on ({} of \
                 the contacts there{}).",
                num(x),
                fmt_sci(y),
                if xl == x {
                    String::new()
                } else {
                    format!(", {} at {}", fmt_sci(yl), num(xl))
                }
            )
        }
        None => format!("The contact capacity{cap} never drops a contact."),
    })
}

/// a(x) / b(x) at every x of `a` where `b` has a positive value.
fn ratios_at_same_x(a: &[(f64, f64)], b: &[(f64, f64)]) -> Vec<f64> {
    a.iter()
        .filter_map(|&(x, ya)| y_at(b, x).filter(|yb| *yb > 0.0).map(|yb| ya / yb))
        .collect()
}

/// The GPU time of the two schemes at the densest point, and their median ratio.
fn cluster_timing(doc: &StudyDoc, xmax: f64) -> Option<String> {
    let (ts, tj) = (pts(doc, "sequential")?, pts(doc, "jacobi")?);
    let mut line = String::new();
    if let (Some(a), Some(b)) = (y_at(ts, xmax), y_at(tj, xmax)) {
        let _ = write!(
            line,
            "GPU time of one step's detection + response at {} contacts per atom: {} ms \
             (sequential), {} ms (Jacobi)",
            num(xmax),
            num(a),
            num(b)
        );
        if let Some(p) = pts(doc, "sequential, projection").and_then(|p| y_at(p, xmax)) {
            let _ = write!(line, ", {} ms (sequential, projection)", num(p));
        }
        if let Some(d) = pts(doc, "detection alone").and_then(|d| y_at(d, xmax)) {
            let _ = write!(line, ", {} ms for detection alone", num(d));
        }
        line.push_str(". ");
    }
    if let Some(tp) = pts(doc, "sequential, projection") {
        let r = ratios_at_same_x(tp, ts);
        if let Some(m) = median(&r) {
            let _ = write!(
                line,
                "The projection takes {} times the rotation's time with the sequential scheme \
                 (median over {} densities). ",
                fmt_sig(m, 3),
                r.len()
            );
        }
    }
    let ratios = ratios_at_same_x(ts, tj);
    if let Some(m) = median(&ratios) {
        let _ = write!(
            line,
            "Over the {} densities, the sequential scheme takes {} times the Jacobi scheme's \
             time (median of the ratios).",
            ratios.len(),
            fmt_sig(m, 3)
        );
    }
    if let Some(d) = pts(doc, "detection alone") {
        let below = |t: &[(f64, f64)]| {
            t.iter()
                .filter(|&&(x, a)| y_at(d, x).is_some_and(|alone| a < alone))
                .count()
        };
        let (bs, bj) = (below(ts), below(tj));
        if bs + bj > 0 {
            let _ = write!(
                line,
                " At {bs} of {} densities (sequential) and {bj} of {} (Jacobi), detection + \
                 response is timed below detection alone, which it contains: differences of \
                 that size are the noise of these timings, not a cost, and are not read as one.",
                ts.len(),
                tj.len()
            );
        }
    }
    (!line.is_empty()).then(|| line.trim_end().to_string())
}

pub(super) fn sticking_conclusions(doc: &StudyDoc) -> Vec<String> {
    let (Some(w), Some(wo)) = (
        pts(doc, "with the approach test"),
        pts(doc, "without the approach test"),
    ) else {
        return Vec::new();
    };
    let mut out = Vec::new();
    let (x0, y0) = w[0];
    out.push(format!(
        "Both runs start with {} overlapping pairs (step {}){}.",
        num(y0),
        num(x0),
        if wo[0].1 == y0 {
            String::new()
        } else {
            format!(" — {} without the test", num(wo[0].1))
        }
    ));
    let (xl, wl) = w[w.len() - 1];
    if let Some(wol) = y_at(wo, xl) {
        out.push(format!(
            "At step {}: {} with the approach test, {} without it{}.",
            num(xl),
            num(wl),
            num(wol),
            if wl > 0.0 {
                format!(" ({} times as many)", times(wol / wl))
            } else {
                String::new()
            }
        ));
    }
    let half = |p: &[(f64, f64)]| p.iter().find(|q| q.1 < 0.5 * y0).map(|q| q.0);
    out.push(format!(
        "With the test the count first falls below half its start {}; without it, {}.",
        match half(w) {
            Some(x) => format!("at step {}", num(x)),
            None => "never".into(),
        },
        match half(wo) {
            Some(x) => format!("at step {}", num(x)),
            None => "never".into(),
        }
    ));
    let tail = |p: &[(f64, f64)]| {
        let k = (p.len() / 10).max(1);
        p[p.len() - k..].iter().map(|q| q.1).sum::<f64>() / k as f64
    };
    out.push(format!(
        "Mean over the last tenth of the counts: {} with the test, {} without.",
        fmt_sig(tail(w), 3),
        fmt_sig(tail(wo), 3)
    ));
    out
}
