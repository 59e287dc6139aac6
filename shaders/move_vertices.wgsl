// move-vertices: add each atom's displacement (its speed) to every vertex of its sphere.
// One thread per float of the vertex buffer, as the assignment's eating kernel does: the
// vertex buffer is interleaved xyz (a vertex-buffer layout), so per-float threads keep the
// writes coalesced, and the speed reads are broadcasts within an atom's 3 * 212 floats.

@compute @workgroup_size(WG)
fn main(@builtin(workgroup_id) wg_id: vec3<u32>, @builtin(num_workgroups) n_wg: vec3<u32>,
        @builtin(local_invocation_index) local: u32) {
    let k = linear_id(wg_id, n_wg, local);
    let floats_per_atom = 3u * params.vertices_per_atom;
    if (k >= params.n_atoms * floats_per_atom) {
        return;
    }
    let atom = k / floats_per_atom;
    let c = k % 3u;
    vbo[k] = vbo[k] + speed[atom + c * params.round_n];
}
