//! The grid section's phases, Verlet list and whole-step run documents.

use super::*;

pub(super) fn phases_section(s: &mut String, g: &SceneGroup, kernel: &str, figs: &FigureIndex) {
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
        let total = r.point.phases_ns.as_ref().map(|p| p.total_ns);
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
pub(super) fn verlet_cell(doc: &RunDoc) -> String {
    let Some(v) = &doc.verlet else {
        return "—".into();
    };
    let skin = fmt_sig(v.skin, 3);
    match v.rebuilds_during_steps {
        0 => format!("skin {skin}"),
        b => format!(
            "skin {skin}: {b} rebuilds (one per {} steps), ≤ {} neighbours",
            fmt_sig(doc.steps as f64 / b as f64, 3),
            v.stats.max_neighbours
        ),
    }
}

/// Does the Verlet list pay? Whole-step rates of lj-verlet against lj-cell, from run pairs.
pub(super) fn verlet_section(s: &mut String, runs: &[(&str, &RunDoc)]) {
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
         (binning, a sort of each cell by index and a 27-cell search) only when an atom has moved skin / 2; lj-cell bins, \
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
            cell(&v.scene.name),
            fmt_n(v.scene.n_atoms as u64),
            v.steps,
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

pub(super) fn runs_section(s: &mut String, runs: &[(&str, &RunDoc)]) {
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
         time, where the document records a wall time. Where lj-cell is fused, every step of \
         the run but the last was one pass of its search, which also kicked and drifted its \
         atom (`run --unfused` runs the plan's kernels one by one).\n\n\
         | file | device | scene | N | steps | kernels | auto | Verlet list | wall time | atom-steps / s | energy drift |\n\
         | --- | --- | --- | --- | --- | --- | --- | --- | --- | --- | --- |\n",
    );
    for (file, doc) in runs {
        let scene = doc.scene.name.as_str();
        let _ = writeln!(
            s,
            "| `{}` | {} | {} | {} | {} | {} | {} | {} | {} | {} | {} |",
            cell(file),
            cell(&run_label(doc)),
            cell(scene),
            fmt_n(doc.scene.n_atoms as u64),
            doc.steps,
            cell(&if doc.kernels.is_empty() {
                "—".to_string()
            } else if let Some(k) = &doc.fused_step {
                format!("{}, one pass a step ({k} fused)", doc.kernels.join(" → "))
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
            fmt_sci(doc.energy.relative_drift),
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
