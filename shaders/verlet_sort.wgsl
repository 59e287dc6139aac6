// verlet-sort: when a rebuild was asked for, one thread per cell of the list's grid sorts the
// cell's atoms by index in place (insertion; a cell holds a few tens), so that what verlet-build
// gathers does not depend on which thread won verlet-bin's atomics. It also records the most
// atoms any cell received, overflow included, in ctl[CTL_MAX_CELL].

@compute @workgroup_size(WG)
fn main(@builtin(workgroup_id) wg_id: vec3<u32>, @builtin(num_workgroups) n_wg: vec3<u32>,
        @builtin(local_invocation_index) local: u32) {
    let c = linear_id(wg_id, n_wg, local);
    var received = 0u;
    if (c < grid.dims.w && rebuild_wanted()) {
        received = atomicLoad(&vcell_count[c]);
        let base = c * verlet.cell_capacity;
        let count = min(received, verlet.cell_capacity);
        for (var a = 1u; a < count; a++) {
            let e = vcell_atoms[base + a];
            // Written as loop/break, as the old per-atom insertion of verlet-build was: a
            // `while` with a compound condition miscompiled on llvmpipe through wgpu's GL
            // backend.
            var s = a;
            loop {
                if (s == 0u) {
                    break;
                }
                let prev = vcell_atoms[base + s - 1u];
                if (prev.w <= e.w) {
                    break;
                }
                vcell_atoms[base + s] = prev;
                s = s - 1u;
            }
            vcell_atoms[base + s] = e;
        }
    }
    workgroup_max_into(CTL_MAX_CELL, received, local);
}
