// grid-lj: Lennard-Jones forces with the cutoff through the cell lists, writing what lj-v1
// writes with USE_CUTOFF: the force on every atom (SoA, at its original index, 24 eps folded
// in, in the scene's force units) and, WITH_ENERGY, half of each pair's energy to each atom.
// For each sorted slot, its thread (or SPLIT threads, below) sums, over the distinct cells of
// the 3 x 3 x 3 block around its atom's cell (periodic grids wrap and visit each cell once,
// however few cells an axis has; walls drop the cells outside), the pair force of every other
// atom: when PERIODIC, its image shifted by whole box lengths per range (image_shift, below), or
// on an axis of fewer than 3 cells the minimum image. The cells are at least rc wide, so every
// atom within the cutoff is in the block; the others would add exactly 0 in lj-v1. The sum
// runs in a fixed order: cells by z, then y, then x offset (-1, 0, +1), atoms within a cell by
// increasing index. The forces are therefore bitwise reproducible from run to run (not bitwise
// equal to lj-v1, which adds the same terms in index order). Each atom's force is written by one thread: no atomics.
//
// SPLIT threads share an atom when the atoms alone are too few to fill the GPU (the host picks
// 1, 3 or 9, a divisor of BLOCK_RANGES): thread q of an atom sums the ranges
// [q * BLOCK_RANGES / SPLIT, (q + 1) * BLOCK_RANGES / SPLIT), and the atom's first thread adds
// the SPLIT partial sums in q order, so the sum order is still fixed for a given SPLIT. A
// workgroup holds WG / SPLIT atoms; its last WG % SPLIT threads only join the barrier.
override SPLIT: u32 = 1u;

// KICK_DRIFT, for whole velocity-Verlet steps (`run`): after storing its atom's force, the
// atom's thread ends this step and starts the next, doing on its atom what lj-kick, lj-kick
// and drift would do next, in that order and with the same arithmetic: two half kicks with
// the force just stored, then the drift. This is safe inside the search because every thread
// reads the sorted copy of the positions, never pos. The host ends a run with an unfused step.
override KICK_DRIFT: bool = false;

// The shift of range k of the block around cell c, in length units, on a periodic grid of at
// least 3 cells an axis (x_runs and axis_cells give the ranges): the cells the block wraps to
// across a face of the box lie one box length away, so their atoms' images are at sorted_pos
// + shift (grid-order folded each atom into its cell's image). One subtraction a pair replaces
// the minimum image's division and rounding; the cells are at least rc wide, so every pair
// within the cutoff is the same pair either way.
fn image_shift(c: vec3<u32>, k: u32) -> vec3<f32> {
    let last = grid.dims.xyz - 1u;
    let l = params.box_len.xyz;
    let run = k % 2u;
    let ky = (k / 2u) % 3u;
    let kz = k / 6u;
    // x: run 0 is the last cell alone when c is the first, run 1 the first alone when c is
    // the last; y and z: offset -1 (k = 0) from the first cell, +1 (k = 2) from the last.
    let lo = vec3<bool>(run == 0u, ky == 0u, kz == 0u) & (c == vec3<u32>(0u));
    let hi = vec3<bool>(run == 1u, ky == 2u, kz == 2u) & (c == last);
    return select(vec3<f32>(0.0), -l, lo) + select(vec3<f32>(0.0), l, hi);
}

// acc plus the pair terms of atom s at pk with every other atom of the sorted range r (the
// minimum image of each separation where `image`; a constant at each call, so that the loop
// compiles without the test).
fn range_sum(acc0: vec4<f32>, pk: vec3<f32>, r: vec2<u32>, s: u32, image: bool) -> vec4<f32> {
    var acc = acc0;
    for (var t = r.x; t < r.y; t++) {
        if (t == s) {
            continue;
        }
        var d = pk - sorted_pos[t].xyz;
        if (image) {
            d = minimum_image(d);
        }
        let fe = lj_pair(dot(d, d));
        acc = acc + vec4<f32>(fe.x * d, fe.y);
    }
    return acc;
}

fn finish_atom(s: u32, acc: vec4<f32>) {
    let i = sorted_index[s];
    store_force(i, acc);
    if (!KICK_DRIFT) {
        return;
    }
    kick_kick_drift(i, params.lj_eps24 * acc.xyz);
}

var<workgroup> partial: array<vec4<f32>, WG>;

@compute @workgroup_size(WG)
fn main(@builtin(workgroup_id) wg_id: vec3<u32>, @builtin(num_workgroups) n_wg: vec3<u32>,
        @builtin(local_invocation_index) local: u32) {
    let per_group = WG / SPLIT;
    let a = local / SPLIT;
    let q = local % SPLIT;
    let s = linear_group(wg_id, n_wg) * per_group + a;
    let live = a < per_group && s < grid.n_atoms;
    var acc = vec4<f32>(0.0);
    if (live) {
        let pi = sorted_pos[s].xyz;
        let c = cell_coord_of(cell_of[sorted_index[s]]);
        let b = block_at(c);
        let shifted = PERIODIC && all(grid.dims.xyz >= vec3<u32>(3u));
        let k1 = (q + 1u) * BLOCK_RANGES / SPLIT;
        for (var k = q * BLOCK_RANGES / SPLIT; k < k1; k++) {
            let r = block_range(b, k);
            var pk = pi;
            if (shifted) {
                pk = pi - image_shift(c, k);
            }
            if (shifted) {
                acc = range_sum(acc, pk, r, s, false);
            } else {
                acc = range_sum(acc, pk, r, s, true);
            }
        }
    }
    if (SPLIT == 1u) {
        if (live) {
            finish_atom(s, acc);
        }
        return;
    }
    partial[local] = acc;
    workgroupBarrier();
    if (live && q == 0u) {
        var sum = partial[local];
        for (var p = 1u; p < SPLIT; p++) {
            sum = sum + partial[local + p];
        }
        finish_atom(s, sum);
    }
}
