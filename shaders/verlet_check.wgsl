// verlet-check: one thread per atom compares the atom's position with its position at the last
// build (minimum image when PERIODIC) and asks for a rebuild when it has moved more than
// skin / 2, or when no list has been built yet. A NaN position never asks: the NaN forces that
// follow are caught as an instability by the runner.

@compute @workgroup_size(WG)
fn main(@builtin(workgroup_id) wg_id: vec3<u32>, @builtin(num_workgroups) n_wg: vec3<u32>,
        @builtin(local_invocation_index) local: u32) {
    let i = linear_id(wg_id, n_wg, local);
    if (i >= params.n_atoms) {
        return;
    }
    let d = minimum_image(load_pos(i) - ref_pos[i].xyz);
    let moved = dot(d, d) > verlet.half_skin2;
    if ((moved || atomicLoad(&ctl[CTL_VALID]) == 0u) && !rebuild_wanted()) {
        atomicStore(&ctl[CTL_REBUILD], 1u);
    }
}
