// verlet-build: when a rebuild was asked for, one thread per atom visits the distinct cells of
// the 3 x 3 x 3 block around its cell in a fixed order, each cell's atoms by index (verlet-sort),
// reads their positions from the cell itself, writes every other atom closer than rc + skin
// (minimum image when PERIODIC) to its list as it finds it, and records its position as the
// reference of the next verlet-check. The list's order is a function of the positions alone.
// Neighbours past NBR_CAPACITY are counted in ctl[CTL_LIST_OVERFLOW], an error the host reports.

@compute @workgroup_size(WG)
fn main(@builtin(workgroup_id) wg_id: vec3<u32>, @builtin(num_workgroups) n_wg: vec3<u32>,
        @builtin(local_invocation_index) local: u32) {
    let i = linear_id(wg_id, n_wg, local);
    var found = 0u;
    if (i < params.n_atoms && rebuild_wanted()) {
        if (i == 0u) {
            atomicAdd(&ctl[CTL_BUILDS], 1u);
            atomicStore(&ctl[CTL_VALID], 1u);
        }
        let pi = load_pos(i);
        let dims = grid.dims.xyz;
        let c = cell_coord(pi);
        let xs = axis_cells(c.x, dims.x);
        let ys = axis_cells(c.y, dims.y);
        let zs = axis_cells(c.z, dims.z);
        let cap = verlet.cell_capacity;
        for (var kz = 0u; kz < zs.x; kz++) {
            for (var ky = 0u; ky < ys.x; ky++) {
                let row = (zs[1u + kz] * dims.y + ys[1u + ky]) * dims.x;
                for (var kx = 0u; kx < xs.x; kx++) {
                    let cell = row + xs[1u + kx];
                    let base = cell * cap;
                    let count = min(atomicLoad(&vcell_count[cell]), cap);
                    for (var t = 0u; t < count; t++) {
                        let e = vcell_atoms[base + t];
                        let d = minimum_image(pi - bitcast<vec3<f32>>(e.xyz));
                        if (e.w == i || dot(d, d) >= verlet.list_range2) {
                            continue;
                        }
                        if (found < NBR_CAPACITY) {
                            nbr[found * verlet.stride + i] = e.w;
                        }
                        found = found + 1u;
                    }
                }
            }
        }
        let kept = min(found, NBR_CAPACITY);
        if (found > kept) {
            atomicAdd(&ctl[CTL_LIST_OVERFLOW], found - kept);
        }
        nbr_count[i] = kept;
        ref_pos[i] = vec4<f32>(pi, 0.0);
    }
    workgroup_max_into(CTL_MAX_COUNT, found, local);
}
