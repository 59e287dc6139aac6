// energy-reduce: per-workgroup sums of kinetic (m |v|^2 / 2, unit masses) and potential
// (epot) energy, by a pairwise tree in workgroup memory (rounding error grows as log2(WG)
// rather than WG). The host adds the partial sums in f64, so the total is accurate to about
// log2(WG) f32 ulps of the per-atom energies.

@group(0) @binding(13) var<storage, read_write> epot: array<f32>;
@group(0) @binding(14) var<storage, read_write> partials: array<vec2<f32>>;

var<workgroup> sums: array<vec2<f32>, WG>;

@compute @workgroup_size(WG)
fn main(@builtin(workgroup_id) wg_id: vec3<u32>, @builtin(num_workgroups) n_wg: vec3<u32>,
        @builtin(local_invocation_index) local: u32) {
    let g = linear_group(wg_id, n_wg);
    let i = g * WG + local;
    var e = vec2<f32>(0.0);
    if (i < params.n_atoms) {
        let v = load_speed(i);
        e = vec2<f32>(0.5 * dot(v, v), epot[i]);
    }
    sums[local] = e;
    workgroupBarrier();
    for (var half = WG / 2u; half > 0u; half = half / 2u) {
        if (local < half) {
            sums[local] = sums[local] + sums[local + half];
        }
        workgroupBarrier();
    }
    if (local == 0u) {
        partials[g] = sums[0];
    }
}
