//! Resident steps (`run --resident`): the fused lj-verlet steps as dispatches that run step after
//! step with a barrier across the dispatch. A dispatch of one workgroup is resident anywhere:
//! its trajectory must be the fused steps' bit for bit, rebuilds included, which checks the
//! steps' order, their exits for rebuilds, the position buffers' parity and the calls' ends.

use atoms_bench::scene;
use atoms_bench::sim::{self, Resident, SimOptions, Simulation};

use crate::{gpu, gpu_lock};

/// Positions and speeds (their bits), the step, and the list's builds after `steps` steps of
/// `calls` calls.
fn trajectory(
    ctx: &atoms_bench::gpu::GpuContext,
    spec: &str,
    resident: Resident,
    calls: &[u32],
) -> Result<(Vec<u32>, Vec<u32>, u32, u32), String> {
    let s = scene::load(spec, 5).unwrap();
    let opts = SimOptions {
        lj_kernel: atoms_bench::kernels::KernelId::LjVerlet,
        resident,
        ..SimOptions::default()
    };
    let mut simulation = Simulation::new(ctx, &s, opts).map_err(|e| e.to_string())?;
    for &k in calls {
        simulation.run(k).map_err(|e| e.to_string())?;
    }
    let soa = simulation.state.read_soa(ctx).unwrap();
    let builds = simulation.verlet_stats().unwrap().unwrap().builds;
    Ok((
        soa.pos.iter().map(|x| x.to_bits()).collect(),
        soa.speed.iter().map(|x| x.to_bits()).collect(),
        simulation.step,
        builds,
    ))
}

#[test]
fn resident_steps_follow_the_fused_steps_bit_for_bit() {
    let Some(ctx) = gpu() else { return };
    let _g = gpu_lock();
    // 2048 atoms at the liquid's temperature rebuild every few steps; calls of 1, 2, 3 and 40
    // steps cover the unfused single step, the shortest resident call and a call with rebuilds.
    let spec = "lj-liquid:n=2048";
    let calls = [1, 2, 3, 40];
    let fused = trajectory(ctx, spec, Resident::Off, &calls).unwrap();
    assert!(
        fused.3 > 3,
        "only {} builds: the test needs rebuilds",
        fused.3
    );
    let one = trajectory(ctx, spec, Resident::Groups(1), &calls).unwrap();
    assert_eq!(one.2, fused.2, "steps");
    assert_eq!(
        one.3, fused.3,
        "builds: resident {} against fused {}",
        one.3, fused.3
    );
    assert!(
        one.0 == fused.0,
        "positions differ after {} steps (1 workgroup)",
        fused.2
    );
    assert!(
        one.1 == fused.1,
        "speeds differ after {} steps (1 workgroup)",
        fused.2
    );
    // Two workgroups and more are not checked here: on lavapipe (Mesa 22.3.6) their
    // trajectories come out different from run to run, as if a workgroup could read positions
    // that another wrote before the barrier too late; the driver gives no device-scope
    // ordering across a dispatch's workgroups, which is why `auto` keeps CPU adapters off.
    // The H100's runs are set against the fused steps in report/recipes/h100-resident.sh.
}

#[test]
fn resident_steps_are_refused_where_they_cannot_run() {
    let Some(ctx) = gpu() else { return };
    let _g = gpu_lock();
    // lj-cell's steps are not lj-verlet's: an explicit count is an error; auto says why it is off.
    let s = scene::load("lj-liquid:n=500", 1).unwrap();
    let cell = SimOptions {
        lj_kernel: atoms_bench::kernels::KernelId::LjCell,
        resident: Resident::Groups(1),
        ..SimOptions::default()
    };
    let err = Simulation::new(ctx, &s, cell)
        .err()
        .expect("lj-cell is refused");
    assert!(err.to_string().contains("fused lj-verlet"), "{err}");
    let auto = SimOptions {
        lj_kernel: atoms_bench::kernels::KernelId::LjVerlet,
        resident: Resident::Auto,
        ..SimOptions::default()
    };
    let simulation = Simulation::new(ctx, &s, auto).unwrap();
    let note = simulation.resident_note.clone().unwrap_or_default();
    if ctx.record.device_type == "Cpu" {
        assert!(
            simulation.resident_groups.is_none() && note.contains("CPU"),
            "{note}"
        );
    } else {
        assert!(
            note.starts_with("on") || note.contains("no probe"),
            "{note}"
        );
    }
    assert!("2".parse::<Resident>() == Ok(Resident::Groups(2)));
    assert!("0".parse::<Resident>().is_err() && "x".parse::<Resident>().is_err());
    let _ = sim::Resident::Off;
}
