// collision-v3: workgroup shared-memory tiles. Atoms are cut into tiles of WG atoms; each
// workgroup owns one tile pair (ti, tj) with ti <= tj of the upper triangle of tiles, so all
// T(T+1)/2 workgroups do the same WG x WG tests (balanced, unlike v1). Thread l holds atom
// ti*WG + l in registers and the workgroup stages tile tj in workgroup memory: each position
// is read from global memory once per workgroup instead of once per test.
// Slots past N hold a sentinel far outside any box, so the inner loop needs no bounds test.

var<workgroup> tile: array<vec4<f32>, WG>;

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
        // Four tests per iteration, so that the checked module's loop counter (naga's loop
        // bounding: 11 SPIR-V instructions per iteration against about 21 for a test and its
        // loop) is paid once per four tests; the remainder loop serves WG not divisible by 4.
        // The four results share one branch: an `if` per test costs the NVIDIA compiler a
        // branch and a reconvergence barrier each (3 of the 13 SASS instructions per test of the
        // CUDA transcription, report/profiles.md), and hits are rare. `|` on bools does not
        // short-circuit, so all four tests run before the one branch.
        let whole = WG - WG % 4u;
        for (var k = 0u; k < whole; k += 4u) {
            let h0 = is_colliding(a, tile[k].xyz, threshold2);
            let h1 = is_colliding(a, tile[k + 1u].xyz, threshold2);
            let h2 = is_colliding(a, tile[k + 2u].xyz, threshold2);
            let h3 = is_colliding(a, tile[k + 3u].xyz, threshold2);
            if (h0 | h1 | h2 | h3) {
                if (h0) {
                    record_hit(i, j0 + k);
                }
                if (h1) {
                    record_hit(i, j0 + k + 1u);
                }
                if (h2) {
                    record_hit(i, j0 + k + 2u);
                }
                if (h3) {
                    record_hit(i, j0 + k + 3u);
                }
            }
        }
        for (var k = whole; k < WG; k++) {
            if (is_colliding(a, tile[k].xyz, threshold2)) {
                record_hit(i, j0 + k);
            }
        }
    }
}
