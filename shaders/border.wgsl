// border: bounce off the walls of [min_ext, max_ext]. The speed component orthogonal to a
// wall flips when the centre is within one radius of that wall AND the atom moves toward it;
// without the second condition an atom that is still inside the band after flipping would
// flip back next step and stick to the wall. One thread per atom: each thread needs all
// three components of its atom for the three wall pairs.

@compute @workgroup_size(WG)
fn main(@builtin(workgroup_id) wg_id: vec3<u32>, @builtin(num_workgroups) n_wg: vec3<u32>,
        @builtin(local_invocation_index) local: u32) {
    let i = linear_id(wg_id, n_wg, local);
    if (i >= params.n_atoms) {
        return;
    }
    let r = params.round_n;
    for (var c = 0u; c < 3u; c++) {
        let p = pos[i + c * r];
        let v = speed[i + c * r];
        let near_min = p - params.min_ext[c] < params.radius && v < 0.0;
        let near_max = params.max_ext[c] - p < params.radius && v > 0.0;
        if (near_min || near_max) {
            speed[i + c * r] = -v;
        }
    }
}
