//! Lennard-Jones: every force variant against the f64 all-pairs twin (named tolerance), the
//! GPU energy reduction, the integrators in lockstep with the twin, and energy conservation
//! of velocity Verlet on the benchmark liquid.

use atoms_bench::cpu::lj::{force_errors, forces};
use atoms_bench::gpu::shader::options;
use atoms_bench::gpu::shader::ShaderChecks;
use atoms_bench::gpu::{GpuState, StateDesc};
use atoms_bench::kernels::pipelines::{dispatch_once, DeviceState, PipelineKey, Pipelines};
use atoms_bench::kernels::KernelId;
use atoms_bench::scene::{self, LjParams, Scene};
use atoms_bench::sim::{self, SimOptions, Simulation};

use crate::{gpu, gpu_lock};

/// Named tolerance: relative L2 error of f32 all-pairs force sums at N <= 600 against f64.
/// Each force sums a few hundred terms of mixed sign; 1e-5 is about 100 f32 ulps.
const REL_L2_SMALL_N: f64 = 1e-5;

const FORCE_KERNELS: [KernelId; 4] = [
    KernelId::LjV1,
    KernelId::LjV1x2,
    KernelId::LjV2Native,
    KernelId::LjV2Cas,
];

fn with_lj(spec: &str, lj: LjParams) -> Scene {
    let mut s = scene::load(spec, 2).unwrap();
    let mut p = s.physics;
    p.lj = Some(lj);
    s.set_physics(p);
    s
}

/// Forces of one kernel call (first) and of the twin (second) on the same f32 positions.
type ForcePair = (Vec<[f64; 3]>, Vec<[f64; 3]>);

fn gpu_and_twin(s: &Scene, kernel: KernelId, wg: u32) -> Option<ForcePair> {
    let ctx = gpu()?;
    let _g = gpu_lock();
    if kernel == KernelId::LjV2Native && !ctx.caps.f32_atomics {
        eprintln!("SKIPPED lj-v2-native: the adapter has no SHADER_FLOAT32_ATOMIC");
        return None;
    }
    let (soa, _) = sim::initial_states(s, false);
    let desc = StateDesc::plain(s.min_ext, s.max_ext, 0.2, 64);
    let mut state = DeviceState::new(GpuState::new(ctx, &soa, &desc).unwrap());
    let bits = sim::apply_lj_params(&mut state.params, s);
    let mut key = PipelineKey::new(kernel, wg, ShaderChecks::Checked);
    key.options = bits & (options::CUTOFF | options::PERIODIC | options::ATTRACTION_ONLY);
    dispatch_once(ctx, &mut Pipelines::new(), &mut state, key).unwrap();
    let gpu_f = sim::soa_to_aos(&state.read_force(ctx).unwrap(), soa.n_atoms);
    let (twin, _) = forces(&soa.pos_aos(), &sim::lj_config(s).unwrap(), usize::MAX);
    Some((gpu_f, twin))
}

fn assert_forces_agree(s: &Scene, what: &str) {
    for k in FORCE_KERNELS {
        for wg in [32, 64] {
            let Some((g, t)) = gpu_and_twin(s, k, wg) else {
                continue;
            };
            let (rel, max) = force_errors(&g, &t);
            assert!(
                rel <= REL_L2_SMALL_N,
                "{what}, {} wg {wg}: relative L2 error {rel:.3e} (largest {max:.3e})",
                k.name()
            );
        }
    }
}

#[test]
fn all_pairs_forces_match_the_twin_in_open_space() {
    // 343 atoms (not a multiple of any tile size) on a jittered grid.
    let s = with_lj(
        "gas:n=343",
        LjParams {
            sigma: 0.42,
            epsilon: 1.0,
            cutoff: None,
            attraction_only: false,
            shift: false,
            mass: 1.0,
        },
    );
    assert_forces_agree(&s, "gas, no cutoff");
}

#[test]
fn forces_with_a_cutoff_and_attraction_only_match_the_twin() {
    let s = with_lj(
        "gas:n=300",
        LjParams {
            sigma: 0.42,
            epsilon: 1.0,
            cutoff: Some(1.5),
            attraction_only: false,
            shift: false,
            mass: 1.0,
        },
    );
    assert_forces_agree(&s, "gas, cutoff 1.5");
    let s = with_lj(
        "gas:n=300",
        LjParams {
            sigma: 0.42,
            epsilon: 1.0,
            cutoff: None,
            attraction_only: true,
            shift: false,
            mass: 1.0,
        },
    );
    assert_forces_agree(&s, "gas, attraction only");
}

#[test]
fn periodic_liquid_forces_match_the_twin() {
    // The generator's perfect lattice has zero net forces, where a relative error means
    // nothing: jitter it (deterministically) first, and move some atoms across the boundary.
    let mut s = scene::load("lj-liquid:n=500", 1).unwrap();
    let mut rng = scene::SplitMix64::new(9);
    let len = s.max_ext[0] - s.min_ext[0];
    for p in &mut s.pos {
        for c in p.iter_mut() {
            *c = (*c + rng.uniform(-0.08, 0.08)).rem_euclid(len);
        }
    }
    assert_forces_agree(&s, "lj-liquid");
}

#[test]
fn gpu_energy_reduction_matches_the_host_sums() {
    let Some(ctx) = gpu() else { return };
    let _g = gpu_lock();
    let mut shifted_by = Vec::new();
    // The plain truncation and the truncated-and-shifted potential (pair_modify shift yes).
    for spec in ["lj-liquid:n=500", "lj-liquid:n=500,shift=on"] {
        let s = scene::load(spec, 1).unwrap();
        let mut simulation = Simulation::new(ctx, &s, SimOptions::default()).unwrap();
        let (ke, pe) = simulation.energy().unwrap();
        let soa = simulation.state.read_soa(ctx).unwrap();
        let ke_host = sim::summarize(&soa, 0).kinetic_energy;
        let (_, epot) = forces(&soa.pos_aos(), &sim::lj_config(&s).unwrap(), usize::MAX);
        let pe_host: f64 = epot.iter().sum();
        assert!(
            ((ke - ke_host) / ke_host).abs() < 1e-6,
            "{spec}: kinetic {ke} vs {ke_host}"
        );
        assert!(
            ((pe - pe_host) / pe_host).abs() < 1e-5,
            "{spec}: potential {pe} vs {pe_host}"
        );
        shifted_by.push(pe);
    }
    // Shifting raises every pair inside the cutoff by -E(rc) > 0 and changes nothing else.
    assert!(shifted_by[1] > shifted_by[0] + 1.0, "{shifted_by:?}");
}

#[test]
fn integrators_agree_with_the_twin_in_lockstep() {
    for (kernel, integrator) in [
        (KernelId::LjV1, scene::Integrator::VelocityVerlet),
        (KernelId::LjV2Cas, scene::Integrator::VelocityVerlet),
        (KernelId::LjV1, scene::Integrator::Assignment),
    ] {
        let Some(ctx) = gpu() else { return };
        let _g = gpu_lock();
        let mut s = scene::load("lj-liquid:n=256", 1).unwrap();
        if integrator == scene::Integrator::Assignment {
            // Speeds per step and k = dt^2 / m: the assignment's update is symplectic Euler.
            let dt = s.physics.dt;
            for v in &mut s.speed {
                *v = v.map(|x| x * dt);
            }
            let mut p = s.physics;
            p.integrator = integrator;
            p.force_k = dt * dt;
            p.dt = 1.0;
            s.set_physics(p);
        }
        let opts = SimOptions {
            lj_kernel: kernel,
            ..SimOptions::default()
        };
        let mut simulation = Simulation::new(ctx, &s, opts).unwrap();
        let (_, c) = sim::run_checked(ctx, &mut simulation, &s, 20).unwrap();
        assert!(
            c.lockstep_ok,
            "{} {integrator}: lockstep {:.3e} > {:.3e}",
            kernel.name(),
            c.lockstep_max,
            c.lockstep_tolerance
        );
    }
}

/// Velocity Verlet on the benchmark liquid (in.lj: rho 0.8442, T 1.44, rc 2.5, dt 0.005) over
/// 2 tau. The potential is truncated, not shifted, so energy jumps a little whenever a pair
/// crosses the cutoff; measured on lavapipe at N = 500: |dE/E| <= 2.1e-3 over 1000 steps.
#[test]
fn velocity_verlet_conserves_energy_on_the_benchmark_liquid() {
    let Some(ctx) = gpu() else { return };
    let _g = gpu_lock();
    let s = scene::load("lj-liquid:n=500", 1).unwrap();
    let mut simulation = Simulation::new(ctx, &s, SimOptions::default()).unwrap();
    let (k0, p0) = simulation.energy().unwrap();
    let e0 = k0 + p0;
    let mut worst: f64 = 0.0;
    for _ in 0..8 {
        simulation.run(50).unwrap();
        let (k, p) = simulation.energy().unwrap();
        worst = worst.max(((k + p - e0) / e0).abs());
    }
    println!("velocity Verlet, lj-liquid n=500, 400 steps: largest |dE/E| = {worst:.3e}");
    assert!(worst < 5e-3, "energy drift {worst:e}");
    assert!(
        worst > 0.0,
        "the energy must be measured, not constant by construction"
    );
}

/// `run` fuses the steps of lj-cell (each step but a call's last is the one pass lj-cell +
/// KICK_DRIFT) and of lj-verlet (each step but a call's first is lj-verlet alone, its check
/// pass doing the kicks and the drift) and leaves the state between calls that of the plan run
/// kernel by kernel, bit for bit. The liquid's list is rebuilt within the calls (skin 0.1).
#[test]
fn fused_steps_leave_the_state_of_the_unfused_plan() {
    let Some(ctx) = gpu() else { return };
    let _g = gpu_lock();
    let s = scene::load("lj-liquid:n=500", 2).unwrap();
    let bits = |v: &[f32]| v.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
    for kernel in [KernelId::LjCell, KernelId::LjVerlet] {
        let mut ends = Vec::new();
        for fuse_steps in [true, false] {
            let opts = SimOptions {
                lj_kernel: kernel,
                fuse_steps,
                verlet_skin: 0.1,
                ..SimOptions::default()
            };
            let mut simulation = Simulation::new(ctx, &s, opts).unwrap();
            assert_eq!(simulation.fused_force(), fuse_steps.then_some(kernel));
            let mut energies = Vec::new();
            for steps in [1, 7, 40] {
                simulation.run(steps).unwrap();
                energies.push(simulation.energy().unwrap());
            }
            let fused = if fuse_steps { 6 + 39 } else { 0 };
            assert_eq!(
                simulation.fused_steps, fused,
                "{kernel:?}, fuse_steps {fuse_steps}"
            );
            if kernel == KernelId::LjVerlet {
                let stats = simulation.state.verlet_stats(ctx).unwrap();
                assert!(stats[0].builds > 3, "the list is rebuilt: {stats:?}");
            }
            let soa = simulation.state.read_soa(ctx).unwrap();
            ends.push((bits(&soa.pos), bits(&soa.speed), energies));
        }
        assert_eq!(ends[0].0, ends[1].0, "{kernel:?}: positions after 48 steps");
        assert_eq!(ends[0].1, ends[1].1, "{kernel:?}: speeds after 48 steps");
        assert_eq!(
            ends[0].2, ends[1].2,
            "{kernel:?}: energies between the calls"
        );
    }
}
