//! The rotation near its singularity: see the module documentation of `bench::study`.

use std::f64::consts::PI;

use super::{
    bad, cube_side, f32r3, kernel_of, param, placed_scene, random_unit, sim_err, widen, Series,
    StudyError, StudyName, StudyOutcome, MAX_STUDY_ATOMS, STREAM_SINGULARITY,
};
use crate::cpu::elastic::{self, Method};
use crate::gpu::{GpuContext, SoaState};
use crate::kernels::KernelId;
use crate::scene::{Response, Scene, SplitMix64};
use crate::sim::{ContactScheme, SimOptions, Simulation};
use crate::vec3::{dot, norm, scale, sub};

/// Distance between the two centres of a singularity pair, in length units: less than 2r = 0.4,
/// so that the pair collides, and large enough that the direction is well resolved in f32.
pub const SINGULARITY_DISTANCE: f64 = 0.3;

#[derive(Clone, Debug, PartialEq)]
pub struct SingularityParams {
    /// Values of δ = 1 + x_i (dimensionless), the distance of the direction of centres i from −x.
    pub deltas: Vec<f64>,
    /// Pairs per δ, each with its own random azimuth around −x and random speeds.
    pub pairs_per_delta: usize,
    /// Typical speed, in length per step: each speed's magnitude is uniform in [0.5, 1.5] times it.
    pub speed: f64,
    pub seed: u64,
}

impl SingularityParams {
    /// δ from 1e-1 down to 1e-8, three values per decade, 64 pairs each: 2816 atoms.
    pub fn standard(seed: u64) -> Self {
        Self {
            deltas: log_range(1e-1, 1e-8, 3),
            pairs_per_delta: 64,
            speed: 0.03,
            seed,
        }
    }
}

/// Values from `from` to `to` (either order), `per_decade` per factor of ten, both ends included.
pub fn log_range(from: f64, to: f64, per_decade: usize) -> Vec<f64> {
    let (a, b) = (from.log10(), to.log10());
    let steps = ((b - a).abs() * per_decade as f64).round() as usize;
    (0..=steps)
        .map(|k| 10f64.powf(a + (b - a) * k as f64 / steps.max(1) as f64))
        .collect()
}

#[derive(Clone, Debug, PartialEq)]
pub struct SingularityPoint {
    /// The δ asked for.
    pub delta: f64,
    /// Geometric mean over the pairs of the δ actually given to the GPU (the f32-rounded
    /// centres shift it by a few percent at the smallest δ).
    pub delta_achieved: f64,
    pub delta_achieved_min: f64,
    pub delta_achieved_max: f64,
    /// Largest and median relative error of the rotation's new speeds against f64.
    pub rotation_max: f64,
    pub rotation_median: f64,
    pub projection_max: f64,
    pub projection_median: f64,
}

#[derive(Clone, Debug, PartialEq)]
pub struct SingularityResult {
    pub params: SingularityParams,
    pub points: Vec<SingularityPoint>,
}

/// Runs detection (collision-v3) and one Jacobi pass of the response on `scene` and returns
/// (initial f32 state, final f32 state).
fn one_response(
    ctx: &GpuContext,
    study: StudyName,
    scene: &Scene,
    response_kernel: KernelId,
    expected_pairs: &[(u32, u32)],
) -> Result<(SoaState, SoaState), StudyError> {
    let opts = SimOptions {
        detection: KernelId::CollisionV3,
        contact_scheme: ContactScheme::Jacobi,
        approach_test: true,
        ..SimOptions::default()
    };
    let mut simulation =
        Simulation::new(ctx, scene, opts).map_err(sim_err(study, "creating the simulation"))?;
    let before = simulation
        .state
        .read_soa(ctx)
        .map_err(sim_err(study, "reading the initial state"))?;
    simulation
        .run_kernels(&[KernelId::CollisionV3, response_kernel])
        .map_err(sim_err(
            study,
            format!("running collision-v3 + {}", response_kernel.name()),
        ))?;
    let after = simulation
        .state
        .read_soa(ctx)
        .map_err(sim_err(study, "reading the speeds back"))?;
    let pairs = simulation
        .state
        .read_pairs(ctx)
        .map_err(sim_err(study, "reading the pair list"))?;
    match pairs {
        Ok(p) if p == expected_pairs => {}
        Ok(p) => {
            return Err(StudyError::Setup {
                study: study.name(),
                message: format!("collision-v3 found {} pairs where the set-up placed {} isolated colliding pairs; the comparison would be meaningless", p.len(), expected_pairs.len()),
            })
        }
        Err(count) => return Err(StudyError::Setup { study: study.name(), message: format!("the pair list overflowed ({count} pairs)") }),
    }
    Ok((before, after))
}

fn median_of(v: &mut [f64]) -> f64 {
    if v.is_empty() {
        return f64::NAN;
    }
    v.sort_by(|a, b| a.total_cmp(b));
    let n = v.len();
    if n % 2 == 1 {
        v[n / 2]
    } else {
        0.5 * (v[n / 2 - 1] + v[n / 2])
    }
}

/// The pairs of the study: pair k of δ's block sits at a site of an m³ lattice of spacing `h`,
/// its second atom at SINGULARITY_DISTANCE along a direction with 1 + x = δ (x the first
/// component), with speeds drawn until the pair approaches at least 0.2 · speed.
#[allow(clippy::type_complexity)]
fn place_pairs(
    p: &SingularityParams,
    total: usize,
    m: usize,
    h: f64,
) -> Result<(Vec<[f64; 3]>, Vec<[f64; 3]>), StudyError> {
    let study = StudyName::Singularity;
    let mut rng = SplitMix64::stream(p.seed, STREAM_SINGULARITY);
    let (mut pos, mut speed) = (Vec::with_capacity(2 * total), Vec::with_capacity(2 * total));
    for (di, &delta) in p.deltas.iter().enumerate() {
        for k in 0..p.pairs_per_delta {
            let site = di * p.pairs_per_delta + k;
            let ca = [
                2.0 + (site % m) as f64 * h,
                2.0 + ((site / m) % m) as f64 * h,
                2.0 + (site / (m * m)) as f64 * h,
            ];
            // s = sqrt(1 - x^2) with x = -1 + δ, written without the cancellation.
            let s = (delta * (2.0 - delta)).sqrt();
            let phi = rng.uniform(0.0, 2.0 * PI);
            let dir = [-1.0 + delta, s * phi.cos(), s * phi.sin()];
            let cb = f32r3([
                ca[0] + SINGULARITY_DISTANCE * dir[0],
                ca[1] + SINGULARITY_DISTANCE * dir[1],
                ca[2] + SINGULARITY_DISTANCE * dir[2],
            ]);
            let d = sub(cb, ca);
            let mut found = None;
            for _ in 0..1000 {
                let va = f32r3(scale(
                    random_unit(&mut rng),
                    p.speed * rng.uniform(0.5, 1.5),
                ));
                let vb = f32r3(scale(
                    random_unit(&mut rng),
                    p.speed * rng.uniform(0.5, 1.5),
                ));
                let rel = dot(sub(vb, va), d) / norm(d);
                if rel.abs() >= 0.2 * p.speed {
                    found = Some(if rel < 0.0 { (va, vb) } else { (vb, va) });
                    break;
                }
            }
            let Some((va, vb)) = found else {
                return Err(StudyError::Setup {
                    study: study.name(),
                    message: "could not draw approaching speeds".into(),
                });
            };
            pos.push(ca);
            pos.push(cb);
            speed.push(va);
            speed.push(vb);
        }
    }
    Ok((pos, speed))
}

/// The rotation method near its singular direction, against the projection method.
///
/// Pair k of δ has centre A on a grid (exact in f32) and centre B = A + 0.3·i with
/// i = (−1 + δ, s cos φ, s sin φ), s = sqrt(δ(2 − δ)), φ random, rounded to f32; pairs are 1.5
/// apart so that each atom has exactly one contact. Speeds have random directions, are rounded
/// to f32, and are swapped if needed so that the pair approaches (by at least a fifth of the
/// typical speed along i, far from the approach test's threshold). The GPU runs collision-v3
/// and one Jacobi pass, so each pair exchanges exactly once; the f64 twin
/// (`cpu::elastic::*_exchange`) evaluates the same exchange on the same f32 inputs. A pair's
/// error is max(|v_A,gpu − v_A,f64|, |v_B,gpu − v_B,f64|) / sqrt(|v_A|² + |v_B|²): the speed
/// scale of the pair, which the exchange conserves.
pub fn singularity(
    ctx: &GpuContext,
    p: &SingularityParams,
) -> Result<SingularityResult, StudyError> {
    let study = StudyName::Singularity;
    if p.deltas.is_empty()
        || p.deltas
            .iter()
            .any(|d| !(d.is_finite() && *d > 0.0 && *d <= 1.0))
    {
        return Err(bad(
            study,
            format!("every δ must be in (0, 1]; got {:?}", p.deltas),
        ));
    }
    if p.pairs_per_delta == 0 || !(p.speed.is_finite() && p.speed > 0.0 && p.speed < 0.1) {
        return Err(bad(
            study,
            format!(
                "need pairs_per_delta >= 1 and 0 < speed < 0.1 (length per step), got {} and {}",
                p.pairs_per_delta, p.speed
            ),
        ));
    }
    let total = p
        .deltas
        .len()
        .checked_mul(p.pairs_per_delta)
        .filter(|t| 2 * t <= MAX_STUDY_ATOMS)
        .ok_or_else(|| bad(study, format!("at most {} atoms", MAX_STUDY_ATOMS)))?;
    let m = cube_side(total);
    let h = 1.5;
    let l = 2.0 + m as f64 * h + 1.0;
    let (pos, speed) = place_pairs(p, total, m, h)?;
    let expected: Vec<(u32, u32)> = (0..total as u32).map(|k| (2 * k, 2 * k + 1)).collect();
    let mut per_method = Vec::new();
    for (response, method) in [
        (Response::ElasticRotation, Method::Rotation),
        (Response::ElasticProjection, Method::Projection),
    ] {
        let scene = placed_scene(study, [l; 3], &pos, &speed, response, p.seed)?;
        let (before, after) = one_response(ctx, study, &scene, kernel_of(response), &expected)?;
        let mut errors = Vec::with_capacity(total);
        for k in 0..total {
            let (a, b) = (2 * k, 2 * k + 1);
            let (ca, cb) = (widen(before.pos_of(a)), widen(before.pos_of(b)));
            let (va, vb) = (widen(before.speed_of(a)), widen(before.speed_of(b)));
            let (ra, rb) = elastic::exchange(method, ca, cb, va, vb);
            let (ga, gb) = (widen(after.speed_of(a)), widen(after.speed_of(b)));
            let pair_scale = (dot(va, va) + dot(vb, vb)).sqrt();
            let e = norm(sub(ga, ra)).max(norm(sub(gb, rb))) / pair_scale;
            errors.push(if e.is_nan() { f64::INFINITY } else { e });
        }
        per_method.push((before, errors));
    }
    let before = &per_method[0].0;
    let mut points = Vec::new();
    for (di, &delta) in p.deltas.iter().enumerate() {
        let range = di * p.pairs_per_delta..(di + 1) * p.pairs_per_delta;
        let achieved: Vec<f64> = range
            .clone()
            .map(|k| {
                let d = sub(widen(before.pos_of(2 * k + 1)), widen(before.pos_of(2 * k)));
                let n = scale(d, 1.0 / norm(d));
                // 1 + x = (y² + z²) / (1 - x) for a unit vector, without the cancellation.
                (n[1] * n[1] + n[2] * n[2]) / (1.0 - n[0])
            })
            .collect();
        let geo = (achieved.iter().map(|x| x.ln()).sum::<f64>() / achieved.len() as f64).exp();
        let stats = |errs: &[f64]| {
            let mut v = errs[range.clone()].to_vec();
            let max = v.iter().copied().fold(0.0f64, f64::max);
            (max, median_of(&mut v))
        };
        let (rmax, rmed) = stats(&per_method[0].1);
        let (pmax, pmed) = stats(&per_method[1].1);
        points.push(SingularityPoint {
            delta,
            delta_achieved: geo,
            delta_achieved_min: achieved.iter().copied().fold(f64::INFINITY, f64::min),
            delta_achieved_max: achieved.iter().copied().fold(0.0, f64::max),
            rotation_max: rmax,
            rotation_median: rmed,
            projection_max: pmax,
            projection_median: pmed,
        });
    }
    Ok(SingularityResult {
        params: p.clone(),
        points,
    })
}

impl SingularityResult {
    pub fn outcome(&self) -> StudyOutcome {
        let p = &self.params;
        let x_label = "δ = 1 + x_i (distance of the line of centres from −x)";
        let y_label = "largest relative speed error against f64";
        let mut rot = Series::new("rotation", x_label, y_label, true, true);
        let mut proj = Series::new("projection", x_label, y_label, true, true);
        let y_median = "median relative speed error against f64";
        let mut rot_med = Series::new("rotation, median", x_label, y_median, true, true);
        let mut proj_med = Series::new("projection, median", x_label, y_median, true, true);
        let mut left_out = 0;
        for pt in &self.points {
            left_out += !rot.push(pt.delta_achieved, pt.rotation_max) as usize;
            left_out += !proj.push(pt.delta_achieved, pt.projection_max) as usize;
            left_out += !rot_med.push(pt.delta_achieved, pt.rotation_median) as usize;
            left_out += !proj_med.push(pt.delta_achieved, pt.projection_median) as usize;
        }
        let mut notes = vec![
            format!(
                "{} pairs per δ, {} values of δ from {:.1e} to {:.1e}; x is the geometric mean of the δ actually given to the GPU (from the f32 centres), which stays within [{:.3}, {:.3}] times the δ asked for.",
                p.pairs_per_delta,
                p.deltas.len(),
                p.deltas.first().copied().unwrap_or(f64::NAN),
                p.deltas.last().copied().unwrap_or(f64::NAN),
                self.points.iter().map(|q| q.delta_achieved_min / q.delta).fold(f64::INFINITY, f64::min),
                self.points.iter().map(|q| q.delta_achieved_max / q.delta).fold(0.0, f64::max),
            ),
            format!(
                "f32 resolves 1 + x_i near x_i = −1 only to 2^-24 ≈ {:.1e} (the spacing of f32 just below 1), so the rotation's 1/(1 + x_i) carries a relative error of about {:.0e}/δ, and 1 + x_i rounds to 0 (M falls back to the identity) once δ is below that spacing.",
                f32::EPSILON as f64 / 2.0,
                f32::EPSILON as f64 / 2.0
            ),
        ];
        if left_out > 0 {
            notes.push(format!("{left_out} points were not finite (NaN or infinite speeds) and are left out of the series."));
        }
        let mut parameters = serde_json::Map::new();
        param(&mut parameters, "seed", p.seed);
        param(&mut parameters, "pairs_per_delta", p.pairs_per_delta as u64);
        param(&mut parameters, "n_deltas", p.deltas.len() as u64);
        param(&mut parameters, "speed", p.speed);
        param(&mut parameters, "centre_distance", SINGULARITY_DISTANCE);
        param(&mut parameters, "detection", "collision-v3");
        param(&mut parameters, "contact_scheme", "jacobi");
        StudyOutcome {
            study: StudyName::Singularity,
            description: format!(
                "The assignment's rotation matrix divides by 1 + x_i, which vanishes when the line of centres i points along −x. Isolated colliding pairs (centres {SINGULARITY_DISTANCE} apart, approaching, speeds about {} per step in random directions) were placed with δ = 1 + x_i from {:.0e} down to {:.0e} and random azimuths around −x. The real kernels ran once in f32 on the GPU (collision-v3, then one Jacobi pass of elastic-rotation or elastic-projection, so every pair exchanges exactly once), and the new speeds were compared with the same exchange evaluated in f64 on the same f32 inputs. The error of a pair is the largest deviation of its two new speeds divided by the pair's speed scale sqrt(|v_A|² + |v_B|²); the series give the largest and the median error over the pairs of each δ.",
                p.speed,
                p.deltas.iter().copied().fold(0.0, f64::max),
                p.deltas.iter().copied().fold(f64::INFINITY, f64::min),
            ),
            parameters,
            series: vec![rot, proj, rot_med, proj_med],
            notes,
        }
    }
}
