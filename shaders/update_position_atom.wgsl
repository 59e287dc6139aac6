// update-position-atom: pos += speed with one thread per atom (three strided adds each), the
// alternative thread shape to update-position's one thread per float. Kept to measure which
// is faster: see the comment in update_position.wgsl for the measurement. The six loads come
// before the three stores: in a loop of read-modify-writes, each component's loads wait for
// the store before them (the compiler cannot prove that pos[i + r] is not pos[i]). Its CUDA
// transcription on an H200 at N = 2^24 (report/profiles.md) went from 76% to 88% of peak DRAM
// throughput (168 µs to 145 µs) with the loads first.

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
    let q = p + v;
    pos[i] = q.x;
    pos[i + r] = q.y;
    pos[i + 2u * r] = q.z;
}
