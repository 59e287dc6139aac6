//! Tunnelling: see the module documentation of `bench::study`.

use super::{
    bad, f32r, f32r3, param, placed_scene, sim_err, square_side, Series, StudyError, StudyName,
    StudyOutcome, MAX_STUDY_ATOMS, STREAM_TUNNELLING,
};
use crate::gpu::GpuContext;
use crate::kernels::KernelId;
use crate::scene::{Response, SplitMix64, ATOM_RADIUS};
use crate::sim::{SimOptions, Simulation};

#[derive(Clone, Debug, PartialEq)]
pub struct TunnellingParams {
    /// Relative displacements per step in units of the contact distance 2r (s/(2r)).
    pub ratios: Vec<f64>,
    /// Pairs per ratio with an impact parameter b uniform in [0, 2r).
    pub pairs: usize,
    /// Pairs per ratio with b = 0, for which the miss threshold is sharp.
    pub head_on_pairs: usize,
    pub seed: u64,
}

impl TunnellingParams {
    /// s/(2r) = 0.1, 0.36, ..., 4.0 (16 values), 1024 random-b and 256 head-on pairs each.
    pub fn standard(seed: u64) -> Self {
        Self {
            ratios: (0..16).map(|k| 0.1 + 0.26 * k as f64).collect(),
            pairs: 1024,
            head_on_pairs: 256,
            seed,
        }
    }
}

#[derive(Clone, Debug, PartialEq)]
pub struct TunnellingPoint {
    /// s/(2r).
    pub ratio: f64,
    /// Steps run: enough for every pair to meet and pass.
    pub steps: u32,
    pub pairs: usize,
    pub missed: usize,
    /// Expected missed fraction for a uniform phase, averaged over b uniform in [0, 2r).
    pub expected: f64,
    pub head_on_pairs: usize,
    pub head_on_missed: usize,
    pub head_on_expected: f64,
    /// Pairs whose speeds are neither the initial ones nor zero (touched by something other
    /// than their own collision); the set-up makes this impossible, and it is checked.
    pub inconsistent: usize,
}

impl TunnellingPoint {
    pub fn missed_fraction(&self) -> f64 {
        self.missed as f64 / self.pairs.max(1) as f64
    }
    pub fn head_on_missed_fraction(&self) -> f64 {
        self.head_on_missed as f64 / self.head_on_pairs.max(1) as f64
    }
}

#[derive(Clone, Debug, PartialEq)]
pub struct TunnellingResult {
    pub params: TunnellingParams,
    pub points: Vec<TunnellingPoint>,
}

/// The probability that a pair with impact parameter b = β·2r, sampled once per step at a
/// uniformly random phase with relative displacement s = ratio·2r per step, is never seen
/// closer than 2r: the pair is inside the contact distance over a stretch of length
/// 2·sqrt(4r² − b²) of its relative path, so it is missed with probability
/// max(0, 1 − 2·sqrt(4r² − b²)/s) = max(0, 1 − 2·sqrt(1 − β²)/ratio).
pub fn miss_probability(ratio: f64, beta: f64) -> f64 {
    if ratio <= 0.0 {
        return 0.0;
    }
    (1.0 - 2.0 * (1.0 - beta * beta).max(0.0).sqrt() / ratio).max(0.0)
}

/// [`miss_probability`] averaged over β uniform in [0, 1), by the midpoint rule on 200 000
/// intervals (the integrand is continuous; its square-root edge costs accuracy near β = 1,
/// where the error is far below 1e-6).
pub fn expected_missed_fraction(ratio: f64) -> f64 {
    let n = 200_000;
    (0..n)
        .map(|k| miss_probability(ratio, (k as f64 + 0.5) / n as f64))
        .sum::<f64>()
        / n as f64
}

/// Head-on pairs fly along one line in the x direction, so pairs are spread over a grid in y
/// and z with this spacing, in length units: a row's impact offset is below 2r = 0.4, so pairs
/// of different rows stay more than 1.1 apart and never touch.
const TUNNEL_SPACING: f64 = 1.5;

/// The ratios a tunnelling study takes (0 < s/(2r) <= 20) and its pair count.
fn check_params(p: &TunnellingParams) -> Result<(), StudyError> {
    let study = StudyName::Tunnelling;
    if p.ratios.is_empty()
        || p.ratios
            .iter()
            .any(|r| !(r.is_finite() && *r > 0.0 && *r <= 20.0))
    {
        return Err(bad(
            study,
            format!("every s/(2r) must be in (0, 20]; got {:?}", p.ratios),
        ));
    }
    let q = p.pairs + p.head_on_pairs;
    if q == 0 || 2 * q > MAX_STUDY_ATOMS {
        return Err(bad(
            study,
            format!(
                "need between 1 and {} pairs per ratio, got {q}",
                MAX_STUDY_ATOMS / 2
            ),
        ));
    }
    Ok(())
}

/// Missed collisions against the displacement per step.
///
/// Per ratio, each pair starts with a relative x separation 2r + 0.01 + u·s (u uniform in
/// [0, 1): the random phase of the sampling lattice) and the two atoms move toward each other
/// at s/2 each along x; B is offset by b in y. The freeze response stops both atoms of every
/// detected pair. After enough steps for every pair to pass (the relative separation goes
/// below −2r), a pair whose speeds are still the initial ones was never detected: a miss.
pub fn tunnelling(ctx: &GpuContext, p: &TunnellingParams) -> Result<TunnellingResult, StudyError> {
    let study = StudyName::Tunnelling;
    check_params(p)?;
    let q = p.pairs + p.head_on_pairs;
    let r = ATOM_RADIUS;
    let mut rng = SplitMix64::stream(p.seed, STREAM_TUNNELLING);
    let mut points = Vec::new();
    for &ratio in &p.ratios {
        let s = ratio * 2.0 * r;
        let d0 = 2.0 * r + 0.01;
        let steps = ((d0 + 2.0 * r) / s).ceil() as u32 + 2;
        // Each atom travels at most steps·s/2 from a start at most (d0 + s)/2 from the middle.
        let half = (d0 + s) / 2.0 + steps as f64 * s / 2.0 + 1.0;
        let xc = half + 0.5;
        let m = square_side(q);
        let side = 1.5 + m as f64 * TUNNEL_SPACING + 1.0;
        let (mut pos, mut speed) = (Vec::with_capacity(2 * q), Vec::with_capacity(2 * q));
        for k in 0..q {
            let b = if k < p.pairs {
                rng.uniform(0.0, 2.0 * r)
            } else {
                0.0
            };
            let x_rel = d0 + rng.next_f64() * s;
            let (y0, z0) = (
                1.5 + (k % m) as f64 * TUNNEL_SPACING,
                1.5 + (k / m) as f64 * TUNNEL_SPACING,
            );
            pos.push(f32r3([xc - x_rel / 2.0, y0, z0]));
            pos.push(f32r3([xc + x_rel / 2.0, y0 + b, z0]));
            speed.push(f32r3([s / 2.0, 0.0, 0.0]));
            speed.push(f32r3([-s / 2.0, 0.0, 0.0]));
        }
        let scene = placed_scene(
            study,
            [2.0 * xc, side, side],
            &pos,
            &speed,
            Response::Freeze,
            p.seed,
        )?;
        let opts = SimOptions {
            detection: KernelId::CollisionV3,
            ..SimOptions::default()
        };
        let mut simulation = Simulation::new(ctx, &scene, opts)
            .map_err(sim_err(study, "creating the simulation"))?;
        let before = simulation
            .state
            .read_soa(ctx)
            .map_err(sim_err(study, "reading the initial state"))?;
        simulation.run(steps).map_err(sim_err(
            study,
            format!("running {steps} steps at s/(2r) = {ratio}"),
        ))?;
        let after = simulation
            .state
            .read_soa(ctx)
            .map_err(sim_err(study, "reading the final state"))?;
        let (mut missed, mut head_on_missed, mut inconsistent, mut eligible, mut head_on) =
            (0, 0, 0, 0, 0);
        let contact = f32r(2.0 * r);
        for k in 0..q {
            let (a, b) = (2 * k, 2 * k + 1);
            // Pairs whose f32 offset reached 2r could not collide at all; none should exist.
            let offset = (before.pos_of(b)[1] as f64 - before.pos_of(a)[1] as f64).abs();
            if offset >= contact {
                continue;
            }
            let frozen = after.speed_of(a) == [0.0; 3] && after.speed_of(b) == [0.0; 3];
            let untouched =
                after.speed_of(a) == before.speed_of(a) && after.speed_of(b) == before.speed_of(b);
            let is_head_on = k >= p.pairs;
            if is_head_on {
                head_on += 1;
            } else {
                eligible += 1;
            }
            if untouched {
                if is_head_on {
                    head_on_missed += 1;
                } else {
                    missed += 1;
                }
            } else if !frozen {
                inconsistent += 1;
            }
        }
        if inconsistent > 0 {
            return Err(StudyError::Setup {
                study: study.name(),
                message: format!("at s/(2r) = {ratio}, {inconsistent} pairs ended neither frozen nor untouched: pairs interact with each other or with a wall"),
            });
        }
        points.push(TunnellingPoint {
            ratio,
            steps,
            pairs: eligible,
            missed,
            expected: expected_missed_fraction(ratio),
            head_on_pairs: head_on,
            head_on_missed,
            head_on_expected: miss_probability(ratio, 0.0),
            inconsistent,
        });
    }
    Ok(TunnellingResult {
        params: p.clone(),
        points,
    })
}

impl TunnellingResult {
    pub fn outcome(&self) -> StudyOutcome {
        let p = &self.params;
        let x_label = "relative displacement per step s / 2r";
        let y_label = "missed fraction";
        let mut measured = Series::new("measured, random b", x_label, y_label, false, false);
        let mut expected = Series::new("expected, random b", x_label, y_label, false, false);
        let mut head = Series::new("measured, head-on (b = 0)", x_label, y_label, false, false);
        let mut head_exp = Series::new("expected, head-on (b = 0)", x_label, y_label, false, false);
        for pt in &self.points {
            if pt.pairs > 0 {
                measured.push(pt.ratio, pt.missed_fraction());
                expected.push(pt.ratio, pt.expected);
            }
            if pt.head_on_pairs > 0 {
                head.push(pt.ratio, pt.head_on_missed_fraction());
                head_exp.push(pt.ratio, pt.head_on_expected);
            }
        }
        let mut notes = vec![
            format!(
                "{} random-b and {} head-on pairs per value of s/(2r); with n pairs the binomial standard deviation of a measured fraction f is sqrt(f(1 − f)/n), at most {:.3} for the random-b pairs.",
                p.pairs,
                p.head_on_pairs,
                0.5 / (p.pairs.max(1) as f64).sqrt()
            ),
            "A head-on pair is inside the contact distance over a stretch 4r of its relative path, so it cannot be missed while s < 4r (s/(2r) < 2); a grazing pair (b close to 2r) is inside over a vanishing stretch and can be missed at any speed.".to_string(),
        ];
        let worst = self
            .points
            .iter()
            .filter(|q| q.pairs > 0)
            .map(|q| (q.missed_fraction() - q.expected).abs())
            .fold(0.0f64, f64::max);
        notes.push(format!(
            "Largest |measured − expected| over the random-b points: {worst:.3}."
        ));
        let mut parameters = serde_json::Map::new();
        param(&mut parameters, "seed", p.seed);
        param(&mut parameters, "pairs", p.pairs as u64);
        param(&mut parameters, "head_on_pairs", p.head_on_pairs as u64);
        param(&mut parameters, "n_ratios", p.ratios.len() as u64);
        param(&mut parameters, "response", "freeze");
        param(&mut parameters, "detection", "collision-v3");
        StudyOutcome {
            study: StudyName::Tunnelling,
            description: "Detection samples positions once per step, so two atoms that move a large distance per step relative to each other can cross without ever being seen closer than 2r. Pairs flew head-on toward each other along x with a relative displacement s per step (each atom s/2), an impact parameter b (offset in y) uniform in [0, 2r) or exactly 0, and a uniformly random initial phase, each pair on its own line far from the others. The real step pipeline ran on the GPU (collision-v3, freeze, walls, position update) for enough steps for every pair to meet and pass. Every pair crosses within 2r in continuous time; a pair whose speeds were never zeroed by the freeze response was never detected and counts as a miss. The expectation for a uniform phase is max(0, 1 − 2·sqrt(4r² − b²)/s), averaged over b numerically.".into(),
            parameters,
            series: vec![measured, expected, head, head_exp],
            notes,
        }
    }
}
