// contact-select: first half of a round of the sequential contact scheme (see
// elastic_common.wgsl). Atom i picks, among its contacts that are still approaching (with the
// speeds at the start of the round, speed_prev), the one whose pair (min(i,j), max(i,j)) is
// lexicographically smallest, and writes the partner to choice[i]. A pair picked from both
// sides is then resolved by the elastic kernel. When params.approach_test is 0 every contact
// counts, once per step: a contact is dropped from the list after it is picked.

fn pair_less(i: u32, a: u32, b: u32) -> bool {
    // Is pair (i, a) smaller than pair (i, b)? Compare (min, max) lexicographically.
    let ka = vec2<u32>(min(i, a), max(i, a));
    let kb = vec2<u32>(min(i, b), max(i, b));
    return ka.x < kb.x || (ka.x == kb.x && ka.y < kb.y);
}

@compute @workgroup_size(WG)
fn main(@builtin(workgroup_id) wg_id: vec3<u32>, @builtin(num_workgroups) n_wg: vec3<u32>,
        @builtin(local_invocation_index) local: u32) {
    let i = linear_id(wg_id, n_wg, local);
    if (i >= params.n_atoms) {
        return;
    }
    let count = min(atomicLoad(&flags[i]), params.contact_capacity);
    var best = NO_PARTNER;
    for (var k = 0u; k < count; k++) {
        let j = contacts[i * params.contact_capacity + k];
        if (j == NO_PARTNER) {
            continue;
        }
        if (params.approach_test != 0u && !pair_approaching(i, j)) {
            continue;
        }
        if (best == NO_PARTNER || pair_less(i, j, best)) {
            best = j;
        }
    }
    choice[i] = best;
}
