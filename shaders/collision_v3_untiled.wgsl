// collision-v3-untiled: the ablation of collision-v3 that keeps its launch and drops its
// tiles. Each workgroup owns one tile pair (ti, tj), ti <= tj, as in v3, so the work is as
// balanced and as parallel as v3's, but every thread reads the WG atoms of tile tj from global
// memory itself instead of from a tile staged once in workgroup memory. Set against v3 it
// measures what workgroup memory buys at v3's launch; set against v1, what the launch buys.

@compute @workgroup_size(WG)
fn main(@builtin(workgroup_id) wg_id: vec3<u32>, @builtin(num_workgroups) n_wg: vec3<u32>,
        @builtin(local_invocation_index) local: u32) {
    let w = linear_group(wg_id, n_wg);
    if (w >= params.n_tiles * (params.n_tiles + 1u) / 2u) {
        return;
    }
    let ab = triangle_coords(w);
    let tj = ab.x;
    let ti = ab.y;
    let n = params.n_atoms;
    let i = ti * WG + local;
    // No barrier follows, so a thread past the last atom can leave on its own.
    if (i >= n) {
        return;
    }
    let a = load_pos(i);
    let threshold2 = collision_threshold2();
    let j0 = tj * WG;
    // On the diagonal tile only j > i; elsewhere the whole tile, clipped at the last atom.
    let first = select(j0, i + 1u, ti == tj);
    let end = min(j0 + WG, n);
    for (var j = first; j < end; j++) {
        if (is_colliding(a, load_pos(j), threshold2)) {
            record_hit(i, j);
        }
    }
}
