// lj-verlet: Lennard-Jones forces with the cutoff over the Verlet neighbour list, writing what
// lj-cell writes: the force on every atom (SoA, 24 eps folded in) and, WITH_ENERGY, half of each
// pair's energy to each atom. One thread per atom sums over its list, in the list's order (a
// function of the positions at the build), from the current positions; pairs between rc and
// rc + skin add exactly 0. No atomics: the forces are bitwise reproducible from run to run.

@compute @workgroup_size(WG)
fn main(@builtin(workgroup_id) wg_id: vec3<u32>, @builtin(num_workgroups) n_wg: vec3<u32>,
        @builtin(local_invocation_index) local: u32) {
    let i = linear_id(wg_id, n_wg, local);
    if (i >= params.n_atoms) {
        return;
    }
    let pi = load_pos(i);
    let n = nbr_count[i];
    var acc = vec4<f32>(0.0);
    for (var k = 0u; k < n; k++) {
        let j = nbr[k * verlet.stride + i];
        let d = minimum_image(pi - load_pos(j));
        let fe = lj_pair(dot(d, d));
        acc = acc + vec4<f32>(fe.x * d, fe.y);
    }
    store_force(i, acc);
}
