// The force buffer as plain floats (SoA, like positions), for kernels that own their atom's
// force: lj-v1 writes it, the integrator kernels read it.
@group(0) @binding(12) var<storage, read_write> force: array<f32>;

fn load_force(i: u32) -> vec3<f32> {
    let r = params.round_n;
    return vec3<f32>(force[i], force[i + r], force[i + 2u * r]);
}
