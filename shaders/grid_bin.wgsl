// grid-bin: the histogram of the counting sort. One thread per atom finds the atom's cell from
// its position (length units, see cell_coord in grid_common.wgsl), stores it in cell_of, and
// counts the atom into its cell with an atomic add. The value the add returns, the atom's
// arrival order in its cell, is kept in rank: the scatter uses it to give every atom its own
// slot. Arrival order depends on scheduling; grid-order removes that dependence later.

// The per-cell counts, atomic for the histogram: cell_start's buffer (scanned in place
// afterwards), or on a small grid a buffer of their own (grid-scatter-scan reads it).
@group(0) @binding(21) var<storage, read_write> cell_count: array<atomic<u32>>;

@compute @workgroup_size(WG)
fn main(@builtin(workgroup_id) wg_id: vec3<u32>, @builtin(num_workgroups) n_wg: vec3<u32>,
        @builtin(local_invocation_index) local: u32) {
    let i = linear_id(wg_id, n_wg, local);
    if (i >= grid.n_atoms) {
        return;
    }
    let c = cell_index(cell_coord(load_pos(i)));
    cell_of[i] = c;
    rank[i] = atomicAdd(&cell_count[c], 1u);
}
