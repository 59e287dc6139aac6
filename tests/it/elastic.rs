//! Elastic collisions: contract tests of the real kernels on hand-made pairs, and the scene
//! outcomes of section 6 (bounce, collide, plan, default) on the GPU.

use atoms_bench::gpu::SoaState;
use atoms_bench::scene::{self, Response, Scene};
use atoms_bench::sim::{self, ContactScheme, SimOptions, Simulation};

use crate::{gpu, gpu_lock};

/// A scene in a large box from `x y z vx vy vz` lines, with the given response.
fn scene_of(atoms: &[[f64; 6]], response: Response) -> Scene {
    let mut text = format!("{}\n0 20 0 20 0 20\n1\n", atoms.len());
    for a in atoms {
        text.push_str(&format!(
            "{} {} {} {} {} {}\n",
            a[0], a[1], a[2], a[3], a[4], a[5]
        ));
    }
    let mut s = scene::parse_conf(&text, "test.conf", 1).unwrap();
    let mut p = s.physics;
    p.response = response;
    p.move_vertices = false;
    s.set_physics(p);
    s
}

fn run(s: &Scene, opts: SimOptions, steps: u32) -> Option<SoaState> {
    let ctx = gpu()?;
    let _g = gpu_lock();
    let mut simulation = Simulation::new(ctx, s, opts).unwrap();
    simulation.run(steps).unwrap();
    Some(simulation.state.read_soa(ctx).unwrap())
}

fn energy_momentum(s: &SoaState) -> (f64, [f64; 3]) {
    let sum = sim::summarize(s, 0);
    (sum.kinetic_energy, sum.momentum)
}

#[test]
fn head_on_pair_exchanges_speeds_exactly_with_both_methods_and_schemes() {
    for response in [Response::ElasticRotation, Response::ElasticProjection] {
        for scheme in [ContactScheme::Sequential, ContactScheme::Jacobi] {
            // 0.35 apart: colliding, approaching.
            let s = scene_of(
                &[
                    [5.0, 5.0, 5.0, 0.0625, 0.0, 0.0],
                    [5.35, 5.0, 5.0, 0.0, 0.0, 0.0],
                ],
                response,
            );
            let opts = SimOptions {
                contact_scheme: scheme,
                ..SimOptions::default()
            };
            let Some(out) = run(&s, opts, 1) else { return };
            assert_eq!(out.speed_of(0), [0.0, 0.0, 0.0], "{response} {scheme:?}");
            assert_eq!(out.speed_of(1), [0.0625, 0.0, 0.0], "{response} {scheme:?}");
        }
    }
}

#[test]
fn overlapping_pair_that_recedes_does_not_respond() {
    let s = scene_of(
        &[
            [5.0, 5.0, 5.0, -0.01, 0.0, 0.0],
            [5.3, 5.0, 5.0, 0.01, 0.0, 0.0],
        ],
        Response::ElasticRotation,
    );
    let Some(out) = run(&s, SimOptions::default(), 1) else {
        return;
    };
    assert_eq!(out.speed_of(0), [-0.01f64 as f32, 0.0, 0.0]);
    assert_eq!(out.speed_of(1), [0.01f64 as f32, 0.0, 0.0]);
}

/// Without the approach test an overlapping pair exchanges every step and stays stuck
/// together; with it, the pair separates after one exchange.
#[test]
fn approach_test_prevents_sticking() {
    // Deep overlap, slow approach: one exchange reverses the relative speed.
    let s = scene_of(
        &[
            [5.0, 5.0, 5.0, 0.005, 0.0, 0.0],
            [5.1, 5.0, 5.0, -0.005, 0.0, 0.0],
        ],
        Response::ElasticProjection,
    );
    let dist = |o: &SoaState| (o.pos_of(1)[0] - o.pos_of(0)[0]) as f64;
    let Some(with) = run(&s, SimOptions::default(), 60) else {
        return;
    };
    let without = run(
        &s,
        SimOptions {
            approach_test: false,
            ..SimOptions::default()
        },
        60,
    )
    .unwrap();
    assert!(
        dist(&with) > 0.4,
        "with the approach test the pair separates: distance {}",
        dist(&with)
    );
    assert!(
        dist(&without) < 0.4,
        "without it the pair stays overlapping: distance {}",
        dist(&without)
    );
}

#[test]
fn bounce_leaves_a_moving_at_minus_0_05_and_b_at_rest() {
    let s = scene::load("bounce", 1).unwrap();
    // Contact at step 33; A reaches the far wall only at step ~83.
    let Some(out) = run(&s, SimOptions::default(), 60) else {
        return;
    };
    assert_eq!(
        out.speed_of(0),
        [(-0.05f64) as f32, 0.0, 0.0],
        "A after the impact"
    );
    assert_eq!(out.speed_of(1), [0.0, 0.0, 0.0], "B after the impact");
}

#[test]
fn collide_conserves_momentum_and_energy_to_1e_6() {
    let s = scene::load("collide", 1).unwrap();
    if gpu().is_none() {
        return;
    }
    let (soa0, _) = sim::initial_states(&s, false);
    let (e0, p0) = energy_momentum(&soa0);
    for response in [Response::ElasticRotation, Response::ElasticProjection] {
        let mut sc = s.clone();
        let mut p = sc.physics;
        p.response = response;
        sc.set_physics(p);
        // The impact happens near step 36; atoms reach no wall before step 60.
        let out = run(&sc, SimOptions::default(), 60).unwrap();
        let (e1, p1) = energy_momentum(&out);
        assert!(
            ((e1 - e0) / e0).abs() <= 1e-6,
            "{response}: energy {e0} -> {e1}"
        );
        let pnorm = (p0[0].powi(2) + p0[1].powi(2) + p0[2].powi(2))
            .sqrt()
            .max(0.05);
        for c in 0..3 {
            assert!(
                ((p1[c] - p0[c]) / pnorm).abs() <= 1e-6,
                "{response}: momentum {p0:?} -> {p1:?}"
            );
        }
        assert!(
            out.speed_of(0)[1] != 0.0,
            "{response}: the off-centre impact deflects A in y"
        );
    }
}

/// Runs `plan` kernel by kernel and checks that only the wall kernel changes momentum and
/// that kinetic energy is conserved through the chain reaction.
#[test]
fn plan_chain_reaction_conserves_energy_and_momentum_changes_only_at_walls() {
    let Some(ctx) = gpu() else { return };
    let _g = gpu_lock();
    let s = scene::load("plan", 1).unwrap();
    let opts = SimOptions::default();
    let kernels = sim::plan_with(&s.physics, &opts, "plan").unwrap();
    let mut simulation = Simulation::new(ctx, &s, opts).unwrap();
    let (e0, _) = energy_momentum(&simulation.state.read_soa(ctx).unwrap());
    let mut max_response_dp: f64 = 0.0;
    let mut wall_dp: f64 = 0.0;
    let mut contacts_seen = false;
    for _step in 0..400 {
        let mut before = energy_momentum(&simulation.state.read_soa(ctx).unwrap()).1;
        for k in &kernels {
            simulation.run_kernels(&[*k]).unwrap();
            let after = energy_momentum(&simulation.state.read_soa(ctx).unwrap()).1;
            let dp = (0..3)
                .map(|c| (after[c] - before[c]).abs())
                .fold(0.0, f64::max);
            if *k == atoms_bench::kernels::KernelId::Border {
                wall_dp = wall_dp.max(dp);
            } else {
                max_response_dp = max_response_dp.max(dp);
            }
            if k.family() == atoms_bench::kernels::Family::Collision
                && simulation
                    .state
                    .read_flags(ctx)
                    .unwrap()
                    .iter()
                    .any(|&f| f > 0)
            {
                contacts_seen = true;
            }
            before = after;
        }
        simulation.step += 1;
    }
    let (e1, _) = energy_momentum(&simulation.state.read_soa(ctx).unwrap());
    assert!(
        contacts_seen,
        "the falling atom must hit the layers within 400 steps"
    );
    assert!(((e1 - e0) / e0).abs() <= 1e-5, "energy {e0} -> {e1}");
    assert!(
        max_response_dp <= 1e-7,
        "collisions changed momentum by {max_response_dp:e}"
    );
    println!("plan: largest momentum change by a wall pass {wall_dp:.3e}, by any other kernel {max_response_dp:.3e}");
}

/// The assignment's gas with walls and elastic collisions only: kinetic energy over 10^4
/// steps. Walls conserve it exactly (a sign flip); each exchange conserves it up to f32
/// rounding, so the drift is a random walk of rounding errors. Measured on lavapipe with
/// seed 1: -6.6e-6 (rotation) and +2.6e-7 (projection), both within 1e-5.
#[test]
fn default_gas_conserves_energy_over_10k_steps() {
    for response in [Response::ElasticRotation, Response::ElasticProjection] {
        let mut s = scene::load("default", 1).unwrap();
        let mut p = s.physics;
        p.response = response;
        p.move_vertices = false;
        s.set_physics(p);
        let (soa0, _) = sim::initial_states(&s, false);
        let e0 = energy_momentum(&soa0).0;
        let Some(out) = run(&s, SimOptions::default(), 10_000) else {
            return;
        };
        let e1 = energy_momentum(&out).0;
        let drift = (e1 - e0) / e0;
        println!("default, {response}: kinetic energy drift over 10^4 steps {drift:+.3e}");
        assert!(drift.abs() <= 1e-5, "{response}: drift {drift:e}");
    }
}

/// Same seed, same adapter, same bits, with many simultaneous contacts (a dense random gas).
#[test]
fn elastic_response_is_deterministic_with_many_contacts() {
    let s = {
        let mut s = scene::load("gas:n=3000,layout=random,density=1.5", 5).unwrap();
        let mut p = s.physics;
        p.response = Response::ElasticRotation;
        s.set_physics(p);
        s
    };
    let Some(a) = run(&s, SimOptions::default(), 30) else {
        return;
    };
    let b = run(&s, SimOptions::default(), 30).unwrap();
    assert_eq!(
        sim::summarize(&a, 0).checksum,
        sim::summarize(&b, 0).checksum
    );
}

#[test]
fn elastic_scenes_agree_with_the_twin_in_lockstep() {
    for (spec, steps) in [
        ("bounce", 80),
        ("collide", 80),
        ("plan", 300),
        ("default", 200),
    ] {
        let Some(ctx) = gpu() else { return };
        let _g = gpu_lock();
        let s = scene::load(spec, 3).unwrap();
        let mut simulation = Simulation::new(ctx, &s, SimOptions::default()).unwrap();
        let (_, c) = sim::run_checked(ctx, &mut simulation, &s, steps).unwrap();
        assert!(
            c.lockstep_ok,
            "{spec}: lockstep deviation {:.3e} > {:.3e} at step {}",
            c.lockstep_max, c.lockstep_tolerance, c.lockstep_worst_step
        );
    }
}
