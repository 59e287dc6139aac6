// calib-fma: the device's f32 FMA issue rate, the ceiling for compute-bound pair kernels.
// Each thread runs 8 independent FMA chains (enough to hide FMA latency) for CALIB_ITERS
// iterations and stores their sum so that nothing is eliminated. The chains stay bounded
// (x * a + b with |a| < 1) so no value overflows.

const CALIB_ITERS: u32 = 256u;

@compute @workgroup_size(WG)
fn main(@builtin(workgroup_id) wg_id: vec3<u32>, @builtin(num_workgroups) n_wg: vec3<u32>,
        @builtin(local_invocation_index) local: u32) {
    let k = linear_id(wg_id, n_wg, local);
    if (k >= params.n_atoms) {
        return;
    }
    let seed = f32(k & 1023u) * 1.0e-3;
    var c0 = vec4<f32>(seed, seed + 0.1, seed + 0.2, seed + 0.3);
    var c1 = vec4<f32>(seed + 0.4, seed + 0.5, seed + 0.6, seed + 0.7);
    let a = vec4<f32>(0.999);
    let b = vec4<f32>(0.001);
    for (var i = 0u; i < CALIB_ITERS; i++) {
        c0 = fma(c0, a, b);
        c1 = fma(c1, a, b);
        c0 = fma(c0, a, b);
        c1 = fma(c1, a, b);
    }
    scratch_a[k] = c0 + c1;
}
