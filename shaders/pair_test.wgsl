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

// Appends `partner` to atom `a`'s contact list; the slot order depends on scheduling, so the
// response sorts each list before using it.
fn push_contact(a: u32, partner: u32) {
    let k = atomicAdd(&flags[a], 1u);
    if (k < params.contact_capacity) {
        contacts[a * params.contact_capacity + k] = partner;
    } else {
        atomicAdd(&counters[1], 1u);
    }
}

// Whether hits also fill the per-atom contact lists, which only the elastic responses read.
// Off for detection alone and for freeze: the extra atomics in the hit path cost about 2x on
// lavapipe (collision-v3, N = 2048: 7-12 ms without, 21 ms with), even though hits are rare.
// Every pipeline sets it from its options; the default is the safe one for a state whose
// contact lists are a stub.
override RECORD_CONTACTS: bool = false;

// Whether hits skip the pair list and its counter, which only a check or a study reads: a run
// sets it, since every hit would otherwise take an atomic on the one counter word.
override SKIP_PAIRS: bool = false;

// Records a hit: both atoms get the other in their contact list (their count is the flag)
// and, unless SKIP_PAIRS, the pair is appended for verification. Only the rare hits pay for atomics; the response
// runs in a later pass, so the outcome does not depend on which thread found the pair first.
fn record_hit(i: u32, j: u32) {
    if (RECORD_CONTACTS) {
        push_contact(i, j);
        push_contact(j, i);
    } else {
        atomicOr(&flags[i], 1u);
        atomicOr(&flags[j], 1u);
    }
    if (SKIP_PAIRS) {
        return;
    }
    let slot = atomicAdd(&counters[0], 1u);
    if (slot < params.pair_capacity) {
        pairs[slot] = vec2<u32>(min(i, j), max(i, j));
    }
}
