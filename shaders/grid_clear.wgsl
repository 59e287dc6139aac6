// grid-clear: the first pass of the binning phase. One thread per entry of cell_start zeroes it
// (dims.w + 1 entries: every cell's atom count, plus the extra last entry that the exclusive
// scan turns into N), so that grid-bin can count atoms into it with atomics. It is a kernel
// rather than a buffer clear so that it lies inside the timed binning pass.

@compute @workgroup_size(WG)
fn main(@builtin(workgroup_id) wg_id: vec3<u32>, @builtin(num_workgroups) n_wg: vec3<u32>,
        @builtin(local_invocation_index) local: u32) {
    let k = linear_id(wg_id, n_wg, local);
    if (k > grid.dims.w) {
        return;
    }
    cell_start[k] = 0u;
}
