// collision-v3: workgroup shared-memory tiles. Atoms are cut into tiles of WG atoms; each
// workgroup owns one tile pair (ti, tj) with ti <= tj of the upper triangle of tiles, so all
// T(T+1)/2 workgroups do the same WG x WG tests (balanced, unlike v1). Thread l holds atom
// ti*WG + l in registers and the workgroup stages tile tj in workgroup memory: each position
// is read from global memory once per workgroup instead of once per test.
// Slots past N hold a sentinel far outside any box, so the inner loop needs no bounds test.

// The staged tile in chunks of CHUNK positions. The off-diagonal loop takes one chunk per
// iteration through one dynamic index, so a checked module pays one index clamp and one loop
// counter (naga's loop bounding) per CHUNK tests; with a flat array each of the CHUNK reads
// had its own clamp, which also kept the driver from addressing the reads off one base.
// Slots past WG, when CHUNK does not divide WG, hold the staged sentinel, which collides with
// nothing: the loop needs no remainder.
const CHUNK: u32 = 8u;
var<workgroup> tile: array<array<vec4<f32>, CHUNK>, (WG + CHUNK - 1u) / CHUNK>;

@compute @workgroup_size(WG)
fn main(@builtin(workgroup_id) wg_id: vec3<u32>, @builtin(num_workgroups) n_wg: vec3<u32>,
        @builtin(local_invocation_index) local: u32) {
    let w = linear_group(wg_id, n_wg);
    let n_pairs_of_tiles = params.n_tiles * (params.n_tiles + 1u) / 2u;
    // Whole workgroups past the triangle leave together, before any barrier.
    if (w >= n_pairs_of_tiles) {
        return;
    }
    let ab = triangle_coords(w);
    let tj = ab.x;
    let ti = ab.y;
    let n = params.n_atoms;
    let i = ti * WG + local;
    let j_load = tj * WG + local;
    let a = own_atom(i, n).xyz;
    let n_chunks = (WG + CHUNK - 1u) / CHUNK;
    tile[local / CHUNK][local % CHUNK] = staged(j_load, n);
    // Every pad slot, however small WG is (WG = 1 leaves CHUNK - 1 of them to one thread).
    for (var pad = WG + local; pad < n_chunks * CHUNK; pad += WG) {
        tile[pad / CHUNK][pad % CHUNK] = vec4<f32>(FAR, FAR, FAR, 0.0);
    }
    workgroupBarrier();
    let threshold2 = collision_threshold2();
    let j0 = tj * WG;
    if (ti == tj) {
        // Diagonal tile: only j > i, i.e. k > local.
        for (var k = local + 1u; k < WG; k++) {
            if (is_colliding(a, tile[k / CHUNK][k % CHUNK].xyz, threshold2)) {
                record_hit(i, j0 + k);
            }
        }
        return;
    }
    for (var m = 0u; m < n_chunks; m++) {
        let c = tile[m];
        // The tests share one branch: an `if` per test costs the NVIDIA compiler a branch and
        // a reconvergence barrier each (3 of the 13 SASS instructions per test of the CUDA
        // transcription, report/profiles.md), and hits are rare. `|` on bools does not
        // short-circuit, so every test runs before the one branch.
        let h0 = is_colliding(a, c[0].xyz, threshold2);
        let h1 = is_colliding(a, c[1].xyz, threshold2);
        let h2 = is_colliding(a, c[2].xyz, threshold2);
        let h3 = is_colliding(a, c[3].xyz, threshold2);
        let h4 = is_colliding(a, c[4].xyz, threshold2);
        let h5 = is_colliding(a, c[5].xyz, threshold2);
        let h6 = is_colliding(a, c[6].xyz, threshold2);
        let h7 = is_colliding(a, c[7].xyz, threshold2);
        if (h0 | h1 | h2 | h3 | h4 | h5 | h6 | h7) {
            let j = j0 + m * CHUNK;
            if (h0) { record_hit(i, j); }
            if (h1) { record_hit(i, j + 1u); }
            if (h2) { record_hit(i, j + 2u); }
            if (h3) { record_hit(i, j + 3u); }
            if (h4) { record_hit(i, j + 4u); }
            if (h5) { record_hit(i, j + 5u); }
            if (h6) { record_hit(i, j + 6u); }
            if (h7) { record_hit(i, j + 7u); }
        }
    }
}
