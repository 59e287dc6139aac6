// update-position: pos += speed, once per step.
// One thread per float of the SoA buffer (3 * round_n threads): the update is a plain vector
// add, so per-component threads give perfectly coalesced loads and three times the
// parallelism of one thread per atom. Padding slots hold zeros and stay zero.

@compute @workgroup_size(WG)
fn main(@builtin(workgroup_id) wg_id: vec3<u32>, @builtin(num_workgroups) n_wg: vec3<u32>,
        @builtin(local_invocation_index) local: u32) {
    let k = linear_id(wg_id, n_wg, local);
    if (k >= 3u * params.round_n) {
        return;
    }
    pos[k] = pos[k] + speed[k];
}
