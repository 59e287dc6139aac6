// The collision pair test shared by every detection variant: two atoms collide when the
// distance between their centres is below two radii. Squared distances avoid a sqrt.

fn collision_threshold2() -> f32 {
    let d = 2.0 * params.radius;
    return d * d;
}

fn is_colliding(a: vec3<f32>, b: vec3<f32>, threshold2: f32) -> bool {
    let d = b - a;
    return dot(d, d) < threshold2;
}

// Records a hit: both atoms are flagged and the pair is appended for verification. Only
// the rare hits pay for atomics; the response runs in a later pass over the flags, so the
// outcome does not depend on which thread found the pair first.
fn record_hit(i: u32, j: u32) {
    atomicOr(&flags[i], 1u);
    atomicOr(&flags[j], 1u);
    let slot = atomicAdd(&counters[0], 1u);
    if (slot < params.pair_capacity) {
        pairs[slot] = vec2<u32>(min(i, j), max(i, j));
    }
}
