// lj-v2 with native f32 atomicAdd for the global sums (needs SHADER_FLOAT32_ATOMIC).
@group(0) @binding(12) var<storage, read_write> force_atomic: array<atomic<f32>>;
@group(0) @binding(15) var<storage, read_write> epot_atomic: array<atomic<f32>>;

fn global_add(index: u32, value: f32) {
    atomicAdd(&force_atomic[index], value);
}

fn global_add_energy(index: u32, value: f32) {
    atomicAdd(&epot_atomic[index], value);
}
