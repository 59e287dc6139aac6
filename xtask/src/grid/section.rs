//! The grid section: per machine and scene, the crossover, what auto chose, and what was not measured.

use super::*;

#[derive(Debug, Clone, Copy, PartialEq)]
pub(super) enum Method {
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
                 Horizontal lines: the H100 targets, on H100 and H200 figures only.",
            );
        }
        let models: Vec<(&str, Option<SceneModel>)> = mine
            .iter()
            .map(|g| (g.scene.as_str(), scene_model(report, g)))
            .collect();
        for (g, (_, model)) in mine.iter().zip(&models) {
            scene_section(s, g, model.as_ref(), figs);
        }
        let fitted: Vec<(&str, &SceneModel)> = models
            .iter()
            .filter_map(|(k, m)| Some((*k, m.as_ref()?)))
            .collect();
        fit_paragraph(s, &fitted);
    }
    runs_section(s, &runs);
    verlet_section(s, &runs);
}

pub(super) fn scene_section(
    s: &mut String,
    g: &SceneGroup,
    model: Option<&SceneModel>,
    figs: &FigureIndex,
) {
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
        if let Some(m) = model {
            model_paragraph(s, m);
        }
    } else {
        s.push_str("No explicit grid points on this scene; only `auto` points.\n\n");
    }
    auto_section(s, g);
    for k in &g.grid_kernels {
        phases_section(s, g, k, figs);
    }
}

/// `—`, or the status of a point that did not run at N.
pub(super) fn not_measured(rows: &[&Row], n: u64) -> String {
    match rows.iter().find(|r| r.n == n && !r.ok) {
        Some(r) => format!("{} ({})", r.point.status, r.point.kernel),
        None => "—".into(),
    }
}

/// One scene's explicit points, against which each `auto` choice is judged.
struct Judge<'g, 'r, 'a> {
    g: &'g SceneGroup<'r, 'a>,
    gb: BTreeMap<u64, &'r Row<'a>>,
    rb: BTreeMap<u64, &'r Row<'a>>,
}

impl<'g, 'r, 'a> Judge<'g, 'r, 'a> {
    fn new(g: &'g SceneGroup<'r, 'a>) -> Self {
        Judge {
            g,
            gb: g.grid_best(),
            rb: g.reference_best(),
        }
    }

    /// The method a point ran.
    fn method_of(&self, r: &Row) -> Method {
        if self.g.is_grid_kernel(&r.point.kernel) || r.point.family == FamilyId::Grid {
            Method::Grid
        } else {
            Method::AllPairs
        }
    }

    /// The faster method at N from the explicit points: Some(Some(m)), Some(None) for a tie,
    /// None when one method was not measured there.
    fn faster_at(&self, n: u64) -> Option<(Option<Method>, f64)> {
        let (gr, pr) = (self.gb.get(&n)?, self.rb.get(&n)?);
        let c = compare(n, pr, gr);
        Some((
            match c.verdict {
                Verdict::Faster => Some(Method::Grid),
                Verdict::Slower => Some(Method::AllPairs),
                Verdict::Same => None,
            },
            c.ratio,
        ))
    }
}

pub(super) fn auto_section(s: &mut String, g: &SceneGroup) {
    let mut autos: Vec<&Row> = g.auto.to_vec();
    autos.sort_by(|a, b| a.n.cmp(&b.n).then_with(|| a.variant.cmp(&b.variant)));
    if autos.is_empty() {
        s.push_str("No `--kernels auto` points on this scene.\n\n");
        return;
    }
    let judge = Judge::new(g);
    auto_table(s, &autos, &judge);
    auto_ends(s, &autos, &judge);
}

/// The table of what `auto` chose at each point, and whether that was the faster method.
fn auto_table(s: &mut String, autos: &[&Row], judge: &Judge) {
    s.push_str(
        "**What `auto` chose** (the runner's choice and reason, recorded in each point; the \
         faster method from the explicit points at that N):\n\n\
         | N | chose | status | time | faster method | right? | reason |\n\
         | --- | --- | --- | --- | --- | --- | --- |\n",
    );
    for r in autos {
        let f = judge.faster_at(r.n);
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
                if m == judge.method_of(r) {
                    "yes"
                } else {
                    "**no**"
                },
            ),
            Some((None, q)) => (format!("tie (all pairs / grid {})", fmt_ratio(q)), "either"),
            None => ("— (not both measured)".into(), "—"),
        };
        let _ = writeln!(
            s,
            "| {} | {} | {} | {} | {} | {} | {} |",
            fmt_n(r.n),
            cell(&r.point.kernel),
            r.point.status,
            r.median_ns.map(fmt_time_ns).unwrap_or_else(|| "—".into()),
            faster,
            right,
            cell(r.point.choice.as_deref().unwrap_or("—")),
        );
    }
    s.push('\n');
}

/// The verdict on `auto` at both ends of the sweep: a headline, then one clause per end.
fn auto_ends(s: &mut String, autos: &[&Row], judge: &Judge) {
    let (lo, hi) = (autos[0].n, autos[autos.len() - 1].n);
    let mut parts = Vec::new();
    let mut verdicts = Vec::new();
    for (end, n) in [("smallest", lo), ("largest", hi)] {
        if end == "largest" && hi == lo {
            break;
        }
        let chosen: Vec<&Row> = autos.iter().copied().filter(|r| r.n == n).collect();
        if let Some((verdict, text)) = end_clause(end, n, &chosen, judge) {
            verdicts.push(verdict);
            parts.push(text);
        }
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

/// What auto chose at one end of the sweep and whether it was right (None: not measured), or
/// None when auto has no point there.
fn end_clause(end: &str, n: u64, chosen: &[&Row], judge: &Judge) -> Option<(Option<bool>, String)> {
    let g = judge.g;
    let kernels: Vec<&str> = chosen.iter().map(|r| r.point.kernel.as_str()).collect();
    let m = judge.method_of(chosen.first()?);
    Some(match judge.faster_at(n) {
        Some((Some(f), q)) => (
            Some(f == m),
            format!(
                "at the {end} N, {}, auto chose {} ({}) and {} was faster (all pairs / grid = {}): {}",
                fmt_n(n),
                kernels.join(", "),
                m.word(),
                f.word(),
                fmt_ratio(q),
                if f == m { "the faster method" } else { "**not** the faster method" }
            ),
        ),
        Some((None, q)) => (
            Some(true),
            format!(
                "at the {end} N, {}, auto chose {} ({}), and the two methods are within the noise there (all pairs / grid = {})",
                fmt_n(n),
                kernels.join(", "),
                m.word(),
                fmt_ratio(q)
            ),
        ),
        None => {
            let missing = if judge.gb.contains_key(&n) {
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
            (
                None,
                format!(
                    "at the {end} N, {}, auto chose {} ({}), but {} was not measured there{why}, so the data cannot say whether it was the faster",
                    fmt_n(n),
                    kernels.join(", "),
                    m.word(),
                    if judge.gb.contains_key(&n) { "all pairs" } else { "the grid" }
                ),
            )
        }
    })
}
