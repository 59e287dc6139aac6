// border: bounce off the walls of [min_ext, max_ext]. The speed component orthogonal to a
// wall flips when the centre is within one radius of that wall AND the atom moves toward it;
// without the second condition an atom that is still inside the band after flipping would
// flip back next step and stick to the wall. One thread per atom: each thread needs all
// three components of its atom for the three wall pairs. The six loads come before the
// stores: in a loop of load, test and store per component, each component's loads wait for
// the store before them (the compiler cannot prove that speed[i + r] is not speed[i]), as in
// update-position-atom before its loads came first (report/profiles.md).

@compute @workgroup_size(WG)
fn main(@builtin(workgroup_id) wg_id: vec3<u32>, @builtin(num_workgroups) n_wg: vec3<u32>,
        @builtin(local_invocation_index) local: u32) {
    let i = linear_id(wg_id, n_wg, local);
    if (i >= params.n_atoms) {
        return;
    }
    let r = params.round_n;
    let p = vec3<f32>(pos[i], pos[i + r], pos[i + 2u * r]);
    let v = vec3<f32>(speed[i], speed[i + r], speed[i + 2u * r]);
    let band = vec3<f32>(params.radius);
    let near_min = (p - params.min_ext.xyz < band) & (v < vec3<f32>(0.0));
    let near_max = (params.max_ext.xyz - p < band) & (v > vec3<f32>(0.0));
    let flip = near_min | near_max;
    if (flip.x) {
        speed[i] = -v.x;
    }
    if (flip.y) {
        speed[i + r] = -v.y;
    }
    if (flip.z) {
        speed[i + 2u * r] = -v.z;
    }
}
