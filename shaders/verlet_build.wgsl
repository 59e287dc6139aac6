// verlet-build: when a rebuild was asked for, one thread per atom gathers, from the distinct
// cells of the 3 x 3 x 3 block around its cell, every other atom closer than rc + skin
// (minimum image when PERIODIC), keeps them sorted by index (insertion into a private array:
// the cells' order depends on scheduling, the list's does not), writes the list, and records
// its position as the reference of the next verlet-check. Neighbours past NBR_CAPACITY are
// counted in ctl[CTL_LIST_OVERFLOW], an error the host reports.

@compute @workgroup_size(WG)
fn main(@builtin(workgroup_id) wg_id: vec3<u32>, @builtin(num_workgroups) n_wg: vec3<u32>,
        @builtin(local_invocation_index) local: u32) {
    let i = linear_id(wg_id, n_wg, local);
    if (i >= params.n_atoms || !rebuild_wanted()) {
        return;
    }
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
    var list: array<u32, NBR_CAPACITY>;
    var n = 0u;
    var lost = 0u;
    for (var kz = 0u; kz < zs.x; kz++) {
        for (var ky = 0u; ky < ys.x; ky++) {
            let row = (zs[1u + kz] * dims.y + ys[1u + ky]) * dims.x;
            for (var kx = 0u; kx < xs.x; kx++) {
                let cell = row + xs[1u + kx];
                let count = min(atomicLoad(&vcell_count[cell]), cap);
                for (var t = 0u; t < count; t++) {
                    let j = vcell_atoms[cell * cap + t];
                    if (j == i) {
                        continue;
                    }
                    let d = minimum_image(pi - load_pos(j));
                    if (dot(d, d) >= verlet.list_range2) {
                        continue;
                    }
                    if (n == NBR_CAPACITY) {
                        lost = lost + 1u;
                        continue;
                    }
                    // Written as loop/break: a `while (s > 0u && list[s - 1u] > j)` form gave
                    // unsorted lists with spurious zeros on llvmpipe through wgpu's GL backend.
                    var s = n;
                    loop {
                        if (s == 0u) {
                            break;
                        }
                        let prev = list[s - 1u];
                        if (prev <= j) {
                            break;
                        }
                        list[s] = prev;
                        s = s - 1u;
                    }
                    list[s] = j;
                    n = n + 1u;
                }
            }
        }
    }
    if (lost > 0u) {
        atomicAdd(&ctl[CTL_LIST_OVERFLOW], lost);
    }
    atomicMax(&ctl[CTL_MAX_COUNT], n + lost);
    for (var k = 0u; k < n; k++) {
        nbr[k * verlet.stride + i] = list[k];
    }
    nbr_count[i] = n;
    ref_pos[i] = vec4<f32>(pi, 0.0);
}
