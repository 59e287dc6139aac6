// grid-lj: Lennard-Jones forces with the cutoff through the cell lists, writing what lj-v1
// writes with USE_CUTOFF: the force on every atom (SoA, at its original index, 24 eps folded
// in, in the scene's force units) and, WITH_ENERGY, half of each pair's energy to each atom.
// One thread per sorted slot sums, over the distinct cells of the 3 x 3 x 3 block around its
// atom's cell (periodic grids wrap and visit each cell once, however few cells an axis has;
// walls drop the cells outside), the pair force of every other atom, with the minimum image
// when PERIODIC. The cells are at least rc wide, so every atom within the cutoff is in the
// block; the others would add exactly 0 in lj-v1. The sum runs in a fixed order: cells by z,
// then y, then x offset (-1, 0, +1), atoms within a cell by increasing index. The forces are
// therefore bitwise reproducible from run to run (not bitwise equal to lj-v1, which adds the
// same terms in index order). Each thread writes only its own atom's force: no atomics.

@compute @workgroup_size(WG)
fn main(@builtin(workgroup_id) wg_id: vec3<u32>, @builtin(num_workgroups) n_wg: vec3<u32>,
        @builtin(local_invocation_index) local: u32) {
    let s = linear_id(wg_id, n_wg, local);
    if (s >= grid.n_atoms) {
        return;
    }
    let i = sorted_index[s];
    let pi = sorted_pos[s].xyz;
    let b = block_of(pi);
    var acc = vec4<f32>(0.0);
    for (var k = 0u; k < BLOCK_RANGES; k++) {
        let r = block_range(b, k);
        for (var t = r.x; t < r.y; t++) {
            if (t == s) {
                continue;
            }
            let d = minimum_image(pi - sorted_pos[t].xyz);
            let fe = lj_pair(dot(d, d));
            acc = acc + vec4<f32>(fe.x * d, fe.y);
        }
    }
    store_force(i, acc);
}
