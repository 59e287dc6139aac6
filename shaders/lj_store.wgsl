// Shared by the Lennard-Jones kernels that own their atom's force (lj-v1, lj-v1-x2, lj-cell's
// grid-lj, lj-verlet): the end of a per-atom sum. acc holds the sum of the pair factors times
// the separations (xyz) and of the pair energies / (4 eps) (w); the force is 24 eps times xyz,
// stored SoA, and WITH_ENERGY stores half of each pair's energy as the atom's.

fn store_force(i: u32, acc: vec4<f32>) {
    let r = params.round_n;
    let f = params.lj_eps24 * acc.xyz;
    force[i] = f.x;
    force[i + r] = f.y;
    force[i + 2u * r] = f.z;
    if (WITH_ENERGY) {
        epot[i] = 0.5 * params.lj_eps4 * acc.w;
    }
}
