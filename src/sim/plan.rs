//! The step plan: which kernels a scene's physics needs, in which order, and `auto`'s choice
//! between all pairs and the grid.

use super::{ContactScheme, SimError, SimOptions};
use crate::kernels::KernelId;
use crate::scene::{Boundary, Integrator, Physics, Response, Scene, ATOM_RADIUS};

/// The ordered kernels of one step for `physics`: forces first, then collisions, then walls,
/// then the position update, then the mesh.
pub fn plan(
    physics: &Physics,
    detection: KernelId,
    scene_name: &str,
) -> Result<Vec<KernelId>, SimError> {
    plan_with(
        physics,
        &SimOptions {
            detection,
            ..SimOptions::default()
        },
        scene_name,
    )
}

pub fn plan_with(
    physics: &Physics,
    opts: &SimOptions,
    scene_name: &str,
) -> Result<Vec<KernelId>, SimError> {
    let detection = opts.detection;
    let unsupported = |m: String| SimError::Unsupported {
        scene: scene_name.into(),
        message: m,
    };
    let mut k = Vec::new();
    if let Some(_lj) = physics.lj {
        if !opts.lj_kernel.is_lj_force() {
            return Err(unsupported(format!(
                "{} is not a Lennard-Jones force kernel",
                opts.lj_kernel.name()
            )));
        }
        if physics.integrator == Integrator::VelocityVerlet {
            if physics.response != Response::None || physics.gravity != 0.0 || physics.eating {
                return Err(unsupported("velocity Verlet runs Lennard-Jones forces only: set response = none, gravity = 0".into()));
            }
            // Half kick, drift (walls bounce first), new forces, half kick.
            k.push(KernelId::LjKick);
            if physics.boundary == Boundary::Walls {
                k.push(KernelId::Border);
            }
            k.push(KernelId::Drift);
            k.push(opts.lj_kernel);
            k.push(KernelId::LjKick);
            if physics.move_vertices {
                return Err(unsupported("the sphere mesh follows per-step displacements; set move_vertices = false with velocity Verlet".into()));
            }
            return Ok(k);
        }
        // The assignment's integrator: speed += F k, then the usual pipeline (pos += speed).
        k.push(opts.lj_kernel);
        k.push(KernelId::LjKick);
    }
    let periodic = physics.boundary == Boundary::Periodic;
    if periodic && physics.response != Response::None {
        return Err(unsupported("collisions are not supported in a periodic box (the detection kernels have no minimum image)".into()));
    }
    if physics.gravity != 0.0 {
        k.push(KernelId::Gravity);
    }
    match physics.response {
        Response::None => {}
        Response::Freeze => {
            if !detection.is_detection() {
                return Err(unsupported(format!(
                    "{} is not a collision-detection kernel",
                    detection.name()
                )));
            }
            k.push(detection);
            k.push(KernelId::Freeze);
        }
        Response::ElasticRotation | Response::ElasticProjection => {
            if !detection.is_detection() {
                return Err(unsupported(format!(
                    "{} is not a collision-detection kernel",
                    detection.name()
                )));
            }
            k.push(detection);
            let response = if physics.response == Response::ElasticRotation {
                KernelId::ElasticRotation
            } else {
                KernelId::ElasticProjection
            };
            match opts.contact_scheme {
                ContactScheme::Jacobi => k.push(response),
                ContactScheme::Sequential => {
                    for _ in 0..opts.contact_rounds.max(1) {
                        k.push(KernelId::ContactSelect);
                        k.push(response);
                    }
                }
            }
        }
    }
    if periodic {
        // pos += speed (dt = 1 for this integrator), wrapped into the box.
        k.push(KernelId::Drift);
    } else {
        k.push(KernelId::Border);
        // One thread per atom measured faster than one per float (shaders/update_position.wgsl).
        k.push(KernelId::UpdatePositionAtom);
    }
    if physics.move_vertices && !periodic {
        k.push(KernelId::MoveVertices);
    }
    if physics.eating {
        k.push(KernelId::Eating);
    }
    Ok(k)
}

pub fn needs_mesh(kernels: &[KernelId]) -> bool {
    kernels
        .iter()
        .any(|k| matches!(k, KernelId::MoveVertices | KernelId::Eating))
}

/// What `auto` weighs for a scene: its number density (atoms per unit volume of the box), the
/// detection range (two radii) and the LJ cutoff, if it has one.
pub fn auto_terms(scene: &Scene) -> (f64, f64, Option<f64>) {
    let volume: f64 = (0..3)
        .map(|c| scene.max_ext[c] - scene.min_ext[c])
        .product();
    let density = scene.n_atoms() as f64 / volume.max(f64::MIN_POSITIVE);
    let cutoff = scene.physics.lj.and_then(|l| l.cutoff);
    (density, 2.0 * ATOM_RADIUS, cutoff)
}

/// `--kernels auto`: all pairs or the grid, by the cost model of `grid::CrossoverModel`
/// (measured on lavapipe for CPU adapters, a first guess for GPUs that the sweep calibrates).
/// Returns the detection kernel (collisions) or force kernel (LJ with a cutoff) and the reason.
pub fn choose_auto(scene: &Scene, device_type: &str) -> (KernelId, KernelId, String) {
    use crate::grid::{CrossoverModel, Pairs};
    let n = scene.n_atoms();
    let (density, detection_range, cutoff) = auto_terms(scene);
    let pick = |pairs: Pairs, range: f64, all: KernelId, grid: KernelId| {
        let model = CrossoverModel::for_device(device_type, pairs);
        let cand = CrossoverModel::candidates(density, range);
        let g = model.recommended(n, density, range);
        let k = if g { grid } else { all };
        (
            k,
            format!(
                "N = {n}, density {density:.3}, range {range:.3}: about {cand:.1} grid candidates per atom against {:.0} all-pairs tests; the {} model prices a candidate at {} tests and an atom at {}, with the grid from N = {} on -> {}",
                n as f64 / 2.0,
                device_type,
                model.candidate_cost,
                model.atom_cost,
                model.min_atoms,
                k.name()
            ),
        )
    };
    let (detection, why_d) = pick(
        Pairs::Detection,
        detection_range,
        KernelId::CollisionV3,
        KernelId::CollisionGrid,
    );
    let (force, why_f) = match cutoff {
        Some(rc) => pick(Pairs::Lj, rc, KernelId::LjV1x2, KernelId::LjCell),
        None => (
            KernelId::LjV1x2,
            "no cutoff: cell lists do not apply, all pairs".to_string(),
        ),
    };
    let mut reason = Vec::new();
    if scene.physics.response != Response::None {
        reason.push(format!("detection: {why_d}"));
    }
    if scene.physics.lj.is_some() {
        reason.push(format!("forces: {why_f}"));
    }
    if reason.is_empty() {
        reason.push("no pair kernel needed".into());
    }
    (detection, force, reason.join("; "))
}
