// lj-kick: speed += force * kick. Velocity Verlet's half kick uses kick = dt / (2 m); the
// assignment's integrator uses kick = k (speed += F k, then pos += speed). One thread per
// float of the SoA buffers; padding stays zero.

@compute @workgroup_size(WG)
fn main(@builtin(workgroup_id) wg_id: vec3<u32>, @builtin(num_workgroups) n_wg: vec3<u32>,
        @builtin(local_invocation_index) local: u32) {
    let k = linear_id(wg_id, n_wg, local);
    if (k >= 3u * params.round_n) {
        return;
    }
    speed[k] = speed[k] + force[k] * params.kick;
}
