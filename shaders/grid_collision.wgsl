// grid-collision: collision detection through the cell lists, with exactly the effect of
// collision-v1/v2/v3. One thread per sorted slot takes atom i (original index) and its position
// (length units), and visits the distinct cells of the 3 x 3 x 3 block around its own cell
// (walls: those inside the grid; periodic grids: wrapped, each once), as 9 contiguous ranges of
// sorted atoms (block_range). Every atom j > i found there is tested with the shared pair test (centres
// closer than 2 radii, the same f32 arithmetic as the all-pairs kernels, with the lower index
// first), and a hit is recorded with record_hit (flags; contact lists with RECORD_CONTACTS; the
// pair list and its counter unless SKIP_PAIRS), so
// each colliding pair is recorded exactly once and the responses run unchanged afterwards. The
// cells are at least 2 radii wide, so no colliding pair lies outside the block. The test does
// not wrap positions: like the all-pairs kernels, collisions act only through direct distance.

@compute @workgroup_size(WG)
fn main(@builtin(workgroup_id) wg_id: vec3<u32>, @builtin(num_workgroups) n_wg: vec3<u32>,
        @builtin(local_invocation_index) local: u32) {
    let s = linear_id(wg_id, n_wg, local);
    if (s >= grid.n_atoms) {
        return;
    }
    let i = sorted_index[s];
    let a = sorted_pos[s].xyz;
    let threshold2 = collision_threshold2();
    let b = block_of(a);
    for (var k = 0u; k < BLOCK_RANGES; k++) {
        let r = block_range(b, k);
        for (var t = r.x; t < r.y; t++) {
            let j = sorted_index[t];
            if (j > i && is_colliding(a, sorted_pos[t].xyz, threshold2)) {
                record_hit(i, j);
            }
        }
    }
}
