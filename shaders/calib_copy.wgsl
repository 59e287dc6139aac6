// calib-copy: achievable DRAM bandwidth, the ceiling for memory-bound per-atom kernels.
// One vec4 read and one vec4 write per thread; the buffers are far larger than the caches.

@compute @workgroup_size(WG)
fn main(@builtin(workgroup_id) wg_id: vec3<u32>, @builtin(num_workgroups) n_wg: vec3<u32>,
        @builtin(local_invocation_index) local: u32) {
    let k = linear_id(wg_id, n_wg, local);
    if (k >= params.n_atoms) {
        return;
    }
    scratch_b[k] = scratch_a[k];
}
