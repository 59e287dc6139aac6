//! Uniform-grid cell lists (src/grid/): the prefix scan on its own, the counting sort, and
//! equality with the CPU twins and the all-pairs GPU kernels for collisions, Lennard-Jones
//! forces and the elastic response on top of the grid.
//!
//! One file per subject: `cells` (the cell-list contract: layout, scan, sort, collisions and
//! the elastic response), `lj` (Lennard-Jones through the grid), `timing` (the crossover
//! model and phase timings) and `verlet` (the lj-verlet neighbour list); the helpers they
//! share live here.

mod cells;
mod lj;
mod timing;
mod verlet;

use atoms_bench::gpu::{GpuContext, GpuState, SoaState, StateDesc};
use atoms_bench::grid::kernels::GridKernel;
use atoms_bench::grid::{GridPipelines, GridState};
use atoms_bench::kernels::pipelines::DeviceState;
use atoms_bench::scene::{self, Boundary, LjParams, Scene, SplitMix64, ATOM_RADIUS};
use atoms_bench::sim;
use wgpu::naga;

pub(super) const WG: u32 = 64;

// ---- shaders (naga, no GPU) ----

pub(super) fn parse(kernel: GridKernel) -> naga::Module {
    crate::parse_wgsl(kernel.name(), &kernel.shader().source())
}

// ---- helpers ----

fn desc_for(min_ext: [f64; 3], max_ext: [f64; 3], n: usize) -> StateDesc {
    // Every pair of a small dense test fits; larger ones have at most 8 pairs per atom.
    let pairs = if n <= 1000 { n * n / 2 } else { 8 * n }.max(1024);
    StateDesc {
        contact_lists: true,
        ..StateDesc::plain(min_ext, max_ext, ATOM_RADIUS, pairs as u32)
    }
}

/// A state of f32 positions (and speeds) with the given box; params uploaded for WG.
pub(super) fn state_of(
    ctx: &GpuContext,
    pos: &[[f64; 3]],
    speed: &[[f64; 3]],
    min_ext: [f64; 3],
    max_ext: [f64; 3],
) -> (DeviceState, SoaState) {
    let soa = SoaState::from_aos(pos, speed);
    let mut state =
        DeviceState::new(GpuState::new(ctx, &soa, &desc_for(min_ext, max_ext, pos.len())).unwrap());
    state.set_params(ctx, WG, 0);
    (state, soa)
}

pub(super) fn scene_state(ctx: &GpuContext, s: &Scene) -> (DeviceState, SoaState) {
    state_of(ctx, &s.pos, &s.speed, s.min_ext, s.max_ext)
}

/// The checks the counting sort must pass: cell_start is the exclusive scan of the cell sizes
/// (last entry N), sorted_index is a permutation, atoms are grouped by cell in increasing
/// index, and sorted_pos holds their positions, or with `folded_by` (the periodic box lengths
/// of a Lennard-Jones search) their images in their cells, computed as grid-order does.
pub(super) fn check_sorted(
    ctx: &GpuContext,
    grid: &GridState,
    soa: &SoaState,
    folded_by: Option<[f32; 4]>,
) {
    let n = soa.n_atoms;
    let lists = grid.read_cells(ctx).unwrap();
    let (start, cell_of, sorted) = (lists.cell_start, lists.cell_of, lists.sorted_index);
    assert_eq!(start.len(), grid.n_cells() as usize + 1);
    assert_eq!(*start.last().unwrap() as usize, n);
    assert!(start.windows(2).all(|w| w[0] <= w[1]));
    let mut seen = vec![false; n];
    for c in 0..grid.n_cells() as usize {
        let seg = &sorted[start[c] as usize..start[c + 1] as usize];
        assert!(
            seg.windows(2).all(|w| w[0] < w[1]),
            "cell {c} is not sorted by index: {seg:?}"
        );
        for &i in seg {
            assert!(!seen[i as usize], "atom {i} sorted twice");
            seen[i as usize] = true;
            assert_eq!(cell_of[i as usize] as usize, c);
        }
    }
    assert!(seen.iter().all(|&s| s));
    let sp = grid.read_sorted_pos(ctx).unwrap();
    let g = grid.params();
    let image = |p: [f32; 3]| match folded_by {
        None => p,
        Some(l) => [0, 1, 2].map(|c| {
            let f = ((p[c] - g.origin[c]) * g.inv_width[c])
                .floor()
                .clamp(-1e9, 1e9);
            let wraps = (f as i32).div_euclid(g.dims[c] as i32);
            p[c] - wraps as f32 * l[c]
        }),
    };
    for (s, &i) in sorted.iter().enumerate() {
        let p = image(soa.pos_of(i as usize));
        assert_eq!(
            [sp[s][0], sp[s][1], sp[s][2]],
            p,
            "sorted position of slot {s}"
        );
    }
}

// ---- Lennard-Jones helpers ----

/// The LJ liquid with every atom moved by up to ±0.1 σ per axis (wrapped into the box): the
/// perfect lattice has forces that cancel to rounding, which no relative error can judge.
pub(super) fn jittered_liquid(spec: &str, seed: u64) -> Scene {
    let mut s = scene::load(spec, seed).unwrap();
    let mut rng = SplitMix64::new(seed ^ 0x5eed);
    for p in &mut s.pos {
        for (c, x) in p.iter_mut().enumerate() {
            let (lo, len) = (s.min_ext[c], s.max_ext[c] - s.min_ext[c]);
            let moved = *x + rng.uniform(-0.1, 0.1);
            *x = moved - len * ((moved - lo) / len).floor();
        }
    }
    s
}

/// A walled gas with a Lennard-Jones force (σ = 0.42, cutoff 2.5σ).
pub(super) fn walled_lj_gas(n: usize, seed: u64) -> Scene {
    walled_lj(&format!("gas:n={n}"), seed)
}

/// The gas generator's scene `spec` with walls and the Lennard-Jones force of [`walled_lj_gas`].
pub(super) fn walled_lj(spec: &str, seed: u64) -> Scene {
    let mut s = scene::load(spec, seed).unwrap();
    let mut p = s.physics;
    p.lj = Some(LjParams {
        sigma: 0.42,
        epsilon: 1.0,
        cutoff: Some(1.05),
        attraction_only: false,
        shift: false,
        mass: 1.0,
    });
    s.set_physics(p);
    s
}

pub(super) struct LjRun {
    pub(super) state: DeviceState,
    pub(super) soa: SoaState,
    pub(super) grid: GridState,
    pub(super) options: u32,
    pub(super) rc: f64,
}

pub(super) fn lj_setup(ctx: &GpuContext, s: &Scene, width: Option<f64>) -> LjRun {
    let (mut state, soa) = scene_state(ctx, s);
    let options = sim::apply_lj_params(&mut state.params, s);
    state.set_params(ctx, WG, 0);
    let rc = s.physics.lj.unwrap().cutoff.unwrap();
    let periodic = s.physics.boundary == Boundary::Periodic;
    let grid = match width {
        None => GridState::new(ctx, &state, rc, s.min_ext, s.max_ext, periodic).unwrap(),
        Some(w) => {
            GridState::with_width(ctx, &state, rc, w, s.min_ext, s.max_ext, periodic).unwrap()
        }
    };
    LjRun {
        state,
        soa,
        grid,
        options,
        rc,
    }
}

/// Grid forces and energies (SoA f32).
pub(super) fn grid_lj(
    ctx: &GpuContext,
    gp: &mut GridPipelines,
    r: &LjRun,
    options: u32,
) -> (Vec<f32>, Vec<f32>) {
    let mut enc = ctx.device.create_command_encoder(&Default::default());
    enc.clear_buffer(&r.state.force, 0, None);
    enc.clear_buffer(&r.state.epot, 0, None);
    gp.encode_lj(ctx, &mut enc, &r.state, &r.grid, options, None)
        .unwrap();
    ctx.queue.submit([enc.finish()]);
    let f = r.state.read_force(ctx).unwrap();
    let e = atoms_bench::gpu::read_buffer::<f32>(ctx, &r.state.epot, "epot").unwrap();
    (f, e)
}

pub(super) fn rel_energy_error(a: &[f32], b: &[f64]) -> f64 {
    let num: f64 = a.iter().zip(b).map(|(x, y)| (*x as f64 - y).powi(2)).sum();
    let den: f64 = b.iter().map(|y| y * y).sum();
    (num / den).sqrt()
}
