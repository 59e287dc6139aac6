// collision-v3-x2: collision-v3 with two atoms per thread. Tiles hold 2·WG atoms; each
// workgroup owns one tile pair (ti, tj), ti <= tj, and stages tile tj in workgroup memory as
// two halves. Thread l holds atoms ti·2WG + l and ti·2WG + WG + l in registers and tests both
// against every staged atom, so each read from workgroup memory serves two pair tests (v3:
// one). The tile count is computed here from WG (params.n_tiles counts tiles of WG atoms).
// Slots past N hold the sentinels of common.wgsl (own_atom, staged), which never collide.

var<workgroup> tile_lo: array<vec4<f32>, WG>;
var<workgroup> tile_hi: array<vec4<f32>, WG>;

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
    tile_lo[local] = staged(j0 + local, n);
    tile_hi[local] = staged(j0 + WG + local, n);
    workgroupBarrier();
    let threshold2 = collision_threshold2();
    if (ti == tj) {
        // Diagonal tile: only j > i. Atom i0 is slot l of the tile, i1 slot WG + l.
        for (var k = local + 1u; k < WG; k++) {
            if (is_colliding(a0, tile_lo[k].xyz, threshold2)) {
                record_hit(i0, j0 + k);
            }
            if (is_colliding(a1, tile_hi[k].xyz, threshold2)) {
                record_hit(i1, j0 + WG + k);
            }
        }
        for (var k = 0u; k < WG; k++) {
            if (is_colliding(a0, tile_hi[k].xyz, threshold2)) {
                record_hit(i0, j0 + WG + k);
            }
        }
    } else {
        // The four tests share one branch (see collision_v3.wgsl): hits are rare.
        for (var k = 0u; k < WG; k++) {
            let b = tile_lo[k].xyz;
            let c = tile_hi[k].xyz;
            let h0 = is_colliding(a0, b, threshold2);
            let h1 = is_colliding(a1, b, threshold2);
            let h2 = is_colliding(a0, c, threshold2);
            let h3 = is_colliding(a1, c, threshold2);
            if (h0 | h1 | h2 | h3) {
                if (h0) {
                    record_hit(i0, j0 + k);
                }
                if (h1) {
                    record_hit(i1, j0 + k);
                }
                if (h2) {
                    record_hit(i0, j0 + WG + k);
                }
                if (h3) {
                    record_hit(i1, j0 + WG + k);
                }
            }
        }
    }
}
