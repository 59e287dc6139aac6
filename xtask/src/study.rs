//! The stability studies of issue 4 (data files with `kind: "study"`, written by
//! `atoms-bench study NAME`): one figure per quantity a study measures (its series grouped by
//! `y_label`), and a README section per study file with its description, conclusions computed
//! from the series, the points, and the study's own notes.
//!
//! The conclusions look series up by the names `src/bench/study.rs` documents; a study whose
//! series are missing or renamed still gets its figures, tables and notes, only fewer
//! conclusions.

use std::fmt::Write as _;

use crate::data::{DataFile, StudyDoc, StudySeries};
use crate::figures::FigureIndex;
use crate::figures::{device_color, Axis, Plot, Scale, Series, SeriesStyle, XY};
use crate::stats::{cell, fmt_sci, fmt_sig, median, shorten};

/// One study file of `report/data/`.
pub struct StudyFile<'a> {
    pub file: &'a str,
    pub doc: &'a StudyDoc,
    /// `adapter.name (adapter.backend)`.
    pub label: String,
}

/// The known studies, in the order of the issue; others follow by name.
const KNOWN: [&str; 4] = ["singularity", "tunnelling", "clusters", "sticking"];

fn order(study: &str) -> usize {
    KNOWN
        .iter()
        .position(|k| *k == study)
        .unwrap_or(KNOWN.len())
}

/// The section title of a study.
pub fn title(study: &str) -> String {
    match study {
        "singularity" => "The rotation near its singularity".into(),
        "tunnelling" => "Tunnelling".into(),
        "clusters" => "Dense clusters".into(),
        "sticking" => "Sticking".into(),
        "" => "Unnamed study".into(),
        other => format!("Study `{other}`"),
    }
}

/// Every study file, in report order (known studies first, then by study name, then by file).
pub fn study_files(files: &[DataFile]) -> Vec<StudyFile<'_>> {
    let mut out: Vec<StudyFile> = files
        .iter()
        .filter_map(|f| match f {
            DataFile::Study { file, doc } => {
                let name = doc
                    .adapter
                    .name
                    .clone()
                    .filter(|s| !s.is_empty())
                    .unwrap_or_else(|| "unknown adapter".into());
                let label = match doc.adapter.backend.as_deref().filter(|s| !s.is_empty()) {
                    Some(b) => format!("{name} ({b})"),
                    None => name,
                };
                Some(StudyFile {
                    file: file.as_str(),
                    doc,
                    label,
                })
            }
            _ => None,
        })
        .collect();
    out.sort_by(|a, b| {
        order(&a.doc.study)
            .cmp(&order(&b.doc.study))
            .then_with(|| a.doc.study.cmp(&b.doc.study))
            .then_with(|| a.file.cmp(b.file))
    });
    out
}

/// The series of a study grouped by `y_label`, groups and series in order of first appearance;
/// series without points are left out.
pub fn groups(doc: &StudyDoc) -> Vec<(String, Vec<&StudySeries>)> {
    let mut out: Vec<(String, Vec<&StudySeries>)> = Vec::new();
    for s in doc.series.iter().filter(|s| !s.points.is_empty()) {
        match out.iter_mut().find(|(y, _)| *y == s.y_label) {
            Some((_, v)) => v.push(s),
            None => out.push((s.y_label.clone(), vec![s])),
        }
    }
    out
}

/// Whether a series is a model curve rather than a measurement.
fn is_model(s: &StudySeries) -> bool {
    s.name.starts_with("expected")
}

/// Points a log axis cannot show (x or y at or below zero).
fn drawable(group: &[&StudySeries], p: (f64, f64)) -> bool {
    let (x_log, y_log) = (group[0].x_log, group[0].y_log);
    (!x_log || p.0 > 0.0) && (!y_log || p.1 > 0.0)
}

/// The figure of one group of series (the axes' scales follow the group's first series).
pub fn plot(sf: &StudyFile, y_label: &str, group: &[&StudySeries]) -> Option<Plot> {
    let first = group.first()?;
    let mut series = Vec::new();
    let mut hidden = 0;
    for (i, s) in group.iter().enumerate() {
        let points: Vec<XY> = s
            .points
            .iter()
            .filter(|p| drawable(group, **p))
            .map(|&(x, y)| XY {
                x,
                y,
                lo: None,
                hi: None,
            })
            .collect();
        hidden += s.points.len() - points.len();
        if points.is_empty() {
            continue;
        }
        let model = is_model(s);
        series.push(Series {
            label: s.name.clone(),
            style: SeriesStyle {
                color: device_color(i),
                dashed: model,
                hollow: model,
            },
            points,
        });
    }
    if series.is_empty() {
        return None;
    }
    let mut notes = Vec::new();
    if group.iter().any(|s| is_model(s)) {
        notes.push("dashed, hollow: model expectation".into());
    }
    if hidden > 0 {
        notes.push(format!("{hidden} point(s) at or below 0"));
        notes.push("not drawn (log axis; see the table)".into());
    }
    let scale = |log: bool| if log { Scale::Log10 } else { Scale::Linear };
    Some(Plot {
        title: format!("{} — {}", title(&sf.doc.study), shorten(&sf.label, 44)),
        x: Axis {
            label: first.x_label.clone(),
            scale: scale(first.x_log),
        },
        y: Axis {
            label: y_label.to_string(),
            scale: scale(first.y_log),
        },
        series,
        hlines: Vec::new(),
        notes,
    })
}

// ---------------------------------------------------------------------------------------------
// Text

/// A number for tables and prose: integers as such, moderate values with 3 significant
/// digits, the rest in scientific notation.
fn num(v: f64) -> String {
    if !v.is_finite() {
        "—".into()
    } else if v == 0.0 {
        "0".into()
    } else if v.fract() == 0.0 && v.abs() < 1e7 {
        format!("{}", v as i64)
    } else if (1e-2..1e4).contains(&v.abs()) {
        fmt_sig(v, 3)
    } else {
        fmt_sci(v)
    }
}

/// A ratio: 3 significant digits, scientific from 10⁴ on.
fn times(v: f64) -> String {
    if v.is_finite() && v.abs() >= 1e4 {
        fmt_sci(v)
    } else {
        fmt_sig(v, 3)
    }
}

/// The smallest power of ten at or above `v` (> 0), as text: `1e-6`.
fn decade_above(v: f64) -> String {
    format!("1e{}", v.log10().ceil() as i32)
}

fn pts<'d>(doc: &'d StudyDoc, name: &str) -> Option<&'d [(f64, f64)]> {
    doc.series(name)
        .map(|s| s.points.as_slice())
        .filter(|p| !p.is_empty())
}

fn y_at(points: &[(f64, f64)], x: f64) -> Option<f64> {
    points.iter().find(|p| p.0 == x).map(|p| p.1)
}

fn max_y(points: &[(f64, f64)]) -> (f64, f64) {
    points.iter().copied().fold(
        (f64::NAN, f64::NEG_INFINITY),
        |a, p| if p.1 > a.1 { p } else { a },
    )
}

/// Least-squares slope of ln y against ln x.
fn log_slope(points: &[(f64, f64)]) -> Option<f64> {
    let v: Vec<(f64, f64)> = points
        .iter()
        .filter(|p| p.0 > 0.0 && p.1 > 0.0)
        .map(|p| (p.0.ln(), p.1.ln()))
        .collect();
    if v.len() < 3 {
        return None;
    }
    let n = v.len() as f64;
    let (mx, my) = (
        v.iter().map(|p| p.0).sum::<f64>() / n,
        v.iter().map(|p| p.1).sum::<f64>() / n,
    );
    let sxx: f64 = v.iter().map(|p| (p.0 - mx).powi(2)).sum();
    let sxy: f64 = v.iter().map(|p| (p.0 - mx) * (p.1 - my)).sum();
    (sxx > 0.0).then(|| sxy / sxx)
}

fn singularity_conclusions(doc: &StudyDoc) -> Vec<String> {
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

fn tunnelling_conclusions(doc: &StudyDoc) -> Vec<String> {
    let mut out = Vec::new();
    if let (Some(m), Some(e)) = (
        pts(doc, "measured, random b"),
        pts(doc, "expected, random b"),
    ) {
        let mut m = m.to_vec();
        m.sort_by(|a, b| a.0.total_cmp(&b.0));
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
        let dev = m
            .iter()
            .filter_map(|&(x, y)| y_at(e, x).map(|ey| (x, (y - ey).abs(), ey)))
            .fold((f64::NAN, -1.0, 0.0), |a, d| if d.1 > a.1 { d } else { a });
        if dev.1 >= 0.0 {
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
            out.push(line);
        }
    }
    if let (Some(m), Some(e)) = (
        pts(doc, "measured, head-on (b = 0)"),
        pts(doc, "expected, head-on (b = 0)"),
    ) {
        let mut m = m.to_vec();
        m.sort_by(|a, b| a.0.total_cmp(&b.0));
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
        out.push(line);
    }
    out
}

fn clusters_conclusions(doc: &StudyDoc) -> Vec<String> {
    let mut out = Vec::new();
    let Some(es) = pts(doc, "energy, sequential") else {
        return out;
    };
    let xmin = es.iter().map(|p| p.0).fold(f64::INFINITY, f64::min);
    let xmax = es.iter().map(|p| p.0).fold(0.0, f64::max);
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
    out.push(line);
    if let Some(ej) = pts(doc, "energy, jacobi") {
        let (lo, hi) = (y_at(ej, xmin), y_at(ej, xmax));
        if let (Some(lo), Some(hi)) = (lo, hi) {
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
            let mut sorted = ej.to_vec();
            sorted.sort_by(|a, b| a.0.total_cmp(&b.0));
            if let Some(p) = sorted.iter().find(|p| p.1 > 1e-3) {
                let _ = write!(
                    line,
                    "; it exceeds 1e-3 from {} contacts per atom on",
                    num(p.0)
                );
            }
            line.push('.');
            out.push(line);
        }
    }
    let momentum: Vec<String> = [
        ("momentum, sequential", "sequential, rotation"),
        ("momentum, jacobi", "Jacobi, rotation"),
        ("momentum, sequential, projection", "sequential, projection"),
    ]
    .iter()
    .filter_map(|(name, what)| pts(doc, name).map(|p| format!("{} ({what})", fmt_sci(max_y(p).1))))
    .collect();
    if !momentum.is_empty() {
        out.push(format!(
            "Total momentum changes by at most {}.",
            momentum.join(", ")
        ));
    }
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
    if !unresolved.is_empty() {
        out.push(format!(
            "Fraction of the contacts still approaching after one step's response: {}.",
            unresolved.join("; ")
        ));
    }
    if let Some(d) = pts(doc, "dropped by the contact capacity") {
        let mut d = d.to_vec();
        d.sort_by(|a, b| a.0.total_cmp(&b.0));
        let cap = doc
            .parameter("contact_capacity")
            .map(|c| format!(" ({} per atom)", num(c)))
            .unwrap_or_default();
        out.push(match d.iter().find(|p| p.1 > 0.0) {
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
        });
    }
    if let (Some(ts), Some(tj)) = (pts(doc, "sequential"), pts(doc, "jacobi")) {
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
            if let Some(d) = pts(doc, "detection alone").and_then(|d| y_at(d, xmax)) {
                let _ = write!(line, ", {} ms for detection alone", num(d));
            }
            line.push_str(". ");
        }
        let ratios: Vec<f64> = ts
            .iter()
            .filter_map(|&(x, a)| y_at(tj, x).filter(|b| *b > 0.0).map(|b| a / b))
            .collect();
        if let Some(m) = median(&ratios) {
            let _ = write!(
                line,
                "Over the {} densities, the sequential scheme takes {} times the Jacobi scheme's \
                 time (median of the ratios).",
                ratios.len(),
                fmt_sig(m, 3)
            );
        }
        if !line.is_empty() {
            out.push(line.trim_end().to_string());
        }
    }
    out
}

fn sticking_conclusions(doc: &StudyDoc) -> Vec<String> {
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

/// lj-attraction: the closest approach with collisions against the bound that once-per-step
/// detection allows, 2r − 2·max|v|, sample by sample.
fn attraction_conclusions(doc: &StudyDoc) -> Vec<String> {
    let label = "with elastic collisions";
    let (Some(d), Some(b)) = (
        pts(doc, &format!("closest approach, {label}")),
        pts(doc, &format!("bound 2r - 2 max|v|, {label}")),
    ) else {
        return Vec::new();
    };
    let pairs: Vec<(f64, f64, f64)> = d
        .iter()
        .filter_map(|&(x, dist)| y_at(b, x).map(|bound| (x, dist, bound)))
        .collect();
    if pairs.is_empty() {
        return Vec::new();
    }
    let Some(contact) = doc
        .parameters
        .get("contact_distance")
        .and_then(|v| v.as_f64())
    else {
        return Vec::new();
    };
    let below: Vec<&(f64, f64, f64)> = pairs.iter().filter(|p| p.1 < contact).collect();
    let under_bound = pairs.iter().filter(|p| p.1 < p.2).count();
    let closest = pairs.iter().fold((f64::NAN, f64::INFINITY), |a, p| {
        if p.1 < a.1 {
            (p.0, p.1)
        } else {
            a
        }
    });
    let mut out = vec![format!(
        "With elastic collisions the closest approach is {} (step {}), below the contact distance \
         2r = {contact} at {} of {} samples: detection sees positions once per step, so a pair \
         closes by up to its relative displacement of one step, at most 2·max|v|, before the \
         response acts.",
        num(closest.1),
        num(closest.0),
        below.len(),
        pairs.len()
    )];
    out.push(if under_bound == 0 {
        format!(
            "Every sample stays at or above the bound 2r − 2·max|v| (from {} to {}): the overlap is \
             what once-per-step detection allows, not a failure of the response.",
            num(pairs.iter().map(|p| p.2).fold(f64::INFINITY, f64::min)),
            num(pairs.iter().map(|p| p.2).fold(f64::NEG_INFINITY, f64::max))
        )
    } else {
        format!(
            "{under_bound} of {} samples fall below the bound 2r − 2·max|v|: there the overlap is \
             more than one step of approach explains (pairs pushed together by neighbours, or a \
             response that did not separate them).",
            pairs.len()
        )
    });
    out
}

fn generic_conclusions(doc: &StudyDoc) -> Vec<String> {
    doc.series
        .iter()
        .filter(|s| !s.points.is_empty())
        .map(|s| {
            let fold = |f: fn(&(f64, f64)) -> f64| {
                s.points
                    .iter()
                    .map(f)
                    .fold((f64::INFINITY, f64::NEG_INFINITY), |a, v| {
                        (a.0.min(v), a.1.max(v))
                    })
            };
            let (x, y) = (fold(|p| p.0), fold(|p| p.1));
            format!(
                "`{}`: {} points, x from {} to {}, y from {} to {}.",
                cell(&s.name),
                s.points.len(),
                num(x.0),
                num(x.1),
                num(y.0),
                num(y.1)
            )
        })
        .collect()
}

pub fn conclusions(doc: &StudyDoc) -> Vec<String> {
    let c = match doc.study.as_str() {
        "singularity" => singularity_conclusions(doc),
        "tunnelling" => tunnelling_conclusions(doc),
        "clusters" => clusters_conclusions(doc),
        "sticking" => sticking_conclusions(doc),
        "lj-attraction" => attraction_conclusions(doc),
        _ => Vec::new(),
    };
    if c.is_empty() {
        generic_conclusions(doc)
    } else {
        c
    }
}

/// The x values of a group in order of first appearance.
fn xs_of(group: &[&StudySeries]) -> Vec<f64> {
    let mut xs: Vec<f64> = Vec::new();
    for s in group {
        for p in &s.points {
            if !xs.contains(&p.0) {
                xs.push(p.0);
            }
        }
    }
    xs
}

/// Groups with at most this many x values get a full table; longer ones a summary per series.
const FULL_TABLE_ROWS: usize = 40;

fn table(s: &mut String, y_label: &str, group: &[&StudySeries]) {
    let xs = xs_of(group);
    let _ = writeln!(
        s,
        "<details><summary>Points: {} ({} series)</summary>\n",
        cell(y_label),
        group.len()
    );
    if xs.len() <= FULL_TABLE_ROWS {
        let _ = write!(s, "| {} |", cell(&group[0].x_label));
        for g in group {
            let _ = write!(s, " {} |", cell(&g.name));
        }
        s.push_str("\n| --- |");
        for _ in group {
            s.push_str(" --- |");
        }
        s.push('\n');
        for x in xs {
            let _ = write!(s, "| {} |", num(x));
            for g in group {
                let _ = write!(s, " {} |", g.y_at(x).map(num).unwrap_or_else(|| "—".into()));
            }
            s.push('\n');
        }
    } else {
        let _ = writeln!(
            s,
            "| series | points | {} from | to | first y | min y | max y | last y |\n\
             | --- | --- | --- | --- | --- | --- | --- | --- |",
            cell(&group[0].x_label)
        );
        for g in group {
            let ys = g.points.iter().map(|p| p.1);
            let (lo, hi) = ys.fold((f64::INFINITY, f64::NEG_INFINITY), |a, v| {
                (a.0.min(v), a.1.max(v))
            });
            let (first, last) = (g.points[0], g.points[g.points.len() - 1]);
            let _ = writeln!(
                s,
                "| {} | {} | {} | {} | {} | {} | {} | {} |",
                cell(&g.name),
                g.points.len(),
                num(first.0),
                num(last.0),
                num(first.1),
                num(lo),
                num(hi),
                num(last.1)
            );
        }
    }
    s.push_str("\n</details>\n\n");
}

fn axes_words(group: &[&StudySeries]) -> &'static str {
    match (group[0].x_log, group[0].y_log) {
        (true, true) => "log-log",
        (true, false) => "log-x",
        (false, true) => "log-y",
        (false, false) => "linear axes",
    }
}

fn parameter_text(v: &serde_json::Value) -> String {
    match v {
        serde_json::Value::Number(n) => n.as_f64().map(num).unwrap_or_else(|| n.to_string()),
        serde_json::Value::String(t) => t.clone(),
        serde_json::Value::Array(a) => {
            let items: Vec<String> = a.iter().map(parameter_text).collect();
            format!("[{}]", items.join(", "))
        }
        other => other.to_string(),
    }
}

/// The README section of every study file; nothing when there is none.
pub fn write_sections(s: &mut String, files: &[DataFile], figs: &FigureIndex) {
    let studies = study_files(files);
    if studies.is_empty() {
        return;
    }
    s.push_str("## Stability studies\n\n");
    s.push_str(
        "Each study provokes one known failure of the collision responses on purpose, with the \
         real kernels on the GPU, and measures it (`atoms-bench study NAME`; the document format \
         is described in `src/bench/study.rs`). The conclusions are computed from the series; \
         the notes are the study's own.\n\n\
         | file | study | device | type | wgpu | git commit | created (UTC) |\n\
         | --- | --- | --- | --- | --- | --- | --- |\n",
    );
    for sf in &studies {
        let doc = sf.doc;
        let commit = match (&doc.tool.git_commit, doc.tool.git_dirty) {
            (Some(c), Some(true)) => format!(
                "`{}` (dirty)",
                cell(&c.chars().take(12).collect::<String>())
            ),
            (Some(c), _) => format!("`{}`", cell(&c.chars().take(12).collect::<String>())),
            (None, _) => "—".into(),
        };
        let _ = writeln!(
            s,
            "| `{}` | {} | {} | {} | {} | {} | {} |",
            cell(sf.file),
            cell(if doc.study.is_empty() {
                "—"
            } else {
                &doc.study
            }),
            cell(&sf.label),
            cell(doc.adapter.device_type.as_deref().unwrap_or("—")),
            cell(doc.wgpu_version.as_deref().unwrap_or("—")),
            commit,
            cell(doc.created_utc.as_deref().unwrap_or("—")),
        );
    }
    s.push('\n');
    for sf in &studies {
        let doc = sf.doc;
        let _ = writeln!(
            s,
            "### {} — {} (`{}`)\n",
            title(&doc.study),
            sf.label,
            sf.file
        );
        if !doc.description.is_empty() {
            let _ = writeln!(s, "{}\n", doc.description.trim());
        }
        let groups = groups(doc);
        if groups.is_empty() {
            s.push_str("This study file has no series with points: nothing to draw.\n\n");
        }
        let stems = figs.studies.get(sf.file);
        for (y_label, group) in &groups {
            let Some((stem, _)) = stems.and_then(|v| v.iter().find(|(_, y)| y == y_label)) else {
                continue;
            };
            let mut caption = format!(
                "{} against {}, {}, one line per series.",
                y_label,
                group[0].x_label,
                axes_words(group)
            );
            if group.iter().any(|g| is_model(g)) {
                caption.push_str(" Dashed lines with hollow markers: the model expectation.");
            }
            if group
                .iter()
                .any(|g| g.points.iter().any(|p| !drawable(group, *p)))
            {
                caption.push_str(
                    " Points at or below 0 cannot be drawn on the log axis; the table lists them.",
                );
            }
            let _ = writeln!(
                s,
                "![{}](figures/{stem}.svg)\n\n*{}* ([PNG](figures/{stem}.png))\n",
                cell(y_label),
                caption
            );
        }
        let c = conclusions(doc);
        if !c.is_empty() {
            s.push_str("**Conclusions** (computed from the data):\n\n");
            for line in &c {
                let _ = writeln!(s, "- {line}");
            }
            s.push('\n');
        }
        for (y_label, group) in &groups {
            table(s, y_label, group);
        }
        if !doc.notes.is_empty() {
            s.push_str("Notes from the study:\n\n");
            for n in &doc.notes {
                let _ = writeln!(s, "- {}", n.trim());
            }
            s.push('\n');
        }
        let mut prov = Vec::new();
        if !doc.command_line.is_empty() {
            prov.push(format!(
                "command `{}`",
                doc.command_line.join(" ").replace('`', "'")
            ));
        }
        if !doc.parameters.is_empty() {
            let p: Vec<String> = doc
                .parameters
                .iter()
                .map(|(k, v)| format!("{k} = {}", parameter_text(v)))
                .collect();
            prov.push(format!("parameters: {}", p.join(", ")));
        }
        let h = &doc.host;
        let host: Vec<String> = [h.hostname.clone(), h.os.clone(), h.arch.clone()]
            .into_iter()
            .flatten()
            .filter(|x| !x.is_empty())
            .collect();
        if !host.is_empty() {
            let mut t = format!("host {}", host.join(" "));
            if let Some(n) = h.cpu_threads {
                let _ = write!(t, " ({n} CPU threads)");
            }
            prov.push(t);
        }
        if !prov.is_empty() {
            let _ = writeln!(s, "Run: {}.\n", prov.join("; "));
        }
    }
}
