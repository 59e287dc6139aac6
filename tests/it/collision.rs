//! Detection kernels v1/v2/v3: exact pair sets on hand-made inputs, and equality with the
//! f64 twin on random gases at sizes that hit odd N, tile edges and partial tiles.

use atoms_bench::cpu::collision::{check_pairs, colliding_pairs};
use atoms_bench::gpu::shader::ShaderChecks;
use atoms_bench::gpu::{GpuState, SoaState, StateDesc};
use atoms_bench::kernels::pipelines::{dispatch_once, DeviceState, PipelineKey, Pipelines};
use atoms_bench::kernels::KernelId;

use crate::{gpu, gpu_lock};

/// Every all-pairs detection kernel of the registry (the grid has its own tests).
fn detectors() -> Vec<KernelId> {
    atoms_bench::kernels::KERNELS
        .iter()
        .filter(|k| k.id.is_detection() && k.family == atoms_bench::kernels::Family::Collision)
        .map(|k| k.id)
        .collect()
}

fn detect(
    pos: &[[f64; 3]],
    kernel: KernelId,
    wg: u32,
    checks: ShaderChecks,
) -> Option<Vec<(u32, u32)>> {
    let ctx = gpu()?;
    let _g = gpu_lock();
    let speed = vec![[0.0; 3]; pos.len()];
    let soa = SoaState::from_aos(pos, &speed);
    let desc = StateDesc::plain([-1.0; 3], [100.0; 3], 0.2, (8 * pos.len()).max(64) as u32);
    let mut state = DeviceState::new(GpuState::new(ctx, &soa, &desc).unwrap());
    let mut p = Pipelines::new();
    dispatch_once(
        ctx,
        &mut p,
        &mut state,
        PipelineKey::new(kernel, wg, checks),
    )
    .unwrap();
    Some(
        state
            .read_pairs(ctx)
            .unwrap()
            .expect("pair list does not overflow"),
    )
}

/// A line of atoms along x with chosen gaps: pairs closer than 0.4 collide.
fn line(gaps: &[f64]) -> Vec<[f64; 3]> {
    let mut x = 1.0;
    let mut out = vec![[x, 1.0, 1.0]];
    for g in gaps {
        x += g;
        out.push([x, 1.0, 1.0]);
    }
    out
}

#[test]
fn hand_made_pairs_are_found_exactly_by_every_variant() {
    // Gaps: 0.25 (collide), 1.0, 0.375 (collide), 0.5 (no: 0.5 > 0.4), 0.125 (collide).
    // Atoms 2,3 and 4,5 pairs; also (2,3) only since 0.375+0.5 > 0.4. N = 6.
    let pos = line(&[0.25, 1.0, 0.375, 0.5, 0.125]);
    let expected = vec![(0, 1), (2, 3), (4, 5)];
    for k in detectors() {
        for wg in [1, 2, 4, 64] {
            let Some(pairs) = detect(&pos, k, wg, ShaderChecks::Checked) else {
                return;
            };
            assert_eq!(pairs, expected, "{} wg {wg}", k.name());
        }
    }
}

#[test]
fn odd_n_middle_row_is_tested_once_by_v2() {
    // Five atoms all within 0.4 of each other: all 10 pairs, each exactly once.
    let pos: Vec<[f64; 3]> = (0..5).map(|i| [1.0 + 0.05 * i as f64, 1.0, 1.0]).collect();
    let all: Vec<(u32, u32)> = (0..5u32)
        .flat_map(|i| (i + 1..5).map(move |j| (i, j)))
        .collect();
    for k in detectors() {
        let Some(pairs) = detect(&pos, k, 2, ShaderChecks::Checked) else {
            return;
        };
        assert_eq!(pairs, all, "{}", k.name());
    }
}

#[test]
fn pairs_across_tile_edges_are_found_by_v3() {
    // 130 atoms in a line, 1.0 apart, except that 63/64, 64/65, 127/128 and 0/129 are close
    // (63/65 are 0.6 apart: no hit): they straddle 64-atom tile boundaries and the last partial tile.
    let mut pos: Vec<[f64; 3]> = (0..130).map(|i| [i as f64, 1.0, 1.0]).collect();
    pos[64] = [63.3, 1.0, 1.0];
    pos[65] = [63.6, 1.0, 1.0];
    pos[128] = [127.2, 1.0, 1.0];
    pos[129] = [0.1, 1.0, 1.0];
    let twin = colliding_pairs(&pos, 0.2, usize::MAX);
    assert!(twin.ambiguous.is_empty());
    assert_eq!(twin.certain, vec![(0, 129), (63, 64), (64, 65), (127, 128)]);
    for k in detectors() {
        for wg in [3, 30, 32, 64, 128] {
            for checks in [
                ShaderChecks::Checked,
                ShaderChecks::BoundsOnly,
                ShaderChecks::Unchecked,
            ] {
                let Some(pairs) = detect(&pos, k, wg, checks) else {
                    return;
                };
                assert_eq!(pairs, twin.certain, "{} wg {wg} {checks}", k.name());
            }
        }
    }
}

#[test]
fn random_gases_match_the_twin_for_every_variant_and_size() {
    for n in [1usize, 2, 3, 63, 64, 65, 257, 1000] {
        // A dense gas so that there are many pairs (the generator forbids overlap, so place atoms randomly here).
        let mut rng = atoms_bench::scene::SplitMix64::new(n as u64);
        let side = (n as f64 / 2.0).cbrt().max(1.0);
        let pos: Vec<[f64; 3]> = (0..n)
            .map(|_| {
                [
                    rng.next_f64() * side,
                    rng.next_f64() * side,
                    rng.next_f64() * side,
                ]
            })
            .collect();
        let soa = SoaState::from_aos(&pos, &vec![[0.0; 3]; n]);
        let pos32 = soa.pos_aos();
        let twin = colliding_pairs(&pos32, 0.2f32 as f64, usize::MAX);
        for k in detectors() {
            // 30: not a power of two, so the tiles meet the atoms at odd offsets.
            for wg in [30, 64, 256] {
                let Some(pairs) = detect(&pos32, k, wg, ShaderChecks::Unchecked) else {
                    return;
                };
                let c = check_pairs(&pairs, &twin, usize::MAX);
                assert!(c.ok(), "{} wg {wg} n {n}: {c:?}", k.name());
            }
        }
        if n >= 257 {
            assert!(
                !twin.certain.is_empty(),
                "the test gas at n = {n} must have collisions"
            );
        }
    }
}

/// A run that does not keep the pair list (`pair_list: false`, what `atoms-bench run` sets)
/// ends bitwise where one that keeps it does, for the all-pairs kernels and the grid, with the
/// freeze and the elastic responses: the list feeds nothing but the checks. Without it the
/// GPU's list stays empty; with it the last step's pairs are there.
#[test]
fn runs_without_the_pair_list_end_where_runs_with_it_do() {
    use atoms_bench::scene;
    use atoms_bench::sim::{SimOptions, Simulation};
    let Some(ctx) = gpu() else { return };
    let _g = gpu_lock();
    let bits = |v: &[f32]| v.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
    for response in ["freeze", "elastic-rotation"] {
        let mut s = scene::load("gas:n=3000,layout=random", 4).unwrap();
        s.physics.response = response.parse().unwrap();
        for detection in [KernelId::CollisionV3, KernelId::CollisionGrid] {
            let mut ends = Vec::new();
            for pair_list in [true, false] {
                let opts = SimOptions {
                    detection,
                    pair_list,
                    ..SimOptions::default()
                };
                let mut simulation = Simulation::new(ctx, &s, opts).unwrap();
                simulation.run(20).unwrap();
                let pairs = simulation.state.read_pairs(ctx).unwrap().unwrap();
                assert_eq!(
                    pairs.is_empty(),
                    !pair_list,
                    "{detection:?}, {response}: {} pairs with pair_list {pair_list}",
                    pairs.len()
                );
                let soa = simulation.state.read_soa(ctx).unwrap();
                ends.push((bits(&soa.pos), bits(&soa.speed)));
            }
            assert!(
                ends[0] == ends[1],
                "{detection:?}, {response}: the states differ"
            );
        }
    }
}
