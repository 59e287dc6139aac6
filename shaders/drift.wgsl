// drift: pos += speed * dt (Velocity Verlet's drift, speeds in length per time), wrapped into
// the periodic box [min_ext, min_ext + box_len) when PERIODIC. One thread per atom.

override PERIODIC: bool = false;

@compute @workgroup_size(WG)
fn main(@builtin(workgroup_id) wg_id: vec3<u32>, @builtin(num_workgroups) n_wg: vec3<u32>,
        @builtin(local_invocation_index) local: u32) {
    let i = linear_id(wg_id, n_wg, local);
    if (i >= params.n_atoms) {
        return;
    }
    let r = params.round_n;
    for (var c = 0u; c < 3u; c++) {
        var p = pos[i + c * r] + speed[i + c * r] * params.dt;
        if (PERIODIC) {
            p = wrap_into_box(p, c);
        }
        pos[i + c * r] = p;
    }
}
