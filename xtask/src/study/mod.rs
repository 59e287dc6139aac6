//! The stability studies of issue 4 (data files with `kind: "study"`, written by
//! `atoms-bench study NAME`): one figure per quantity a study measures (its series grouped by
//! `y_label`), and a README section per study file with its description, conclusions computed
//! from the series, the points, and the study's own notes.
//!
//! The conclusions look series up by the names `src/bench/study.rs` documents; a study whose
//! series are missing or renamed still gets its figures, tables and notes, only fewer
//! conclusions.

use std::fmt::Write as _;

use crate::data::{commit_cell, host_words, DataFile, StudyDoc, StudyName, StudySeries};
use crate::figures::{device_color, Axis, Plot, Scale, Series, SeriesStyle, XY};
use crate::figures::{figure_link, FigureIndex};
use crate::stats::{cell, fmt_sci, fmt_sig, median, shorten};

mod collisions;
mod conclusions;

use collisions::*;
pub use conclusions::*;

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
                let label = format!("{} ({})", doc.adapter.name, doc.adapter.backend);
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
        order(a.doc.study.name())
            .cmp(&order(b.doc.study.name()))
            .then_with(|| a.doc.study.name().cmp(b.doc.study.name()))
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
            .map(|&(x, y)| XY::at(x, y))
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
        title: format!(
            "{} — {}",
            title(sf.doc.study.name()),
            shorten(&sf.label, 44)
        ),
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

/// The points in order of x.
fn sorted_by_x(points: &[(f64, f64)]) -> Vec<(f64, f64)> {
    let mut v = points.to_vec();
    v.sort_by(|a, b| a.0.total_cmp(&b.0));
    v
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
    studies_table(s, &studies);
    for sf in &studies {
        study_section(s, sf, figs);
    }
}

/// The table of study files: study, device, versions and when.
fn studies_table(s: &mut String, studies: &[StudyFile]) {
    s.push_str(
        "Each study provokes one known failure of the collision responses on purpose, with the \
         real kernels on the GPU, and measures it (`atoms-bench study NAME`; the document format \
         is described in `src/bench/study.rs`). The conclusions are computed from the series; \
         the notes are the study's own.\n\n\
         | file | study | device | type | wgpu | git commit | created (UTC) |\n\
         | --- | --- | --- | --- | --- | --- | --- |\n",
    );
    for sf in studies {
        let doc = sf.doc;
        let _ = writeln!(
            s,
            "| `{}` | {} | {} | {} | {} | {} | {} |",
            cell(sf.file),
            cell(doc.study.name()),
            cell(&sf.label),
            cell(&doc.adapter.device_type),
            cell(&doc.wgpu_version),
            commit_cell(&doc.tool),
            cell(&doc.created_utc),
        );
    }
    s.push('\n');
}

/// One study file's section: description, figures, conclusions, tables, notes and how it was run.
fn study_section(s: &mut String, sf: &StudyFile, figs: &FigureIndex) {
    let doc = sf.doc;
    let _ = writeln!(
        s,
        "### {} — {} (`{}`)\n",
        title(doc.study.name()),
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
        study_figure(s, stem, y_label, group);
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
    provenance(s, doc);
}

/// One group's figure with its caption.
fn study_figure(s: &mut String, stem: &str, y_label: &str, group: &[&StudySeries]) {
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
    figure_link(s, stem, &cell(y_label), &caption);
}

/// How a study was run: its command line, parameters and host.
fn provenance(s: &mut String, doc: &StudyDoc) {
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
    let host = host_words(h);
    if !host.is_empty() {
        let mut t = format!("host {}", host.join(" "));
        let _ = write!(t, " ({} CPU threads)", h.cpu_threads);
        prov.push(t);
    }
    if !prov.is_empty() {
        let _ = writeln!(s, "Run: {}.\n", prov.join("; "));
    }
}
