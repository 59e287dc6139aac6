//! The grid's rows of the targets (issues 7 and 14): its rates at the target sizes, the whole
//! steps of the run documents, and the crossover N per scene.

use super::*;

/// Issue 7: lj-cell on the liquid at N ≈ 1M, collision-grid on the gas at N ≥ 4M.
pub(super) fn grid_rates(lines: &mut Vec<Line>, report: &Report) {
    for (kernel, scene, target, what, f) in [
        (
            KernelId::LjCell.name(),
            "lj-liquid",
            grid::LJ_CELL_TARGET,
            format!(
                "lj-cell on lj-liquid at N ≈ {} ≥ {} atom-steps/s (issue 7)",
                fmt_n(grid::LJ_CELL_TARGET_N),
                fmt_sci(grid::LJ_CELL_TARGET)
            ),
            grid::lj_cell_target
                as for<'r, 'a> fn(&'r Report<'a>, usize) -> Option<(f64, &'r Row<'a>)>,
        ),
        (
            KernelId::CollisionGrid.name(),
            "gas",
            grid::GAS_TARGET,
            format!(
                "collision-grid on gas at N ≥ {} ≥ {} atom-steps/s (issue 7)",
                fmt_n(grid::GAS_TARGET_MIN_N),
                fmt_sci(grid::GAS_TARGET)
            ),
            grid::gas_target,
        ),
    ] {
        let from = lines.len();
        for (mi, m) in report.machines.iter().enumerate() {
            let Some(largest) = grid::largest_n(report, mi, kernel, scene) else {
                continue;
            };
            let (measured, verdict) = match f(report, mi) {
                Some((p, r)) => {
                    // The cell lists' setting, where it is not the one default of older builds.
                    let c = report.devices[r.device].doc.settings.cells_per_atom;
                    let cells = if c == atoms_bench::grid::MAX_CELLS_PER_ATOM {
                        String::new()
                    } else {
                        let unit = if c == 1.0 { "cell" } else { "cells" };
                        format!(", at most {c} {unit} per atom")
                    };
                    (
                        format!("{} ({}{cells})", fmt_sci(p), at(r)),
                        throughput_verdict(m, p, target),
                    )
                }
                None => (
                    format!("not in range (largest N measured {})", fmt_n(largest)),
                    "—".into(),
                ),
            };
            lines.push(Line::new(&what, &m.label, measured, verdict));
        }
        no_h100(
            lines,
            report,
            &what,
            from,
            &format!("{kernel} on {scene} in range"),
        );
    }
}

/// Issues 7 and 14: whole steps from run documents.
pub(super) fn whole_steps(lines: &mut Vec<Line>, report: &Report) {
    for (file, doc) in grid::runs(report.files) {
        let label = grid::run_label(doc);
        let n = doc.scene.n_atoms as u64;
        let scene = doc.scene.name.as_str();
        let near_1m = grid::octaves_from_lj_target_n(n) <= 1.0;
        // Only runs at the targets' sizes are lines here; the grid section lists every run.
        // The 1M target is lj-cell's; the 32k and the gas ones hold for any kernel.
        let (target, lj_cell_only) = if scene.starts_with("lj-liquid") && near_1m {
            (grid::LJ_CELL_TARGET, true)
        } else if scene.starts_with("lj-liquid") && n == LIQUID_32K_N {
            (LIQUID_32K_TARGET, false)
        } else if scene.starts_with("gas") && n >= grid::GAS_TARGET_MIN_N {
            (grid::GAS_TARGET, false)
        } else {
            continue;
        };
        let (measured, verdict) = match grid::run_rate(doc) {
            Some(r) => (
                format!(
                    "{} atom-steps/s ({} steps of N = {}, {})",
                    fmt_sci(r),
                    doc.steps,
                    fmt_n(n),
                    grid::force_kernel(doc).unwrap_or("no force kernel")
                ),
                if !crate::model::is_target_card(&label) {
                    "—".into()
                } else if lj_cell_only && grid::force_kernel(doc) != Some("lj-cell") {
                    // The Verlet table compares the other kernels with lj-cell.
                    "— (the target is lj-cell's)".into()
                } else if r >= target {
                    format!("met ({} of {})", fmt_pct(r / target), fmt_sci(target))
                } else {
                    format!(
                        "**missed** ({} of {})",
                        fmt_pct(r / target),
                        fmt_sci(target)
                    )
                },
            ),
            None => ("no wall time in the document".into(), "—".into()),
        };
        lines.push(Line {
            target: format!("whole steps of `{file}` (issues 7, 14)"),
            device: label,
            measured,
            verdict,
        });
    }
}

/// Issue 7: a crossover N.
pub(super) fn crossover(lines: &mut Vec<Line>, report: &Report) {
    let mut groups = grid::scene_groups(report);
    groups.retain(|g| !g.grid_kernels.is_empty());
    groups.sort_by(|a, b| a.scene.cmp(&b.scene).then(a.machine.cmp(&b.machine)));
    for g in &groups {
        let c = grid::crossover(&grid::duels(g));
        lines.push(Line {
            target: format!(
                "grid faster than all pairs from a crossover N, `{}` (issue 7)",
                g.scene
            ),
            device: report.machines[g.machine].label.clone(),
            measured: crate::collision::capitalize(&grid::crossover_text(&c)),
            verdict: match c {
                grid::Crossover::BelowSmallest { .. } | grid::Crossover::Between { .. } => {
                    "met".into()
                }
                grid::Crossover::NotReached { .. } => "**not reached**".into(),
                grid::Crossover::NoCommonN => "—".into(),
            },
        });
    }
}
