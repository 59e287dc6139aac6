// verlet-bin: when a rebuild was asked for, one thread per atom appends the atom, its position
// and its index, to its cell (cell_coord of grid_common.wgsl). A full cell counts the atom in
// ctl[CTL_CELL_OVERFLOW]; the host then reports the list as broken instead of using it.

@compute @workgroup_size(WG)
fn main(@builtin(workgroup_id) wg_id: vec3<u32>, @builtin(num_workgroups) n_wg: vec3<u32>,
        @builtin(local_invocation_index) local: u32) {
    let i = linear_id(wg_id, n_wg, local);
    if (i >= params.n_atoms || !rebuild_wanted()) {
        return;
    }
    let p = load_pos(i);
    let c = cell_index(cell_coord(p));
    let k = atomicAdd(&vcell_count[c], 1u);
    if (k < verlet.cell_capacity) {
        vcell_atoms[c * verlet.cell_capacity + k] = vec4<u32>(bitcast<vec3<u32>>(p), i);
    } else {
        atomicAdd(&ctl[CTL_CELL_OVERFLOW], 1u);
    }
}
