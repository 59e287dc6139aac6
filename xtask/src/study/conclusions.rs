//! Conclusions of the other studies (lj-attraction, and a generic summary), and the dispatch by study name.

use super::*;

/// lj-attraction: the closest approach with collisions against the bound that once-per-step
/// detection allows, 2r − 2·max|v|, sample by sample.
pub(super) fn attraction_conclusions(doc: &StudyDoc) -> Vec<String> {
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

pub(super) fn generic_conclusions(doc: &StudyDoc) -> Vec<String> {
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
    let c = match doc.study {
        StudyName::Singularity => singularity_conclusions(doc),
        StudyName::Tunnelling => tunnelling_conclusions(doc),
        StudyName::Clusters => clusters_conclusions(doc),
        StudyName::Sticking => sticking_conclusions(doc),
        StudyName::LjAttraction => attraction_conclusions(doc),
        StudyName::LjStability => Vec::new(),
    };
    if c.is_empty() {
        generic_conclusions(doc)
    } else {
        c
    }
}
