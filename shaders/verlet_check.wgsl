// KICK_DRIFT (whole steps in `run`): the thread first finishes the previous step and starts
// this one for its atom, so that a velocity-Verlet step is this call alone.
override KICK_DRIFT: bool = false;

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
    if (KICK_DRIFT) {
        // The previous step's closing half kick and this step's opening one, from the force
        // that the previous step's lj-verlet left in this run call (a call's first step is
        // never fused), then this step's drift: the plan's lj-kick, lj-kick and drift on this
        // thread's atom, with their arithmetic.
        kick_kick_drift(i, load_force(i));
    }
    let d = minimum_image(load_pos(i) - ref_pos[i].xyz);
    let moved = dot(d, d) > verlet.half_skin2;
    if ((moved || atomicLoad(&ctl[CTL_VALID]) == 0u) && !rebuild_wanted()) {
        atomicStore(&ctl[CTL_REBUILD], 1u);
    }
}
