//! Uniform-grid cell lists against all pairs (issue 7): per machine (every sweep file of one
//! adapter) and scene key, the crossover N from which the grid kernel is faster than the
//! fastest all-pairs kernel, what `--kernels auto` chose and whether that was the faster
//! method, the grid's phases, atom-steps/s against N, and the whole-step run documents.

use std::collections::{BTreeMap, BTreeSet};
use std::fmt::Write as _;

use crate::collision::{compare, n_list, Verdict};
use crate::data::{DataFile, RunDoc};
use crate::figures::FigureIndex;
use crate::figures::{device_color, Axis, HLine, Plot, Scale, Series, SeriesStyle, XY};
use crate::model::{best_per_n, scene_key, Report, Row, AUTO_FAMILY};
use crate::stats::{
    cell, fmt_n, fmt_n_long, fmt_pct, fmt_ratio, fmt_sci, fmt_sig, fmt_time_ns, round_sig2,
    shorten, slugify,
};

pub const FAMILY: &str = "grid";
/// Issue 7's targets on the H100.
pub const LJ_CELL_TARGET: f64 = 1e9;
pub const LJ_CELL_TARGET_N: u64 = 1 << 20;
pub const GAS_TARGET: f64 = 2e9;
pub const GAS_TARGET_MIN_N: u64 = 4 << 20;

/// The all-pairs family a grid kernel stands in for: `collision-grid` → `collision`,
/// `lj-cell` → `lj`.
pub fn reference_family(grid_kernel: &str) -> Option<&'static str> {
    if grid_kernel.starts_with("collision") {
        Some("collision")
    } else if grid_kernel.starts_with("lj") {
        Some("lj")
    } else {
        None
    }
}

/// One machine's grid, all-pairs and auto points on one scene key.
pub struct SceneGroup<'r, 'a> {
    pub machine: usize,
    pub scene: String,
    pub grid_kernels: Vec<String>,
    /// Explicit grid points (any status).
    pub grid: Vec<&'r Row<'a>>,
    /// All-pairs points of the families the grid kernels replace (any status).
    pub reference: Vec<&'r Row<'a>>,
    /// `auto` points.
    pub auto: Vec<&'r Row<'a>>,
}

impl<'r, 'a> SceneGroup<'r, 'a> {
    fn grid_best(&self) -> BTreeMap<u64, &'r Row<'a>> {
        best_per_n(self.grid.iter().copied())
    }
    fn reference_best(&self) -> BTreeMap<u64, &'r Row<'a>> {
        best_per_n(self.reference.iter().copied())
    }
    fn is_grid_kernel(&self, k: &str) -> bool {
        self.grid_kernels.iter().any(|g| g == k)
    }
}

/// Every (machine, scene key) with grid or auto points, machines in report order.
pub fn scene_groups<'r, 'a>(report: &'r Report<'a>) -> Vec<SceneGroup<'r, 'a>> {
    let mut out = Vec::new();
    for (mi, m) in report.machines.iter().enumerate() {
        let mut by_scene: BTreeMap<String, (Vec<&Row>, Vec<&Row>)> = BTreeMap::new();
        for r in report.machine_rows(FAMILY, m) {
            by_scene
                .entry(scene_key(&r.point.scene))
                .or_default()
                .0
                .push(r);
        }
        for r in report.machine_rows(AUTO_FAMILY, m) {
            by_scene
                .entry(scene_key(&r.point.scene))
                .or_default()
                .1
                .push(r);
        }
        for (scene, (grid, auto)) in by_scene {
            let mut grid_kernels: Vec<String> =
                grid.iter().map(|r| r.point.kernel.clone()).collect();
            grid_kernels.sort();
            grid_kernels.dedup();
            let mut families: BTreeSet<String> = grid_kernels
                .iter()
                .filter_map(|k| reference_family(k))
                .map(String::from)
                .collect();
            if families.is_empty() {
                families = auto
                    .iter()
                    .filter(|r| r.point.family != FAMILY && !r.point.family.is_empty())
                    .map(|r| r.point.family.clone())
                    .collect();
            }
            let reference = families
                .iter()
                .flat_map(|f| report.machine_rows(f, m))
                .filter(|r| scene_key(&r.point.scene) == scene)
                .collect();
            out.push(SceneGroup {
                machine: mi,
                scene,
                grid_kernels,
                grid,
                reference,
                auto,
            });
        }
    }
    out
}

/// Where the grid becomes faster than all pairs.
#[derive(Debug, Clone, PartialEq)]
pub enum Crossover {
    /// No N with ok points of both methods.
    NoCommonN,
    /// The grid is faster beyond the noise from the smallest common N on.
    BelowSmallest { n: u64 },
    /// The grid is not faster at the largest common N.
    NotReached { n_max: u64 },
    /// All pairs (or a tie) at `before`, the grid from `after` on.
    Between {
        before: u64,
        after: u64,
        estimate: Option<f64>,
    },
}

/// One N where both methods have ok points: all-pairs median over grid median.
pub struct Duel {
    pub n: u64,
    pub ratio: f64,
    /// `Faster`: the grid is faster.
    pub verdict: Verdict,
}

pub fn duels(g: &SceneGroup) -> Vec<Duel> {
    let gb = g.grid_best();
    let rb = g.reference_best();
    gb.iter()
        .filter_map(|(n, gr)| {
            let pr = rb.get(n)?;
            let c = compare(*n, pr, gr);
            Some(Duel {
                n: *n,
                ratio: c.ratio,
                verdict: c.verdict,
            })
        })
        .collect()
}

pub fn crossover(d: &[Duel]) -> Crossover {
    let Some(last) = d.last() else {
        return Crossover::NoCommonN;
    };
    if last.verdict != Verdict::Faster {
        return Crossover::NotReached { n_max: last.n };
    }
    let first_of_run = d
        .iter()
        .rposition(|x| x.verdict != Verdict::Faster)
        .map(|i| i + 1)
        .unwrap_or(0);
    if first_of_run == 0 {
        return Crossover::BelowSmallest { n: d[0].n };
    }
    let (a, b) = (&d[first_of_run - 1], &d[first_of_run]);
    let (la, lb) = (a.ratio.ln(), b.ratio.ln());
    let estimate = (la < 0.0 && lb > 0.0).then(|| {
        let (xa, xb) = ((a.n as f64).ln(), (b.n as f64).ln());
        (xa + (xb - xa) * (-la) / (lb - la)).exp()
    });
    Crossover::Between {
        before: a.n,
        after: b.n,
        estimate,
    }
}

/// The crossover as a sentence fragment.
pub fn crossover_text(c: &Crossover) -> String {
    match c {
        Crossover::NoCommonN => "not measured: no N with ok points of both methods".into(),
        Crossover::BelowSmallest { n } => format!(
            "below the smallest N measured: the grid is already faster at N = {}",
            fmt_n(*n)
        ),
        Crossover::NotReached { n_max } => format!(
            "not reached: the grid is not faster than all pairs at the largest common N, {}",
            fmt_n(*n_max)
        ),
        Crossover::Between {
            before,
            after,
            estimate,
        } => {
            let est = estimate
                .map(|e| format!(", the curves cross near N ≈ {}", round_sig2(e)))
                .unwrap_or_default();
            format!(
                "between N = {} and {} (the grid is faster from N = {} on{est})",
                fmt_n(*before),
                fmt_n(*after),
                fmt_n(*after)
            )
        }
    }
}

/// Atom-steps per second of a row: its throughput where the unit is atom-steps, else N per
/// call over the median time (one call is one step of detection or forces).
pub fn atom_steps_per_s(r: &Row) -> f64 {
    match (r.unit.as_deref(), r.per_s) {
        (Some("atom-steps"), Some(p)) => p,
        _ => r.n as f64 / (r.median() * 1e-9),
    }
}

/// The best ok row of `kernel` on a scene kind, by atom-steps/s, among points that `keep`.
fn best_grid_row<'r, 'a>(
    report: &'r Report<'a>,
    machine: usize,
    kernel: &str,
    scene_kind: &str,
    keep: impl Fn(&Row) -> bool,
) -> Vec<&'r Row<'a>> {
    report
        .machine_rows(FAMILY, &report.machines[machine])
        .into_iter()
        .filter(|r| {
            r.ok && r.point.kernel == kernel && r.variant.scene_kind == scene_kind && keep(r)
        })
        .collect()
}

fn fastest_by_rate<'r, 'a>(rows: Vec<&'r Row<'a>>) -> Option<(f64, &'r Row<'a>)> {
    rows.into_iter()
        .map(|r| (atom_steps_per_s(r), r))
        .fold(None, |b: Option<(f64, &Row)>, x| match b {
            Some(b) if b.0 >= x.0 => Some(b),
            _ => Some(x),
        })
}

/// How many factors of 2 N is from the lj-cell target's N (2^20): within 1 counts as "≈ 1M".
pub fn octaves_from_lj_target_n(n: u64) -> f64 {
    ((n as f64) / LJ_CELL_TARGET_N as f64).log2().abs()
}

/// lj-cell on the liquid at the N nearest 2^20 (within a factor 2): the fastest point there.
pub fn lj_cell_target<'r, 'a>(
    report: &'r Report<'a>,
    machine: usize,
) -> Option<(f64, &'r Row<'a>)> {
    let dist = octaves_from_lj_target_n;
    let rows = best_grid_row(report, machine, "lj-cell", "lj-liquid", |r| {
        dist(r.n) <= 1.0
    });
    let nearest = rows
        .iter()
        .map(|r| r.n)
        .min_by(|a, b| dist(*a).total_cmp(&dist(*b)).then(b.cmp(a)))?;
    fastest_by_rate(rows.into_iter().filter(|r| r.n == nearest).collect())
}

/// collision-grid on the gas at N ≥ 4M: the fastest point.
pub fn gas_target<'r, 'a>(report: &'r Report<'a>, machine: usize) -> Option<(f64, &'r Row<'a>)> {
    fastest_by_rate(best_grid_row(
        report,
        machine,
        "collision-grid",
        "gas",
        |r| r.n >= GAS_TARGET_MIN_N,
    ))
}

/// The largest N of ok points of a grid kernel on a scene kind, if any.
pub fn largest_n(report: &Report, machine: usize, kernel: &str, scene_kind: &str) -> Option<u64> {
    best_grid_row(report, machine, kernel, scene_kind, |_| true)
        .iter()
        .map(|r| r.n)
        .max()
}

/// Every run document, in file order.
pub fn runs(files: &[DataFile]) -> Vec<(&str, &RunDoc)> {
    files
        .iter()
        .filter_map(|f| match f {
            DataFile::Run { file, doc } => Some((file.as_str(), doc.as_ref())),
            _ => None,
        })
        .collect()
}

/// `adapter.name (adapter.backend)` of a run document.
pub fn run_label(doc: &RunDoc) -> String {
    let name = doc
        .adapter
        .name
        .clone()
        .filter(|s| !s.is_empty())
        .unwrap_or_else(|| "unknown adapter".into());
    match doc.adapter.backend.as_deref().filter(|s| !s.is_empty()) {
        Some(b) => format!("{name} ({b})"),
        None => name,
    }
}

/// The force or detection kernel of a run (lj-*, collision-*), if its plan has one.
pub fn force_kernel(doc: &RunDoc) -> Option<&str> {
    doc.kernels
        .iter()
        .map(String::as_str)
        .find(|k| (k.starts_with("lj-") && *k != "lj-kick") || k.starts_with("collision-"))
}

/// Pairs of run documents that differ only in the force kernel, lj-cell against lj-verlet:
/// (cell file, cell doc, verlet file, verlet doc). Same device, scene, N and steps.
pub fn verlet_duels<'a>(
    runs: &[(&'a str, &'a RunDoc)],
) -> Vec<(&'a str, &'a RunDoc, &'a str, &'a RunDoc)> {
    let mut out = Vec::new();
    for (vf, v) in runs {
        if force_kernel(v) != Some("lj-verlet") {
            continue;
        }
        let same = |d: &RunDoc| {
            run_label(d) == run_label(v)
                && d.scene.name == v.scene.name
                && d.scene.n_atoms == v.scene.n_atoms
                && d.steps == v.steps
        };
        // The run named like this one with lj-cell for lj-verlet (repetitions pair up), else
        // the first that matches.
        let twin_name = vf.replace("lj-verlet", "lj-cell");
        let candidates = || {
            runs.iter()
                .filter(|(_, d)| force_kernel(d) == Some("lj-cell") && same(d))
        };
        if let Some((cf, c)) = candidates()
            .find(|(f, _)| *f == twin_name)
            .or_else(|| candidates().next())
        {
            out.push((*cf, *c, *vf, *v));
        }
    }
    out
}

/// n_atoms · steps / wall time, when the document has all three.
pub fn run_rate(doc: &RunDoc) -> Option<f64> {
    let n = doc.scene.n_atoms? as f64;
    let steps = doc.steps? as f64;
    let w = doc.wall_s.filter(|w| w.is_finite() && *w > 0.0)?;
    Some(n * steps / w)
}

// ---------------------------------------------------------------------------------------------
// Figures

/// The figures of the grid section: (machine → atom-steps/s figure) and
/// ((machine, scene key, kernel) → phases figure), each with its stem.
#[derive(Default)]
pub struct GridPlots {
    pub steps: Vec<(usize, String, Plot)>,
    pub phases: Vec<((usize, String, String), String, Plot)>,
}

fn phase_rows<'r, 'a>(g: &SceneGroup<'r, 'a>, kernel: &str) -> Vec<&'r Row<'a>> {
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
        ("force", p.force_ns),
    ]
    .into_iter()
    .filter_map(|(k, v)| v.filter(|x| x.is_finite() && *x >= 0.0).map(|x| (k, x)))
    .collect()
}

pub fn plots(report: &Report) -> GridPlots {
    let mut out = GridPlots::default();
    let groups = scene_groups(report);
    for (mi, m) in report.machines.iter().enumerate() {
        let mine: Vec<&SceneGroup> = groups.iter().filter(|g| g.machine == mi).collect();
        let mut series = Vec::new();
        let mut color = 0;
        for g in &mine {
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
                    points: rows
                        .iter()
                        .map(|r| XY {
                            x: r.n as f64,
                            y: atom_steps_per_s(r),
                            lo: None,
                            hi: None,
                        })
                        .collect(),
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
                    points: refs
                        .iter()
                        .map(|r| XY {
                            x: r.n as f64,
                            y: atom_steps_per_s(r),
                            lo: None,
                            hi: None,
                        })
                        .collect(),
                });
                color += 1;
            }
        }
        if series.is_empty() {
            continue;
        }
        let mut hlines = Vec::new();
        let kernels: BTreeSet<&str> = mine
            .iter()
            .flat_map(|g| g.grid_kernels.iter().map(String::as_str))
            .collect();
        if m.is_h100() {
            if kernels.contains("lj-cell") {
                hlines.push(HLine {
                    label: format!(
                        "target lj-cell, liquid\n≈ 1M atoms: {}",
                        fmt_sci(LJ_CELL_TARGET)
                    ),
                    y: LJ_CELL_TARGET,
                    color: plotters::style::RGBColor(90, 90, 90),
                });
            }
            if kernels.contains("collision-grid") {
                hlines.push(HLine {
                    label: format!(
                        "target collision-grid,\ngas ≥ 4M atoms: {}",
                        fmt_sci(GAS_TARGET)
                    ),
                    y: GAS_TARGET,
                    color: plotters::style::RGBColor(40, 40, 40),
                });
            }
        }
        out.steps.push((
            mi,
            format!("grid-atom-steps-{}", m.slug),
            Plot {
                title: format!(
                    "grid vs all pairs: atom-steps / s — {}",
                    shorten(&m.label, 44)
                ),
                x: Axis {
                    label: "atoms N".into(),
                    scale: Scale::Log2,
                },
                y: Axis {
                    label: "atom steps / s (N per call / median time)".into(),
                    scale: Scale::Log10,
                },
                series,
                hlines,
                notes: vec![
                    "each N: the fastest settings".into(),
                    "dashed, hollow: fastest all-pairs".into(),
                    "kernel at that N".into(),
                ],
            },
        ));
        for g in &mine {
            for k in &g.grid_kernels {
                let rows = phase_rows(g, k);
                if rows.is_empty() {
                    continue;
                }
                let mut names: Vec<&str> = Vec::new();
                for r in &rows {
                    for (p, _) in phases_of(r) {
                        if !names.contains(&p) {
                            names.push(p);
                        }
                    }
                }
                let mut series: Vec<Series> = names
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
                                phases_of(r).into_iter().find(|x| x.0 == *p).map(|x| XY {
                                    x: r.n as f64,
                                    y: x.1 * 1e-6,
                                    lo: None,
                                    hi: None,
                                })
                            })
                            .filter(|xy| xy.y > 0.0)
                            .collect(),
                    })
                    .collect();
                series.push(Series {
                    label: "median time per call".into(),
                    style: SeriesStyle {
                        color: plotters::style::RGBColor(60, 60, 60),
                        dashed: true,
                        hollow: true,
                    },
                    points: rows
                        .iter()
                        .map(|r| XY {
                            x: r.n as f64,
                            y: r.median() * 1e-6,
                            lo: None,
                            hi: None,
                        })
                        .collect(),
                });
                series.retain(|s| !s.points.is_empty());
                out.phases.push((
                    (mi, g.scene.clone(), k.clone()),
                    format!(
                        "grid-phases-{}-{}-{}",
                        slugify(k),
                        slugify(&g.scene),
                        m.slug
                    ),
                    Plot {
                        title: format!("{k}: phases — {}", shorten(&m.label, 44)),
                        x: Axis {
                            label: "atoms N".into(),
                            scale: Scale::Log2,
                        },
                        y: Axis {
                            label: "time per call [ms]".into(),
                            scale: Scale::Log10,
                        },
                        series,
                        hlines: Vec::new(),
                        notes: vec![
                            format!("scene {}", shorten(&g.scene, 30)),
                            "phases timed apart".into(),
                            "each N: the fastest settings".into(),
                        ],
                    },
                ));
            }
        }
    }
    out
}

// ---------------------------------------------------------------------------------------------
// Text

#[derive(Debug, Clone, Copy, PartialEq)]
enum Method {
    Grid,
    AllPairs,
}

impl Method {
    fn word(self) -> &'static str {
        match self {
            Method::Grid => "the grid",
            Method::AllPairs => "all pairs",
        }
    }
}

pub fn write_section(s: &mut String, report: &Report, figs: &FigureIndex) {
    let groups = scene_groups(report);
    let runs = runs(report.files);
    if groups.is_empty() && runs.is_empty() {
        return;
    }
    s.push_str("## Grid cell lists against all pairs\n\n");
    s.push_str(
        "The grid kernels (`collision-grid`, `lj-cell`: binning, a counting sort by cell and a \
         search of the 27 neighbouring cells) against the all-pairs kernels they replace, per \
         device (every sweep file of one adapter) and scene (its spec without `n`). At each N \
         each method is at its fastest measured kernel and settings; *all pairs* is the fastest \
         all-pairs kernel of the matching family (collision-v1/v2/v3 for collisions, the lj \
         kernels for LJ) at that N. Ratios are all-pairs time over grid time (above 1: the grid \
         is faster), with the noise test of the v2 question. Each call of a grid kernel is one \
         step for all N atoms, hence *atom-steps/s* = N / time per call for both methods.\n\n",
    );
    for (mi, m) in report.machines.iter().enumerate() {
        let mine: Vec<&SceneGroup> = groups.iter().filter(|g| g.machine == mi).collect();
        if mine.is_empty() {
            continue;
        }
        let used = mine
            .iter()
            .flat_map(|g| g.grid.iter().chain(&g.reference).chain(&g.auto).copied());
        let _ = writeln!(
            s,
            "### {} ({})\n",
            m.label,
            crate::model::files_of(&report.devices, used)
        );
        if let Some(stem) = figs.grid_steps.get(&mi) {
            crate::figures::figure_link(
                s,
                stem,
                "atom-steps per second against N",
                "Atom-steps/s against N, log-log: each grid kernel at its fastest settings per N, \
                 and the fastest all-pairs kernel at each N (dashed, hollow), per scene. \
                 Horizontal lines: the H100 targets, on the H100 only.",
            );
        }
        for g in mine {
            scene_section(s, g, figs);
        }
    }
    runs_section(s, &runs);
    verlet_section(s, &runs);
}

fn scene_section(s: &mut String, g: &SceneGroup, figs: &FigureIndex) {
    let _ = writeln!(s, "#### Scene `{}`\n", g.scene);
    let d = duels(g);
    let gb = g.grid_best();
    let rb = g.reference_best();
    let mut all_ns: Vec<u64> = gb.keys().chain(rb.keys()).copied().collect();
    all_ns.sort();
    all_ns.dedup();
    if !g.grid_kernels.is_empty() {
        let auto_at: BTreeMap<u64, &Row> = best_per_n(g.auto.iter().copied());
        s.push_str(
            "| N | grid | all pairs (fastest) | all pairs / grid | faster | auto ran |\n\
             | --- | --- | --- | --- | --- | --- |\n",
        );
        for n in &all_ns {
            let gr = gb.get(n);
            let pr = rb.get(n);
            let du = d.iter().find(|x| x.n == *n);
            let _ = writeln!(
                s,
                "| {} | {} | {} | {} | {} | {} |",
                fmt_n(*n),
                gr.map(|r| format!(
                    "{} ({} {})",
                    fmt_time_ns(r.median()),
                    r.point.kernel,
                    r.variant.settings()
                ))
                .unwrap_or_else(|| not_measured(&g.grid, *n)),
                pr.map(|r| format!(
                    "{} ({} {})",
                    fmt_time_ns(r.median()),
                    r.point.kernel,
                    r.variant.settings()
                ))
                .unwrap_or_else(|| not_measured(&g.reference, *n)),
                du.map(|x| fmt_ratio(x.ratio)).unwrap_or_else(|| "—".into()),
                du.map(|x| match x.verdict {
                    Verdict::Faster => "grid",
                    Verdict::Slower => "all pairs",
                    Verdict::Same => "within noise",
                })
                .unwrap_or("—"),
                auto_at
                    .get(n)
                    .map(|r| format!("{} ({})", r.point.kernel, fmt_time_ns(r.median())))
                    .unwrap_or_else(|| "—".into()),
            );
        }
        s.push('\n');
        let c = crossover(&d);
        let _ = write!(s, "**Crossover:** {}.", crossover_text(&c));
        let wins: Vec<u64> = d
            .iter()
            .filter(|x| x.verdict == Verdict::Faster)
            .map(|x| x.n)
            .collect();
        let ns: Vec<u64> = d.iter().map(|x| x.n).collect();
        match &c {
            Crossover::NotReached { .. } if !wins.is_empty() => {
                let _ = write!(s, " The grid is faster only at N = {}.", n_list(&wins, &ns));
            }
            Crossover::Between { before, .. } => {
                let earlier: Vec<u64> = wins.iter().copied().filter(|n| n < before).collect();
                if !earlier.is_empty() {
                    let _ = write!(
                        s,
                        " (It is also faster at N = {}, below the crossover.)",
                        n_list(&earlier, &ns)
                    );
                }
            }
            _ => {}
        }
        if let Some(last) = d.last() {
            let _ = write!(
                s,
                " At N = {}, all pairs / grid = {}.",
                fmt_n(last.n),
                fmt_ratio(last.ratio)
            );
        }
        if let (Some(max_common), Some(max_grid)) = (d.last().map(|x| x.n), gb.keys().last()) {
            if *max_grid > max_common {
                let skipped = g
                    .reference
                    .iter()
                    .filter(|r| !r.ok && r.n > max_common)
                    .min_by_key(|r| r.n);
                let why = skipped
                    .and_then(|r| r.point.reason.as_deref())
                    .map(|w| {
                        format!(
                            " (at N = {}: {} — {})",
                            fmt_n(skipped.map(|r| r.n).unwrap_or(0)),
                            skipped.map(|r| r.point.status.as_str()).unwrap_or(""),
                            shorten(w, 120)
                        )
                    })
                    .unwrap_or_default();
                let _ = write!(
                    s,
                    " All pairs was not measured above N = {}{why}; the grid goes on to N = {}.",
                    fmt_n(max_common),
                    fmt_n(*max_grid)
                );
            }
        }
        s.push_str("\n\n");
    } else {
        s.push_str("No explicit grid points on this scene; only `auto` points.\n\n");
    }
    auto_section(s, g);
    for k in &g.grid_kernels {
        phases_section(s, g, k, figs);
    }
}

/// `—`, or the status of a point that did not run at N.
fn not_measured(rows: &[&Row], n: u64) -> String {
    match rows.iter().find(|r| r.n == n && !r.ok) {
        Some(r) => format!(
            "{} ({})",
            if r.point.status.is_empty() {
                "not ok"
            } else {
                &r.point.status
            },
            r.point.kernel
        ),
        None => "—".into(),
    }
}

fn auto_section(s: &mut String, g: &SceneGroup) {
    let mut autos: Vec<&Row> = g.auto.to_vec();
    autos.sort_by(|a, b| a.n.cmp(&b.n).then_with(|| a.variant.cmp(&b.variant)));
    if autos.is_empty() {
        s.push_str("No `--kernels auto` points on this scene.\n\n");
        return;
    }
    let gb = g.grid_best();
    let rb = g.reference_best();
    let method_of = |r: &Row| {
        if g.is_grid_kernel(&r.point.kernel) || r.point.family == FAMILY {
            Method::Grid
        } else {
            Method::AllPairs
        }
    };
    // The faster method at N from the explicit points: Some(Some(m)), Some(None) for a tie,
    // None when one method was not measured there.
    let faster_at = |n: u64| -> Option<(Option<Method>, f64)> {
        let (gr, pr) = (gb.get(&n)?, rb.get(&n)?);
        let c = compare(n, pr, gr);
        Some((
            match c.verdict {
                Verdict::Faster => Some(Method::Grid),
                Verdict::Slower => Some(Method::AllPairs),
                Verdict::Same => None,
            },
            c.ratio,
        ))
    };
    s.push_str(
        "**What `auto` chose** (the runner's choice and reason, recorded in each point; the \
         faster method from the explicit points at that N):\n\n\
         | N | chose | status | time | faster method | right? | reason |\n\
         | --- | --- | --- | --- | --- | --- | --- |\n",
    );
    for r in &autos {
        let f = faster_at(r.n);
        let (faster, right) = match f {
            Some((Some(m), q)) => (
                format!(
                    "{} ({} {})",
                    m.word(),
                    if m == Method::Grid {
                        "all pairs / grid"
                    } else {
                        "grid / all pairs"
                    },
                    fmt_ratio(if m == Method::Grid { q } else { 1.0 / q })
                ),
                if m == method_of(r) { "yes" } else { "**no**" },
            ),
            Some((None, q)) => (format!("tie (all pairs / grid {})", fmt_ratio(q)), "either"),
            None => ("— (not both measured)".into(), "—"),
        };
        let _ = writeln!(
            s,
            "| {} | {} | {} | {} | {} | {} | {} |",
            fmt_n(r.n),
            cell(&r.point.kernel),
            cell(if r.point.status.is_empty() {
                "—"
            } else {
                &r.point.status
            }),
            r.median_ns.map(fmt_time_ns).unwrap_or_else(|| "—".into()),
            faster,
            right,
            cell(r.point.choice.as_deref().unwrap_or("—")),
        );
    }
    s.push('\n');
    // Both ends of the sweep.
    let (lo, hi) = (autos[0].n, autos[autos.len() - 1].n);
    let mut parts = Vec::new();
    let mut verdicts = Vec::new();
    for (end, n) in [("smallest", lo), ("largest", hi)] {
        if end == "largest" && hi == lo {
            break;
        }
        let chosen: Vec<&Row> = autos.iter().copied().filter(|r| r.n == n).collect();
        let kernels: Vec<&str> = chosen.iter().map(|r| r.point.kernel.as_str()).collect();
        let m = chosen.first().map(|r| method_of(r));
        let text = match (faster_at(n), m) {
            (Some((Some(f), q)), Some(m)) => {
                verdicts.push(Some(f == m));
                format!(
                    "at the {end} N, {}, auto chose {} ({}) and {} was faster (all pairs / grid = {}): {}",
                    fmt_n(n),
                    kernels.join(", "),
                    m.word(),
                    f.word(),
                    fmt_ratio(q),
                    if f == m { "the faster method" } else { "**not** the faster method" }
                )
            }
            (Some((None, q)), Some(m)) => {
                verdicts.push(Some(true));
                format!(
                    "at the {end} N, {}, auto chose {} ({}), and the two methods are within the noise there (all pairs / grid = {})",
                    fmt_n(n),
                    kernels.join(", "),
                    m.word(),
                    fmt_ratio(q)
                )
            }
            (None, Some(m)) => {
                verdicts.push(None);
                let missing = if gb.contains_key(&n) {
                    &g.reference
                } else {
                    &g.grid
                };
                let why = missing
                    .iter()
                    .find(|r| r.n == n && !r.ok)
                    .and_then(|r| {
                        r.point.reason.as_deref().map(|w| {
                            format!(
                                " ({} {}: {})",
                                r.point.kernel,
                                r.point.status,
                                shorten(w, 100)
                            )
                        })
                    })
                    .unwrap_or_default();
                format!(
                    "at the {end} N, {}, auto chose {} ({}), but {} was not measured there{why}, so the data cannot say whether it was the faster",
                    fmt_n(n),
                    kernels.join(", "),
                    m.word(),
                    if gb.contains_key(&n) { "all pairs" } else { "the grid" }
                )
            }
            (_, None) => continue,
        };
        parts.push(text);
    }
    let headline = if verdicts.iter().all(|v| *v == Some(true)) {
        "**auto picked the faster method at both ends of the sweep.**"
    } else if verdicts.contains(&Some(false)) {
        "**auto did not pick the faster method at both ends of the sweep.**"
    } else {
        "**Whether auto picked the faster method at both ends is not fully measured.**"
    };
    let _ = writeln!(
        s,
        "{headline} {}.\n",
        crate::collision::capitalize(&parts.join("; "))
    );
}

fn phases_section(s: &mut String, g: &SceneGroup, kernel: &str, figs: &FigureIndex) {
    let rows = phase_rows(g, kernel);
    if rows.is_empty() {
        let _ = writeln!(s, "No phase timings for {kernel} on this scene.\n");
        return;
    }
    if let Some(stem) = figs
        .grid_phases
        .get(&(g.machine, g.scene.clone(), kernel.to_string()))
    {
        crate::figures::figure_link(
            s,
            stem,
            "grid phases against N",
            &format!(
                "Phases of {kernel} against N, log-log, each timed apart at the fastest \
                 settings per N; dashed: the median time per call of the whole kernel."
            ),
        );
    }
    let mut names: Vec<&str> = Vec::new();
    for r in &rows {
        for (p, _) in phases_of(r) {
            if !names.contains(&p) {
                names.push(p);
            }
        }
    }
    let _ = write!(
        s,
        "**Where the time of {kernel} goes** (phases timed apart; shares of their sum):\n\n| N |"
    );
    for p in &names {
        let _ = write!(s, " {p} |");
    }
    s.push_str(" sum | total (recorded) | median per call |");
    for p in &names {
        let _ = write!(s, " {p} share |");
    }
    let _ = writeln!(s, "\n|{}", " --- |".repeat(2 * names.len() + 4));
    let mut dominant: Vec<(u64, &str, f64)> = Vec::new();
    for r in &rows {
        let ph = phases_of(r);
        let sum: f64 = ph.iter().map(|x| x.1).sum();
        let _ = write!(s, "| {} |", fmt_n(r.n));
        for p in &names {
            match ph.iter().find(|x| x.0 == *p) {
                Some(x) => {
                    let _ = write!(s, " {} |", fmt_time_ns(x.1));
                }
                None => s.push_str(" — |"),
            }
        }
        let total = r.point.phases_ns.as_ref().and_then(|p| p.total_ns);
        let _ = write!(
            s,
            " {} | {} | {} |",
            fmt_time_ns(sum),
            total.map(fmt_time_ns).unwrap_or_else(|| "—".into()),
            fmt_time_ns(r.median())
        );
        for p in &names {
            match ph.iter().find(|x| x.0 == *p) {
                Some(x) if sum > 0.0 => {
                    let _ = write!(s, " {} |", fmt_pct(x.1 / sum));
                }
                _ => s.push_str(" — |"),
            }
        }
        s.push('\n');
        if let Some(top) = ph.iter().max_by(|a, b| a.1.total_cmp(&b.1)) {
            if sum > 0.0 {
                dominant.push((r.n, top.0, top.1 / sum));
            }
        }
    }
    s.push('\n');
    if let Some((n, p, share)) = dominant.last() {
        let same = dominant.iter().all(|d| d.1 == *p);
        let _ = writeln!(
            s,
            "{} At the largest N, {}, it takes {} of the phase sum.\n",
            if same {
                format!("The {p} phase takes the most time at every N measured.")
            } else {
                let by: Vec<String> = dominant
                    .iter()
                    .map(|d| format!("{} at {}", d.1, fmt_n(d.0)))
                    .collect();
                format!("The phase that takes the most time: {}.", by.join(", "))
            },
            fmt_n_long(*n),
            fmt_pct(*share),
        );
    }
}

/// "skin 0.3: 48 rebuilds (one per 8.3 steps), ≤ 86 neighbours", or — without a list.
fn verlet_cell(doc: &RunDoc) -> String {
    let Some(v) = &doc.verlet else {
        return "—".into();
    };
    let skin = v.skin.map(|x| fmt_sig(x, 3)).unwrap_or_else(|| "?".into());
    match (v.rebuilds_during_steps.or(v.stats.builds), doc.steps) {
        (Some(b), Some(steps)) if b > 0 => format!(
            "skin {skin}: {b} rebuilds (one per {} steps), ≤ {} neighbours",
            fmt_sig(steps as f64 / b as f64, 3),
            v.stats
                .max_neighbours
                .map(|m| m.to_string())
                .unwrap_or_else(|| "?".into())
        ),
        _ => format!("skin {skin}"),
    }
}

/// Does the Verlet list pay? Whole-step rates of lj-verlet against lj-cell, from run pairs.
fn verlet_section(s: &mut String, runs: &[(&str, &RunDoc)]) {
    s.push_str("### Does the Verlet neighbour list pay?\n\n");
    let duels = verlet_duels(runs);
    if duels.is_empty() {
        s.push_str(
            "No pair of run documents compares lj-verlet with lj-cell on the same device, \
             scene, N and steps yet (`atoms-bench run lj-liquid:n=N --lj-kernel lj-verlet \
             --json …` and the same with `--lj-kernel lj-cell`).\n\n",
        );
        return;
    }
    s.push_str(
        "lj-verlet sums the forces over a list of the pairs within rc + skin and rebuilds it \
         (binning and a 27-cell gather) only when an atom has moved skin / 2; lj-cell bins, \
         sorts and searches 27 cells every step. Both runs below are whole velocity Verlet \
         steps, timed by the wall clock from encoding the first batch to the GPU going idle.\n\n\
         | device | scene | N | steps | lj-cell atom-steps/s | lj-verlet atom-steps/s | verlet / cell | list | files |\n\
         | --- | --- | --- | --- | --- | --- | --- | --- | --- |\n",
    );
    for (cf, c, vf, v) in &duels {
        let (rc, rv) = (run_rate(c), run_rate(v));
        let _ = writeln!(
            s,
            "| {} | {} | {} | {} | {} | {} | {} | {} | `{}`, `{}` |",
            cell(&run_label(v)),
            cell(v.scene.name.as_deref().unwrap_or("—")),
            v.scene.n_atoms.map(fmt_n).unwrap_or_else(|| "—".into()),
            v.steps.map(|k| k.to_string()).unwrap_or_else(|| "—".into()),
            rc.map(fmt_sci).unwrap_or_else(|| "—".into()),
            rv.map(fmt_sci).unwrap_or_else(|| "—".into()),
            match (rc, rv) {
                (Some(a), Some(b)) => format!("{}×", fmt_sig(b / a, 3)),
                _ => "—".into(),
            },
            cell(&verlet_cell(v)),
            cell(cf),
            cell(vf),
        );
    }
    s.push('\n');
    let ratios: Vec<f64> = duels
        .iter()
        .filter_map(|(_, c, _, v)| Some(run_rate(v)? / run_rate(c)?))
        .collect();
    if !ratios.is_empty() {
        // Whole-step wall times of one run vary by a few percent: within 5% is no verdict.
        let pays = ratios.iter().filter(|r| **r > 1.05).count();
        let costs = ratios.iter().filter(|r| **r < 1.0 / 1.05).count();
        let _ = writeln!(
            s,
            "lj-verlet was more than 5% faster than lj-cell in {pays}, more than 5% slower in \
             {costs}, and within 5% in {} of {} comparisons (lj-verlet over lj-cell from {} to {}).\n",
            ratios.len() - pays - costs,
            ratios.len(),
            fmt_sig(ratios.iter().cloned().fold(f64::INFINITY, f64::min), 3),
            fmt_sig(ratios.iter().cloned().fold(0.0, f64::max), 3)
        );
    }
}

fn runs_section(s: &mut String, runs: &[(&str, &RunDoc)]) {
    s.push_str("### Whole steps (`data/runs/`)\n\n");
    if runs.is_empty() {
        s.push_str(
            "No run documents yet: `atoms-bench run SCENE --steps K --json \
             report/data/runs/NAME.json` writes one (whole simulation steps, timed by the wall \
             clock).\n\n",
        );
        return;
    }
    s.push_str(
        "Whole simulation steps (`atoms-bench run --json`): atom-steps/s = N · steps / wall \
         time, where the document records a wall time.\n\n\
         | file | device | scene | N | steps | kernels | auto | Verlet list | wall time | atom-steps / s | energy drift |\n\
         | --- | --- | --- | --- | --- | --- | --- | --- | --- | --- | --- |\n",
    );
    for (file, doc) in runs {
        let scene = doc.scene.name.as_deref().unwrap_or("—");
        let _ = writeln!(
            s,
            "| `{}` | {} | {} | {} | {} | {} | {} | {} | {} | {} | {} |",
            cell(file),
            cell(&run_label(doc)),
            cell(scene),
            doc.scene.n_atoms.map(fmt_n).unwrap_or_else(|| "—".into()),
            doc.steps
                .map(|k| k.to_string())
                .unwrap_or_else(|| "—".into()),
            cell(&if doc.kernels.is_empty() {
                "—".to_string()
            } else {
                doc.kernels.join(" → ")
            }),
            cell(
                doc.auto_choice
                    .as_deref()
                    .map(|c| shorten(c, 120))
                    .as_deref()
                    .unwrap_or("—")
            ),
            verlet_cell(doc),
            doc.wall_s
                .map(|w| format!("{} s", fmt_sig(w, 3)))
                .unwrap_or_else(|| "not recorded".into()),
            run_rate(doc).map(fmt_sci).unwrap_or_else(|| "—".into()),
            doc.energy
                .relative_drift
                .map(fmt_sci)
                .unwrap_or_else(|| "—".into()),
        );
    }
    s.push('\n');
    let without: Vec<&str> = runs
        .iter()
        .filter(|(_, d)| run_rate(d).is_none())
        .map(|(f, _)| *f)
        .collect();
    if !without.is_empty() {
        let _ = writeln!(
            s,
            "{} of {} document(s) record no wall time (or no N or steps), so their atom-steps/s \
             cannot be computed; the table lists what they have.\n",
            without.len(),
            runs.len()
        );
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn families() {
        assert_eq!(reference_family("collision-grid"), Some("collision"));
        assert_eq!(reference_family("lj-cell"), Some("lj"));
        assert_eq!(reference_family("other"), None);
    }

    #[test]
    fn crossovers() {
        let d = |v: &[(u64, f64, Verdict)]| -> Vec<Duel> {
            v.iter()
                .map(|&(n, ratio, verdict)| Duel { n, ratio, verdict })
                .collect()
        };
        use Verdict::*;
        assert_eq!(crossover(&[]), Crossover::NoCommonN);
        assert_eq!(
            crossover(&d(&[(256, 2.0, Faster), (1024, 9.0, Faster)])),
            Crossover::BelowSmallest { n: 256 }
        );
        assert_eq!(
            crossover(&d(&[
                (256, 0.5, Slower),
                (1024, 2.0, Faster),
                (4096, 0.9, Same)
            ])),
            Crossover::NotReached { n_max: 4096 }
        );
        let Crossover::Between {
            before,
            after,
            estimate,
        } = crossover(&d(&[
            (256, 2.0, Faster),
            (1024, 0.5, Slower),
            (4096, 2.0, Faster),
            (16384, 8.0, Faster),
        ]))
        else {
            panic!("expected a crossover between two N");
        };
        assert_eq!((before, after), (1024, 4096));
        // ln ratio goes from ln 0.5 to ln 2 between 2^10 and 2^12: zero at 2^11.
        assert!((estimate.unwrap() - 2048.0).abs() < 1e-6);
    }

    #[test]
    fn crossover_texts() {
        assert!(
            crossover_text(&Crossover::BelowSmallest { n: 256 }).contains("below the smallest N")
        );
        assert!(crossover_text(&Crossover::NotReached { n_max: 4096 }).starts_with("not reached"));
        let t = crossover_text(&Crossover::Between {
            before: 256,
            after: 1024,
            estimate: Some(420.0),
        });
        assert!(
            t.contains("between N = 2^8 and 2^10") && t.contains("N ≈ 420"),
            "{t}"
        );
    }
}
