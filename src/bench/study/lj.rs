//! Stability studies of the Lennard-Jones integrators (issue 5, section 7) and of the
//! assignment's attraction-only variant (section 3). They write study documents in the format
//! of `bench::study` (kind "study", named series of [x, y] points), which the report draws.
//!
//! * `lj-stability`: the benchmark liquid (lj-liquid) simulated over a fixed time span with
//!   each integrator at a sweep of time steps. For each dt: the largest |E(t) - E(0)| / |E(0)|
//!   over the span (energy sampled every tenth of it, reduced on the GPU and summed in f64),
//!   and the GPU wall time of the span. A run whose energy error exceeds 0.5 or turns
//!   non-finite is recorded as unstable (never as a timing), and the smallest such dt is
//!   reported as the blow-up step. Plotting error against time gives the work-precision
//!   diagram.
//! * `lj-attraction`: the assignment's suggestion to drop the (sigma/d)^12 repulsion once
//!   elastic collisions handle contact. A gas with attraction only is run with the elastic
//!   response and without any collision response; the closest approach of any two centres is
//!   tracked. With collisions it stays near the contact distance 2r; without, atoms fall into
//!   each other, where the attraction diverges.

use std::time::Instant;

use serde_json::{json, Value};

use super::{Series, StudyName, StudyOutcome};
use crate::gpu::GpuContext;
use crate::scene::{self, Integrator, LjParams, Response, Scene};
use crate::sim::{SimError, SimOptions, Simulation};

use crate::sim::thermo::BLOW_UP;

/// The liquid with the given integrator and time step; the assignment's integrator works in
/// speeds per step with k = dt^2 / m (it is then symplectic Euler: v += F dt / m, x += v dt).
pub fn liquid(
    n: usize,
    seed: u64,
    integrator: Integrator,
    dt: f64,
    shift: bool,
) -> Result<Scene, scene::SceneError> {
    let shift = if shift { ",shift=on" } else { "" };
    let mut s = scene::load(&format!("lj-liquid:n={n}{shift}"), seed)?;
    let mut p = s.physics;
    p.integrator = integrator;
    match integrator {
        Integrator::VelocityVerlet => p.dt = dt,
        Integrator::Assignment => {
            for v in &mut s.speed {
                *v = v.map(|x| x * dt);
            }
            p.dt = 1.0;
            p.force_k = dt * dt;
        }
    }
    s.set_physics(p);
    Ok(s)
}

/// One run of the liquid over `span` time units: (largest relative energy error, GPU wall
/// seconds of the stepping, stable).
pub fn span_run(
    ctx: &GpuContext,
    scene: &Scene,
    dt: f64,
    span: f64,
) -> Result<(f64, f64, bool), SimError> {
    let mut sim = Simulation::new(ctx, scene, SimOptions::default())?;
    let (k0, p0) = sim.energy()?;
    let e0 = k0 + p0;
    let steps = (span / dt).round().max(1.0) as u32;
    let chunk = (steps / 10).max(1);
    let mut done = 0;
    let mut worst: f64 = 0.0;
    let mut wall = 0.0;
    while done < steps {
        let k = chunk.min(steps - done);
        let t = Instant::now();
        sim.run(k)?;
        ctx.wait()?;
        wall += t.elapsed().as_secs_f64();
        done += k;
        let (ke, pe) = sim.energy()?;
        let err = ((ke + pe - e0) / e0).abs();
        if !err.is_finite() || err > BLOW_UP {
            return Ok((f64::INFINITY, wall, false));
        }
        worst = worst.max(err);
    }
    Ok((worst, wall, true))
}

/// From well inside the stable range to past the blow-up of both integrators.
pub const STABILITY_DTS: [f64; 12] = [
    0.001, 0.002, 0.003, 0.005, 0.0075, 0.01, 0.015, 0.02, 0.03, 0.04, 0.05, 0.07,
];

pub fn lj_stability(
    ctx: &GpuContext,
    n: usize,
    span: f64,
    dts: &[f64],
    seed: u64,
) -> Result<StudyOutcome, SimError> {
    let mut out = Vec::new();
    let mut notes = Vec::new();
    // Both forms of the potential: the plain truncation's energy jumps when a pair crosses rc,
    // a floor under the integrators' own error; the shifted form has no jump, so the
    // integrators can be ranked.
    for (shift, (integrator, label)) in [false, true].into_iter().flat_map(|sh| {
        [
            (Integrator::VelocityVerlet, "velocity Verlet"),
            (Integrator::Assignment, "assignment (symplectic Euler)"),
        ]
        .map(|il| (sh, il))
    }) {
        let form = if shift { "shifted" } else { "truncated" };
        let label = &format!("{label}, {form}");
        let mut drift = Series::new(
            &format!("energy error, {label}"),
            "time step dt [tau]",
            "largest |dE/E| over the span",
            true,
            true,
        );
        // The blow-ups, drawn on the same axes at the threshold.
        let mut blown = Series::new(
            &format!("blow-up (|dE/E| > {BLOW_UP}), {label}"),
            "time step dt [tau]",
            "largest |dE/E| over the span",
            true,
            true,
        );
        let mut work = Series::new(
            &format!("work-precision, {label}"),
            "GPU wall time per unit of simulated time [s/tau]",
            "largest |dE/E| per unit of simulated time [1/tau]",
            true,
            true,
        );
        let mut blow_up = None;
        for &dt in dts {
            let scene =
                liquid(n, seed, integrator, dt, shift).map_err(|e| SimError::Unsupported {
                    scene: "lj-liquid".into(),
                    message: e.to_string(),
                })?;
            let (err, wall, stable) = span_run(ctx, &scene, dt, span)?;
            if stable {
                drift.push(dt, err);
                work.push(wall / span, err / span);
            } else {
                blown.push(dt, BLOW_UP);
                blow_up.get_or_insert(dt);
            }
        }
        notes.push(match blow_up {
            Some(dt) => format!("{label}: unstable (|dE/E| > {BLOW_UP} or non-finite) from dt = {dt} on; those runs are left out of the curves"),
            None => format!("{label}: stable at every dt measured (up to {})", dts.last().copied().unwrap_or(0.0)),
        });
        out.push(drift);
        out.push(blown);
        out.push(work);
    }
    notes.push("Truncated: the potential is cut at rc = 2.5 sigma without a shift, as in LAMMPS in.lj, and pairs crossing the cutoff make the energy jump. Shifted: E(r) - E(rc) inside the cutoff (pair_modify shift yes), no jump, the same forces.".into());
    Ok(outcome(
        StudyName::LjStability,
        &format!("The benchmark liquid (lj-liquid, N = {n}, rho* = 0.8442, T* = 1.44, rc = 2.5) simulated for {span} tau with each integrator at each time step; energy sampled every tenth of the span, reduced on the GPU and summed in f64."),
        json!({ "n_atoms": n, "span_tau": span, "seed": seed, "blow_up_threshold": BLOW_UP }),
        out,
        notes,
    ))
}

/// Closest distance between any two centres (all pairs on the CPU).
fn min_distance(pos: &[[f64; 3]]) -> f64 {
    let mut best = f64::INFINITY;
    for i in 0..pos.len() {
        for j in i + 1..pos.len() {
            let d2 = (0..3).map(|c| (pos[i][c] - pos[j][c]).powi(2)).sum::<f64>();
            best = best.min(d2);
        }
    }
    best.sqrt()
}

pub fn lj_attraction(
    ctx: &GpuContext,
    n: usize,
    steps: u32,
    seed: u64,
) -> Result<StudyOutcome, SimError> {
    let mut out = Vec::new();
    let mut notes = Vec::new();
    for (response, label) in [
        (Response::ElasticRotation, "with elastic collisions"),
        (Response::None, "without collisions"),
    ] {
        let mut s = scene::load(&format!("gas:n={n},density=0.4"), seed).map_err(|e| {
            SimError::Unsupported {
                scene: "gas".into(),
                message: e.to_string(),
            }
        })?;
        let mut p = s.physics;
        // Assignment units: sigma a little more than 2r, a well depth comparable with the
        // kinetic energy per atom (speeds of 0.01-0.04 per step), k = 1.
        p.lj = Some(LjParams {
            sigma: 0.42,
            epsilon: 1e-6,
            cutoff: None,
            attraction_only: true,
            shift: false,
            mass: 1.0,
        });
        p.response = response;
        p.move_vertices = false;
        s.set_physics(p);
        let mut sim = Simulation::new(ctx, &s, SimOptions::default())?;
        let mut dist = Series::new(
            &format!("closest approach, {label}"),
            "step",
            "smallest centre distance",
            false,
            true,
        );
        // Detection samples positions once per step, so a pair can close by up to its
        // relative displacement of one step, at most twice the largest speed, before the
        // response acts: 2r - 2 max|v| bounds the closest approach from below.
        let mut bound = Series::new(
            &format!("bound 2r - 2 max|v|, {label}"),
            "step",
            "smallest centre distance",
            false,
            true,
        );
        let every = (steps / 40).max(1);
        let mut step = 0;
        let mut blew = None;
        while step <= steps {
            let soa = sim.state.read_soa(ctx)?;
            let d = min_distance(&soa.pos_aos());
            if !d.is_finite() || soa.pos.iter().any(|x| !x.is_finite()) {
                blew = Some(step);
                break;
            }
            dist.push(step as f64, d);
            let v_max = soa
                .speed_aos()
                .iter()
                .map(|v| crate::vec3::norm(*v))
                .fold(0.0, f64::max);
            if response != Response::None {
                bound.push(step as f64, 2.0 * scene::ATOM_RADIUS - 2.0 * v_max);
            }
            sim.run(every)?;
            step += every;
        }
        notes.push(match blew {
            Some(k) => format!(
                "{label}: positions became non-finite by step {k} (atoms fell into each other)"
            ),
            None => format!(
                "{label}: finite through step {steps}; closest approach at the end {:.3}",
                dist.points.last().map(|p| p.1).unwrap_or(f64::NAN)
            ),
        });
        out.push(dist);
        if !bound.points.is_empty() {
            out.push(bound);
        }
    }
    Ok(outcome(
        StudyName::LjAttraction,
        &format!("A gas of {n} atoms (density 0.4) with the attraction-only LJ force (sigma 0.42, eps 1e-6, assignment units, k = 1), with the elastic-rotation response and with none; the closest approach of two centres every {} steps.", (steps / 40).max(1)),
        json!({ "n_atoms": n, "steps": steps, "seed": seed, "contact_distance": 0.4 }),
        out,
        notes,
    ))
}

fn outcome(
    study: StudyName,
    description: &str,
    parameters: Value,
    series: Vec<Series>,
    notes: Vec<String>,
) -> StudyOutcome {
    let Value::Object(parameters) = parameters else {
        unreachable!("the parameters are written as an object literal")
    };
    StudyOutcome {
        study,
        description: description.into(),
        parameters,
        series,
        notes,
    }
}
