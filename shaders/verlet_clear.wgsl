// verlet-clear: when a rebuild was asked for, one thread per cell of the list's grid empties
// the cell.

@compute @workgroup_size(WG)
fn main(@builtin(workgroup_id) wg_id: vec3<u32>, @builtin(num_workgroups) n_wg: vec3<u32>,
        @builtin(local_invocation_index) local: u32) {
    let c = linear_id(wg_id, n_wg, local);
    if (c >= grid.dims.w || !rebuild_wanted()) {
        return;
    }
    atomicStore(&vcell_count[c], 0u);
}
