//! The grid figures: atom-steps/s against N per machine, and the phases of each grid kernel.

use super::*;
use crate::model::Machine;

/// The figures of the grid section: (machine → atom-steps/s figure) and
/// ((machine, scene key, kernel) → phases figure), each with its stem.
#[derive(Default)]
pub struct GridPlots {
    pub steps: Vec<(usize, String, Plot)>,
    pub phases: Vec<((usize, String, String), String, Plot)>,
}

pub(super) fn phase_rows<'r, 'a>(g: &SceneGroup<'r, 'a>, kernel: &str) -> Vec<&'r Row<'a>> {
    best_per_n(
        g.grid
            .iter()
            .copied()
            .filter(|r| r.point.kernel == kernel && r.point.phases_ns.is_some()),
    )
    .into_values()
    .collect()
}

/// (name, ns) of each phase a point recorded, in pipeline order.
pub fn phases_of(r: &Row) -> Vec<(&'static str, f64)> {
    let Some(p) = r.point.phases_ns.as_ref() else {
        return Vec::new();
    };
    [
        ("binning", p.binning_ns),
        ("sort", p.sort_ns),
        ("search", p.search_ns),
    ]
    .into_iter()
    .filter(|(_, x)| x.is_finite() && *x >= 0.0)
    .collect()
}

pub fn plots(report: &Report) -> GridPlots {
    let mut out = GridPlots::default();
    let groups = scene_groups(report);
    for (mi, m) in report.machines.iter().enumerate() {
        let mine: Vec<&SceneGroup> = groups.iter().filter(|g| g.machine == mi).collect();
        let series = steps_series(&mine);
        if series.is_empty() {
            continue;
        }
        let hlines = target_lines(m, &mine);
        out.steps.push((
            mi,
            format!("grid-atom-steps-{}", m.slug),
            steps_plot(m, series, hlines),
        ));
        for g in &mine {
            for k in &g.grid_kernels {
                if let Some(plot) = phases_plot(m, g, k) {
                    out.phases.push((
                        (mi, g.scene.clone(), k.clone()),
                        format!(
                            "grid-phases-{}-{}-{}",
                            slugify(k),
                            slugify(&g.scene),
                            m.slug
                        ),
                        plot,
                    ));
                }
            }
        }
    }
    out
}

/// Atom-steps/s against N of each row.
fn rate_points(rows: &[&Row]) -> Vec<XY> {
    rows.iter()
        .map(|r| XY::at(r.n as f64, atom_steps_per_s(r)))
        .collect()
}

/// One machine's atom-steps/s series: each grid kernel per scene, then that scene's fastest
/// all-pairs kernel, coloured in that order.
fn steps_series(mine: &[&SceneGroup]) -> Vec<Series> {
    let mut series = Vec::new();
    let mut color = 0;
    for g in mine {
        for k in &g.grid_kernels {
            let rows: Vec<&Row> =
                best_per_n(g.grid.iter().copied().filter(|r| &r.point.kernel == k))
                    .into_values()
                    .collect();
            if rows.is_empty() {
                continue;
            }
            series.push(Series {
                label: format!("{k}\n[{}]", shorten(&g.scene, 40)),
                style: SeriesStyle {
                    color: device_color(color),
                    dashed: false,
                    hollow: false,
                },
                points: rate_points(&rows),
            });
            color += 1;
        }
        let refs: Vec<&Row> = g.reference_best().into_values().collect();
        if !refs.is_empty() && !g.grid_kernels.is_empty() {
            series.push(Series {
                label: format!("all pairs, fastest\n[{}]", shorten(&g.scene, 40)),
                style: SeriesStyle {
                    color: device_color(color),
                    dashed: true,
                    hollow: true,
                },
                points: rate_points(&refs),
            });
            color += 1;
        }
    }
    series
}

/// Issue 7's targets as horizontal lines, on an H100 and for the grid kernels it measured.
fn target_lines(m: &Machine, mine: &[&SceneGroup]) -> Vec<HLine> {
    let mut hlines = Vec::new();
    let kernels: BTreeSet<&str> = mine
        .iter()
        .flat_map(|g| g.grid_kernels.iter().map(String::as_str))
        .collect();
    if m.is_target_card() {
        if kernels.contains(KernelId::LjCell.name()) {
            hlines.push(HLine {
                label: format!(
                    "target {}, liquid\n≈ 1M atoms: {}",
                    KernelId::LjCell.name(),
                    fmt_sci(LJ_CELL_TARGET)
                ),
                y: LJ_CELL_TARGET,
                color: plotters::style::RGBColor(90, 90, 90),
            });
        }
        if kernels.contains(KernelId::CollisionGrid.name()) {
            hlines.push(HLine {
                label: format!(
                    "target {},\ngas ≥ 4M atoms: {}",
                    KernelId::CollisionGrid.name(),
                    fmt_sci(GAS_TARGET)
                ),
                y: GAS_TARGET,
                color: plotters::style::RGBColor(40, 40, 40),
            });
        }
    }
    hlines
}

/// The atom-steps/s figure of one machine.
fn steps_plot(m: &Machine, series: Vec<Series>, hlines: Vec<HLine>) -> Plot {
    Plot {
        title: format!(
            "grid vs all pairs: atom-steps / s — {}",
            shorten(&m.label, 44)
        ),
        x: Axis::atoms(),
        y: Axis::new("atom steps / s (N per call / median time)", Scale::Log10),
        series,
        hlines,
        notes: vec![
            "each N: the fastest settings".into(),
            "dashed, hollow: fastest all-pairs".into(),
            "kernel at that N".into(),
        ],
    }
}

/// The phases figure of one grid kernel on one scene, if it recorded phases.
fn phases_plot(m: &Machine, g: &SceneGroup, k: &str) -> Option<Plot> {
    let rows = phase_rows(g, k);
    if rows.is_empty() {
        return None;
    }
    let mut series = phase_series(&rows);
    series.push(Series {
        label: "median time per call".into(),
        style: SeriesStyle {
            color: plotters::style::RGBColor(60, 60, 60),
            dashed: true,
            hollow: true,
        },
        points: rows
            .iter()
            .map(|r| XY::at(r.n as f64, r.median() * 1e-6))
            .collect(),
    });
    series.retain(|s| !s.points.is_empty());
    Some(Plot {
        title: format!("{k}: phases — {}", shorten(&m.label, 44)),
        x: Axis::atoms(),
        y: Axis::new("time per call [ms]", Scale::Log10),
        series,
        hlines: Vec::new(),
        notes: vec![
            format!("scene {}", shorten(&g.scene, 30)),
            "phases timed apart".into(),
            "each N: the fastest settings".into(),
        ],
    })
}

/// One series per phase the rows recorded (first-seen order): its time per call in ms.
fn phase_series(rows: &[&Row]) -> Vec<Series> {
    let mut names: Vec<&str> = Vec::new();
    for r in rows {
        for (p, _) in phases_of(r) {
            if !names.contains(&p) {
                names.push(p);
            }
        }
    }
    names
        .iter()
        .enumerate()
        .map(|(i, p)| Series {
            label: (*p).to_string(),
            style: SeriesStyle {
                color: device_color(i),
                dashed: false,
                hollow: false,
            },
            points: rows
                .iter()
                .filter_map(|r| {
                    phases_of(r)
                        .into_iter()
                        .find(|x| x.0 == *p)
                        .map(|x| XY::at(r.n as f64, x.1 * 1e-6))
                })
                .filter(|xy| xy.y > 0.0)
                .collect(),
        })
        .collect()
}
