// update-position-atom: pos += speed with one thread per atom (three strided adds each), the
// alternative thread shape to update-position's one thread per float. Kept to measure which
// is faster: see the comment in update_position.wgsl for the measurement.

@compute @workgroup_size(WG)
fn main(@builtin(workgroup_id) wg_id: vec3<u32>, @builtin(num_workgroups) n_wg: vec3<u32>,
        @builtin(local_invocation_index) local: u32) {
    let i = linear_id(wg_id, n_wg, local);
    if (i >= params.n_atoms) {
        return;
    }
    let r = params.round_n;
    for (var c = 0u; c < 3u; c++) {
        pos[i + c * r] = pos[i + c * r] + speed[i + c * r];
    }
}
