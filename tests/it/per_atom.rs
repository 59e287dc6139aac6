//! Contract tests: the real per-atom shaders on tiny hand-made inputs with exact answers.
//! Inputs are dyadic fractions, so every f32 result below is exact.

use atoms_bench::gpu::shader::ShaderChecks;
use atoms_bench::gpu::{GpuState, SoaState, StateDesc};
use atoms_bench::kernels::pipelines::{dispatch_once, DeviceState, PipelineKey, Pipelines};
use atoms_bench::kernels::KernelId;

use crate::{gpu, gpu_lock};

fn desc(with_mesh: bool) -> StateDesc {
    StateDesc {
        min_ext: [0.0, 0.0, 0.0],
        max_ext: [4.0, 4.0, 4.0],
        radius: 0.25,
        gravity: 0.125,
        with_mesh,
        contact_lists: false,
        pair_capacity: 64,
        eating_amplitude: 0.0625,
        eating_period: 9,
        scratch_bytes: 0,
    }
}

/// Runs `kernel` once on the given atoms and returns the state after it.
fn run(
    kernel: KernelId,
    pos: &[[f64; 3]],
    speed: &[[f64; 3]],
    with_mesh: bool,
    step: u32,
) -> Option<(SoaState, Vec<f32>, Vec<f32>)> {
    let ctx = gpu()?;
    let _g = gpu_lock();
    let soa = SoaState::from_aos(pos, speed);
    let mut state = DeviceState::new(GpuState::new(ctx, &soa, &desc(with_mesh)).unwrap());
    let vbo_before = state.read_vbo(ctx).unwrap();
    state.params.step = step;
    let mut p = Pipelines::new();
    dispatch_once(
        ctx,
        &mut p,
        &mut state,
        PipelineKey::new(kernel, 64, ShaderChecks::Checked),
    )
    .unwrap();
    Some((
        state.read_soa(ctx).unwrap(),
        vbo_before,
        state.read_vbo(ctx).unwrap(),
    ))
}

#[test]
fn update_position_adds_speed_exactly_and_keeps_padding_zero() {
    let pos = [[1.0, 2.0, 3.0], [0.5, 0.25, 0.125], [3.5, 1.5, 2.5]];
    let speed = [[0.5, -0.25, 0.125], [0.0, 0.0, 0.0], [-1.0, 2.0, -0.5]];
    for kernel in [KernelId::UpdatePosition, KernelId::UpdatePositionAtom] {
        let Some((s, _, _)) = run(kernel, &pos, &speed, false, 0) else {
            return;
        };
        assert_eq!(s.pos_of(0), [1.5, 1.75, 3.125]);
        assert_eq!(s.pos_of(1), [0.5, 0.25, 0.125]);
        assert_eq!(s.pos_of(2), [2.5, 3.5, 2.0]);
        assert_eq!(s.speed_of(2), [-1.0, 2.0, -0.5], "speeds untouched");
        let r = atoms_bench::gpu::round_n(3);
        for c in 0..3 {
            assert!(
                s.pos[c * r + 3..(c + 1) * r].iter().all(|&x| x == 0.0),
                "padding of block {c} stays zero"
            );
        }
    }
}

#[test]
fn border_flips_only_atoms_near_a_wall_and_moving_toward_it() {
    // Box [0,4]^3, radius 0.25.
    let pos = [
        [0.125, 2.0, 2.0],     // near x-min, moving toward it: flips vx
        [0.125, 2.0, 2.0],     // near x-min, moving away: keeps
        [2.0, 3.875, 2.0],     // near y-max, moving toward it: flips vy
        [2.0, 2.0, 2.0],       // in the middle: keeps
        [3.875, 0.125, 3.875], // near three walls, toward x-max and z-max, away from y-min
    ];
    let speed = [
        [-0.5, 0.25, 0.0],
        [0.5, 0.25, 0.0],
        [0.0, 0.5, 0.125],
        [-0.5, 0.5, -0.5],
        [0.5, 0.5, 0.25],
    ];
    let Some((s, _, _)) = run(KernelId::Border, &pos, &speed, false, 0) else {
        return;
    };
    assert_eq!(s.speed_of(0), [0.5, 0.25, 0.0]);
    assert_eq!(s.speed_of(1), [0.5, 0.25, 0.0]);
    assert_eq!(s.speed_of(2), [0.0, -0.5, 0.125]);
    assert_eq!(s.speed_of(3), [-0.5, 0.5, -0.5]);
    assert_eq!(s.speed_of(4), [-0.5, 0.5, -0.25]);
    assert_eq!(s.pos_of(4), [3.875, 0.125, 3.875], "positions untouched");
}

#[test]
fn gravity_subtracts_g_from_vy_only() {
    let pos = [[1.0, 1.0, 1.0], [2.0, 2.0, 2.0]];
    let speed = [[0.5, 0.5, 0.5], [0.0, -1.0, 0.25]];
    let Some((s, _, _)) = run(KernelId::Gravity, &pos, &speed, false, 0) else {
        return;
    };
    assert_eq!(s.speed_of(0), [0.5, 0.375, 0.5]);
    assert_eq!(s.speed_of(1), [0.0, -1.125, 0.25]);
}

#[test]
fn move_vertices_moves_every_vertex_by_its_atoms_speed() {
    let pos = [[1.0, 1.0, 1.0], [3.0, 3.0, 3.0], [2.0, 1.0, 3.0]];
    let speed = [[0.5, 0.0, -0.25], [0.0, 0.125, 0.0], [-0.5, -0.5, 0.5]];
    let Some((_, before, after)) = run(KernelId::MoveVertices, &pos, &speed, true, 0) else {
        return;
    };
    let vpa = atoms_bench::mesh::VERTICES_PER_ATOM;
    assert_eq!(after.len(), 3 * vpa * 3);
    for (k, (b, a)) in before.iter().zip(&after).enumerate() {
        let atom = k / (3 * vpa);
        let expected = b + speed[atom][k % 3] as f32;
        assert_eq!(*a, expected, "float {k} of atom {atom}");
    }
}

#[test]
fn eating_moves_even_atoms_hemispheres_apart_and_flips_after_the_period() {
    let pos = [[1.0, 1.0, 1.0], [3.0, 3.0, 3.0], [2.0, 2.0, 2.0]];
    let speed = [[0.0; 3]; 3];
    let vpa = atoms_bench::mesh::VERTICES_PER_ATOM;
    for (step, direction) in [(0u32, 1.0f32), (8, 1.0), (9, -1.0), (17, -1.0), (18, 1.0)] {
        let Some((_, before, after)) = run(KernelId::Eating, &pos, &speed, true, step) else {
            return;
        };
        for v in 0..3 * vpa {
            let atom = v / vpa;
            let h = atoms_bench::mesh::hemisphere(v % vpa) as f32;
            let dy = if atom.is_multiple_of(2) {
                h * direction * 0.0625
            } else {
                0.0
            };
            assert_eq!(after[3 * v], before[3 * v], "x of vertex {v} unchanged");
            assert_eq!(
                after[3 * v + 1],
                before[3 * v + 1] + dy,
                "y of vertex {v} at step {step}"
            );
            assert_eq!(
                after[3 * v + 2],
                before[3 * v + 2],
                "z of vertex {v} unchanged"
            );
        }
    }
}

#[test]
fn freeze_stops_exactly_the_flagged_atoms_and_clears_flags() {
    let Some(ctx) = gpu() else { return };
    let _g = gpu_lock();
    let pos = [[0.5, 0.5, 0.5], [2.0, 2.0, 2.0], [0.75, 0.5, 0.5]];
    let speed = [[0.5, 0.5, 0.5], [0.25, 0.25, 0.25], [-0.5, 0.0, 0.0]];
    let soa = SoaState::from_aos(&pos, &speed);
    let mut state = DeviceState::new(GpuState::new(ctx, &soa, &desc(false)).unwrap());
    let mut p = Pipelines::new();
    // Atoms 0 and 2 are 0.25 apart (< 2r = 0.5): detection flags them, freeze stops them.
    let key = |kernel| PipelineKey::new(kernel, 64, ShaderChecks::Checked);
    dispatch_once(ctx, &mut p, &mut state, key(KernelId::CollisionV1)).unwrap();
    assert_eq!(state.read_flags(ctx).unwrap(), vec![1, 0, 1]);
    let mut enc = ctx.device.create_command_encoder(&Default::default());
    p.encode(ctx, &mut enc, &mut state, key(KernelId::Freeze), None)
        .unwrap();
    ctx.queue.submit([enc.finish()]);
    let s = state.read_soa(ctx).unwrap();
    assert_eq!(s.speed_of(0), [0.0; 3]);
    assert_eq!(s.speed_of(1), [0.25; 3]);
    assert_eq!(s.speed_of(2), [0.0; 3]);
    assert_eq!(
        state.read_flags(ctx).unwrap(),
        vec![0, 0, 0],
        "flags cleared for the next step"
    );
}
