// gravity: a uniform field along -y; vy -= g each step (g in speed units per step), touching
// only the y block. Four atoms a thread, t + q·T for q < 4 (T: the threads of the dispatch),
// all four loads issued before the stores: with one atom a thread each thread has a single
// 4-byte load in flight, too few to cover the DRAM latency. Measured on an H200 at N = 2^24
// (report/data/profiles/): its CUDA transcription took 57.6 µs with one atom a thread (ncu:
// DRAM throughput 47% of peak) and 39.6 µs with four (70%), against 36.9 µs for calib-copy.

const ATOMS_PER_THREAD: u32 = 4u;

@compute @workgroup_size(WG)
fn main(@builtin(workgroup_id) wg_id: vec3<u32>, @builtin(num_workgroups) n_wg: vec3<u32>,
        @builtin(local_invocation_index) local: u32) {
    let t = linear_id(wg_id, n_wg, local);
    let stride = n_wg.x * n_wg.y * WG;
    var v: array<f32, ATOMS_PER_THREAD>;
    for (var q = 0u; q < ATOMS_PER_THREAD; q++) {
        let i = t + q * stride;
        if (i < params.n_atoms) {
            v[q] = speed[i + params.round_n];
        }
    }
    for (var q = 0u; q < ATOMS_PER_THREAD; q++) {
        let i = t + q * stride;
        if (i < params.n_atoms) {
            speed[i + params.round_n] = v[q] - params.gravity;
        }
    }
}
