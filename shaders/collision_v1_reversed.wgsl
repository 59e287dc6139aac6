// collision-v1-reversed: collision-v1 with its rows handed out in the opposite order. Thread t
// tests row i = N-1-t, so the first workgroups get the shortest rows and the last ones the
// longest. Set against v1, it tests the explanation that v1's imbalance is hidden because
// workgroups start roughly in index order with the longest rows first (longest job first):
// if that is why, starting with the shortest rows leaves the longest ones for the end.

@compute @workgroup_size(WG)
fn main(@builtin(workgroup_id) wg_id: vec3<u32>, @builtin(num_workgroups) n_wg: vec3<u32>,
        @builtin(local_invocation_index) local: u32) {
    let t = linear_id(wg_id, n_wg, local);
    let n = params.n_atoms;
    if (t >= n) {
        return;
    }
    let i = n - 1u - t;
    let threshold2 = collision_threshold2();
    let a = load_pos(i);
    for (var j = i + 1u; j < n; j++) {
        if (is_colliding(a, load_pos(j), threshold2)) {
            record_hit(i, j);
        }
    }
}
