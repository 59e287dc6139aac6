//! The crossover model that `--kernels auto` decides by (`atoms_bench::grid::CrossoverModel`)
//! against the data: per scene, the grid's cost per atom that the model assumes and the one
//! each measured N implies; per machine, the model's two cost constants fitted to those
//! (issue 14, step 4).

use super::*;
use atoms_bench::grid::{CrossoverModel, Pairs};

/// The model's terms on one scene of one machine, and the data's.
pub struct SceneModel {
    pub device_type: String,
    pub pairs: Pairs,
    pub model: CrossoverModel,
    pub candidates: f64,
    /// Per N with ok points of both methods: the grid's cost per atom in all-pairs tests
    /// that the data imply (N/2 over all pairs / grid), the model's pick (true: the grid) and
    /// the measured verdict.
    pub at: Vec<(u64, f64, bool, Verdict)>,
    /// The measured crossover.
    pub crossover: Crossover,
}

impl SceneModel {
    /// The grid's cost per atom in all-pairs tests, as the model has it.
    pub fn modelled(&self) -> f64 {
        self.model.candidate_cost * self.candidates + self.model.atom_cost
    }

    /// The smallest N from which the model picks the grid.
    pub fn model_crossover(&self) -> f64 {
        (self.model.min_atoms as f64).max(2.0 * self.modelled())
    }
}

/// The model on `g`, from the scene of its smallest point (the density and the range do not
/// depend on N). None without a loadable scene, or for an LJ scene without a cutoff.
pub fn scene_model(report: &Report, g: &SceneGroup) -> Option<SceneModel> {
    let first = g.grid.iter().chain(&g.reference).min_by_key(|r| r.n)?;
    let scene = atoms_bench::scene::load(&first.point.scene, first.point.seed).ok()?;
    let (density, detection, cutoff) = atoms_bench::sim::auto_terms(&scene);
    let lj = g
        .grid_kernels
        .iter()
        .any(|k| reference_family(k) == Some(FamilyId::Lj.name()));
    let range = if lj { cutoff? } else { detection };
    let device_type = report.devices[first.device].doc.adapter.device_type.clone();
    let pairs = if lj { Pairs::Lj } else { Pairs::Detection };
    let model = CrossoverModel::for_device(&device_type, pairs);
    let d = duels(g);
    let at = d
        .iter()
        .map(|d| {
            (
                d.n,
                d.n as f64 / 2.0 / d.ratio,
                model.recommended(d.n as usize, density, range),
                d.verdict,
            )
        })
        .collect();
    Some(SceneModel {
        device_type,
        pairs,
        model,
        candidates: CrossoverModel::candidates(density, range),
        at,
        crossover: crossover(&d),
    })
}

/// The paragraph under a scene's crossover: what the model assumes, what the data imply, and
/// where the model's pick was not the faster method.
pub fn model_paragraph(s: &mut String, m: &SceneModel) {
    if m.at.is_empty() {
        return;
    }
    let implied: Vec<String> =
        m.at.iter()
            .map(|(n, c, _, _)| format!("{} at N = {}", fmt_sig(*c, 3), fmt_n(*n)))
            .collect();
    let wrong: Vec<u64> =
        m.at.iter()
            .filter(|(_, _, grid, v)| match v {
                Verdict::Faster => !grid,
                Verdict::Slower => *grid,
                Verdict::Same => false,
            })
            .map(|x| x.0)
            .collect();
    let ns: Vec<u64> = m.at.iter().map(|x| x.0).collect();
    let _ = write!(
        s,
        "**The cost model** of `auto` for {} adapters (candidate cost {}, atom cost {}, \
         min atoms {}) counts {} grid candidates per atom on this scene, a grid cost of {} \
         all-pairs tests per atom, and so picks the grid from N ≈ {} on. The data imply a \
         grid cost per atom, in all-pairs tests (N/2 over all pairs / grid), of {}. ",
        m.device_type,
        fmt_sig(m.model.candidate_cost, 3),
        fmt_sig(m.model.atom_cost, 3),
        m.model.min_atoms,
        fmt_sig(m.candidates, 3),
        fmt_sig(m.modelled(), 3),
        fmt_sig(m.model_crossover(), 3),
        implied.join(", ")
    );
    if let Some((n, c, _, _)) = m.at.last() {
        let atom_cost = c - m.model.candidate_cost * m.candidates;
        if atom_cost >= 0.0 {
            let _ = write!(
                s,
                "With its candidate cost, the atom cost that matches N = {} is {} (the model's {}). ",
                fmt_n(*n),
                fmt_sig(atom_cost, 3),
                fmt_sig(m.model.atom_cost, 3)
            );
        } else {
            let _ = write!(
                s,
                "At N = {} the grid cost less than its candidates alone at the model's candidate \
                 cost ({} tests): no atom cost fits, and the candidate cost is at most {}. ",
                fmt_n(*n),
                fmt_sig(m.model.candidate_cost * m.candidates, 3),
                fmt_sig(c / m.candidates, 3)
            );
        }
    }
    if wrong.is_empty() {
        s.push_str(
            "The model picks the faster method at every N measured (or one within the noise).\n\n",
        );
    } else {
        let _ = write!(
            s,
            "The model picks the slower method at N = {}.\n\n",
            n_list(&wrong, &ns)
        );
    }
}

/// The model's cost constants fitted to one machine's scenes: the implied cost at each scene's
/// largest common N (where the grid's fixed cost weighs least) against its candidates, a line
/// through two scenes of one kind (detection or LJ) whose candidates differ at least tenfold.
#[derive(Debug, Clone, PartialEq)]
pub enum Fit {
    /// Fewer than two such scenes.
    TooFew,
    /// The line has a negative slope or intercept: the data do not have the model's form.
    NotOfTheForm {
        slope: f64,
        intercept: f64,
    },
    Constants {
        candidate_cost: f64,
        atom_cost: f64,
    },
}

pub fn fit(models: &[(&str, &SceneModel)]) -> Fit {
    // The unit is one all-pairs test of the scenes' own kind: scenes of two kinds do not mix.
    if models.windows(2).any(|w| w[0].1.pairs != w[1].1.pairs) {
        return Fit::TooFew;
    }
    let mut pts: Vec<(f64, f64)> = models
        .iter()
        .filter_map(|(_, m)| m.at.last().map(|(_, c, _, _)| (m.candidates, *c)))
        .collect();
    pts.sort_by(|a, b| a.0.total_cmp(&b.0));
    let (Some(lo), Some(hi)) = (pts.first(), pts.last()) else {
        return Fit::TooFew;
    };
    if hi.0 < 10.0 * lo.0 {
        return Fit::TooFew;
    }
    let slope = (hi.1 - lo.1) / (hi.0 - lo.0);
    let intercept = lo.1 - slope * lo.0;
    if slope <= 0.0 || intercept < 0.0 {
        Fit::NotOfTheForm { slope, intercept }
    } else {
        Fit::Constants {
            candidate_cost: slope,
            atom_cost: intercept,
        }
    }
}

/// The machine's fitted constants as a paragraph.
pub fn fit_paragraph(s: &mut String, models: &[(&str, &SceneModel)]) {
    let Some((_, first)) = models.first() else {
        return;
    };
    let Some(fewest) = models
        .iter()
        .min_by(|a, b| a.1.candidates.total_cmp(&b.1.candidates))
    else {
        return;
    };
    match fit(models) {
        Fit::TooFew => {}
        Fit::NotOfTheForm { slope, intercept } => {
            let _ = writeln!(
                s,
                "**The cost model fitted to this device**: through the scenes with the fewest and \
                 the most candidates, each at its largest N, the grid's cost per atom has slope \
                 {} and intercept {} against the candidates, which is not the model's form (both \
                 must be positive).\n",
                fmt_sig(slope, 3),
                fmt_sig(intercept, 3)
            );
        }
        Fit::Constants {
            candidate_cost,
            atom_cost,
        } => {
            let _ = writeln!(
                s,
                "**The cost model fitted to this device**: a line through the scenes with the \
                 fewest and the most candidates, each at its largest N (where the grid's fixed \
                 cost weighs least), gives candidate cost {} and atom cost {} all-pairs tests, \
                 against the {} model's {} and {}. Where the two scenes are of different \
                 families (detection, LJ), their all-pairs tests differ in cost, and the fitted \
                 candidate cost takes up the difference, as `auto`'s one model for both does. Min atoms (the model's {}) \
                 stands for the grid's fixed cost, which decides the scene with the fewest \
                 candidates, `{}`: there the crossover is {}.\n",
                fmt_sig(candidate_cost, 3),
                fmt_sig(atom_cost, 3),
                first.device_type,
                fmt_sig(first.model.candidate_cost, 3),
                fmt_sig(first.model.atom_cost, 3),
                first.model.min_atoms,
                fewest.0,
                crossover_text(&fewest.1.crossover)
            );
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn scene(candidates: f64, implied_at_largest_n: f64) -> SceneModel {
        SceneModel {
            device_type: "DiscreteGpu".into(),
            pairs: Pairs::Detection,
            model: CrossoverModel::GPU_DETECTION,
            candidates,
            at: vec![(1 << 20, implied_at_largest_n, true, Verdict::Faster)],
            crossover: Crossover::BelowSmallest { n: 1 << 20 },
        }
    }

    #[test]
    fn the_fit_goes_through_two_scenes_whose_candidates_differ_tenfold() {
        // 2 tests per candidate and 50 per atom: 56 at 3 candidates, 750 at 350.
        let (gas, liquid) = (scene(3.0, 56.0), scene(350.0, 750.0));
        assert_eq!(
            fit(&[("gas", &gas), ("liquid", &liquid)]),
            Fit::Constants {
                candidate_cost: 2.0,
                atom_cost: 50.0
            }
        );
        // One scene, or two alike, fit nothing.
        assert_eq!(fit(&[("gas", &gas)]), Fit::TooFew);
        let near = scene(20.0, 90.0);
        assert_eq!(fit(&[("gas", &gas), ("near", &near)]), Fit::TooFew);
        // A grid that costs less per atom where it has more candidates is not the model's form.
        // Scenes of two kinds (a collision test against an LJ interaction) do not mix.
        let mut lj = scene(350.0, 750.0);
        lj.pairs = Pairs::Lj;
        assert_eq!(fit(&[("gas", &gas), ("liquid", &lj)]), Fit::TooFew);
        let odd = scene(350.0, 40.0);
        assert!(matches!(
            fit(&[("gas", &gas), ("odd", &odd)]),
            Fit::NotOfTheForm { .. }
        ));
    }
}
