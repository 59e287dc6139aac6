// collision-v1-tiled: the ablation of collision-v3 that keeps its tiles and drops its launch.
// One thread per atom, as in v1: thread i of row block b = i / WG walks the tiles tb >= b of
// its row of the triangle, and the workgroup stages each tile in workgroup memory once, as v3
// does. The rows stay as unbalanced as v1's (block 0 walks T tiles, the last block one), and
// the launch stays v1's N / WG workgroups. Set against v1 it measures what workgroup memory
// buys at v1's launch; set against v3, what v3's tile-pair launch buys.

var<workgroup> tile: array<vec4<f32>, WG>;

@compute @workgroup_size(WG)
fn main(@builtin(workgroup_id) wg_id: vec3<u32>, @builtin(num_workgroups) n_wg: vec3<u32>,
        @builtin(local_invocation_index) local: u32) {
    let b = linear_group(wg_id, n_wg);
    let n_tiles = params.n_tiles;
    // Whole workgroups past the last block leave together, before any barrier.
    if (b >= n_tiles) {
        return;
    }
    let n = params.n_atoms;
    let i = b * WG + local;
    // Threads past the last atom stay for the barriers and hold the never-colliding sentinel.
    let a = own_atom(i, n).xyz;
    let threshold2 = collision_threshold2();
    for (var tb = b; tb < n_tiles; tb++) {
        let j0 = tb * WG;
        workgroupBarrier();
        tile[local] = staged(j0 + local, n);
        workgroupBarrier();
        // On the diagonal tile only j > i, i.e. k > local.
        let first = select(0u, local + 1u, tb == b);
        for (var k = first; k < WG; k++) {
            if (is_colliding(a, tile[k].xyz, threshold2)) {
                record_hit(i, j0 + k);
            }
        }
    }
}
