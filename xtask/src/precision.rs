//! Work–precision: for each family, cost against error, one marker per method and setting,
//! the Pareto front drawn through the markers that nothing beats on both, and one sentence
//! computed from the front that says which method to pick for what accuracy.
//!
//! The diagrams come from data the report already holds: the LJ force checks of the sweeps
//! (force error relative to the force scale, against the f64 twin; time per atom), the clusters study
//! (energy change of one response step against its GPU time) and the lj-stability study
//! (energy error against GPU time per unit of simulated time). Detection has no diagram: every
//! detection point is exact (no missing and no extra pair), so its choice is speed alone.

use std::collections::BTreeMap;
use std::fmt::Write as _;

use crate::data::{DataFile, StudyDoc, StudyName};
use crate::figures::{
    device_color, figure_link, Axis, FigureIndex, Plot, Scale, Series, SeriesStyle, XY,
};
use crate::model::{scene_key, Report};
use crate::stats::{fmt_n, fmt_ratio, fmt_sci, fmt_sig, shorten, slugify};

/// One method at one setting.
pub struct Marker {
    /// The method: markers of one method share a colour and a line.
    pub method: String,
    /// The setting, e.g. `N = 2^12` or `dt = 0.005`.
    pub setting: String,
    pub cost: f64,
    pub error: f64,
}

pub struct Diagram {
    /// The figure's stem root.
    pub key: String,
    pub title: String,
    pub x_label: String,
    pub y_label: String,
    /// What the cost unit is, in words, for the sentence.
    pub cost_words: &'static str,
    pub markers: Vec<Marker>,
    pub notes: Vec<String>,
}

/// The markers no other marker beats on both cost and error, by increasing cost.
pub fn front(markers: &[Marker]) -> Vec<&Marker> {
    let mut sorted: Vec<&Marker> = markers
        .iter()
        .filter(|m| m.cost > 0.0 && m.error > 0.0 && m.cost.is_finite() && m.error.is_finite())
        .collect();
    sorted.sort_by(|a, b| a.cost.total_cmp(&b.cost).then(a.error.total_cmp(&b.error)));
    let mut out: Vec<&Marker> = Vec::new();
    for m in sorted {
        if out.last().is_none_or(|best| m.error < best.error) {
            out.push(m);
        }
    }
    out
}

fn describe(m: &Marker) -> String {
    format!("{} at {}", m.method, m.setting)
}

/// The sentence under a diagram: what the front says to pick.
pub fn sentence(d: &Diagram) -> String {
    let f = front(&d.markers);
    let (Some(cheap), Some(best)) = (f.first(), f.last()) else {
        return "No marker has a positive cost and error, so there is no front to read.".into();
    };
    // Runs of one method along the front, by increasing cost (so decreasing error).
    let mut runs: Vec<(&str, f64, f64)> = Vec::new();
    for m in &f {
        match runs.last_mut() {
            Some((method, _, lo)) if *method == m.method => *lo = m.error,
            _ => runs.push((m.method.as_str(), m.error, m.error)),
        }
    }
    if f.len() == 1 {
        return format!(
            "Pick {}: it is both the cheapest ({} {}) and the most accurate (error {}) of the {} \
             markers.",
            describe(cheap),
            fmt_sig(cheap.cost, 3),
            d.cost_words,
            fmt_sci(cheap.error),
            d.markers.len()
        );
    }
    let only = if runs.len() == 1 {
        format!(
            " Every point of the front is {}: it wins at every accuracy measured.",
            runs[0].0
        )
    } else {
        let parts: Vec<String> = runs
            .iter()
            .map(|(method, hi, lo)| {
                if hi == lo {
                    format!("{method} at an error of {}", fmt_sci(*hi))
                } else {
                    format!(
                        "{method} for errors from {} down to {}",
                        fmt_sci(*hi),
                        fmt_sci(*lo)
                    )
                }
            })
            .collect();
        format!(" Along the front, by growing cost: {}.", parts.join("; "))
    };
    format!(
        "For the lowest cost pick {} ({} {}, error {}); for the smallest error pick {} (error {}, \
         {} the cost).{only}",
        describe(cheap),
        fmt_sig(cheap.cost, 3),
        d.cost_words,
        fmt_sci(cheap.error),
        describe(best),
        fmt_sci(best.error),
        fmt_ratio(best.cost / cheap.cost) + "×",
    )
}

pub fn plot(d: &Diagram) -> Plot {
    let mut by_method: BTreeMap<&str, Vec<&Marker>> = BTreeMap::new();
    for m in &d.markers {
        by_method.entry(m.method.as_str()).or_default().push(m);
    }
    let xy = |m: &Marker| XY::at(m.cost, m.error);
    let mut series: Vec<Series> = by_method
        .into_iter()
        .enumerate()
        .map(|(i, (method, mut ms))| {
            ms.sort_by(|a, b| a.cost.total_cmp(&b.cost));
            Series {
                label: method.to_string(),
                style: SeriesStyle {
                    color: device_color(i),
                    dashed: false,
                    hollow: false,
                },
                points: ms.into_iter().map(xy).collect(),
            }
        })
        .collect();
    series.push(Series {
        label: "Pareto front".into(),
        style: SeriesStyle {
            color: plotters::style::RGBColor(60, 60, 60),
            dashed: true,
            hollow: true,
        },
        points: front(&d.markers).into_iter().map(xy).collect(),
    });
    let mut notes = vec!["lower left: cheaper and more accurate".to_string()];
    notes.extend(d.notes.iter().cloned());
    Plot {
        title: shorten(&d.title, 70),
        x: Axis {
            label: d.x_label.clone(),
            scale: Scale::Log10,
        },
        y: Axis {
            label: d.y_label.clone(),
            scale: Scale::Log10,
        },
        series,
        hlines: Vec::new(),
        notes,
    }
}

/// LJ forces: every LJ point with a force-scale error, per machine and scene.
fn lj_forces(report: &Report) -> Vec<Diagram> {
    let mut out = Vec::new();
    for m in &report.machines {
        let mut by_scene: BTreeMap<String, Vec<Marker>> = BTreeMap::new();
        for fam in [crate::lj::FAMILY, crate::grid::FAMILY] {
            for r in report.machine_rows(fam, m) {
                let Some(err) = crate::lj::force_error(r).filter(|_| r.ok) else {
                    continue;
                };
                by_scene
                    .entry(scene_key(&r.point.scene))
                    .or_default()
                    .push(Marker {
                        method: r.variant.label(false),
                        setting: format!("N = {}", fmt_n(r.n)),
                        cost: r.median() / r.n.max(1) as f64,
                        error: err,
                    });
            }
        }
        for (scene, markers) in by_scene {
            if markers.len() < 2 {
                continue;
            }
            out.push(Diagram {
                key: format!("precision-lj-{}-{}", slugify(&scene), m.slug),
                title: format!(
                    "LJ forces: cost against error, {scene} — {}",
                    shorten(&m.label, 40)
                ),
                x_label: "GPU time per call per atom [ns]".into(),
                y_label: "force error / force scale, against f64".into(),
                cost_words: "ns per atom",
                markers,
                notes: vec![format!(
                    "one marker per variant and N; scene {}",
                    shorten(&scene, 24)
                )],
            });
        }
    }
    out
}

fn series<'d>(doc: &'d StudyDoc, name: &str) -> Option<&'d [(f64, f64)]> {
    doc.series
        .iter()
        .find(|s| s.name == name)
        .map(|s| s.points.as_slice())
}

/// Responses: the clusters study's energy change of one step against its GPU time, per scheme
/// and density (the schemes whose time the study records).
fn responses(file: &str, doc: &StudyDoc) -> Option<Diagram> {
    let mut markers = Vec::new();
    // The runs' time series are named by scheme, with ", projection" where the method is not
    // the assignment's rotation; their energy series add "energy, " before the name.
    for run in ["sequential", "jacobi", "sequential, projection"] {
        let (Some(time), Some(err)) = (series(doc, run), series(doc, &format!("energy, {run}")))
        else {
            continue;
        };
        let method = if run.ends_with(", projection") {
            run.to_string()
        } else {
            format!("{run}, rotation")
        };
        for &(x, t) in time {
            if let Some(&(_, e)) = err.iter().find(|(xe, _)| *xe == x) {
                markers.push(Marker {
                    method: method.clone(),
                    setting: format!("{} contacts per atom", fmt_sig(x, 2)),
                    cost: t,
                    error: e,
                });
            }
        }
    }
    (markers.len() >= 2).then(|| Diagram {
        key: format!(
            "precision-responses-{}",
            slugify(file.trim_end_matches(".json"))
        ),
        title: "Elastic responses: cost against energy error".into(),
        x_label: "GPU time per call, detection and response [ms]".into(),
        y_label: "relative energy change in one step".into(),
        cost_words: "ms per call",
        markers,
        notes: vec![
            "one marker per scheme and density".into(),
            "each density is a different problem".into(),
        ],
    })
}

/// Integrators: the lj-stability study's energy error against GPU time per unit of simulated
/// time, per integrator and potential form; blown-up runs are not in the series.
fn integrators(file: &str, doc: &StudyDoc) -> Option<Diagram> {
    let prefix = "work-precision, ";
    let mut markers = Vec::new();
    for s in doc.series.iter().filter(|s| s.name.starts_with(prefix)) {
        let method = s.name.trim_start_matches(prefix).to_string();
        let dts = doc
            .series
            .iter()
            .find(|e| e.name == format!("energy error, {method}"))
            .map(|e| e.points.as_slice())
            .unwrap_or(&[]);
        for (k, &(cost, err)) in s.points.iter().enumerate() {
            let setting = dts
                .get(k)
                .map(|&(dt, _)| format!("dt = {}", fmt_sig(dt, 2)))
                .unwrap_or_else(|| format!("point {k}"));
            markers.push(Marker {
                method: method.clone(),
                setting,
                cost,
                error: err,
            });
        }
    }
    (markers.len() >= 2).then(|| Diagram {
        key: format!(
            "precision-integrators-{}",
            slugify(file.trim_end_matches(".json"))
        ),
        title: "Integrators: cost against energy error".into(),
        x_label: "GPU wall time per unit of simulated time [s/tau]".into(),
        y_label: "largest |dE/E| per unit of simulated time".into(),
        cost_words: "s per tau",
        markers,
        notes: vec![
            "one marker per integrator, potential form and dt".into(),
            "blown-up runs left out".into(),
        ],
    })
}

/// Every work–precision diagram the data supports, in report order.
pub fn diagrams(report: &Report) -> Vec<Diagram> {
    let mut out = lj_forces(report);
    for f in report.files {
        if let DataFile::Study { file, doc } = f {
            match doc.study {
                StudyName::Clusters => out.extend(responses(file, doc)),
                StudyName::LjStability => out.extend(integrators(file, doc)),
                _ => {}
            }
        }
    }
    out
}

/// The README's section: each diagram with its sentence, and what detection needs instead.
pub fn write_section(s: &mut String, report: &Report, figs: &FigureIndex) {
    let ds = diagrams(report);
    if ds.is_empty() {
        return;
    }
    s.push_str("## Speed against accuracy\n\n");
    s.push_str(
        "Each figure sets a method's cost against its error, one marker per method and setting; \
         the dashed line is the Pareto front, the markers that no other marker beats on both. \
         Detection has no such figure: every detection point in the data found exactly the \
         twin's pairs (none missing, none extra), so among detection kernels the choice is \
         speed alone (the family pages).\n\n",
    );
    for d in &ds {
        let _ = writeln!(s, "### {}\n", d.title);
        if let Some(stem) = figs.precision.get(&d.key) {
            figure_link(
                s,
                stem,
                &d.title,
                &format!("{} ({} markers).", d.y_label, d.markers.len()),
            );
        }
        let _ = writeln!(s, "{}\n", sentence(d));
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn m(method: &str, cost: f64, error: f64) -> Marker {
        Marker {
            method: method.into(),
            setting: format!("c{cost}"),
            cost,
            error,
        }
    }

    #[test]
    fn the_front_keeps_what_nothing_beats() {
        let ms = vec![
            m("a", 1.0, 1e-2),
            m("b", 2.0, 1e-3),
            m("a", 3.0, 5e-3),
            m("c", 4.0, 1e-4),
            m("c", 0.0, 1e-9),
        ];
        let f: Vec<(f64, f64)> = front(&ms).iter().map(|m| (m.cost, m.error)).collect();
        assert_eq!(f, [(1.0, 1e-2), (2.0, 1e-3), (4.0, 1e-4)]);
        let d = Diagram {
            key: "k".into(),
            title: "t".into(),
            x_label: "x".into(),
            y_label: "y".into(),
            cost_words: "ms",
            markers: ms,
            notes: Vec::new(),
        };
        let text = sentence(&d);
        assert!(text.contains("lowest cost pick a at c1"), "{text}");
        assert!(
            text.contains("smallest error pick c at c4") && text.contains("4.00×"),
            "{text}"
        );
        assert!(
            text.contains("a at an error of 1.00e-2; b at an error of 1.00e-3; c at"),
            "{text}"
        );
    }
}
