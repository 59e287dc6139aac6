//! Uniform-grid cell lists against all pairs (issue 7): per machine (every sweep file of one
//! adapter) and scene key, the crossover N from which the grid kernel is faster than the
//! fastest all-pairs kernel, what `--kernels auto` chose and whether that was the faster
//! method, the grid's phases, atom-steps/s against N, and the whole-step run documents.

use std::collections::{BTreeMap, BTreeSet};
use std::fmt::Write as _;

use crate::collision::{compare, n_list, Verdict};
use atoms_bench::kernels::Role;

use crate::data::{DataFile, FamilyId, KernelId, RunDoc};
use crate::figures::FigureIndex;
use crate::figures::{device_color, Axis, HLine, Plot, Scale, Series, SeriesStyle, XY};
use crate::model::{best_per_n, scene_key, Report, Row, AUTO_FAMILY};
use crate::stats::{
    cell, fmt_n, fmt_n_long, fmt_pct, fmt_ratio, fmt_sci, fmt_sig, fmt_time_ns, round_sig2,
    shorten, slugify,
};

mod model;
mod plots;
mod runs;
mod section;

pub use model::*;
pub use plots::*;
use runs::*;
pub use section::*;

pub const FAMILY: &str = FamilyId::Grid.name();
/// Issue 7's targets on the H100.
pub const LJ_CELL_TARGET: f64 = 1e9;
pub const LJ_CELL_TARGET_N: u64 = 1 << 20;
pub const GAS_TARGET: f64 = 2e9;
pub const GAS_TARGET_MIN_N: u64 = 4 << 20;

/// The all-pairs family a grid kernel stands in for, by its role: `collision-grid` →
/// `collision`, `lj-cell` → `lj`.
pub fn reference_family(grid_kernel: &str) -> Option<&'static str> {
    match KernelId::from_name(grid_kernel)?.facts().role {
        Role::Detection => Some(FamilyId::Collision.name()),
        Role::LjForce => Some(FamilyId::Lj.name()),
        Role::Plain => None,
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
                    .filter(|r| r.point.family != FamilyId::Grid)
                    .map(|r| r.point.family.name().to_string())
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
/// The ok points of a grid kernel on a scene kind that `keep` keeps, its own and those of
/// `auto` that chose it.
fn best_grid_row<'r, 'a>(
    report: &'r Report<'a>,
    machine: usize,
    kernel: &str,
    scene_kind: &str,
    keep: impl Fn(&Row) -> bool,
) -> Vec<&'r Row<'a>> {
    // `auto` points that ran the kernel count too: the same kernel on the same scene.
    let m = &report.machines[machine];
    report
        .machine_rows(FAMILY, m)
        .into_iter()
        .chain(report.machine_rows(AUTO_FAMILY, m))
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
    let rows = best_grid_row(report, machine, KernelId::LjCell.name(), "lj-liquid", |r| {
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
        KernelId::CollisionGrid.name(),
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
    format!("{} ({})", doc.adapter.name, doc.adapter.backend)
}

/// The force or detection kernel of a run (lj-*, collision-*), if its plan has one.
pub fn force_kernel(doc: &RunDoc) -> Option<&str> {
    doc.kernels
        .iter()
        .map(String::as_str)
        .find(|k| KernelId::from_name(k).is_some_and(|id| id.facts().role != Role::Plain))
}

/// Pairs of run documents that differ only in the force kernel, lj-cell against lj-verlet:
/// (cell file, cell doc, verlet file, verlet doc). Same device, scene, N and steps.
pub fn verlet_duels<'a>(
    runs: &[(&'a str, &'a RunDoc)],
) -> Vec<(&'a str, &'a RunDoc, &'a str, &'a RunDoc)> {
    let mut out = Vec::new();
    for (vf, v) in runs {
        if force_kernel(v) != Some(KernelId::LjVerlet.name()) {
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
        let twin_name = vf.replace(KernelId::LjVerlet.name(), KernelId::LjCell.name());
        let candidates = || {
            runs.iter()
                .filter(|(_, d)| force_kernel(d) == Some(KernelId::LjCell.name()) && same(d))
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

/// n_atoms · steps / wall time, when the document has a wall time.
pub fn run_rate(doc: &RunDoc) -> Option<f64> {
    let n = doc.scene.n_atoms as f64;
    let steps = doc.steps as f64;
    let w = doc.wall_s.filter(|w| w.is_finite() && *w > 0.0)?;
    Some(n * steps / w)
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
