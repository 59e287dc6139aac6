// grid-scatter: the scatter of the counting sort. After the exclusive scan, cell_start[c] is
// the first slot of cell c; one thread per atom writes its position and index to slot
// cell_start[cell] + rank, the rank grid-bin gave it. Every slot gets exactly one atom, but the
// order inside a cell is the binning's arrival order, which depends on scheduling.

@compute @workgroup_size(WG)
fn main(@builtin(workgroup_id) wg_id: vec3<u32>, @builtin(num_workgroups) n_wg: vec3<u32>,
        @builtin(local_invocation_index) local: u32) {
    let i = linear_id(wg_id, n_wg, local);
    if (i >= grid.n_atoms) {
        return;
    }
    unsorted[cell_start[cell_of[i]] + rank[i]] = vec4<u32>(bitcast<vec3<u32>>(load_pos(i)), i);
}
