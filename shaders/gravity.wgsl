// gravity: a uniform field along -y; vy -= g each step (g in speed units per step), touching
// only the y block. Four atoms a thread, t + q·T for q < 4 (T: the threads of the dispatch):
// the four loads are unconditional (indices clamped to the last atom) and come before the
// stores, so each thread has four loads in flight; with one atom a thread it has a single
// 4-byte load in flight, too few to cover the DRAM latency. Measured on an H200 at N = 2^24
// (report/data/profiles/): the CUDA transcription took 55.4 µs with one atom a thread (ncu:
// DRAM throughput 47% of peak) and 39.4 µs with four (70%), against 36.7 µs for calib-copy.

@compute @workgroup_size(WG)
fn main(@builtin(workgroup_id) wg_id: vec3<u32>, @builtin(num_workgroups) n_wg: vec3<u32>,
        @builtin(local_invocation_index) local: u32) {
    let n = params.n_atoms;
    let t = linear_id(wg_id, n_wg, local);
    if (t >= n) {
        return;
    }
    let stride = n_wg.x * n_wg.y * WG;
    let last = n - 1u;
    let r = params.round_n;
    let i1 = t + stride;
    let i2 = i1 + stride;
    let i3 = i2 + stride;
    let v0 = speed[t + r];
    let v1 = speed[min(i1, last) + r];
    let v2 = speed[min(i2, last) + r];
    let v3 = speed[min(i3, last) + r];
    speed[t + r] = v0 - params.gravity;
    if (i1 < n) {
        speed[i1 + r] = v1 - params.gravity;
    }
    if (i2 < n) {
        speed[i2 + r] = v2 - params.gravity;
    }
    if (i3 < n) {
        speed[i3 + r] = v3 - params.gravity;
    }
}
