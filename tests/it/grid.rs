//! Uniform-grid cell lists (src/grid/): the prefix scan on its own, the counting sort, and
//! equality with the CPU twins and the all-pairs GPU kernels for collisions, Lennard-Jones
//! forces and the elastic response on top of the grid.

use atoms_bench::bench::timing::{measure, TimingSettings};
use atoms_bench::cpu::collision::{check_pairs, colliding_pairs_grid};
use atoms_bench::cpu::lj::{force_errors, forces};
use atoms_bench::gpu::shader::options;
use atoms_bench::gpu::shader::PassTimestamps;
use atoms_bench::gpu::shader::ShaderChecks;
use atoms_bench::gpu::{GpuContext, GpuError, GpuParams, GpuState, SoaState, StateDesc};
use atoms_bench::grid::kernels::GridKernel;
use atoms_bench::grid::scan::{scan_exclusive, Scanner, SCAN_ITEMS};
use atoms_bench::grid::{
    self, GridParams, GridPipelines, GridSearch, GridState, Phase, PhaseTimestamps,
};
use atoms_bench::kernels::pipelines::{dispatch_once, PipelineKey, Pipelines};
use atoms_bench::kernels::KernelId;
use atoms_bench::scene::{self, Boundary, LjParams, Scene, SplitMix64, ATOM_RADIUS};
use atoms_bench::sim;
use wgpu::naga;

use crate::{gpu, gpu_lock};

const WG: u32 = 64;

// ---- shaders (naga, no GPU) ----

fn parse(kernel: GridKernel) -> naga::Module {
    crate::parse_wgsl(kernel.name(), &kernel.shader().source())
}

#[test]
fn grid_params_layout_and_scan_items_match_wgsl() {
    let module = parse(GridKernel::Clear);
    let (handle, ty) = module
        .types
        .iter()
        .find(|(_, t)| t.name.as_deref() == Some("GridParams"))
        .expect("struct GridParams");
    let mut layouter = naga::proc::Layouter::default();
    layouter.update(module.to_ctx()).unwrap();
    let naga::TypeInner::Struct { members, .. } = &ty.inner else {
        panic!("GridParams is not a struct")
    };
    assert_eq!(
        layouter[handle].size as usize,
        std::mem::size_of::<GridParams>()
    );
    let host = [
        ("dims", std::mem::offset_of!(GridParams, dims)),
        ("origin", std::mem::offset_of!(GridParams, origin)),
        ("inv_width", std::mem::offset_of!(GridParams, inv_width)),
        ("periodic", std::mem::offset_of!(GridParams, periodic)),
        ("n_atoms", std::mem::offset_of!(GridParams, n_atoms)),
        ("pad0", std::mem::offset_of!(GridParams, pad0)),
        ("pad1", std::mem::offset_of!(GridParams, pad1)),
    ];
    assert_eq!(members.len(), host.len());
    for (m, (name, off)) in members.iter().zip(host) {
        assert_eq!(m.name.as_deref(), Some(name));
        assert_eq!(m.offset as usize, off, "offset of GridParams.{name}");
    }
    let (_, c) = module
        .constants
        .iter()
        .find(|(_, c)| c.name.as_deref() == Some("SCAN_ITEMS"))
        .expect("const SCAN_ITEMS");
    let naga::Expression::Literal(naga::Literal::U32(v)) = module.global_expressions[c.init] else {
        panic!("SCAN_ITEMS is not a u32 literal")
    };
    assert_eq!(
        v, SCAN_ITEMS,
        "SCAN_ITEMS in grid_common.wgsl and src/grid/scan.rs"
    );
}

#[test]
fn recommendation_follows_n_density_and_range() {
    // Tiny scenes: all pairs. Large ones: the grid.
    assert!(!grid::recommended(500, 0.8, 0.4));
    assert!(grid::recommended(1 << 20, 0.8, 0.4));
    assert!(!grid::recommended(1000, 0.8442, 2.5));
    assert!(grid::recommended(1 << 20, 0.8442, 2.5));
    // A longer range needs more atoms before the grid pays.
    let crossover = |range: f64| {
        (8..30)
            .map(|k| 1usize << k)
            .find(|&n| grid::recommended(n, 0.8442, range))
            .unwrap()
    };
    assert!(crossover(2.5) < crossover(5.0));
    assert!(!grid::recommended(1 << 20, 0.0, 2.5));
    // The lavapipe calibration: the gas from 256 atoms, the liquid from about 1000.
    let lp = grid::CrossoverModel::LAVAPIPE;
    assert!(lp.recommended(1024, 0.8, 0.4) && !lp.recommended(256, 0.8, 0.4));
    assert!(lp.recommended(1024, 0.8442, 2.5) && !lp.recommended(512, 0.8442, 2.5));
}

// ---- helpers ----

fn desc_for(min_ext: [f64; 3], max_ext: [f64; 3], n: usize) -> StateDesc {
    StateDesc {
        min_ext,
        max_ext,
        radius: ATOM_RADIUS,
        gravity: 0.0,
        with_mesh: false,
        // Every pair of a small dense test fits; larger ones have at most 8 pairs per atom.
        pair_capacity: if n <= 1000 { n * n / 2 } else { 8 * n }.max(1024) as u32,
        eating_amplitude: 0.0,
        eating_period: 1,
        scratch_bytes: 0,
    }
}

/// A state of f32 positions (and speeds) with the given box; params uploaded for WG.
fn state_of(
    ctx: &GpuContext,
    pos: &[[f64; 3]],
    speed: &[[f64; 3]],
    min_ext: [f64; 3],
    max_ext: [f64; 3],
) -> (GpuState, SoaState) {
    let soa = SoaState::from_aos(pos, speed);
    let mut state = GpuState::new(ctx, &soa, &desc_for(min_ext, max_ext, pos.len())).unwrap();
    state.set_params(ctx, WG, 0);
    (state, soa)
}

fn scene_state(ctx: &GpuContext, s: &Scene) -> (GpuState, SoaState) {
    state_of(ctx, &s.pos, &s.speed, s.min_ext, s.max_ext)
}

fn grid_pairs(
    ctx: &GpuContext,
    gp: &mut GridPipelines,
    state: &GpuState,
    grid: &GridState,
) -> (Vec<(u32, u32)>, Vec<u32>) {
    let mut enc = ctx.device.create_command_encoder(&Default::default());
    state.encode_clear_detection(&mut enc);
    gp.encode_collision(ctx, &mut enc, state, grid, None)
        .unwrap();
    ctx.queue.submit([enc.finish()]);
    (
        state
            .read_pairs(ctx)
            .unwrap()
            .expect("the pair list does not overflow"),
        state.read_flags(ctx).unwrap(),
    )
}

fn v3_pairs(ctx: &GpuContext, state: &mut GpuState) -> (Vec<(u32, u32)>, Vec<u32>) {
    let mut p = Pipelines::new();
    dispatch_once(
        ctx,
        &mut p,
        state,
        PipelineKey {
            options: options::CONTACTS,
            ..PipelineKey::new(KernelId::CollisionV3, 64, ShaderChecks::Checked)
        },
    )
    .unwrap();
    let out = (
        state
            .read_pairs(ctx)
            .unwrap()
            .expect("the pair list does not overflow"),
        state.read_flags(ctx).unwrap(),
    );
    state.set_params(ctx, WG, 0);
    out
}

/// Grid pairs equal the f64 twin's (check_pairs) and collision-v3's exactly (pairs and flags).
fn check_collisions(
    ctx: &GpuContext,
    gp: &mut GridPipelines,
    state: &mut GpuState,
    soa: &SoaState,
    grid: &GridState,
    what: &str,
) -> usize {
    let (pairs, flags) = grid_pairs(ctx, gp, state, grid);
    let twin = colliding_pairs_grid(&soa.pos_aos(), ATOM_RADIUS as f32 as f64);
    let c = check_pairs(&pairs, &twin, usize::MAX);
    assert!(
        c.ok(),
        "{what} (dims {:?}): grid vs twin {c:?}",
        grid.dims()
    );
    let (v3, v3_flags) = v3_pairs(ctx, state);
    assert_eq!(
        pairs,
        v3,
        "{what} (dims {:?}): grid vs collision-v3 pairs",
        grid.dims()
    );
    assert_eq!(flags, v3_flags, "{what}: grid vs collision-v3 flags");
    pairs.len()
}

/// The checks the counting sort must pass: cell_start is the exclusive scan of the cell sizes
/// (last entry N), sorted_index is a permutation, atoms are grouped by cell in increasing
/// index, and sorted_pos holds their positions.
fn check_sorted(ctx: &GpuContext, grid: &GridState, soa: &SoaState) {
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
    for (s, &i) in sorted.iter().enumerate() {
        let p = soa.pos_of(i as usize);
        assert_eq!(
            [sp[s][0], sp[s][1], sp[s][2]],
            p,
            "sorted position of slot {s}"
        );
    }
}

// ---- the scan ----

#[test]
fn scan_matches_a_cpu_exclusive_scan_at_awkward_lengths() {
    let Some(ctx) = gpu() else { return };
    let _g = gpu_lock();
    // Scan workgroups 64, 256 (the grid's) and 7 (odd); blocks of wg * SCAN_ITEMS elements.
    // Lengths: the classic awkward ones, and 1 off every block and level boundary, up to 4
    // levels (wg 7: 112-element blocks, 112^3 + 1 needs four).
    for wg in [64u32, 256, 7] {
        let b = (wg * SCAN_ITEMS) as usize;
        let mut lengths = vec![
            1usize,
            2,
            255,
            256,
            257,
            65537,
            b - 1,
            b,
            b + 1,
            2 * b + 1,
            b * b - 1,
            b * b,
            b * b + 1,
            b * b * b + 1,
        ];
        lengths.retain(|&l| l <= 1_500_000);
        lengths.sort_unstable();
        lengths.dedup();
        let scanner = Scanner::new(ctx, wg, ShaderChecks::Checked).unwrap();
        let mut deepest = 0;
        for &len in &lengths {
            let mut rng = SplitMix64::new(len as u64 * 31 + wg as u64);
            // Mostly small counts, some zero runs, a few large values: the sums stay exact in u32.
            let values: Vec<u32> = (0..len)
                .map(|k| match rng.below(8) {
                    0 | 1 => 0,
                    7 => rng.below(4000) as u32,
                    _ => (k % 5) as u32 + 1,
                })
                .collect();
            let mut expected = Vec::with_capacity(len);
            let mut acc = 0u32;
            for &v in &values {
                expected.push(acc);
                acc = acc.wrapping_add(v);
            }
            let got = scan_exclusive(ctx, &scanner, &values).unwrap();
            let first_bad = got.iter().zip(&expected).position(|(a, b)| a != b);
            assert!(
                first_bad.is_none(),
                "wg {wg} len {len}: first difference at {first_bad:?}"
            );
            let plan = scanner.plan(ctx, len as u32, "test").unwrap();
            let block = (wg * SCAN_ITEMS) as usize;
            let mut levels = 1;
            let mut l = len;
            while l > block {
                l = l.div_ceil(block);
                levels += 1;
            }
            assert_eq!(
                plan.levels(),
                levels,
                "wg {wg} len {len}: levels {:?}",
                plan.level_lengths()
            );
            deepest = deepest.max(levels);
        }
        assert!(
            deepest >= if wg == 256 { 2 } else { 3 },
            "wg {wg}: the lengths must reach several levels"
        );
    }
    // An unchecked scanner gives the same answer.
    let scanner = Scanner::new(ctx, 256, ShaderChecks::Unchecked).unwrap();
    let values: Vec<u32> = (0..300_001u32).map(|k| k % 3).collect();
    let got = scan_exclusive(ctx, &scanner, &values).unwrap();
    assert_eq!(got[300_000], (0..300_000u32).map(|k| k % 3).sum::<u32>());
}

// ---- collisions ----

#[test]
fn random_gases_give_the_pairs_of_the_twin_and_of_collision_v3() {
    let Some(ctx) = gpu() else { return };
    let _g = gpu_lock();
    let mut gp = GridPipelines::new(ctx, WG, ShaderChecks::Checked).unwrap();
    let mut total = 0;
    for (spec, seed) in [
        ("gas:n=5000,layout=random", 1u64),
        ("gas:n=5000,layout=random,density=2", 2),
        ("gas:n=777,layout=random", 3),
    ] {
        let s = scene::load(spec, seed).unwrap();
        let (mut state, soa) = scene_state(ctx, &s);
        let range = 2.0 * ATOM_RADIUS;
        // The default width (one cell per atom at most) and cells exactly the range wide.
        for width in [None, Some(range)] {
            let grid = match width {
                None => GridState::new(ctx, &state, range, s.min_ext, s.max_ext, false).unwrap(),
                Some(w) => {
                    GridState::with_width(ctx, &state, range, w, s.min_ext, s.max_ext, false)
                        .unwrap()
                }
            };
            let pairs = check_collisions(
                ctx,
                &mut gp,
                &mut state,
                &soa,
                &grid,
                &format!("{spec} width {width:?}"),
            );
            check_sorted(ctx, &grid, &soa);
            total += pairs;
        }
        // A periodic grid over the same box finds the same (unwrapped) pairs.
        let grid =
            GridState::with_width(ctx, &state, range, range, s.min_ext, s.max_ext, true).unwrap();
        check_collisions(
            ctx,
            &mut gp,
            &mut state,
            &soa,
            &grid,
            &format!("{spec} periodic grid"),
        );
    }
    assert!(total > 1000, "the test gases must collide: {total} pairs");
}

#[test]
fn tiny_grids_and_atoms_outside_the_box_give_the_same_pairs() {
    let Some(ctx) = gpu() else { return };
    let _g = gpu_lock();
    for checks in [ShaderChecks::Checked, ShaderChecks::Unchecked] {
        let mut gp = GridPipelines::new(ctx, 32, checks).unwrap();
        // Boxes of 1, 2 and 3 cells per axis and a mixed one; atoms spill out by up to 0.3.
        for (k, ext) in [
            [0.5, 0.5, 0.5],
            [0.9, 0.9, 0.9],
            [1.3, 0.85, 0.45],
            [0.45, 1.0, 2.2],
        ]
        .into_iter()
        .enumerate()
        {
            let mut rng = SplitMix64::new(100 + k as u64);
            let n = 200;
            let pos: Vec<[f64; 3]> = (0..n)
                .map(|_| [0, 1, 2].map(|c| rng.uniform(-0.3, ext[c] + 0.3)))
                .collect();
            for periodic in [false, true] {
                let (mut state, soa) = state_of(ctx, &pos, &vec![[0.0; 3]; n], [0.0; 3], ext);
                let grid =
                    GridState::with_width(ctx, &state, 0.4, 0.4, [0.0; 3], ext, periodic).unwrap();
                let dims = grid.dims();
                assert!(dims.iter().all(|&d| d <= 5), "{dims:?}");
                let pairs = check_collisions(
                    ctx,
                    &mut gp,
                    &mut state,
                    &soa,
                    &grid,
                    &format!("box {ext:?} periodic {periodic} {checks}"),
                );
                assert!(pairs > 100);
                check_sorted(ctx, &grid, &soa);
            }
        }
    }
}

#[test]
fn atoms_on_cell_boundaries_are_found_across_them() {
    let Some(ctx) = gpu() else { return };
    let _g = gpu_lock();
    let mut gp = GridPipelines::new(ctx, WG, ShaderChecks::Checked).unwrap();
    let ext = [4.0, 4.0, 4.0];
    // Learn the cell width the grid will use, then put atoms exactly on cell faces (in f32),
    // just beside them, and pairs straddling them at distances just under and over 2r.
    let probe = state_of(ctx, &[[1.0; 3]], &[[0.0; 3]], [0.0; 3], ext).0;
    let w = GridState::with_width(ctx, &probe, 0.4, 0.4, [0.0; 3], ext, false)
        .unwrap()
        .cell_width()[0];
    let mut rng = SplitMix64::new(9);
    let mut pos = Vec::new();
    let nb = (4.0 / w) as usize;
    for _ in 0..800 {
        let coord = |rng: &mut SplitMix64| {
            let face = (rng.below(nb as u64 + 1) as f64 * w) as f32 as f64;
            match rng.below(4) {
                0 => face,
                1 => face + rng.uniform(-1e-6, 1e-6),
                2 => face + [-0.399, -0.2, 0.2, 0.3999][rng.below(4) as usize],
                _ => rng.uniform(0.0, 4.0),
            }
        };
        pos.push([coord(&mut rng), coord(&mut rng), coord(&mut rng)]);
    }
    // Pairs straddling a face along x at distance 0.4 - 1e-5 (collide) and 0.4 + 1e-5 (not).
    for k in 1..nb {
        let f = (k as f64 * w) as f32 as f64;
        pos.push([f - 0.2, 1.1, 1.1]);
        pos.push([f + 0.2 - 1e-5, 1.1, 1.1]);
        pos.push([f - 0.2, 2.9, 2.9]);
        pos.push([f + 0.2 + 1e-5, 2.9, 2.9]);
    }
    let n = pos.len();
    let (mut state, soa) = state_of(ctx, &pos, &vec![[0.0; 3]; n], [0.0; 3], ext);
    let grid = GridState::with_width(ctx, &state, 0.4, 0.4, [0.0; 3], ext, false).unwrap();
    let pairs = check_collisions(ctx, &mut gp, &mut state, &soa, &grid, "atoms on cell faces");
    assert!(pairs > 200, "{pairs}");
    check_sorted(ctx, &grid, &soa);
}

#[test]
fn a_grid_narrower_than_the_collision_range_is_refused() {
    let Some(ctx) = gpu() else { return };
    let _g = gpu_lock();
    let (state, _) = state_of(
        ctx,
        &[[1.0; 3], [1.3, 1.0, 1.0]],
        &[[0.0; 3]; 2],
        [0.0; 3],
        [4.0; 3],
    );
    let grid = GridState::with_width(ctx, &state, 0.3, 0.3, [0.0; 3], [4.0; 3], false).unwrap();
    let mut gp = GridPipelines::new(ctx, WG, ShaderChecks::Checked).unwrap();
    let mut enc = ctx.device.create_command_encoder(&Default::default());
    let err = gp
        .encode_collision(ctx, &mut enc, &state, &grid, None)
        .unwrap_err()
        .to_string();
    assert!(err.contains("2 radii") && err.contains("range"), "{err}");
    // A grid too fine for u32 cell indices names the limit.
    let err = GridState::with_width(ctx, &state, 1e-4, 1e-4, [0.0; 3], [4.0; 3], false)
        .err()
        .expect("refused")
        .to_string();
    assert!(err.contains("cell") && err.contains("limit"), "{err}");
    let err = GridState::new(ctx, &state, 0.4, [0.0; 3], [0.0, 4.0, 4.0], false)
        .err()
        .expect("refused")
        .to_string();
    assert!(err.contains("extent"), "{err}");
}

// ---- elastic response on top of the grid ----

/// Detection then 8 sequential rounds of contact-select + elastic-rotation; returns the speeds.
fn elastic_after(
    ctx: &GpuContext,
    state: &mut GpuState,
    detect: &mut dyn FnMut(&mut GpuState),
) -> Vec<f32> {
    detect(state);
    let mut p = Pipelines::new();
    for _ in 0..sim::CONTACT_ROUNDS {
        for k in [KernelId::ContactSelect, KernelId::ElasticRotation] {
            dispatch_once(
                ctx,
                &mut p,
                state,
                PipelineKey::new(k, WG, ShaderChecks::Checked),
            )
            .unwrap();
        }
    }
    state.read_soa(ctx).unwrap().speed
}

#[test]
fn elastic_rotation_on_grid_contacts_gives_the_speeds_of_collision_v3() {
    let Some(ctx) = gpu() else { return };
    let _g = gpu_lock();
    let s = scene::load("gas:n=4000,layout=random,density=1.5", 5).unwrap();
    let mut gp = GridPipelines::new(ctx, WG, ShaderChecks::Checked).unwrap();
    let (mut a, soa) = scene_state(ctx, &s);
    let grid = GridState::new(ctx, &a, 2.0 * ATOM_RADIUS, s.min_ext, s.max_ext, false).unwrap();
    let via_grid = elastic_after(ctx, &mut a, &mut |st| {
        let mut enc = ctx.device.create_command_encoder(&Default::default());
        st.encode_clear_detection(&mut enc);
        gp.encode_collision(ctx, &mut enc, st, &grid, None).unwrap();
        ctx.queue.submit([enc.finish()]);
    });
    let (mut b, _) = scene_state(ctx, &s);
    let via_v3 = elastic_after(ctx, &mut b, &mut |st| {
        let mut p = Pipelines::new();
        dispatch_once(
            ctx,
            &mut p,
            st,
            PipelineKey {
                options: options::CONTACTS,
                ..PipelineKey::new(KernelId::CollisionV3, 64, ShaderChecks::Checked)
            },
        )
        .unwrap();
    });
    assert_eq!(a.read_contact_overflow(ctx).unwrap(), 0);
    let changed = (0..soa.speed.len())
        .filter(|&k| via_grid[k] != soa.speed[k])
        .count();
    assert!(
        changed > 500,
        "the response must act: {changed} speed components changed"
    );
    let differing = via_grid
        .iter()
        .zip(&via_v3)
        .filter(|(x, y)| x.to_bits() != y.to_bits())
        .count();
    assert_eq!(
        differing, 0,
        "speeds after the elastic response differ in {differing} components"
    );
}

// ---- Lennard-Jones ----

/// The LJ liquid with every atom moved by up to ±0.1 σ per axis (wrapped into the box): the
/// perfect lattice has forces that cancel to rounding, which no relative error can judge.
fn jittered_liquid(spec: &str, seed: u64) -> Scene {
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
fn walled_lj_gas(n: usize, seed: u64) -> Scene {
    walled_lj(&format!("gas:n={n}"), seed)
}

/// The gas generator's scene `spec` with walls and the Lennard-Jones force of [`walled_lj_gas`].
fn walled_lj(spec: &str, seed: u64) -> Scene {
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

struct LjRun {
    state: GpuState,
    soa: SoaState,
    grid: GridState,
    options: u32,
    rc: f64,
}

fn lj_setup(ctx: &GpuContext, s: &Scene, width: Option<f64>) -> LjRun {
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
fn grid_lj(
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

fn lj_v1(ctx: &GpuContext, r: &mut LjRun, options: u32) -> (Vec<f32>, Vec<f32>) {
    let mut p = Pipelines::new();
    let mut key = PipelineKey::new(KernelId::LjV1, 64, ShaderChecks::Checked);
    key.options = options | options::CUTOFF;
    dispatch_once(ctx, &mut p, &mut r.state, key).unwrap();
    r.state.set_params(ctx, WG, 0);
    let f = r.state.read_force(ctx).unwrap();
    let e = atoms_bench::gpu::read_buffer::<f32>(ctx, &r.state.epot, "epot").unwrap();
    (f, e)
}

fn rel_energy_error(a: &[f32], b: &[f64]) -> f64 {
    let num: f64 = a.iter().zip(b).map(|(x, y)| (*x as f64 - y).powi(2)).sum();
    let den: f64 = b.iter().map(|y| y * y).sum();
    (num / den).sqrt()
}

/// Grid forces (and energies) against the f64 twin and against lj-v1 with the cutoff.
fn check_lj(ctx: &GpuContext, gp: &mut GridPipelines, s: &Scene, width: Option<f64>, what: &str) {
    let mut r = lj_setup(ctx, s, width);
    let n = r.soa.n_atoms;
    let opts = r.options | options::ENERGY;
    let (f, e) = grid_lj(ctx, gp, &r, opts);
    let cfg = sim::lj_config(s).unwrap();
    assert_eq!(cfg.cutoff, Some(r.rc));
    let (reference, e_ref) = forces(&r.soa.pos_aos(), &cfg, usize::MAX);
    let gpu = sim::soa_to_aos(&f, n);
    let (rel, max) = force_errors(&gpu, &reference);
    assert!(
        rel < 1e-5,
        "{what} (dims {:?}): grid vs f64 twin rel L2 {rel:.3e} (max {max:.3e})",
        r.grid.dims()
    );
    let rel_e = rel_energy_error(&e[..n], &e_ref);
    assert!(rel_e < 1e-5, "{what}: energies vs twin rel L2 {rel_e:.3e}");
    let (f1, e1) = lj_v1(ctx, &mut r, opts);
    let (rel1, max1) = force_errors(&gpu, &sim::soa_to_aos(&f1, n));
    assert!(
        rel1 < 1e-5,
        "{what} (dims {:?}): grid vs lj-v1 rel L2 {rel1:.3e} (max {max1:.3e})",
        r.grid.dims()
    );
    let rel_e1 = rel_energy_error(
        &e[..n],
        &e1[..n].iter().map(|&x| x as f64).collect::<Vec<_>>(),
    );
    assert!(
        rel_e1 < 1e-5,
        "{what}: energies vs lj-v1 rel L2 {rel_e1:.3e}"
    );
    check_sorted(ctx, &r.grid, &r.soa);
}

#[test]
fn lj_liquid_forces_match_the_twin_and_lj_v1() {
    let Some(ctx) = gpu() else { return };
    let _g = gpu_lock();
    let mut gp = GridPipelines::new(ctx, WG, ShaderChecks::Checked).unwrap();
    let s = jittered_liquid("lj-liquid:n=2048", 1);
    let r = lj_setup(ctx, &s, None);
    assert_eq!(r.options & options::PERIODIC, options::PERIODIC);
    assert_eq!(r.grid.dims(), [5, 5, 5], "L = 13.4, rc = 2.5");
    drop(r);
    check_lj(ctx, &mut gp, &s, None, "lj-liquid n=2048");
    // Wider cells change the neighbour ranges, not the forces.
    check_lj(
        ctx,
        &mut gp,
        &s,
        Some(3.3),
        "lj-liquid n=2048, 4 cells per axis",
    );
}

#[test]
fn tiny_periodic_boxes_visit_each_cell_once() {
    let Some(ctx) = gpu() else { return };
    let _g = gpu_lock();
    let mut gp = GridPipelines::new(ctx, 32, ShaderChecks::Unchecked).unwrap();
    // L = 3.36 (1 cell per axis), 5.04 and 6.72 (2), 8.40 (3): with fewer than 3 cells every
    // atom must still be seen exactly once (minimum image), as lj-v1 sees it.
    for (n, cells) in [(32, 1u32), (108, 2), (256, 2), (500, 3)] {
        let s = jittered_liquid(&format!("lj-liquid:n={n}"), 7);
        let r = lj_setup(ctx, &s, None);
        assert_eq!(r.grid.dims(), [cells; 3], "n = {n}");
        drop(r);
        check_lj(ctx, &mut gp, &s, None, &format!("lj-liquid n={n}"));
    }
}

#[test]
fn walled_gas_forces_with_a_cutoff_match_the_twin_and_lj_v1() {
    let Some(ctx) = gpu() else { return };
    let _g = gpu_lock();
    let mut gp = GridPipelines::new(ctx, WG, ShaderChecks::Checked).unwrap();
    let s = walled_lj_gas(3000, 4);
    assert_eq!(
        sim::apply_lj_params(&mut GpuParams::default(), &s) & options::PERIODIC,
        0
    );
    check_lj(ctx, &mut gp, &s, None, "walled gas");
    check_lj(ctx, &mut gp, &s, Some(1.05), "walled gas, cells of rc");
    // Attraction only, through the same grid.
    let mut a = s.clone();
    let mut p = a.physics;
    p.lj.as_mut().unwrap().attraction_only = true;
    a.set_physics(p);
    check_lj(ctx, &mut gp, &a, None, "walled gas, attraction only");
}

#[test]
fn lj_grid_forces_are_bitwise_reproducible() {
    let Some(ctx) = gpu() else { return };
    let _g = gpu_lock();
    let s = jittered_liquid("lj-liquid:n=2048", 3);
    let r = lj_setup(ctx, &s, None);
    let opts = r.options | options::ENERGY;
    let mut gp = GridPipelines::new(ctx, WG, ShaderChecks::Checked).unwrap();
    let first = grid_lj(ctx, &mut gp, &r, opts);
    // Another pipeline set, another workgroup size: the sum order is the grid's, not the threads'.
    let mut gp2 = GridPipelines::new(ctx, 128, ShaderChecks::Unchecked).unwrap();
    for which in [0, 1, 0] {
        let g = if which == 0 { &mut gp } else { &mut gp2 };
        let again = grid_lj(ctx, g, &r, opts);
        let bits = |v: &[f32]| v.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
        assert_eq!(bits(&first.0), bits(&again.0), "forces differ between runs");
        assert_eq!(
            bits(&first.1),
            bits(&again.1),
            "energies differ between runs"
        );
    }
}

#[test]
fn lj_through_a_walled_grid_is_refused_for_a_periodic_box_or_a_short_range() {
    let Some(ctx) = gpu() else { return };
    let _g = gpu_lock();
    let s = jittered_liquid("lj-liquid:n=256", 1);
    let r = lj_setup(ctx, &s, None);
    let walls = GridState::new(ctx, &r.state, 2.5, s.min_ext, s.max_ext, false).unwrap();
    let short = GridState::new(ctx, &r.state, 2.0, s.min_ext, s.max_ext, true).unwrap();
    let mut gp = GridPipelines::new(ctx, WG, ShaderChecks::Checked).unwrap();
    let mut enc = ctx.device.create_command_encoder(&Default::default());
    let e = gp
        .encode_lj(ctx, &mut enc, &r.state, &walls, r.options, None)
        .unwrap_err()
        .to_string();
    assert!(e.contains("periodic grid"), "{e}");
    let e = gp
        .encode_lj(ctx, &mut enc, &r.state, &short, r.options, None)
        .unwrap_err()
        .to_string();
    assert!(e.contains("cutoff"), "{e}");
    let e = gp
        .encode_lj(ctx, &mut enc, &r.state, &r.grid, 1 << 9, None)
        .unwrap_err();
    assert!(matches!(e, GpuError::Kernel { .. }), "{e}");
}

// ---- timing ----

#[test]
fn phase_timestamps_cover_the_call() {
    let Some(ctx) = gpu() else { return };
    if !ctx.caps.timestamps {
        eprintln!("SKIPPED: adapter has no timestamp queries");
        return;
    }
    let _g = gpu_lock();
    let s = scene::load("gas:n=3000,layout=random", 1).unwrap();
    let (state, _) = scene_state(ctx, &s);
    let grid = GridState::new(ctx, &state, 0.4, s.min_ext, s.max_ext, false).unwrap();
    let mut gp = GridPipelines::new(ctx, WG, ShaderChecks::Checked).unwrap();
    let t = grid::measure_phases(ctx, &mut gp, &state, &grid, GridSearch::Collision, 3).unwrap();
    assert!(
        t.binning_ns > 0.0 && t.sort_ns > 0.0 && t.search_ns > 0.0,
        "{t:?}"
    );
    assert!(t.total_ns >= t.binning_ns + t.search_ns, "{t:?}");
    assert_eq!(Phase::ALL.map(Phase::name), ["binning", "sort", "search"]);
    // The explicit form works too.
    let qs = ctx.device.create_query_set(&wgpu::QuerySetDescriptor {
        label: None,
        ty: wgpu::QueryType::Timestamp,
        count: 6,
    });
    let ts = PhaseTimestamps {
        query_set: &qs,
        phases: [(0, 1), (2, 3), (4, 5)],
    };
    let mut enc = ctx.device.create_command_encoder(&Default::default());
    state.encode_clear_detection(&mut enc);
    gp.encode_collision(ctx, &mut enc, &state, &grid, Some(&ts))
        .unwrap();
    ctx.queue.submit([enc.finish()]);
    ctx.wait().unwrap();
}

fn env_or<T: std::str::FromStr>(name: &str, default: T) -> T {
    std::env::var(name)
        .ok()
        .and_then(|v| v.parse().ok())
        .unwrap_or(default)
}

/// Median GPU time in ms of `encode` (timestamps around the whole call) via bench::timing.
fn measured_ms(
    ctx: &GpuContext,
    calls: u32,
    encode: impl FnMut(&mut wgpu::CommandEncoder, Option<PassTimestamps<'_>>) -> Result<(), GpuError>,
) -> f64 {
    let settings = TimingSettings {
        warmup: 1,
        min_samples: calls,
        max_samples: calls,
        target_rel_noise: 0.0,
        budget_s: 30.0,
    };
    let m = measure(ctx, &settings, false, encode).unwrap();
    m.samples.summary().map_or(f64::NAN, |s| s.median * 1e-6)
}

/// Phase times of the random gas (at several cell widths and sizes) and of the LJ liquid,
/// printed, with the all-pairs kernels (collision-v3, lj-v1 with the cutoff) for comparison
/// when GRID_TIMING_ALL_PAIRS=1 (slow on lavapipe beyond a few thousand atoms). Knobs:
/// GRID_TIMING_NS (gas sizes, comma-separated; default 65536; 0 skips), GRID_TIMING_LJ_NS (liquid
/// sizes; default 32000; 0 skips), GRID_TIMING_CALLS, GRID_TIMING_WIDTHS (comma-separated; 0 = default).
/// `cargo test --test it grid_phase_timings -- --ignored --nocapture`
#[test]
#[ignore]
fn grid_phase_timings() {
    let Some(ctx) = gpu() else { return };
    let _g = gpu_lock();
    let calls: u32 = env_or("GRID_TIMING_CALLS", 5);
    let list = |name: &str, default: &str| -> Vec<f64> {
        std::env::var(name)
            .unwrap_or_else(|_| default.into())
            .split(',')
            .map(|w| w.trim().parse().expect("comma-separated numbers"))
            .collect()
    };
    let sizes = list("GRID_TIMING_NS", "65536");
    let widths = list("GRID_TIMING_WIDTHS", "0");
    let liquid_sizes = list("GRID_TIMING_LJ_NS", "32000");
    let all_pairs = std::env::var("GRID_TIMING_ALL_PAIRS").is_ok_and(|v| v == "1");
    eprintln!(
        "adapter: {} ({}), {calls} calls per point, medians of GPU timestamps",
        ctx.record.name, ctx.record.backend
    );
    let mut gp = GridPipelines::new(ctx, WG, ShaderChecks::Unchecked).unwrap();
    let mut p = Pipelines::new();
    let ms = |ns: f64| ns * 1e-6;
    for n in sizes.into_iter().map(|n| n as usize).filter(|&n| n > 0) {
        let s = scene::load(&format!("gas:n={n},layout=random"), 1).unwrap();
        let (state, _) = scene_state(ctx, &s);
        for &width in &widths {
            let grid = if width == 0.0 {
                GridState::new(ctx, &state, 0.4, s.min_ext, s.max_ext, false).unwrap()
            } else {
                GridState::with_width(ctx, &state, 0.4, width, s.min_ext, s.max_ext, false).unwrap()
            };
            let t = grid::measure_phases(ctx, &mut gp, &state, &grid, GridSearch::Collision, calls)
                .unwrap();
            eprintln!(
                "gas n={n} collision grid {:?} width {:.3} ({:.2} cells/atom): binning {:.3} ms, sort {:.3} ms, search {:.3} ms, total {:.3} ms",
                grid.dims(),
                grid.cell_width()[0],
                grid.n_cells() as f64 / n as f64,
                ms(t.binning_ns),
                ms(t.sort_ns),
                ms(t.search_ns),
                ms(t.total_ns)
            );
        }
        if all_pairs {
            let grid = GridState::new(ctx, &state, 0.4, s.min_ext, s.max_ext, false).unwrap();
            let g = measured_ms(ctx, calls, |enc, ts| {
                state.encode_clear_detection(enc);
                gp.encode_spanned(ctx, enc, &state, &grid, GridSearch::Collision, ts)
            });
            let key = PipelineKey::new(KernelId::CollisionV3, 64, ShaderChecks::Unchecked);
            let v3 = measured_ms(ctx, calls, |enc, ts| {
                state.encode_clear_detection(enc);
                p.encode(ctx, enc, &state, key, ts)
            });
            eprintln!(
                "gas n={n}: grid (default width) {g:.3} ms, collision-v3 {v3:.3} ms, ratio {:.1}",
                v3 / g
            );
        }
    }
    for liquid_n in liquid_sizes
        .into_iter()
        .map(|n| n as usize)
        .filter(|&n| n > 0)
    {
        let s = jittered_liquid(&format!("lj-liquid:n={liquid_n}"), 1);
        let r = lj_setup(ctx, &s, None);
        let t = grid::measure_phases(
            ctx,
            &mut gp,
            &r.state,
            &r.grid,
            GridSearch::Lj(r.options),
            calls,
        )
        .unwrap();
        eprintln!(
            "lj-liquid n={} grid {:?}: binning {:.3} ms, sort {:.3} ms, search {:.3} ms, total {:.3} ms",
            r.soa.n_atoms,
            r.grid.dims(),
            ms(t.binning_ns),
            ms(t.sort_ns),
            ms(t.search_ns),
            ms(t.total_ns)
        );
        if all_pairs {
            let mut key = PipelineKey::new(KernelId::LjV1, 64, ShaderChecks::Unchecked);
            key.options = r.options;
            let v1 = measured_ms(ctx, calls, |enc, ts| p.encode(ctx, enc, &r.state, key, ts));
            eprintln!(
                "lj-liquid n={}: lj-v1 with the cutoff {v1:.3} ms, ratio {:.1}",
                r.soa.n_atoms,
                v1 / ms(t.total_ns)
            );
        }
    }
}

// ---- Verlet neighbour list (lj-verlet) ----

/// lj-verlet's forces and energies (SoA f32) through `p`, whose lists persist between calls.
fn verlet_lj(
    ctx: &GpuContext,
    p: &mut Pipelines,
    state: &mut GpuState,
    options: u32,
) -> (Vec<f32>, Vec<f32>) {
    let mut key = PipelineKey::new(KernelId::LjVerlet, WG, ShaderChecks::Checked);
    key.options = options | options::CUTOFF;
    dispatch_once(ctx, p, state, key).unwrap();
    let f = state.read_force(ctx).unwrap();
    let e = atoms_bench::gpu::read_buffer::<f32>(ctx, &state.epot, "epot").unwrap();
    (f, e)
}

/// The distance of atoms i and j of `pos` in the box of `s` (minimum image when `periodic`).
fn image_dist(s: &Scene, pos: &[[f64; 3]], i: usize, j: usize, periodic: bool) -> f64 {
    (0..3)
        .map(|c| {
            let len = s.max_ext[c] - s.min_ext[c];
            let mut d = pos[i][c] - pos[j][c];
            if periodic {
                d -= len * (d / len).round();
            }
            d * d
        })
        .sum::<f64>()
        .sqrt()
}

/// Every j != i within `range` of i (minimum image when `periodic`), by increasing j, in f64.
fn pairs_within(s: &Scene, pos: &[[f64; 3]], range: f64, periodic: bool) -> Vec<Vec<u32>> {
    (0..pos.len())
        .map(|i| {
            (0..pos.len())
                .filter(|&j| j != i && image_dist(s, pos, i, j, periodic) < range)
                .map(|j| j as u32)
                .collect()
        })
        .collect()
}

/// lj-verlet against the f64 twin and lj-cell's grid on `s`; returns the pipelines (with the
/// list) and the state for further steps.
fn check_verlet(ctx: &GpuContext, s: &Scene, what: &str) -> (Pipelines, LjRun) {
    let mut r = lj_setup(ctx, s, None);
    let n = r.soa.n_atoms;
    let opts = r.options | options::ENERGY;
    let mut p = Pipelines::new();
    let (f, e) = verlet_lj(ctx, &mut p, &mut r.state, opts);
    let cfg = sim::lj_config(s).unwrap();
    let (reference, e_ref) = forces(&r.soa.pos_aos(), &cfg, usize::MAX);
    let gpu = sim::soa_to_aos(&f, n);
    let (rel, max) = force_errors(&gpu, &reference);
    assert!(
        rel < 1e-5,
        "{what}: lj-verlet vs f64 twin rel L2 {rel:.3e} (max {max:.3e})"
    );
    let rel_e = rel_energy_error(&e[..n], &e_ref);
    assert!(rel_e < 1e-5, "{what}: energies vs twin rel L2 {rel_e:.3e}");
    let mut gp = GridPipelines::new(ctx, WG, ShaderChecks::Checked).unwrap();
    let (fc, _) = grid_lj(ctx, &mut gp, &r, opts);
    let (rel_c, max_c) = force_errors(&gpu, &sim::soa_to_aos(&fc, n));
    assert!(
        rel_c < 1e-5,
        "{what}: lj-verlet vs lj-cell rel L2 {rel_c:.3e} (max {max_c:.3e})"
    );
    (p, r)
}

fn only_list(p: &Pipelines, ctx: &GpuContext) -> atoms_bench::grid::verlet::VerletStats {
    let stats = p.verlet_stats(ctx).unwrap();
    assert_eq!(stats.len(), 1, "one Verlet list");
    stats[0]
}

#[test]
fn verlet_lists_hold_every_pair_within_rc_plus_skin_and_give_the_forces_of_the_twin() {
    let Some(ctx) = gpu() else { return };
    let _g = gpu_lock();
    for (spec_scene, what) in [
        (jittered_liquid("lj-liquid:n=2048", 1), "lj-liquid n=2048"),
        (walled_lj_gas(3000, 2), "walled gas n=3000"),
    ] {
        let (p, r) = check_verlet(ctx, &spec_scene, what);
        let stats = only_list(&p, ctx);
        assert_eq!(stats.builds, 1, "{what}: the first call builds");
        stats.check().unwrap();
        let skin = atoms_bench::grid::verlet::DEFAULT_SKIN;
        let periodic = r.options & options::PERIODIC != 0;
        let want = pairs_within(&spec_scene, &r.soa.pos_aos(), r.rc + skin, periodic);
        let mut key = PipelineKey::new(KernelId::LjVerlet, WG, ShaderChecks::Checked);
        key.options = r.options;
        let mut p = p;
        let (_, list) = p.verlet_for(ctx, &r.state, key).unwrap();
        let got = list.read_lists(ctx).unwrap();
        // Only pairs within rounding of rc + skin (the f32 list range is widened by 1e-6) may
        // differ from the f64 pairs within rc + skin.
        let pos = r.soa.pos_aos();
        let dist = |i: usize, j: usize| image_dist(&spec_scene, &pos, i, j, periodic);
        let range = r.rc + skin;
        for i in 0..want.len() {
            assert!(
                got[i].windows(2).all(|w| w[0] < w[1]),
                "{what}: list of {i} is sorted"
            );
            let only_got = got[i].iter().filter(|j| !want[i].contains(j));
            let only_want = want[i].iter().filter(|j| !got[i].contains(j));
            for &j in only_got.chain(only_want) {
                let d = dist(i, j as usize);
                assert!(
                    (d - range).abs() <= 1e-5 * range,
                    "{what}: pair ({i}, {j}) at {d} differs from the f64 list (range {range})"
                );
            }
        }
        assert_eq!(
            stats.max_neighbours as usize,
            got.iter().map(Vec::len).max().unwrap(),
            "{what}: max neighbour count"
        );
    }
}

#[test]
fn verlet_params_layout_and_capacity_match_wgsl() {
    use atoms_bench::grid::verlet::{VerletParams, NBR_CAPACITY};
    let module = parse(GridKernel::VerletBuild);
    let (handle, ty) = module
        .types
        .iter()
        .find(|(_, t)| t.name.as_deref() == Some("VerletParams"))
        .expect("struct VerletParams");
    let mut layouter = naga::proc::Layouter::default();
    layouter.update(module.to_ctx()).unwrap();
    let naga::TypeInner::Struct { members, .. } = &ty.inner else {
        panic!("VerletParams is not a struct")
    };
    assert_eq!(
        layouter[handle].size as usize,
        std::mem::size_of::<VerletParams>()
    );
    let host = [
        (
            "list_range2",
            std::mem::offset_of!(VerletParams, list_range2),
        ),
        ("half_skin2", std::mem::offset_of!(VerletParams, half_skin2)),
        (
            "cell_capacity",
            std::mem::offset_of!(VerletParams, cell_capacity),
        ),
        ("stride", std::mem::offset_of!(VerletParams, stride)),
    ];
    assert_eq!(members.len(), host.len());
    for (m, (name, off)) in members.iter().zip(host) {
        assert_eq!(m.name.as_deref(), Some(name));
        assert_eq!(m.offset as usize, off, "offset of VerletParams.{name}");
    }
    let (_, c) = module
        .constants
        .iter()
        .find(|(_, c)| c.name.as_deref() == Some("NBR_CAPACITY"))
        .expect("const NBR_CAPACITY");
    let naga::Expression::Literal(naga::Literal::U32(v)) = module.global_expressions[c.init] else {
        panic!("NBR_CAPACITY is not a u32 literal")
    };
    assert_eq!(
        v, NBR_CAPACITY,
        "NBR_CAPACITY in verlet_common.wgsl and src/grid/verlet.rs"
    );
}

/// Moves every atom of the state by `shift(i)` (f64 twin positions updated alike).
fn shift_atoms(ctx: &GpuContext, r: &mut LjRun, shift: impl Fn(usize) -> [f64; 3]) {
    let mut pos = r.soa.pos_aos();
    for (i, p) in pos.iter_mut().enumerate() {
        let d = shift(i);
        for c in 0..3 {
            p[c] += d[c];
        }
    }
    let speed = r.soa.speed_aos();
    r.soa = SoaState::from_aos(&pos, &speed);
    r.state.write_soa(ctx, &r.soa);
}

#[test]
fn verlet_lists_are_rebuilt_exactly_when_an_atom_moves_half_the_skin() {
    let Some(ctx) = gpu() else { return };
    let _g = gpu_lock();
    let s = walled_lj_gas(2000, 4);
    let (mut p, mut r) = check_verlet(ctx, &s, "walled gas n=2000");
    let opts = r.options;
    let cfg = sim::lj_config(&s).unwrap();
    let half = 0.5 * atoms_bench::grid::verlet::DEFAULT_SKIN;
    // Every atom moves 0.4 · skin/2 along a direction of its own, twice: 0.8 · skin/2 in all,
    // no rebuild, and the old list still gives the twin's forces at the new positions.
    for round in 1..=2 {
        shift_atoms(ctx, &mut r, |i| {
            let a = i as f64 * 0.7;
            let u = [a.cos() * 0.6, a.sin() * 0.6, 0.8];
            u.map(|x| x * 0.4 * half)
        });
        let (f, _) = verlet_lj(ctx, &mut p, &mut r.state, opts);
        assert_eq!(
            only_list(&p, ctx).builds,
            1,
            "round {round}: no rebuild below skin/2"
        );
        let (reference, _) = forces(&r.soa.pos_aos(), &cfg, usize::MAX);
        let (rel, max) = force_errors(&sim::soa_to_aos(&f, r.soa.n_atoms), &reference);
        assert!(
            rel < 1e-5,
            "round {round}: stale list vs twin rel L2 {rel:.3e} (max {max:.3e})"
        );
    }
    // One atom goes on along its direction to 1.1 · skin/2 from where the list was built.
    shift_atoms(ctx, &mut r, |i| {
        if i == 17 {
            let a = i as f64 * 0.7;
            [a.cos() * 0.6, a.sin() * 0.6, 0.8].map(|x| x * 0.3 * half)
        } else {
            [0.0; 3]
        }
    });
    let (f, _) = verlet_lj(ctx, &mut p, &mut r.state, opts);
    assert_eq!(only_list(&p, ctx).builds, 2, "an atom past skin/2 rebuilds");
    let (reference, _) = forces(&r.soa.pos_aos(), &cfg, usize::MAX);
    let (rel, _) = force_errors(&sim::soa_to_aos(&f, r.soa.n_atoms), &reference);
    assert!(rel < 1e-5, "after the rebuild: rel L2 {rel:.3e}");
}

#[test]
fn a_verlet_list_that_loses_pairs_is_an_error() {
    let Some(ctx) = gpu() else { return };
    let _g = gpu_lock();
    // Density 14 with rc + skin = 1.35: about 144 neighbours per atom, more than NBR_CAPACITY,
    // in cells that do not overflow (the jittered grid is uniform).
    let s = walled_lj("gas:n=4000,density=14", 5);
    let mut r = lj_setup(ctx, &s, None);
    let mut p = Pipelines::new();
    let _ = verlet_lj(ctx, &mut p, &mut r.state, r.options);
    let stats = only_list(&p, ctx);
    assert!(
        stats.list_overflow > 0 && stats.cell_overflow == 0,
        "{stats:?}"
    );
    let err = stats.check().unwrap_err().to_string();
    assert!(
        err.contains("lj-verlet") && err.contains("NBR_CAPACITY") && err.contains("128"),
        "{err}"
    );
    // 400 atoms squeezed into a corner of the same box: cells overflow first.
    let mut s = walled_lj_gas(400, 5);
    let mut rng = SplitMix64::new(9);
    for p in &mut s.pos {
        *p = [0; 3].map(|_| 1.0 + rng.uniform(0.0, 1.5));
    }
    let mut r = lj_setup(ctx, &s, None);
    let mut p = Pipelines::new();
    let _ = verlet_lj(ctx, &mut p, &mut r.state, r.options);
    let stats = only_list(&p, ctx);
    assert!(stats.cell_overflow > 0, "{stats:?}");
    let err = stats.check().unwrap_err().to_string();
    assert!(err.contains("cell of the list's grid full"), "{err}");
}

#[test]
fn verlet_steps_follow_lj_cell_on_the_liquid() {
    let Some(ctx) = gpu() else { return };
    let _g = gpu_lock();
    let s = scene::load("lj-liquid:n=2048", 3).unwrap();
    let mut energies = Vec::new();
    for k in [KernelId::LjCell, KernelId::LjVerlet] {
        let opts = sim::SimOptions {
            lj_kernel: k,
            ..sim::SimOptions::default()
        };
        let mut simulation = sim::Simulation::new(ctx, &s, opts).unwrap();
        let (ke0, pe0) = simulation.energy().unwrap();
        simulation.run(100).unwrap();
        let (ke1, pe1) = simulation.energy().unwrap();
        let stats = simulation.verlet_stats().unwrap();
        assert_eq!(stats.is_some(), k == KernelId::LjVerlet);
        if let Some(v) = stats {
            assert!(
                v.builds > 1 && v.builds < 100,
                "rebuilds along 100 steps: {v:?}"
            );
        }
        let soa = simulation.state.read_soa(ctx).unwrap();
        energies.push(((ke0 + pe0), (ke1 + pe1), soa));
    }
    let (c, v) = (&energies[0], &energies[1]);
    assert!(
        (c.0 - v.0).abs() <= 1e-6 * c.0.abs(),
        "initial energies {} vs {}",
        c.0,
        v.0
    );
    // The same terms in another order: trajectories part only by f32 rounding over 100 steps.
    eprintln!("final energies: lj-cell {}, lj-verlet {}", c.1, v.1);
    assert!(
        (c.1 - v.1).abs() <= 1e-5 * c.1.abs(),
        "final energies {} vs {}",
        c.1,
        v.1
    );
    // Displacements over the run (minimum image), not positions, whose size is the box's.
    let len: Vec<f64> = (0..3).map(|k| s.max_ext[k] - s.min_ext[k]).collect();
    let moved = |soa: &SoaState| -> Vec<[f64; 3]> {
        soa.pos_aos()
            .iter()
            .zip(&s.pos)
            .map(|(p, p0)| {
                std::array::from_fn(|k| {
                    let d = p[k] - p0[k];
                    d - len[k] * (d / len[k]).round()
                })
            })
            .collect()
    };
    let (ddisp, _) = force_errors(&moved(&v.2), &moved(&c.2));
    eprintln!("displacements differ by rel L2 {ddisp:.3e}");
    assert!(
        ddisp < 1e-4,
        "displacements over 100 steps differ by rel L2 {ddisp:.3e}"
    );
}

#[test]
fn a_verlet_list_without_skin_rebuilds_every_step_and_loses_no_pair() {
    let Some(ctx) = gpu() else { return };
    let _g = gpu_lock();
    let s = walled_lj_gas(2000, 6);
    let mut r = lj_setup(ctx, &s, None);
    let cfg = sim::lj_config(&s).unwrap();
    let mut p = Pipelines::new();
    p.set_verlet_skin(0.0);
    for round in 0..3u32 {
        if round > 0 {
            shift_atoms(ctx, &mut r, |i| [1e-4 * (i % 7) as f64, 0.0, -1e-4]);
        }
        let (f, _) = verlet_lj(ctx, &mut p, &mut r.state, r.options);
        let stats = only_list(&p, ctx);
        assert_eq!(stats.builds, round + 1, "skin 0: every move rebuilds");
        let (reference, _) = forces(&r.soa.pos_aos(), &cfg, usize::MAX);
        let (rel, max) = force_errors(&sim::soa_to_aos(&f, r.soa.n_atoms), &reference);
        assert!(
            rel < 1e-5,
            "skin 0, round {round}: rel L2 {rel:.3e} (max {max:.3e})"
        );
    }
}
