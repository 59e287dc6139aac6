// lj-v2 with a compare-exchange loop on u32 bit patterns for the global sums (any adapter).
// (WGSL cannot pass storage pointers to functions, so each buffer has its own loop.)
@group(0) @binding(12) var<storage, read_write> force_bits: array<atomic<u32>>;
@group(0) @binding(15) var<storage, read_write> epot_bits: array<atomic<u32>>;

fn global_add(index: u32, value: f32) {
    var old = atomicLoad(&force_bits[index]);
    loop {
        let r = atomicCompareExchangeWeak(&force_bits[index], old, bitcast<u32>(bitcast<f32>(old) + value));
        if (r.exchanged) {
            break;
        }
        old = r.old_value;
    }
}

fn global_add_energy(index: u32, value: f32) {
    var old = atomicLoad(&epot_bits[index]);
    loop {
        let r = atomicCompareExchangeWeak(&epot_bits[index], old, bitcast<u32>(bitcast<f32>(old) + value));
        if (r.exchanged) {
            break;
        }
        old = r.old_value;
    }
}
