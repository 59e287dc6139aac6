// gravity: a uniform field along -y; vy -= g each step (g in speed units per step).
// One thread per atom, touching only the y block.

@compute @workgroup_size(WG)
fn main(@builtin(workgroup_id) wg_id: vec3<u32>, @builtin(num_workgroups) n_wg: vec3<u32>,
        @builtin(local_invocation_index) local: u32) {
    let i = linear_id(wg_id, n_wg, local);
    if (i >= params.n_atoms) {
        return;
    }
    let k = i + params.round_n;
    speed[k] = speed[k] - params.gravity;
}
