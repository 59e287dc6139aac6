// Shared by contact-select and the elastic responses: the approach test and the limits of
// the per-atom contact lists.

const MAX_CONTACTS: u32 = 16u;

// A pair responds only while approaching: (V_B - V_A) . (C_B - C_A) < 0. Without this test
// two atoms still overlapping after an exchange would exchange again next step and stick.
fn approaching(ca: vec3<f32>, cb: vec3<f32>, va: vec3<f32>, vb: vec3<f32>) -> bool {
    return dot(vb - va, cb - ca) < 0.0;
}

// The approach test of pair (i, j) in its canonical orientation, with the round's speeds.
fn pair_approaching(i: u32, j: u32) -> bool {
    let a = min(i, j);
    let b = max(i, j);
    return approaching(load_pos(a), load_pos(b), load_speed_prev(a), load_speed_prev(b));
}

