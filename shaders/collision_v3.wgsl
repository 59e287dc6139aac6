// collision-v3: workgroup shared-memory tiles. Atoms are cut into tiles of WG atoms; each
// workgroup owns one tile pair (ti, tj) with ti <= tj of the upper triangle of tiles, so all
// T(T+1)/2 workgroups do the same WG x WG tests (balanced, unlike v1). Thread l holds atom
// ti*WG + l in registers and the workgroup stages tile tj in workgroup memory: each position
// is read from global memory once per workgroup instead of once per test.
// Slots past N hold a sentinel far outside any box, so the inner loop needs no bounds test.

var<workgroup> tile: array<vec4<f32>, WG>;

// Staged atoms tested per iteration of the off-diagonal loop, with one branch for all of them.
// In the default (checked) module naga bounds every loop with a 64-bit counter, a handful of
// instructions per iteration beside a 7-instruction pair test; one iteration of UNROLL tests
// shares that cost, and the rare hits take the branch.
const UNROLL: u32 = 4u;

// Tests atom a (slot i) against staged slots k .. k + UNROLL - 1 of tile tj (first atom j0).
// Written out for UNROLL = 4: a change of UNROLL must change the four tests below with it.
fn test_four(a: vec3<f32>, i: u32, j0: u32, k: u32, threshold2: f32) {
    let hit = vec4<bool>(is_colliding(a, tile[k].xyz, threshold2),
                         is_colliding(a, tile[k + 1u].xyz, threshold2),
                         is_colliding(a, tile[k + 2u].xyz, threshold2),
                         is_colliding(a, tile[k + 3u].xyz, threshold2));
    if (any(hit)) {
        for (var m = 0u; m < UNROLL; m++) {
            if (hit[m]) {
                record_hit(i, j0 + k + m);
            }
        }
    }
}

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
    tile[local] = staged(j_load, n);
    workgroupBarrier();
    let threshold2 = collision_threshold2();
    let j0 = tj * WG;
    if (ti == tj) {
        // Diagonal tile: only j > i, i.e. k > local.
        for (var k = local + 1u; k < WG; k++) {
            if (is_colliding(a, tile[k].xyz, threshold2)) {
                record_hit(i, j0 + k);
            }
        }
    } else {
        let whole = WG - WG % UNROLL;
        for (var k = 0u; k < whole; k += UNROLL) {
            test_four(a, i, j0, k, threshold2);
        }
        for (var k = whole; k < WG; k++) {
            if (is_colliding(a, tile[k].xyz, threshold2)) {
                record_hit(i, j0 + k);
            }
        }
    }
}
