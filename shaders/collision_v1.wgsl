// collision-v1: N threads over the triangle of pairs. Thread i tests (i, j) for all j > i,
// N(N-1)/2 tests in all. Row lengths fall from N-1 to 0, so the work is badly unbalanced
// between threads; that is the point of comparing it with v2 and v3.

@compute @workgroup_size(WG)
fn main(@builtin(workgroup_id) wg_id: vec3<u32>, @builtin(num_workgroups) n_wg: vec3<u32>,
        @builtin(local_invocation_index) local: u32) {
    let i = linear_id(wg_id, n_wg, local);
    let n = params.n_atoms;
    if (i >= n) {
        return;
    }
    let threshold2 = collision_threshold2();
    let a = load_pos(i);
    for (var j = i + 1u; j < n; j++) {
        if (is_colliding(a, load_pos(j), threshold2)) {
            record_hit(i, j);
        }
    }
}
