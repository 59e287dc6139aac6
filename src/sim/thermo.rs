//! What MD users read of an LJ run: LAMMPS-style thermo lines, and the step at which a run
//! blew up.

/// Relative energy error above which a run counts as blown up.
pub const BLOW_UP: f64 = 0.5;

use super::{lj_config, summarize, SimError, SimOptions, Simulation};
use crate::cpu;
use crate::gpu::{GpuContext, SoaState};
use crate::scene::{Integrator, Response, Scene};

/// Whether a scene's total energy should stay put: LJ forces integrated by velocity Verlet
/// with nothing else adding or taking energy.
pub fn conserves_energy(scene: &Scene) -> bool {
    let p = &scene.physics;
    p.lj.is_some()
        && p.integrator == Integrator::VelocityVerlet
        && p.gravity == 0.0
        && p.response == Response::None
        && !p.eating
}

/// Replays a run from its initial state one step at a time and returns the first step after
/// which an atom is not finite or, where the energy is conserved, the total energy is off its
/// start by more than `BLOW_UP` of it. Only called once a run has blown up: the
/// readback of every step is the price of naming the step.
pub fn first_unstable_step(
    ctx: &GpuContext,
    scene: &Scene,
    opts: SimOptions,
    steps: u32,
) -> Result<Option<u32>, SimError> {
    let mut sim = Simulation::new(ctx, scene, opts)?;
    // Relative to |KE| + |PE| at the start: a total energy near zero is no reason to blow up.
    let e0 = if conserves_energy(scene) {
        let (k, p) = sim.energy()?;
        Some((k + p, k.abs() + p.abs()))
    } else {
        None
    };
    for step in 1..=steps {
        sim.run(1)?;
        if summarize(&sim.state.read_soa(ctx)?, step).non_finite > 0 {
            return Ok(Some(step));
        }
        if let Some((e0, scale)) = e0 {
            let (k, p) = sim.energy()?;
            let rel = (k + p - e0).abs() / scale.max(f64::MIN_POSITIVE);
            if !(rel.is_finite() && rel <= BLOW_UP) {
                return Ok(Some(step));
            }
        }
    }
    Ok(None)
}

/// Thermodynamic output as LAMMPS's `thermo` prints it, per atom and in reduced units.
#[derive(Clone, Copy, Debug, serde::Serialize, serde::Deserialize)]
pub struct Thermo {
    pub step: u32,
    /// 2 KE / (3N - 3): the centre of mass's three degrees of freedom removed, as LAMMPS does.
    pub temp: f64,
    /// Potential energy per atom (the GPU's per-workgroup sums added in f64).
    pub e_pair: f64,
    /// (KE + PE) / N.
    pub tot_eng: f64,
    /// (2 KE + W) / (3 V), as LAMMPS computes it (its dof T is 2 KE), with the virial W
    /// computed in f64 from the GPU's positions.
    pub press: f64,
}

/// The thermo line of an LJ scene's state (None for a scene without LJ forces).
pub fn thermo(scene: &Scene, soa: &SoaState, ke: f64, pe: f64, step: u32) -> Option<Thermo> {
    let cfg = lj_config(scene)?;
    let n = soa.n_atoms as f64;
    let dof = (3.0 * n - 3.0).max(1.0);
    let temp = 2.0 * ke / dof;
    let volume: f64 = (0..3)
        .map(|c| match cfg.periodic {
            Some(l) => l[c],
            None => scene.max_ext[c] - scene.min_ext[c],
        })
        .product();
    let w = cpu::lj::virial(&soa.pos_aos(), &cfg);
    Some(Thermo {
        step,
        temp,
        e_pair: pe / n,
        tot_eng: (ke + pe) / n,
        press: (2.0 * ke + w) / (3.0 * volume),
    })
}
