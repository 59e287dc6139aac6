// lj-v1: all N(N-1) interactions, one thread per atom, positions staged through tiles of WG
// atoms in workgroup memory (as collision-v3 stages them). Thread i sums the force of every
// j != i on i; each pair is computed twice in all (once per atom), so no thread ever writes
// another atom's force and the result is deterministic. The self-interaction lives only in
// the tile holding i, handled in a separate loop so the other tiles' loops have no test.
// Slots past N hold a sentinel far away, whose force underflows to exactly 0; with periodic
// boundaries the minimum image would fold the sentinel back into the box, so there the
// tile's w component (1 valid, 0 padding) masks it instead.

var<workgroup> tile: array<vec4<f32>, WG>;

@compute @workgroup_size(WG)
fn main(@builtin(workgroup_id) wg_id: vec3<u32>, @builtin(num_workgroups) n_wg: vec3<u32>,
        @builtin(local_invocation_index) local: u32) {
    let ti = linear_group(wg_id, n_wg);
    let n = params.n_atoms;
    let i = ti * WG + local;
    let pi = own_atom(i, n).xyz;
    var acc = vec4<f32>(0.0);
    let n_tiles = params.n_tiles;
    for (var t = 0u; t < n_tiles; t++) {
        let j_load = t * WG + local;
        workgroupBarrier();
        tile[local] = staged(j_load, n);
        workgroupBarrier();
        if (t == ti) {
            for (var k = 0u; k < WG; k++) {
                if (k != local) {
                    acc += pair_force(vec4<f32>(pi, 1.0), tile[k]);
                }
            }
        } else {
            for (var k = 0u; k < WG; k++) {
                acc += pair_force(vec4<f32>(pi, 1.0), tile[k]);
            }
        }
    }
    if (i >= n) {
        return;
    }
    store_force(i, acc);
}
