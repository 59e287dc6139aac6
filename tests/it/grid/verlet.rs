//! The Verlet neighbour list (lj-verlet): its contents, layout, rebuilds, overflow errors and steps.

use atoms_bench::cpu::lj::{force_errors, forces};
use atoms_bench::gpu::shader::options;
use atoms_bench::gpu::shader::ShaderChecks;
use atoms_bench::gpu::{GpuContext, SoaState};
use atoms_bench::grid::kernels::GridKernel;
use atoms_bench::grid::GridPipelines;
use atoms_bench::kernels::pipelines::{dispatch_once, DeviceState, PipelineKey, Pipelines};
use atoms_bench::kernels::KernelId;
use atoms_bench::scene::{self, Scene, SplitMix64};
use atoms_bench::sim;
use wgpu::naga;

use crate::{gpu, gpu_lock};

use super::{
    grid_lj, jittered_liquid, lj_setup, parse, rel_energy_error, walled_lj, walled_lj_gas, LjRun,
    WG,
};

// ---- Verlet neighbour list (lj-verlet) ----

/// lj-verlet's forces and energies (SoA f32) through `p`, whose lists persist between calls.
fn verlet_lj(
    ctx: &GpuContext,
    p: &mut Pipelines,
    state: &mut DeviceState,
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

fn only_list(state: &DeviceState, ctx: &GpuContext) -> atoms_bench::grid::verlet::VerletStats {
    let stats = state.verlet_stats(ctx).unwrap();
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
        let stats = only_list(&r.state, ctx);
        assert_eq!(stats.builds, 1, "{what}: the first call builds");
        stats.check().unwrap();
        let skin = atoms_bench::grid::verlet::DEFAULT_SKIN;
        let periodic = r.options & options::PERIODIC != 0;
        let want = pairs_within(&spec_scene, &r.soa.pos_aos(), r.rc + skin, periodic);
        let mut key = PipelineKey::new(KernelId::LjVerlet, WG, ShaderChecks::Checked);
        key.options = r.options;
        let mut p = p;
        let mut r = r;
        let (_, _, list) = p.verlet_for(ctx, &mut r.state, key).unwrap();
        let got = list.read_lists(ctx).unwrap();
        // Only pairs within rounding of rc + skin (the f32 list range is widened by 1e-6) may
        // differ from the f64 pairs within rc + skin.
        let pos = r.soa.pos_aos();
        let dist = |i: usize, j: usize| image_dist(&spec_scene, &pos, i, j, periodic);
        let range = r.rc + skin;
        for i in 0..want.len() {
            let mut sorted = got[i].clone();
            sorted.sort_unstable();
            sorted.dedup();
            assert_eq!(
                sorted.len(),
                got[i].len(),
                "{what}: list of {i} repeats an atom"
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

/// The lists, and so the forces' summation order, are a function of the positions: two lists
/// built on copies of one state, at workgroup sizes that schedule the binning's atomics
/// differently, hold the same neighbours in the same order and give bitwise the same forces.
/// The second is built from trusted (unchecked) modules, which the recipes time.
#[test]
fn verlet_lists_do_not_depend_on_scheduling() {
    let Some(ctx) = gpu() else { return };
    let _g = gpu_lock();
    let s = jittered_liquid("lj-liquid:n=2048", 5);
    let build = |wg: u32, checks: ShaderChecks| {
        let mut r = lj_setup(ctx, &s, None);
        let mut p = Pipelines::new();
        let mut key = PipelineKey::new(KernelId::LjVerlet, wg, checks);
        key.options = r.options | options::CUTOFF;
        dispatch_once(ctx, &mut p, &mut r.state, key).unwrap();
        let force = r.state.read_force(ctx).unwrap();
        let (_, _, list) = p.verlet_for(ctx, &mut r.state, key).unwrap();
        (list.read_lists(ctx).unwrap(), force)
    };
    let (lists_a, force_a) = build(32, ShaderChecks::Checked);
    let (lists_b, force_b) = build(256, ShaderChecks::Unchecked);
    assert!(
        lists_a.iter().all(|l| l.len() > 20),
        "a liquid's lists are full"
    );
    let first_diff = (0..lists_a.len()).find(|&i| lists_a[i] != lists_b[i]);
    assert_eq!(
        first_diff, None,
        "lists built at workgroups 32 and 256 differ"
    );
    let bits = |f: &[f32]| f.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
    assert!(
        bits(&force_a) == bits(&force_b),
        "forces differ between the two builds"
    );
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
            only_list(&r.state, ctx).builds,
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
    assert_eq!(
        only_list(&r.state, ctx).builds,
        2,
        "an atom past skin/2 rebuilds"
    );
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
    let stats = only_list(&r.state, ctx);
    assert!(
        stats.list_overflow > 0 && stats.cell_overflow == 0,
        "{stats:?}"
    );
    // The largest count is the one before truncation: the f64 count of the fullest atom, but
    // for pairs within rounding of rc + skin.
    let periodic = r.options & options::PERIODIC != 0;
    let range = r.rc + atoms_bench::grid::verlet::DEFAULT_SKIN;
    let want = pairs_within(&s, &r.soa.pos_aos(), range, periodic);
    let most = want.iter().map(Vec::len).max().unwrap() as i64;
    assert!(
        stats.max_neighbours > atoms_bench::grid::verlet::NBR_CAPACITY
            && (stats.max_neighbours as i64 - most).abs() <= 2,
        "max neighbours {} against {most} in f64",
        stats.max_neighbours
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
    let stats = only_list(&r.state, ctx);
    assert!(stats.cell_overflow > 0, "{stats:?}");
    assert!(
        stats.max_cell_atoms > stats.cell_capacity,
        "the fullest cell is counted before truncation: {stats:?}"
    );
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
    let r = lj_setup(ctx, &s, None);
    let mut r = LjRun {
        state: DeviceState::with_verlet_skin(r.state.atoms, 0.0),
        ..r
    };
    let cfg = sim::lj_config(&s).unwrap();
    let mut p = Pipelines::new();
    for round in 0..3u32 {
        if round > 0 {
            shift_atoms(ctx, &mut r, |i| [1e-4 * (i % 7) as f64, 0.0, -1e-4]);
        }
        let (f, _) = verlet_lj(ctx, &mut p, &mut r.state, r.options);
        let stats = only_list(&r.state, ctx);
        assert_eq!(stats.builds, round + 1, "skin 0: every move rebuilds");
        let (reference, _) = forces(&r.soa.pos_aos(), &cfg, usize::MAX);
        let (rel, max) = force_errors(&sim::soa_to_aos(&f, r.soa.n_atoms), &reference);
        assert!(
            rel < 1e-5,
            "skin 0, round {round}: rel L2 {rel:.3e} (max {max:.3e})"
        );
    }
}

/// Every pass's bind group is made on its first call over a state and reused after: later
/// steps of lj-cell (both sorts: the small grid's scatter-scan and the scan of a larger grid)
/// and lj-verlet make none.
#[test]
fn later_steps_make_no_bind_groups() {
    let Some(ctx) = gpu() else { return };
    let _g = gpu_lock();
    // 2048 atoms: a grid under SCATTER_SCAN_CELLS; 48668 (4 * 23^3): 15^3 cells, scanned.
    for (spec, k) in [
        ("lj-liquid:n=2048", KernelId::LjCell),
        ("lj-liquid:n=48668", KernelId::LjCell),
        ("lj-liquid:n=2048", KernelId::LjVerlet),
    ] {
        let s = scene::load(spec, 3).unwrap();
        let opts = sim::SimOptions {
            lj_kernel: k,
            ..sim::SimOptions::default()
        };
        let mut simulation = sim::Simulation::new(ctx, &s, opts).unwrap();
        simulation.energy().unwrap();
        simulation.run(3).unwrap();
        let first = simulation.state.bind_groups_made();
        simulation.run(3).unwrap();
        simulation.energy().unwrap();
        simulation.run(3).unwrap();
        let later = simulation.state.bind_groups_made();
        assert!(first >= 3, "{spec} {}: only {first} bind groups", k.name());
        assert_eq!(
            later,
            first,
            "{spec} {}: {first} bind groups after the first call, {later} after two more",
            k.name()
        );
    }
}
