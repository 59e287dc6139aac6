// collision-v3-x2: collision-v3 with two atoms per thread. Tiles hold 2·WG atoms; each
// workgroup owns one tile pair (ti, tj), ti <= tj, and stages tile tj in workgroup memory as
// two halves. Thread l holds atoms ti·2WG + l and ti·2WG + WG + l in registers and tests both
// against every staged atom, so each read from workgroup memory serves two pair tests (v3:
// one). The tile count is computed here from WG (params.n_tiles counts tiles of WG atoms).
// Slots past N hold the sentinels of common.wgsl (own_atom, staged), which never collide.

// Each half in chunks of CHUNK positions, as in collision_v3.wgsl: the off-diagonal loop takes
// one chunk of each half per iteration, 4 CHUNK tests behind one loop counter and two index
// clamps (one per half, of the same index) of a checked module. Slots past WG hold the staged sentinel.
const CHUNK: u32 = 4u;
var<workgroup> tile_lo: array<array<vec4<f32>, CHUNK>, (WG + CHUNK - 1u) / CHUNK>;
var<workgroup> tile_hi: array<array<vec4<f32>, CHUNK>, (WG + CHUNK - 1u) / CHUNK>;

@compute @workgroup_size(WG)
fn main(@builtin(workgroup_id) wg_id: vec3<u32>, @builtin(num_workgroups) n_wg: vec3<u32>,
        @builtin(local_invocation_index) local: u32) {
    let w = linear_group(wg_id, n_wg);
    let n = params.n_atoms;
    let span = 2u * WG;
    let n_tiles = (n + span - 1u) / span;
    // Whole workgroups past the triangle leave together, before any barrier.
    if (w >= n_tiles * (n_tiles + 1u) / 2u) {
        return;
    }
    let ab = triangle_coords(w);
    let tj = ab.x;
    let ti = ab.y;
    let i0 = ti * span + local;
    let i1 = i0 + WG;
    let a0 = own_atom(i0, n).xyz;
    let a1 = own_atom(i1, n).xyz;
    let j0 = tj * span;
    let n_chunks = (WG + CHUNK - 1u) / CHUNK;
    tile_lo[local / CHUNK][local % CHUNK] = staged(j0 + local, n);
    tile_hi[local / CHUNK][local % CHUNK] = staged(j0 + WG + local, n);
    // Every pad slot, however small WG is (WG = 1 leaves CHUNK - 1 of them to one thread).
    for (var pad = WG + local; pad < n_chunks * CHUNK; pad += WG) {
        let far = vec4<f32>(FAR, FAR, FAR, 0.0);
        tile_lo[pad / CHUNK][pad % CHUNK] = far;
        tile_hi[pad / CHUNK][pad % CHUNK] = far;
    }
    workgroupBarrier();
    let threshold2 = collision_threshold2();
    if (ti == tj) {
        // Diagonal tile: only j > i. Atom i0 is slot l of the tile, i1 slot WG + l.
        for (var k = local + 1u; k < WG; k++) {
            if (is_colliding(a0, tile_lo[k / CHUNK][k % CHUNK].xyz, threshold2)) {
                record_hit(i0, j0 + k);
            }
            if (is_colliding(a1, tile_hi[k / CHUNK][k % CHUNK].xyz, threshold2)) {
                record_hit(i1, j0 + WG + k);
            }
        }
        for (var k = 0u; k < WG; k++) {
            if (is_colliding(a0, tile_hi[k / CHUNK][k % CHUNK].xyz, threshold2)) {
                record_hit(i0, j0 + WG + k);
            }
        }
        return;
    }
    // The tests share one branch (see collision_v3.wgsl): hits are rare.
    for (var m = 0u; m < n_chunks; m++) {
        let lo = tile_lo[m];
        let hi = tile_hi[m];
        let h0 = is_colliding(a0, lo[0].xyz, threshold2);
        let h1 = is_colliding(a1, lo[0].xyz, threshold2);
        let h2 = is_colliding(a0, lo[1].xyz, threshold2);
        let h3 = is_colliding(a1, lo[1].xyz, threshold2);
        let h4 = is_colliding(a0, lo[2].xyz, threshold2);
        let h5 = is_colliding(a1, lo[2].xyz, threshold2);
        let h6 = is_colliding(a0, lo[3].xyz, threshold2);
        let h7 = is_colliding(a1, lo[3].xyz, threshold2);
        let g0 = is_colliding(a0, hi[0].xyz, threshold2);
        let g1 = is_colliding(a1, hi[0].xyz, threshold2);
        let g2 = is_colliding(a0, hi[1].xyz, threshold2);
        let g3 = is_colliding(a1, hi[1].xyz, threshold2);
        let g4 = is_colliding(a0, hi[2].xyz, threshold2);
        let g5 = is_colliding(a1, hi[2].xyz, threshold2);
        let g6 = is_colliding(a0, hi[3].xyz, threshold2);
        let g7 = is_colliding(a1, hi[3].xyz, threshold2);
        if (h0 | h1 | h2 | h3 | h4 | h5 | h6 | h7 | g0 | g1 | g2 | g3 | g4 | g5 | g6 | g7) {
            let j = j0 + m * CHUNK;
            let jh = j + WG;
            if (h0) { record_hit(i0, j); }
            if (h1) { record_hit(i1, j); }
            if (h2) { record_hit(i0, j + 1u); }
            if (h3) { record_hit(i1, j + 1u); }
            if (h4) { record_hit(i0, j + 2u); }
            if (h5) { record_hit(i1, j + 2u); }
            if (h6) { record_hit(i0, j + 3u); }
            if (h7) { record_hit(i1, j + 3u); }
            if (g0) { record_hit(i0, jh); }
            if (g1) { record_hit(i1, jh); }
            if (g2) { record_hit(i0, jh + 1u); }
            if (g3) { record_hit(i1, jh + 1u); }
            if (g4) { record_hit(i0, jh + 2u); }
            if (g5) { record_hit(i1, jh + 2u); }
            if (g6) { record_hit(i0, jh + 3u); }
            if (g7) { record_hit(i1, jh + 3u); }
        }
    }
}
