// update-position: pos += speed, once per step, one thread per float of the SoA buffer
// (3 * round_n threads): a plain vector add with perfectly coalesced loads and three times the
// parallelism of one thread per atom. Padding slots hold zeros and stay zero.
// Which thread shape is faster was measured (report/data/lavapipe-update-position.json,
// `sweep --kernels update-position,update-position-atom --atoms 64k,256k,1M --scene gas`):
// on lavapipe one thread per atom was 1.2-1.4x faster (its cost is per invocation), so the
// step plan uses update-position-atom; on a GPU both are bound by memory bandwidth and this
// comparison has not been measured yet.

@compute @workgroup_size(WG)
fn main(@builtin(workgroup_id) wg_id: vec3<u32>, @builtin(num_workgroups) n_wg: vec3<u32>,
        @builtin(local_invocation_index) local: u32) {
    let k = linear_id(wg_id, n_wg, local);
    if (k >= 3u * params.round_n) {
        return;
    }
    pos[k] = pos[k] + speed[k];
}
