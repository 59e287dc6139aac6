//! A scene's step pipeline: which kernels its physics needs, in which order, on the GPU and
//! on the CPU twin. A scene runs no kernel it does not need.

use crate::cpu::{self, CpuState};
use crate::gpu::shader::ShaderChecks;
use crate::gpu::{GpuContext, GpuError, GpuState, SoaState, StateDesc};
use crate::kernels::pipelines::{DeviceState, PipelineKey, Pipelines};
use crate::kernels::KernelId;
use crate::scene::{Boundary, Integrator, Physics, Scene, ATOM_RADIUS};

mod check;
mod plan;
pub mod thermo;
mod twin;
pub use check::*;
pub use plan::*;
pub use thermo::*;
pub use twin::*;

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
    /// Fuse the end of each velocity-Verlet step with the start of the next into the force
    /// kernel where it can (lj-cell and lj-verlet in a periodic box: see
    /// [`Simulation::fused_force`]).
    pub fuse_steps: bool,
    /// Detection counts and lists its pairs (`GpuState::read_pairs`), as the studies need;
    /// `run`, which never reads them, turns it off (NO_PAIR_LIST).
    pub pair_list: bool,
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
            fuse_steps: true,
            pair_list: true,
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
    pub state: DeviceState,
    pub kernels: Vec<KernelId>,
    /// The pipelines of the plan, compiled up front; drivers that time the plan's kernels
    /// reuse them.
    pub(crate) pipelines: Pipelines,
    pub opts: SimOptions,
    pub step: u32,
    /// `kernels::options` bits for the LJ kernels and the drift (cutoff, periodic, ...).
    pub lj_options: u32,
    /// Steps that `run` has taken as one fused pass (see [`Simulation::fused_force`]).
    pub fused_steps: u64,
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
        let contact_lists = kernels.iter().any(|k| k.reads_contact_lists());
        let state = GpuState::new(
            ctx,
            &soa,
            &StateDesc {
                min_ext: scene.min_ext,
                max_ext: scene.max_ext,
                radius: ATOM_RADIUS,
                gravity: scene.physics.gravity,
                with_mesh: needs_mesh(&kernels),
                contact_lists,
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
        if contact_lists {
            lj_options |= crate::gpu::shader::options::CONTACTS;
        }
        if !opts.pair_list {
            lj_options |= crate::gpu::shader::options::NO_PAIR_LIST;
        }
        let mut sim = Self {
            ctx,
            state: DeviceState::with_verlet_skin(state, opts.verlet_skin),
            kernels,
            pipelines: Pipelines::new(),
            opts,
            step: 0,
            lj_options,
            fused_steps: 0,
            physics: scene.physics,
        };
        // Compile everything up front so that errors surface before the first step.
        for &k in &sim.kernels.clone() {
            let key = sim.key(k);
            sim.pipelines.prepare(ctx, &mut sim.state, key)?;
        }
        if let Some(f) = sim.fused_force() {
            let mut key = sim.key(f);
            key.options |= crate::gpu::shader::options::KICK_DRIFT;
            sim.pipelines.prepare(ctx, &mut sim.state, key)?;
        }
        // Velocity Verlet starts with a half kick, which needs the forces of the initial state.
        if scene.physics.lj.is_some() && scene.physics.integrator == Integrator::VelocityVerlet {
            sim.run_kernels(&[sim.opts.lj_kernel])?;
        }
        Ok(sim)
    }

    pub(crate) fn key(&self, kernel: KernelId) -> PipelineKey {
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
        let all = self.state.verlet_stats(self.ctx)?;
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
        let plan: Vec<PipelineKey> = kernels.iter().map(|&k| self.key(k)).collect();
        self.pipelines
            .encode_plan(self.ctx, encoder, &mut self.state, &plan, None)?;
        Ok(())
    }

    /// The force kernel of a velocity-Verlet step that `run` fuses, if any: the plan must be
    /// [lj-kick, drift, F, lj-kick] with an F that takes KICK_DRIFT (lj-cell, lj-verlet).
    /// - lj-cell: every step of a `run` call but the last is the one pass F + KICK_DRIFT, which
    ///   ends the step with the second half kick and starts the next with its half kick and
    ///   drift; the call opens with lj-kick and drift and closes with F and lj-kick.
    /// - lj-verlet reads the positions it would move, so its check pass does the kicks and the
    ///   drift before the forces: the call opens with lj-kick, drift and F, every later step is
    ///   F + KICK_DRIFT alone, and the call closes with lj-kick.
    ///
    /// Either way the state between calls is that of the unfused plan, with the same arithmetic
    /// on every atom, and all steps of a call but one are fused.
    pub fn fused_force(&self) -> Option<KernelId> {
        use crate::gpu::shader::options::KICK_DRIFT;
        match *self.kernels.as_slice() {
            [KernelId::LjKick, KernelId::Drift, f, KernelId::LjKick]
                if self.opts.fuse_steps && f.overrides().iter().any(|&(_, b)| b == KICK_DRIFT) =>
            {
                Some(f)
            }
            _ => None,
        }
    }

    /// The kernels of step `i` of a `run` call of `steps` steps: the plan, or its fused form.
    fn step_keys(&self, fused: Option<KernelId>, i: u32, steps: u32) -> Vec<PipelineKey> {
        let Some(f) = fused else {
            return self.kernels.iter().map(|&k| self.key(k)).collect();
        };
        let mut keys = Vec::with_capacity(4);
        let mut force = self.key(f);
        if f.is_verlet() {
            if i == 0 {
                keys.extend([self.key(KernelId::LjKick), self.key(KernelId::Drift)]);
            } else {
                force.options |= crate::gpu::shader::options::KICK_DRIFT;
            }
            keys.push(force);
            if i + 1 == steps {
                keys.push(self.key(KernelId::LjKick));
            }
            return keys;
        }
        if i == 0 {
            keys.extend([self.key(KernelId::LjKick), self.key(KernelId::Drift)]);
        }
        if i + 1 == steps {
            keys.extend([force, self.key(KernelId::LjKick)]);
        } else {
            force.options |= crate::gpu::shader::options::KICK_DRIFT;
            keys.push(force);
        }
        keys
    }

    /// Advances `steps` steps on the GPU.
    pub fn run(&mut self, steps: u32) -> Result<(), SimError> {
        let needs_step = self.kernels.contains(&KernelId::Eating);
        let batch = if needs_step {
            1
        } else {
            self.opts.steps_per_submit.max(1)
        };
        let fused = self.fused_force();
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
            for i in done..done + this {
                let keys = self.step_keys(fused, i, steps);
                self.pipelines
                    .encode_plan(self.ctx, &mut encoder, &mut self.state, &keys, None)?;
                // One step of each call is unfused: lj-cell's last, lj-verlet's first.
                self.fused_steps += (fused.is_some() && i + 1 < steps) as u64;
            }
            self.ctx.queue.submit([encoder.finish()]);
            done += this;
            self.step += this;
        }
        Ok(())
    }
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
