//! `run --check`: the GPU against its f64 twin, in lockstep and in a free run, with the
//! minimum image in periodic boxes and events on a threshold evaluated both ways.

use super::{
    apply_lj_params, coordinate_scale, initial_states, needs_mesh, run_twin, soa_to_aos, SimError,
    Simulation,
};
use crate::cpu::{CpuState, Edge};
use crate::gpu::{GpuContext, SoaState};
use crate::kernels::KernelId;
use crate::scene::{Boundary, Integrator, Scene};

/// Largest deviations of a GPU state from the twin: positions, speeds, vertices.
#[derive(Clone, Debug, Default, serde::Serialize, serde::Deserialize, PartialEq)]
pub struct Deviation {
    pub max_pos: f64,
    pub max_speed: f64,
    pub max_vertex: Option<f64>,
    pub worst_atom: usize,
}

/// The box lengths of a periodic scene as the GPU sees them: positions are compared through
/// the minimum image there, since an atom wrapped on one side and not on the other is still in
/// the same place.
pub fn periodic_box(scene: &Scene) -> Option<[f64; 3]> {
    let gp = crate::gpu::GpuParams::default();
    (scene.physics.boundary == Boundary::Periodic)
        .then(|| [0, 1, 2].map(|c| gp.box_len_for(scene, c)))
}

fn finite_or_inf(x: f64) -> f64 {
    if x.is_nan() {
        f64::INFINITY
    } else {
        x
    }
}

/// Atom i's largest position and speed deviation from the twin.
fn atom_deviation(
    soa: &SoaState,
    twin: &CpuState,
    i: usize,
    periodic: Option<[f64; 3]>,
) -> (f64, f64) {
    let (p, v) = (soa.pos_of(i), soa.speed_of(i));
    let (mut dp, mut dv) = (0.0f64, 0.0f64);
    for c in 0..3 {
        let mut d = p[c] as f64 - twin.pos[i][c];
        if let Some(l) = periodic {
            d -= l[c] * (d / l[c]).round();
        }
        dp = dp.max(finite_or_inf(d.abs()));
        dv = dv.max(finite_or_inf((v[c] as f64 - twin.speed[i][c]).abs()));
    }
    (dp, dv)
}

/// Each atom's largest deviation from the twin over its position, speed and mesh vertices.
fn atom_deviations(
    soa: &SoaState,
    vbo: Option<&[f32]>,
    twin: &CpuState,
    periodic: Option<[f64; 3]>,
) -> Vec<f64> {
    let mut out: Vec<f64> = (0..soa.n_atoms)
        .map(|i| {
            let (dp, dv) = atom_deviation(soa, twin, i, periodic);
            dp.max(dv)
        })
        .collect();
    if let Some(vbo) = vbo {
        let vpa = crate::mesh::VERTICES_PER_ATOM;
        for (k, t) in twin.vbo.iter().enumerate() {
            for c in 0..3 {
                let d = finite_or_inf((vbo[3 * k + c] as f64 - t[c]).abs());
                out[k / vpa] = out[k / vpa].max(d);
            }
        }
    }
    out
}

pub fn deviation(
    soa: &SoaState,
    vbo: Option<&[f32]>,
    twin: &CpuState,
    periodic: Option<[f64; 3]>,
) -> Deviation {
    let mut d = Deviation::default();
    for i in 0..soa.n_atoms {
        let (dp, dv) = atom_deviation(soa, twin, i, periodic);
        if dp > d.max_pos {
            d.max_pos = dp;
            d.worst_atom = i;
        }
        d.max_speed = d.max_speed.max(dv);
    }
    if let Some(vbo) = vbo {
        let mut m: f64 = 0.0;
        for (k, t) in twin.vbo.iter().enumerate() {
            for c in 0..3 {
                m = m.max(finite_or_inf((vbo[3 * k + c] as f64 - t[c]).abs()));
            }
        }
        d.max_vertex = Some(m);
    }
    d
}

/// Atoms with two or more LJ pairs on the cutoff in one step may have had some counted and
/// others not: for each such atom still beyond `tol`, every subset of its edge pairs is added
/// to the twin evaluated with none, and the atom is a tie if one subset matches the GPU.
/// Returns how many atoms became ties.
fn mixed_ties(
    gpu: &SoaState,
    outside: &CpuState,
    edge_pairs: &[(u32, [f64; 3])],
    kick: f64,
    tol: f64,
    periodic: Option<[f64; 3]>,
    per_atom: &mut [f64],
) -> usize {
    let mut by_atom: std::collections::BTreeMap<u32, Vec<[f64; 3]>> = Default::default();
    for &(i, f) in edge_pairs {
        by_atom.entry(i).or_default().push(f);
    }
    let mut ties = 0;
    for (i, forces) in by_atom {
        let i = i as usize;
        if forces.len() < 2 || per_atom[i] <= tol {
            continue;
        }
        let (dp, _) = atom_deviation(gpu, outside, i, periodic);
        let v = gpu.speed_of(i);
        // At most 12 pairs are combined (4096 subsets); more on one atom is not a tie.
        let k = forces.len().min(12);
        let best = (1u32..(1 << k))
            .map(|subset| {
                (0..3)
                    .map(|c| {
                        let added: f64 = (0..k)
                            .filter(|b| subset & (1 << b) != 0)
                            .map(|b| forces[b][c])
                            .sum();
                        (v[c] as f64 - outside.speed[i][c] - kick * added).abs()
                    })
                    .fold(dp, f64::max)
            })
            .fold(f64::INFINITY, f64::min);
        if best <= tol {
            per_atom[i] = best;
            ties += 1;
        }
    }
    ties
}

/// Result of `run --check`: the GPU against its twin in two ways.
///
/// * Lockstep: before every step the twin is set to the GPU's exact f32 state, advances one
///   step in f64, and is compared with the GPU's next state. This checks that each kernel
///   computes the twin's function, for any number of steps, chaotic or not.
///   A discrete event on its threshold within f32 rounding (a pair at the LJ cutoff, a contact
///   at exactly 2r, an atom on a wall band's edge) may go either way on the GPU: the twin then
///   evaluates the step both ways and each atom may match either. Such atoms are counted as
///   ties, not failures.
/// * Free run: the twin runs on its own from the same initial state. Discrete events (a wall
///   flip, a collision) decided on the knife edge can fall on different steps in f32 and f64,
///   after which the trajectories part; the check reports for how many steps they agreed.
#[derive(Clone, Debug, Default, serde::Serialize, serde::Deserialize, PartialEq)]
pub struct TwinCheck {
    pub steps: u32,
    /// Largest one-step deviation of positions, speeds and vertices in lockstep.
    pub lockstep_max: f64,
    pub lockstep_worst_step: u32,
    pub lockstep_tolerance: f64,
    pub lockstep_ok: bool,
    /// Events on a threshold that the lockstep twin met, over all steps.
    #[serde(default)]
    pub lockstep_edge_events: usize,
    /// Atom-steps that matched the twin only with an edge event decided the other way.
    #[serde(default)]
    pub lockstep_ties: usize,
    /// Deviation of the free-running twin after the last step.
    pub free_final: Deviation,
    /// Tolerance of the free run: `lockstep_tolerance` per step.
    pub free_tolerance_per_step: f64,
    /// The last step up to which the free run stayed within tolerance (== steps when it never left it).
    pub free_agrees_until: u32,
}

/// One-step tolerance: the f32 rounding of one update of coordinates of size `scale`, with
/// room for the few operations a step chains (8 ulps of the largest coordinate).
pub fn lockstep_tolerance(scene: &Scene) -> f64 {
    step_tolerance(coordinate_scale(scene))
}

/// The one-step tolerance for coordinates of magnitude up to `scale` (see
/// [`lockstep_tolerance`]); the sweep's per-atom checks use it too.
pub fn step_tolerance(scale: f64) -> f64 {
    8.0 * f32::EPSILON as f64 * scale
}

fn max_dev(d: &Deviation) -> f64 {
    d.max_pos.max(d.max_speed).max(d.max_vertex.unwrap_or(0.0))
}

/// Runs `steps` steps on the GPU, one submission each, checking against the twin.
pub fn run_checked(
    ctx: &GpuContext,
    sim: &mut Simulation<'_>,
    scene: &Scene,
    steps: u32,
) -> Result<(SoaState, TwinCheck), SimError> {
    run_checked_sampling(ctx, sim, scene, steps, 0, &mut |_, _| Ok(()))
}

/// [`run_checked`], calling `sample` with the simulation and the step count after every
/// `every` steps (never with 0), once the step's check is done: `run --check --energy-every K`
/// records its energies there. `sample` must not move the atoms.
pub fn run_checked_sampling(
    ctx: &GpuContext,
    sim: &mut Simulation<'_>,
    scene: &Scene,
    steps: u32,
    every: u32,
    sample: &mut dyn FnMut(&mut Simulation<'_>, u32) -> Result<(), SimError>,
) -> Result<(SoaState, TwinCheck), SimError> {
    let kernels = sim.kernels.clone();
    let with_mesh = needs_mesh(&kernels);
    let (_, mut free) = initial_states(scene, with_mesh);
    let tol = lockstep_tolerance(scene);
    let periodic = periodic_box(scene);
    // In velocity Verlet the forces of a step enter only its last half kick, v += F kick, so
    // each LJ pair on the cutoff moves its atoms' speeds by exactly its force times the kick.
    let last_kick = (scene.physics.lj.is_some()
        && scene.physics.integrator == Integrator::VelocityVerlet
        && kernels.last() == Some(&KernelId::LjKick))
    .then(|| {
        let mut gp = crate::gpu::GpuParams::default();
        apply_lj_params(&mut gp, scene);
        gp.kick as f64
    });
    let mut check = TwinCheck {
        steps,
        lockstep_tolerance: tol,
        free_tolerance_per_step: tol,
        free_agrees_until: steps,
        ..Default::default()
    };
    let mut gpu = sim.state.read_soa(ctx)?;
    let mut gpu_vbo = if with_mesh {
        Some(sim.state.read_vbo(ctx)?)
    } else {
        None
    };
    let mut free_left = false;
    let has_lj = scene.physics.lj.is_some();
    let mut lock_force = if has_lj {
        soa_to_aos(&sim.state.read_force(ctx)?, gpu.n_atoms)
    } else {
        Vec::new()
    };
    free.force = lock_force.clone();
    for k in 0..steps {
        let mut lock = CpuState {
            pos: gpu.pos_aos(),
            speed: gpu.speed_aos(),
            vbo: gpu_vbo
                .as_ref()
                .map(|v| {
                    v.chunks(3)
                        .map(|c| [c[0] as f64, c[1] as f64, c[2] as f64])
                        .collect()
                })
                .unwrap_or_default(),
            step: sim.step,
            contacts: Vec::new(),
            force: lock_force.clone(),
        };
        sim.run(1)?;
        gpu = sim.state.read_soa(ctx)?;
        lock_force = if has_lj {
            soa_to_aos(&sim.state.read_force(ctx)?, gpu.n_atoms)
        } else {
            Vec::new()
        };
        gpu_vbo = if with_mesh {
            Some(sim.state.read_vbo(ctx)?)
        } else {
            None
        };
        let opts = sim.opts.clone();
        let mut other = lock.clone();
        let events = run_twin(&mut lock, &kernels, scene, &opts, 1, Edge::Inside);
        run_twin(&mut free, &kernels, scene, &opts, 1, Edge::AsComputed);
        let mut per_atom = atom_deviations(&gpu, gpu_vbo.as_deref(), &lock, periodic);
        if events.count > 0 {
            // The same step with every edge event decided the other way.
            check.lockstep_edge_events += events.count;
            run_twin(&mut other, &kernels, scene, &opts, 1, Edge::Outside);
            let outside = atom_deviations(&gpu, gpu_vbo.as_deref(), &other, periodic);
            for (d, o) in per_atom.iter_mut().zip(outside) {
                if *d > tol && o <= tol {
                    check.lockstep_ties += 1;
                }
                *d = d.min(o);
            }
            if let Some(kick) = last_kick {
                check.lockstep_ties +=
                    mixed_ties(&gpu, &other, &events.lj, kick, tol, periodic, &mut per_atom);
            }
        }
        let d = per_atom.iter().copied().fold(0.0, f64::max);
        if d > check.lockstep_max {
            check.lockstep_max = d;
            check.lockstep_worst_step = k + 1;
        }
        let fd = deviation(&gpu, gpu_vbo.as_deref(), &free, periodic);
        if !free_left && max_dev(&fd) > tol * (k + 1) as f64 {
            free_left = true;
            check.free_agrees_until = k;
        }
        check.free_final = fd;
        if every > 0 && (k + 1) % every == 0 {
            sample(sim, k + 1)?;
            // The sample recomputed the forces (the same positions: the same forces, up to the
            // order of lj-v2's atomics); the next step's first half kick reads these.
            if has_lj {
                lock_force = soa_to_aos(&sim.state.read_force(ctx)?, gpu.n_atoms);
            }
        }
    }
    check.lockstep_ok = check.lockstep_max <= tol;
    Ok((gpu, check))
}
