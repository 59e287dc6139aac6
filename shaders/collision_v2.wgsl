// collision-v2: ceil(N/2) threads with balanced rows. Thread t tests row t and row N-1-t of
// the triangle, (N-1-t) + t = N-1 tests for every thread. For odd N the middle thread
// t = (N-1)/2 owns a single row, so no row is tested twice.

fn test_row(i: u32, n: u32, threshold2: f32) {
    let a = load_pos(i);
    for (var j = i + 1u; j < n; j++) {
        if (is_colliding(a, load_pos(j), threshold2)) {
            record_hit(i, j);
        }
    }
}

@compute @workgroup_size(WG)
fn main(@builtin(workgroup_id) wg_id: vec3<u32>, @builtin(num_workgroups) n_wg: vec3<u32>,
        @builtin(local_invocation_index) local: u32) {
    let t = linear_id(wg_id, n_wg, local);
    let n = params.n_atoms;
    if (t >= params.half_rows) {
        return;
    }
    let threshold2 = collision_threshold2();
    test_row(t, n, threshold2);
    let mirror = n - 1u - t;
    if (mirror != t) {
        test_row(mirror, n, threshold2);
    }
}
