// freeze: the assignment's first collision response. Every atom flagged by a detection
// kernel this step stops (speed := 0); the flag is cleared for the next step. Running as a
// separate pass over flags makes the result independent of thread scheduling.

@compute @workgroup_size(WG)
fn main(@builtin(workgroup_id) wg_id: vec3<u32>, @builtin(num_workgroups) n_wg: vec3<u32>,
        @builtin(local_invocation_index) local: u32) {
    let i = linear_id(wg_id, n_wg, local);
    if (i >= params.n_atoms) {
        return;
    }
    if (atomicExchange(&flags[i], 0u) != 0u) {
        store_speed(i, vec3<f32>(0.0));
    }
}
