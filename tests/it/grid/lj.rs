//! Lennard-Jones forces through the grid (lj-cell) against the f64 twin and lj-v1, and its refusals.

use atoms_bench::cpu::lj::{force_errors, forces};
use atoms_bench::gpu::shader::options;
use atoms_bench::gpu::shader::ShaderChecks;
use atoms_bench::gpu::{GpuContext, GpuError, GpuParams};
use atoms_bench::grid::{GridPipelines, GridState};
use atoms_bench::kernels::pipelines::{dispatch_once, PipelineKey, Pipelines};
use atoms_bench::kernels::KernelId;
use atoms_bench::scene::Scene;
use atoms_bench::sim;

use crate::{gpu, gpu_lock};

use super::{
    check_sorted, grid_lj, jittered_liquid, lj_setup, rel_energy_error, walled_lj_gas, LjRun, WG,
};

// ---- Lennard-Jones ----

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
    let folded = (opts & options::PERIODIC != 0).then_some(r.state.params.box_len);
    check_sorted(ctx, &r.grid, &r.soa, folded);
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
    // Every split of an atom's search among threads (a CPU adapter picks 1 by itself).
    for split in atoms_bench::grid::LJ_SPLITS {
        gp.set_lj_split(Some(split)).unwrap();
        check_lj(
            ctx,
            &mut gp,
            &s,
            None,
            &format!("lj-liquid n=2048, split {split}"),
        );
        // Wider cells change the neighbour ranges, not the forces.
        check_lj(
            ctx,
            &mut gp,
            &s,
            Some(3.3),
            &format!("lj-liquid n=2048, 4 cells per axis, split {split}"),
        );
    }
    // A split the kernel cannot take is refused, naming the choices.
    let err = gp.set_lj_split(Some(2)).unwrap_err().to_string();
    assert!(err.contains("[1, 3, 9]"), "{err}");
}

/// Periodic forces search each range with one image shift, on positions that grid-order folds
/// into the image of their cell: atoms whole box lengths away, on the upper face and on the
/// lower one feel the forces of the twin and of lj-v1 (both minimum image), at every split.
#[test]
fn atoms_outside_the_periodic_box_feel_the_forces_of_their_image() {
    let Some(ctx) = gpu() else { return };
    let _g = gpu_lock();
    let mut gp = GridPipelines::new(ctx, WG, ShaderChecks::Checked).unwrap();
    let mut s = jittered_liquid("lj-liquid:n=2048", 9);
    let len = [0, 1, 2].map(|c| s.max_ext[c] - s.min_ext[c]);
    for (k, p) in s.pos.iter_mut().enumerate().filter(|(k, _)| k % 7 == 0) {
        let c = k % 3;
        match (k / 7) % 6 {
            0 => p[c] = s.max_ext[c],
            1 => p[c] = s.min_ext[c],
            m => p[c] += [-2.0, -1.0, 1.0, 2.0][m - 2] * len[c],
        }
    }
    let outside = s
        .pos
        .iter()
        .filter(|p| (0..3).any(|c| p[c] < s.min_ext[c] || p[c] >= s.max_ext[c]))
        .count();
    assert!(outside > 200, "{outside} atoms outside the box");
    for split in atoms_bench::grid::LJ_SPLITS {
        gp.set_lj_split(Some(split)).unwrap();
        check_lj(
            ctx,
            &mut gp,
            &s,
            None,
            &format!("atoms outside, split {split}"),
        );
        check_lj(
            ctx,
            &mut gp,
            &s,
            Some(3.3),
            &format!("atoms outside, 4 cells, split {split}"),
        );
    }
    gp.set_lj_split(None).unwrap();
}

/// Both sorts fold the periodic images alike: the scan path (grid-order's FOLD_IMAGES without
/// CLEAR_COUNTS) gives the one-pass sort's cell lists, sorted positions and forces, bit for bit,
/// with atoms outside the box, at every split, and switching back leaves nothing behind.
#[test]
fn periodic_forces_are_the_same_through_either_sort() {
    let Some(ctx) = gpu() else { return };
    let _g = gpu_lock();
    let mut gp = GridPipelines::new(ctx, WG, ShaderChecks::Checked).unwrap();
    let mut s = jittered_liquid("lj-liquid:n=2048", 11);
    let len = s.max_ext[0] - s.min_ext[0];
    for p in s.pos.iter_mut().step_by(5) {
        p[1] += len;
    }
    let bits = |v: &[f32]| v.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
    for split in atoms_bench::grid::LJ_SPLITS {
        gp.set_lj_split(Some(split)).unwrap();
        let mut r = lj_setup(ctx, &s, None);
        let opts = r.options | options::ENERGY;
        let mut seen = Vec::new();
        for one_pass in [true, false, true] {
            assert_eq!(r.grid.set_scan_in_scatter(one_pass), one_pass);
            let (f, e) = grid_lj(ctx, &mut gp, &r, opts);
            let sorted = r.grid.read_sorted_pos(ctx).unwrap();
            let sorted: Vec<u32> = sorted.iter().flatten().map(|x| x.to_bits()).collect();
            seen.push((bits(&f), bits(&e), r.grid.read_cells(ctx).unwrap(), sorted));
        }
        assert!(seen[0] == seen[1], "split {split}: the scan path differs");
        assert!(
            seen[0] == seen[2],
            "split {split}: the one-pass sort after the scan differs"
        );
    }
    gp.set_lj_split(None).unwrap();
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
    gp.set_lj_split(Some(9)).unwrap();
    check_lj(
        ctx,
        &mut gp,
        &s,
        Some(1.05),
        "walled gas, cells of rc, split 9",
    );
    gp.set_lj_split(None).unwrap();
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
    let split = atoms_bench::grid::search_split(ctx, r.soa.n_atoms as u32, WG);
    assert_eq!(
        split,
        atoms_bench::grid::search_split(ctx, r.soa.n_atoms as u32, 128)
    );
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
    // So is a split's, at either workgroup size.
    gp.set_lj_split(Some(9)).unwrap();
    gp2.set_lj_split(Some(9)).unwrap();
    let nine = grid_lj(ctx, &mut gp, &r, opts);
    let again = grid_lj(ctx, &mut gp2, &r, opts);
    let bits = |v: &[f32]| v.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
    assert_eq!(
        bits(&nine.0),
        bits(&again.0),
        "split 9: forces differ between runs"
    );
    assert_eq!(
        bits(&nine.1),
        bits(&again.1),
        "split 9: energies differ between runs"
    );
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

/// lj-cell's search with KICK_DRIFT does on every atom what lj-kick, lj-kick and drift would do
/// after it, with the same arithmetic: the same forces, positions and speeds bit for bit, at
/// every split, in a periodic liquid (the drift wraps) and in a walled gas (it does not).
#[test]
fn kick_drift_in_the_search_equals_the_kernels_it_replaces() {
    let Some(ctx) = gpu() else { return };
    let _g = gpu_lock();
    let mut gp = GridPipelines::new(ctx, WG, ShaderChecks::Checked).unwrap();
    let bits = |v: &[f32]| v.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
    for (s, what) in [
        (jittered_liquid("lj-liquid:n=1024", 5), "liquid"),
        (walled_lj_gas(1500, 6), "walled gas"),
    ] {
        for split in [1, 3, 9] {
            gp.set_lj_split(Some(split)).unwrap();
            let mut apart = lj_setup(ctx, &s, None);
            let before = apart.state.read_soa(ctx).unwrap();
            let (force, _) = grid_lj(ctx, &mut gp, &apart, apart.options);
            let mut p = Pipelines::new();
            for k in [KernelId::LjKick, KernelId::LjKick, KernelId::Drift] {
                let mut key = PipelineKey::new(k, WG, ShaderChecks::Checked);
                key.options = apart.options & k.overrides().iter().fold(0, |m, (_, b)| m | b);
                dispatch_once(ctx, &mut p, &mut apart.state, key).unwrap();
            }
            let expected = apart.state.read_soa(ctx).unwrap();
            let fused = lj_setup(ctx, &s, None);
            let (fused_force, _) =
                grid_lj(ctx, &mut gp, &fused, fused.options | options::KICK_DRIFT);
            let got = fused.state.read_soa(ctx).unwrap();
            for (name, want, have) in [
                ("forces", &force, &fused_force),
                ("speeds", &expected.speed, &got.speed),
                ("positions", &expected.pos, &got.pos),
            ] {
                assert_eq!(bits(want), bits(have), "{what}, split {split}: {name}");
            }
            assert_ne!(
                bits(&before.pos),
                bits(&got.pos),
                "{what}: the atoms must move"
            );
            assert_ne!(
                bits(&before.speed),
                bits(&got.speed),
                "{what}: the kicks must count"
            );
        }
    }
    gp.set_lj_split(None).unwrap();
}
