//! A scene's step pipeline: which kernels its physics needs, in which order, on the GPU and
//! on the CPU twin. A scene runs no kernel it does not need.

use crate::cpu::{self, CpuState, Edge};
use crate::gpu::shader::ShaderChecks;
use crate::gpu::{GpuContext, GpuError, GpuState, SoaState, StateDesc};
use crate::kernels::pipelines::{PipelineKey, Pipelines};
use crate::kernels::KernelId;
use crate::kernels::Twin;
use crate::scene::{Boundary, Integrator, Physics, Response, Scene, ATOM_RADIUS};

mod check;
pub mod thermo;
pub use check::*;
pub use thermo::*;

/// The assignment's eating demo: 0.01 per step along y, direction flips every 9 steps.
pub const EATING_AMPLITUDE: f64 = 0.01;
pub const EATING_PERIOD: u32 = 9;

/// How the contacts of one step are resolved (see `shaders/elastic_common.wgsl`).
#[derive(Clone, Copy, Debug, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum ContactScheme {
    /// Matching rounds of two-body collisions: conserves kinetic energy.
    Sequential,
    /// One pass of simultaneous impulses: cheaper, does not conserve energy in clusters.
    Jacobi,
}

impl std::str::FromStr for ContactScheme {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, String> {
        match s {
            "sequential" => Ok(ContactScheme::Sequential),
            "jacobi" => Ok(ContactScheme::Jacobi),
            _ => Err(format!(
                "unknown contact scheme {s:?}: expected sequential or jacobi"
            )),
        }
    }
}

/// Matching rounds per step of the sequential scheme. A chain of k simultaneous contacts
/// needs up to k rounds; pairs still approaching after the last round wait for the next step.
pub const CONTACT_ROUNDS: u32 = 8;

#[derive(Clone, Debug)]
pub struct SimOptions {
    /// Detection kernel used when the physics has a collision response.
    pub detection: KernelId,
    pub workgroup: u32,
    pub checks: ShaderChecks,
    /// Steps recorded into one submission (ignored, i.e. 1, when a kernel needs the step number).
    pub steps_per_submit: u32,
    pub contact_scheme: ContactScheme,
    pub contact_rounds: u32,
    /// The elastic response's approach test (off only for the sticking study).
    pub approach_test: bool,
    /// The Lennard-Jones force kernel (lj-v1, lj-v1-x2, lj-v2-native, lj-v2-cas, lj-cell or
    /// lj-verlet).
    pub lj_kernel: KernelId,
    /// The skin of lj-verlet's neighbour list, in length units.
    pub verlet_skin: f64,
}

impl Default for SimOptions {
    fn default() -> Self {
        Self {
            detection: KernelId::CollisionV3,
            workgroup: 64,
            checks: ShaderChecks::Checked,
            steps_per_submit: 32,
            contact_scheme: ContactScheme::Sequential,
            contact_rounds: CONTACT_ROUNDS,
            approach_test: true,
            lj_kernel: KernelId::LjV1,
            verlet_skin: crate::grid::verlet::DEFAULT_SKIN,
        }
    }
}

#[derive(Debug, thiserror::Error)]
pub enum SimError {
    #[error(transparent)]
    Gpu(#[from] GpuError),
    #[error("scene {scene}: {message}")]
    Unsupported { scene: String, message: String },
}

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

fn needs_mesh(kernels: &[KernelId]) -> bool {
    kernels
        .iter()
        .any(|k| matches!(k, KernelId::MoveVertices | KernelId::Eating))
}

/// `--kernels auto`: all pairs or the grid, by the cost model of `grid::CrossoverModel`
/// (measured on lavapipe for CPU adapters, a first guess for GPUs that the sweep calibrates).
/// Returns the detection kernel (collisions) or force kernel (LJ with a cutoff) and the reason.
pub fn choose_auto(scene: &Scene, device_type: &str) -> (KernelId, KernelId, String) {
    let model = if device_type == "Cpu" {
        crate::grid::CrossoverModel::LAVAPIPE
    } else {
        crate::grid::CrossoverModel::GPU
    };
    let n = scene.n_atoms();
    let volume: f64 = (0..3)
        .map(|c| scene.max_ext[c] - scene.min_ext[c])
        .product();
    let density = n as f64 / volume.max(f64::MIN_POSITIVE);
    let pick = |range: f64, all: KernelId, grid: KernelId| {
        let cand = crate::grid::CrossoverModel::candidates(density, range);
        let g = model.recommended(n, density, range);
        let k = if g { grid } else { all };
        (
            k,
            format!(
                "N = {n}, density {density:.3}, range {range:.3}: about {cand:.1} grid candidates per atom against {:.0} all-pairs tests, model {:?} ({} device) -> {}",
                n as f64 / 2.0,
                model,
                device_type,
                k.name()
            ),
        )
    };
    let (detection, why_d) = pick(
        2.0 * ATOM_RADIUS,
        KernelId::CollisionV3,
        KernelId::CollisionGrid,
    );
    let (force, why_f) = match scene.physics.lj.and_then(|l| l.cutoff) {
        Some(rc) => pick(rc, KernelId::LjV1x2, KernelId::LjCell),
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

/// Initial f32 state of a scene and the f64 twin state built from the *same* f32 values, so
/// that twin comparisons measure arithmetic, not input rounding.
pub fn initial_states(scene: &Scene, with_mesh: bool) -> (SoaState, CpuState) {
    let soa = SoaState::from_aos(&scene.pos, &scene.speed);
    let pos = soa.pos_aos();
    let speed = soa.speed_aos();
    let twin = if with_mesh {
        CpuState::with_mesh(pos, speed, ATOM_RADIUS)
    } else {
        CpuState::without_mesh(pos, speed)
    };
    (soa, twin)
}

pub struct Simulation<'a> {
    ctx: &'a GpuContext,
    pub state: GpuState,
    pub kernels: Vec<KernelId>,
    pipelines: Pipelines,
    pub opts: SimOptions,
    pub step: u32,
    /// `kernels::options` bits for the LJ kernels and the drift (cutoff, periodic, ...).
    pub lj_options: u32,
    physics: Physics,
}

/// Sets the LJ and integrator parameters of a scene on the GPU parameters and returns the
/// compile-time option bits its kernels need.
pub fn apply_lj_params(p: &mut crate::gpu::GpuParams, scene: &Scene) -> u32 {
    use crate::gpu::shader::options;
    let mut bits = 0;
    if scene.physics.boundary == Boundary::Periodic {
        bits |= options::PERIODIC;
    }
    if let Some(lj) = scene.physics.lj {
        p.lj_sigma2 = (lj.sigma * lj.sigma) as f32;
        p.lj_eps24 = (24.0 * lj.epsilon) as f32;
        p.lj_eps4 = (4.0 * lj.epsilon) as f32;
        if let Some(rc) = lj.cutoff {
            p.lj_rc2 = (rc * rc) as f32;
            bits |= options::CUTOFF;
            if lj.shift {
                // E(rc) / (4 eps), in the kernels' units, from the f32 constants they use.
                let s6 = (p.lj_sigma2 as f64 / p.lj_rc2 as f64).powi(3);
                p.lj_eshift = if lj.attraction_only {
                    -s6
                } else {
                    s6 * (s6 - 1.0)
                } as f32;
            }
        }
        if lj.attraction_only {
            bits |= options::ATTRACTION_ONLY;
        }
        match scene.physics.integrator {
            Integrator::VelocityVerlet => {
                p.dt = scene.physics.dt as f32;
                p.kick = (0.5 * scene.physics.dt / lj.mass) as f32;
            }
            Integrator::Assignment => {
                p.dt = 1.0;
                p.kick = scene.physics.force_k as f32;
            }
        }
    }
    bits
}

/// The twin's view of a scene's LJ parameters, with the constants rounded as the GPU sees them.
pub fn lj_config(scene: &Scene) -> Option<cpu::lj::LjConfig> {
    let lj = scene.physics.lj?;
    let periodic = (scene.physics.boundary == Boundary::Periodic)
        .then(|| [0, 1, 2].map(|c| as_gpu(as_gpu(scene.max_ext[c]) - as_gpu(scene.min_ext[c]))));
    Some(cpu::lj::LjConfig {
        sigma: as_gpu(lj.sigma * lj.sigma).sqrt(),
        epsilon: lj.epsilon,
        cutoff: lj.cutoff,
        attraction_only: lj.attraction_only,
        shift: lj.shift,
        periodic,
    })
}

impl<'a> Simulation<'a> {
    pub fn new(ctx: &'a GpuContext, scene: &Scene, opts: SimOptions) -> Result<Self, SimError> {
        let kernels = plan_with(&scene.physics, &opts, &scene.name)?;
        let (soa, _) = initial_states(scene, false);
        let n = scene.n_atoms();
        let state = GpuState::new(
            ctx,
            &soa,
            &StateDesc {
                min_ext: scene.min_ext,
                max_ext: scene.max_ext,
                radius: ATOM_RADIUS,
                gravity: scene.physics.gravity,
                with_mesh: needs_mesh(&kernels),
                pair_capacity: (4 * n).max(1024) as u32,
                eating_amplitude: EATING_AMPLITUDE,
                eating_period: EATING_PERIOD,
                scratch_bytes: 0,
            },
        )?;
        let mut state = state;
        state.params.approach_test = opts.approach_test as u32;
        state.params.contact_scheme = match opts.contact_scheme {
            ContactScheme::Sequential => 0,
            ContactScheme::Jacobi => 1,
        };
        let mut lj_options = apply_lj_params(&mut state.params, scene);
        // A deliberately wrong force kernel, for the test that the check catches one.
        let wrong = crate::fault::lj_epsilon_factor();
        state.params.lj_eps24 *= wrong;
        state.params.lj_eps4 *= wrong;
        if kernels
            .iter()
            .any(|k| matches!(k, KernelId::ElasticRotation | KernelId::ElasticProjection))
        {
            lj_options |= crate::gpu::shader::options::CONTACTS;
        }
        let mut sim = Self {
            ctx,
            state,
            kernels,
            pipelines: Pipelines::new(),
            opts,
            step: 0,
            lj_options,
            physics: scene.physics,
        };
        sim.pipelines.set_verlet_skin(sim.opts.verlet_skin);
        // Compile everything up front so that errors surface before the first step.
        for &k in &sim.kernels.clone() {
            let key = sim.key(k);
            sim.pipelines.prepare(ctx, &sim.state, key)?;
        }
        // Velocity Verlet starts with a half kick, which needs the forces of the initial state.
        if scene.physics.lj.is_some() && scene.physics.integrator == Integrator::VelocityVerlet {
            sim.run_kernels(&[sim.opts.lj_kernel])?;
        }
        Ok(sim)
    }

    fn key(&self, kernel: KernelId) -> PipelineKey {
        let checks = if kernel.allows_unchecked() {
            self.opts.checks
        } else {
            ShaderChecks::Checked
        };
        let mut key = PipelineKey::new(kernel, self.opts.workgroup, checks);
        let declared = kernel.overrides().iter().fold(0, |m, (_, bit)| m | bit);
        key.options = self.lj_options & declared;
        if kernel == KernelId::EnergyReduce {
            key.workgroup = crate::gpu::ENERGY_WG;
        }
        key
    }

    /// The counters of the Verlet list (None unless the plan runs lj-verlet), after a check that
    /// no build lost pairs: a full cell or list is an error naming the limit.
    pub fn verlet_stats(&self) -> Result<Option<crate::grid::verlet::VerletStats>, SimError> {
        if !self.kernels.contains(&KernelId::LjVerlet) {
            return Ok(None);
        }
        let all = self.pipelines.verlet_stats(self.ctx)?;
        let Some(first) = all.first().copied() else {
            return Ok(None);
        };
        for s in &all {
            s.check()?;
        }
        Ok(Some(first))
    }

    /// Kinetic and potential energy of the current state, reduced on the GPU (per-workgroup
    /// sums) and added in f64 on the host. Kinetic energy is m |v|^2 / 2 with m = 1 for
    /// velocity Verlet and m = 1 / k for the assignment's integrator (speed += F k per step
    /// is an acceleration F / m with m = 1 / k and dt = 1). Returns (kinetic, potential).
    pub fn energy(&mut self) -> Result<(f64, f64), SimError> {
        let mut kernels = Vec::new();
        let saved = self.lj_options;
        if self.physics.lj.is_some() {
            self.lj_options |= crate::gpu::shader::options::ENERGY;
            kernels.push(self.opts.lj_kernel);
        }
        kernels.push(KernelId::EnergyReduce);
        if self.physics.lj.is_none() {
            // No potential: clear per-atom energies so only kinetic energy is summed.
            let mut enc = self.ctx.device.create_command_encoder(&Default::default());
            enc.clear_buffer(&self.state.epot, 0, None);
            self.ctx.queue.submit([enc.finish()]);
        }
        let r = self.run_kernels(&kernels);
        self.lj_options = saved;
        r?;
        let (ke, pe) = self.state.read_energy(self.ctx)?;
        let mass = match (self.physics.lj, self.physics.integrator) {
            (Some(_), Integrator::Assignment) => 1.0 / self.physics.force_k,
            (Some(lj), Integrator::VelocityVerlet) => lj.mass,
            (None, _) => 1.0,
        };
        Ok((ke * mass, pe))
    }

    /// Runs the given kernels once, in order, in one submission, and waits (for tests and
    /// studies that look between kernels). The step counter is not advanced.
    pub fn run_kernels(&mut self, kernels: &[KernelId]) -> Result<(), SimError> {
        self.state
            .set_params(self.ctx, self.opts.workgroup, self.step);
        let mut encoder = self
            .ctx
            .device
            .create_command_encoder(&wgpu::CommandEncoderDescriptor {
                label: Some("atoms:kernels"),
            });
        self.encode_kernels(&mut encoder, kernels)?;
        self.ctx.queue.submit([encoder.finish()]);
        self.ctx.wait()?;
        Ok(())
    }

    /// Records `kernels` in order, each detection after clearing its flags and counters.
    fn encode_kernels(
        &mut self,
        encoder: &mut wgpu::CommandEncoder,
        kernels: &[KernelId],
    ) -> Result<(), SimError> {
        for &k in kernels {
            if k.is_detection() {
                self.state.encode_clear_detection(encoder);
            }
            let key = self.key(k);
            self.pipelines
                .encode(self.ctx, encoder, &self.state, key, None)?;
        }
        Ok(())
    }

    /// Advances `steps` steps on the GPU.
    pub fn run(&mut self, steps: u32) -> Result<(), SimError> {
        let needs_step = self.kernels.contains(&KernelId::Eating);
        let batch = if needs_step {
            1
        } else {
            self.opts.steps_per_submit.max(1)
        };
        let plan = self.kernels.clone();
        let mut done = 0;
        while done < steps {
            let this = batch.min(steps - done);
            self.state
                .set_params(self.ctx, self.opts.workgroup, self.step);
            let mut encoder =
                self.ctx
                    .device
                    .create_command_encoder(&wgpu::CommandEncoderDescriptor {
                        label: Some("atoms:steps"),
                    });
            for _ in 0..this {
                self.encode_kernels(&mut encoder, &plan)?;
            }
            self.ctx.queue.submit([encoder.finish()]);
            done += this;
            self.step += this;
        }
        Ok(())
    }
}

/// Rounds a constant the way the GPU sees it. The twin takes the same inputs as the kernels,
/// and the uniform parameters are f32: with f64 constants a wall test such as
/// `max_ext - y < radius` can flip on a different step than on the GPU.
fn as_gpu(x: f64) -> f64 {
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

/// SoA f32 (ROUND(N) blocks) to AoS f64.
pub fn soa_to_aos(v: &[f32], n: usize) -> Vec<[f64; 3]> {
    let r = crate::gpu::round_n(n);
    (0..n)
        .map(|i| [v[i] as f64, v[i + r] as f64, v[i + 2 * r] as f64])
        .collect()
}

/// A state summary printed and recorded by `run`.
#[derive(Clone, Debug, serde::Serialize, serde::Deserialize, PartialEq)]
pub struct Summary {
    pub n_atoms: usize,
    pub step: u32,
    /// FNV-1a 64 over the f32 bits of the N positions then the N speeds, x/y/z blocks in order.
    pub checksum: String,
    /// Sum of |v|^2 / 2 with unit masses, in (length/step)^2.
    pub kinetic_energy: f64,
    pub momentum: [f64; 3],
    pub bbox_min: [f64; 3],
    pub bbox_max: [f64; 3],
    pub non_finite: usize,
}

pub fn summarize(soa: &SoaState, step: u32) -> Summary {
    let n = soa.n_atoms;
    let r = crate::gpu::round_n(n);
    let mut hash: u64 = 0xcbf29ce484222325;
    for buf in [&soa.pos, &soa.speed] {
        for c in 0..3 {
            for x in &buf[c * r..c * r + n] {
                for b in x.to_bits().to_le_bytes() {
                    hash ^= b as u64;
                    hash = hash.wrapping_mul(0x100000001b3);
                }
            }
        }
    }
    let mut ke = 0.0;
    let mut mom = [0.0; 3];
    let mut lo = [f64::INFINITY; 3];
    let mut hi = [f64::NEG_INFINITY; 3];
    let mut non_finite = 0;
    for i in 0..n {
        let p = soa.pos_of(i);
        let v = soa.speed_of(i);
        if p.iter().chain(&v).any(|x| !x.is_finite()) {
            non_finite += 1;
        }
        for c in 0..3 {
            let vc = v[c] as f64;
            ke += 0.5 * vc * vc;
            mom[c] += vc;
            lo[c] = lo[c].min(p[c] as f64);
            hi[c] = hi[c].max(p[c] as f64);
        }
    }
    Summary {
        n_atoms: n,
        step,
        checksum: format!("{hash:016x}"),
        kinetic_energy: ke,
        momentum: mom,
        bbox_min: lo,
        bbox_max: hi,
        non_finite,
    }
}
