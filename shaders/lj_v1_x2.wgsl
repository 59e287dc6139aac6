// lj-v1-x2: lj-v1 with two atoms per thread (register blocking). A workgroup owns 2*WG atoms:
// thread l holds atoms i0 = 2*WG*g + l and i1 = i0 + WG, and every position staged in the
// tile is used twice per load, halving the workgroup-memory reads and the loop overhead per
// interaction. Same sums as lj-v1 in the same order for each atom, so the same results.

var<workgroup> tile: array<vec4<f32>, WG>;

@compute @workgroup_size(WG)
fn main(@builtin(workgroup_id) wg_id: vec3<u32>, @builtin(num_workgroups) n_wg: vec3<u32>,
        @builtin(local_invocation_index) local: u32) {
    let g = linear_group(wg_id, n_wg);
    let n = params.n_atoms;
    let i0 = 2u * WG * g + local;
    let i1 = i0 + WG;
    let p0 = own_atom(i0, n).xyz;
    let p1 = own_atom(i1, n).xyz;
    var acc0 = vec4<f32>(0.0);
    var acc1 = vec4<f32>(0.0);
    let n_tiles = params.n_tiles;
    let own0 = 2u * g;
    let own1 = own0 + 1u;
    for (var t = 0u; t < n_tiles; t++) {
        let j_load = t * WG + local;
        workgroupBarrier();
        tile[local] = staged(j_load, n);
        workgroupBarrier();
        if (t == own0 || t == own1) {
            // The tile holding i0 or i1: skip the self-interaction.
            for (var k = 0u; k < WG; k++) {
                let pj = tile[k];
                if (!(t == own0 && k == local)) {
                    acc0 += pair_force(vec4<f32>(p0, 1.0), pj);
                }
                if (!(t == own1 && k == local)) {
                    acc1 += pair_force(vec4<f32>(p1, 1.0), pj);
                }
            }
        } else {
            for (var k = 0u; k < WG; k++) {
                let pj = tile[k];
                acc0 += pair_force(vec4<f32>(p0, 1.0), pj);
                acc1 += pair_force(vec4<f32>(p1, 1.0), pj);
            }
        }
    }
    if (i0 < n) {
        store_force(i0, acc0);
    }
    if (i1 < n) {
        store_force(i1, acc1);
    }
}
