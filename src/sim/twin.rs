//! The f64 CPU twin's step: the same kernel sequence as the GPU's, in f64, with the events on
//! a threshold decided as the caller asks.

use super::{
    apply_lj_params, lj_config, ContactScheme, SimOptions, EATING_AMPLITUDE, EATING_PERIOD,
};
use crate::cpu::{self, CpuState, Edge};
use crate::kernels::KernelId;
use crate::kernels::Twin;
use crate::scene::{Boundary, Scene, ATOM_RADIUS};

/// Rounds a constant the way the GPU sees it. The twin takes the same inputs as the kernels,
/// and the uniform parameters are f32: with f64 constants a wall test such as
/// `max_ext - y < radius` can flip on a different step than on the GPU.
pub(super) fn as_gpu(x: f64) -> f64 {
    x as f32 as f64
}

/// The largest coordinate magnitude of a scene (at least 1): the scale of the f32 rounding of
/// its positions, which sets the tolerances and the bands of the edge events.
pub fn coordinate_scale(scene: &Scene) -> f64 {
    scene
        .min_ext
        .iter()
        .chain(&scene.max_ext)
        .fold(1.0f64, |m, x| m.max(x.abs()))
}

/// The events on a threshold (within f32 rounding of it) that the twin met.
#[derive(Clone, Debug, Default)]
pub struct EdgeEvents {
    /// Pairs on the LJ cutoff or at a contact distance of exactly 2r, atoms on a wall band's edge.
    pub count: usize,
    /// The LJ pairs on the cutoff in the last step: (atom, the pair's force on it), twice a pair.
    pub lj: Vec<(u32, [f64; 3])>,
}

/// Advances the CPU twin by `steps` steps of the same kernel sequence, deciding the events on
/// a threshold as `edge` says, and returns the events it met.
pub fn run_twin(
    twin: &mut CpuState,
    kernels: &[KernelId],
    scene: &Scene,
    opts: &SimOptions,
    steps: u32,
    edge: Edge,
) -> EdgeEvents {
    let mut on_edge = EdgeEvents::default();
    let scale = coordinate_scale(scene);
    let capacity = crate::gpu::CONTACT_CAPACITY as usize;
    let mut choice: Vec<u32> = Vec::new();
    let lj = lj_config(scene);
    let mut gp = crate::gpu::GpuParams::default();
    apply_lj_params(&mut gp, scene);
    let (kick, dt) = (gp.kick as f64, gp.dt as f64);
    let periodic = (scene.physics.boundary == Boundary::Periodic).then(|| {
        let lo = scene.min_ext.map(as_gpu);
        (lo, [0, 1, 2].map(|c| gp.box_len_for(scene, c)))
    });
    let min_ext = scene.min_ext.map(as_gpu);
    let max_ext = scene.max_ext.map(as_gpu);
    let radius = as_gpu(ATOM_RADIUS);
    for _ in 0..steps {
        for &k in kernels {
            match k.facts().twin {
                Twin::Gravity => cpu::per_atom::gravity(twin, as_gpu(scene.physics.gravity)),
                Twin::PairSet => {
                    let sets = if twin.n_atoms() > 4096 {
                        cpu::collision::colliding_pairs_grid(&twin.pos, radius)
                    } else {
                        cpu::collision::colliding_pairs(&twin.pos, radius, usize::MAX)
                    };
                    let mut contacts = vec![Vec::new(); twin.n_atoms()];
                    on_edge.count += sets.ambiguous.len();
                    let ambiguous: &[(u32, u32)] = match edge {
                        Edge::AsComputed | Edge::Inside => &sets.ambiguous,
                        Edge::Outside => &[],
                    };
                    for &(i, j) in sets.certain.iter().chain(ambiguous) {
                        contacts[i as usize].push(j);
                        contacts[j as usize].push(i);
                    }
                    for c in &mut contacts {
                        c.sort_unstable();
                        c.truncate(capacity);
                    }
                    twin.contacts = contacts;
                }
                Twin::Freeze => {
                    let flagged: Vec<bool> = std::mem::take(&mut twin.contacts)
                        .iter()
                        .map(|c| !c.is_empty())
                        .collect();
                    cpu::per_atom::freeze(twin, &flagged);
                }
                Twin::ContactSelect => {
                    choice = cpu::elastic::select(twin, &twin.contacts, opts.approach_test)
                }
                Twin::Elastic(method) => match opts.contact_scheme {
                    ContactScheme::Jacobi => {
                        let contacts = std::mem::take(&mut twin.contacts);
                        cpu::elastic::resolve(
                            twin,
                            &contacts,
                            method,
                            opts.approach_test,
                            capacity,
                        );
                    }
                    ContactScheme::Sequential => {
                        let mut contacts = std::mem::take(&mut twin.contacts);
                        cpu::elastic::apply_matched(twin, &mut contacts, &choice, method);
                        twin.contacts = contacts;
                    }
                },
                Twin::Border => {
                    on_edge.count +=
                        cpu::per_atom::border(twin, min_ext, max_ext, radius, scale, edge)
                }
                Twin::UpdatePosition => cpu::per_atom::update_position(twin),
                Twin::MoveVertices => cpu::per_atom::move_vertices(twin),
                Twin::Eating => {
                    cpu::per_atom::eating(twin, as_gpu(EATING_AMPLITUDE), EATING_PERIOD)
                }
                Twin::LjForces => {
                    if let Some(cfg) = &lj {
                        let f = cpu::lj::forces_edge(&twin.pos, cfg, scale, edge);
                        twin.force = f.force;
                        on_edge.count += f.on_edge.len() / 2;
                        on_edge.lj = f.on_edge;
                    }
                }
                Twin::LjKick => cpu::lj::kick(twin, kick),
                Twin::Drift => cpu::lj::drift(twin, dt, periodic),
                Twin::NoStateChange => {}
                Twin::Missing => {
                    unreachable!("{} has no twin (the registry test forbids it)", k.name())
                }
            }
        }
        twin.step += 1;
    }
    on_edge
}
