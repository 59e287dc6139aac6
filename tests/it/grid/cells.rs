//! The cell-list contract: the GridParams layout, the prefix scan, the counting sort, grid collisions against the twin and collision-v3, and the elastic response on grid contacts.

use atoms_bench::cpu::collision::{check_pairs, colliding_pairs_grid};
use atoms_bench::gpu::shader::options;
use atoms_bench::gpu::shader::ShaderChecks;
use atoms_bench::gpu::{GpuContext, GpuState, SoaState};
use atoms_bench::grid::kernels::GridKernel;
use atoms_bench::grid::scan::{scan_exclusive, Scanner, SCAN_ITEMS};
use atoms_bench::grid::{GridParams, GridPipelines, GridState};
use atoms_bench::kernels::pipelines::{dispatch_once, DeviceState, PipelineKey, Pipelines};
use atoms_bench::kernels::KernelId;
use atoms_bench::scene::{self, SplitMix64, ATOM_RADIUS};
use atoms_bench::sim;
use wgpu::naga;

use crate::{gpu, gpu_lock};

use super::{check_sorted, parse, scene_state, state_of, WG};

// ---- shaders (naga, no GPU) ----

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

// ---- collision helpers ----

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

fn v3_pairs(ctx: &GpuContext, state: &mut DeviceState) -> (Vec<(u32, u32)>, Vec<u32>) {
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
    state: &mut DeviceState,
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

// ---- the scan ----

/// Atoms at NaN, infinite and huge coordinates still get one slot each in a cell of the grid,
/// the cell grid-bin gave them (grid-order recomputes it from the same bits), on walls and
/// periodic grids, through both sorts and both check modes.
#[test]
fn non_finite_positions_keep_the_sort_a_permutation() {
    let Some(ctx) = gpu() else { return };
    let _g = gpu_lock();
    let odd = [
        f64::NAN,
        f64::INFINITY,
        f64::NEG_INFINITY,
        1e30,
        -1e30,
        3e9,
        -3e9,
    ];
    let ext = [2.0, 2.0, 2.0];
    let mut rng = SplitMix64::new(21);
    let n = 600;
    let pos: Vec<[f64; 3]> = (0..n)
        .map(|k| {
            let mut p = [0, 1, 2].map(|c| rng.uniform(0.0, ext[c]));
            if k % 5 == 0 {
                p[k % 3] = odd[(k / 5) % odd.len()];
            }
            p
        })
        .collect();
    for checks in [ShaderChecks::Checked, ShaderChecks::Unchecked] {
        let mut gp = GridPipelines::new(ctx, 64, checks).unwrap();
        for periodic in [false, true] {
            let (state, _) = state_of(ctx, &pos, &vec![[0.0; 3]; n], [0.0; 3], ext);
            let mut grid =
                GridState::with_width(ctx, &state, 0.4, 0.4, [0.0; 3], ext, periodic).unwrap();
            for one_pass in [true, false] {
                assert_eq!(grid.set_scan_in_scatter(one_pass), one_pass);
                grid_pairs(ctx, &mut gp, &state, &grid);
                let lists = grid.read_cells(ctx).unwrap();
                let what = format!("periodic {periodic}, one-pass {one_pass}, {checks}");
                assert_eq!(*lists.cell_start.last().unwrap() as usize, n, "{what}");
                let mut seen = vec![false; n];
                for c in 0..grid.n_cells() as usize {
                    let (a, b) = (
                        lists.cell_start[c] as usize,
                        lists.cell_start[c + 1] as usize,
                    );
                    for &i in &lists.sorted_index[a..b] {
                        assert!(!seen[i as usize], "{what}: atom {i} sorted twice");
                        seen[i as usize] = true;
                        assert_eq!(lists.cell_of[i as usize] as usize, c, "{what}: atom {i}");
                    }
                }
                assert!(seen.iter().all(|&s| s), "{what}: an atom lost its slot");
            }
        }
    }
}

/// A grid of at most SCATTER_SCAN_CELLS entries sorts in one pass (grid-scatter-scan, its counts
/// in their own buffer, cleared by grid-order): the same cell lists and pairs as the clear, scan
/// and scatter passes, call after call, with more cells than atoms, at the limit and past it.
#[test]
fn the_one_pass_sort_of_small_grids_gives_the_cell_lists_of_the_scan() {
    use atoms_bench::grid::kernels::SCATTER_SCAN_CELLS;
    let Some(ctx) = gpu() else { return };
    let _g = gpu_lock();
    let w = 0.4;
    for checks in [ShaderChecks::Checked, ShaderChecks::Unchecked] {
        let mut gp = GridPipelines::new(ctx, 64, checks).unwrap();
        // (cells per axis, atoms): far more cells than atoms; the largest small grid; one more.
        for (dims, n) in [
            ([20, 15, 10], 300),
            ([37, 83, 1], 4000),
            ([64, 48, 1], 4000),
        ] {
            let ext = dims.map(|d| d as f64 * w * 1.0015);
            let mut rng = SplitMix64::new(7 + n as u64);
            let pos: Vec<[f64; 3]> = (0..n)
                .map(|_| [0, 1, 2].map(|c| rng.uniform(0.0, ext[c])))
                .collect();
            let (mut state, soa) = state_of(ctx, &pos, &vec![[0.0; 3]; n], [0.0; 3], ext);
            let mut grid = GridState::with_width(ctx, &state, w, w, [0.0; 3], ext, false).unwrap();
            assert_eq!(grid.dims(), dims);
            let small = grid.n_cells() < SCATTER_SCAN_CELLS;
            assert_eq!(grid.scans_in_scatter(), small, "{dims:?}");
            assert_eq!(
                small,
                dims != [64, 48, 1],
                "{dims:?}: the cases straddle the limit"
            );
            let what = format!("{dims:?} {checks}");
            let first = check_collisions(ctx, &mut gp, &mut state, &soa, &grid, &what);
            check_sorted(ctx, &grid, &soa, None);
            let lists = grid.read_cells(ctx).unwrap();
            for on in [true, false, true] {
                assert_eq!(grid.set_scan_in_scatter(on), on && small);
                let again = check_collisions(ctx, &mut gp, &mut state, &soa, &grid, &what);
                assert_eq!(again, first, "{what}, one-pass sort {on}: pairs");
                assert_eq!(
                    grid.read_cells(ctx).unwrap(),
                    lists,
                    "{what}, one-pass sort {on}"
                );
            }
        }
    }
}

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
            check_sorted(ctx, &grid, &soa, None);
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
                check_sorted(ctx, &grid, &soa, None);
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
    check_sorted(ctx, &grid, &soa, None);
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
    // A state made without contact lists cannot record contacts through the grid.
    let soa = SoaState::from_aos(&[[1.0; 3], [1.3, 1.0, 1.0]], &[[0.0; 3]; 2]);
    let plain = atoms_bench::gpu::StateDesc::plain([0.0; 3], [4.0; 3], ATOM_RADIUS, 64);
    let bare = GpuState::new(ctx, &soa, &plain).unwrap();
    let grid = GridState::new(ctx, &bare, 0.4, [0.0; 3], [4.0; 3], false).unwrap();
    let err = gp
        .encode_collision(ctx, &mut enc, &bare, &grid, None)
        .unwrap_err()
        .to_string();
    assert!(err.contains("contact lists"), "{err}");
}

// ---- elastic response on top of the grid ----

/// Detection then 8 sequential rounds of contact-select + elastic-rotation; returns the speeds.
fn elastic_after(
    ctx: &GpuContext,
    state: &mut DeviceState,
    detect: &mut dyn FnMut(&mut DeviceState),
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

/// The cells-per-atom setting reaches the cell lists a kernel builds: fewer, wider cells at 1
/// than at 8, each within its bound; changing it drops the lists already made.
#[test]
fn the_cells_per_atom_setting_sizes_the_cell_lists() {
    let Some(ctx) = gpu() else { return };
    let _g = gpu_lock();
    let s = scene::load("gas:n=5000,layout=random", 1).unwrap();
    let (mut state, _) = scene_state(ctx, &s);
    let mut pipelines = Pipelines::new();
    let key = PipelineKey::new(KernelId::CollisionGrid, WG, ShaderChecks::Checked);
    let mut cells = |state: &mut DeviceState, c: Option<f64>| {
        state.set_cells_per_atom(c);
        let (_, _, grid) = pipelines.grid_for(ctx, state, key).unwrap();
        grid.dims()
    };
    let eight = cells(&mut state, Some(8.0));
    let one = cells(&mut state, Some(1.0));
    let count = |d: [u32; 3]| d.iter().map(|&x| x as u64).product::<u64>();
    assert!(count(one) <= 5000, "{one:?}");
    assert!(count(eight) <= 8 * 5000, "{eight:?}");
    assert!(
        one.iter().zip(eight).all(|(a, b)| *a < b),
        "{one:?} against {eight:?}"
    );
    let default = cells(&mut state, None);
    let expected = atoms_bench::grid::default_cells_per_atom(&ctx.record.device_type);
    assert_eq!(default, if expected == 1.0 { one } else { eight });
}
