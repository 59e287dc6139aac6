//! GPU against the f64 CPU twin on every shipped scene, and determinism.

use atoms_bench::scene::{self, Response};
use atoms_bench::sim::{self, SimOptions, Simulation};

use crate::{gpu, gpu_lock};

/// Runs `spec` for `steps` steps in lockstep with the twin and returns the check.
fn check_scene(
    spec: &str,
    response: Option<Response>,
    gravity: Option<f64>,
    steps: u32,
) -> Option<sim::TwinCheck> {
    let ctx = gpu()?;
    let _g = gpu_lock();
    let mut s = scene::load(spec, 7).unwrap();
    let mut physics = s.physics;
    if let Some(r) = response {
        physics.response = r;
    }
    if let Some(g) = gravity {
        physics.gravity = g;
    }
    s.set_physics(physics);
    let mut simulation = Simulation::new(ctx, &s, SimOptions::default()).unwrap();
    let (_, check) = sim::run_checked(ctx, &mut simulation, &s, steps).unwrap();
    Some(check)
}

/// Named tolerance: see `sim::lockstep_tolerance` (8 f32 ulps of the largest coordinate per step).
fn assert_agrees(spec: &str, response: Option<Response>, gravity: Option<f64>, steps: u32) {
    let Some(c) = check_scene(spec, response, gravity, steps) else {
        return;
    };
    assert!(
        c.lockstep_ok,
        "{spec}: lockstep deviation {:.3e} > {:.3e} at step {}",
        c.lockstep_max, c.lockstep_tolerance, c.lockstep_worst_step
    );
    assert_eq!(
        c.free_agrees_until, steps,
        "{spec}: free run left the tolerance at step {}",
        c.free_agrees_until
    );
}

#[test]
fn bounce_without_response_agrees_with_twin() {
    // B starts at x = 4.5 with vx = -0.05 and reaches x = 0, exactly the wall band's edge
    // (x - min_ext = radius), at step 90: a knife edge where f32 and f64 may flip on different
    // steps. The free run is asserted up to step 85; lockstep holds past it.
    assert_agrees("bounce", Some(Response::None), None, 85);
    let Some(c) = check_scene("bounce", Some(Response::None), None, 150) else {
        return;
    };
    assert!(c.lockstep_ok, "lockstep through the knife edge: {c:?}");
}

#[test]
fn collide_with_freeze_agrees_with_twin() {
    assert_agrees("collide", Some(Response::Freeze), None, 120);
}

#[test]
fn plan_walls_and_gravity_agree_with_twin() {
    assert_agrees("plan", Some(Response::None), Some(0.005), 60);
}

#[test]
fn default_gas_with_freeze_agrees_with_twin() {
    assert_agrees("default", Some(Response::Freeze), None, 100);
}

#[test]
fn huge_gas_freeze_agrees_with_twin_for_a_few_steps() {
    assert_agrees("huge", None, None, 3);
}

#[test]
fn same_seed_same_adapter_same_bits() {
    let Some(ctx) = gpu() else { return };
    let _g = gpu_lock();
    let run = |seed| {
        let mut s = scene::load("gas:n=2000", seed).unwrap();
        let mut p = s.physics;
        p.gravity = 0.005;
        s.set_physics(p);
        let mut simulation = Simulation::new(ctx, &s, SimOptions::default()).unwrap();
        simulation.run(200).unwrap();
        sim::summarize(&simulation.state.read_soa(ctx).unwrap(), simulation.step)
    };
    let a = run(3);
    let b = run(3);
    assert_eq!(a.checksum, b.checksum, "same seed must give the same bits");
    assert_eq!(a, b);
    let c = run(4);
    assert_ne!(a.checksum, c.checksum, "another seed gives another run");
}
