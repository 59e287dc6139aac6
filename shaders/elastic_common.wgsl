// The multi-contact schemes shared by the elastic responses. Every thread writes only its
// own atom's speed and reads partners' speeds from speed_prev (the speeds when the pass
// started), so no two threads write one speed and results are bitwise independent of
// scheduling. Two schemes, chosen by params.contact_scheme:
//
// 0, sequential matching rounds (the default). A step's contacts are resolved as a sequence
// of two-body elastic collisions. In each round, every atom picks (contact-select) its
// lexicographically smallest pair (min(i,j), max(i,j)) among the contacts that are still
// approaching; a pair whose two atoms picked each other is resolved (this pass). The picked
// pairs form a matching, so each round updates every atom at most once, and the globally
// smallest approaching pair is always picked, so every round makes progress. Each exchange
// conserves momentum and kinetic energy exactly in exact arithmetic. The host runs a fixed
// number of rounds per step; pairs still approaching after them wait for the next step and
// are counted in counters[2].
//
// 1, one Jacobi pass. Each atom sums, over its contacts sorted by partner, the speed change
// each contact alone would give it. All contacts act simultaneously and independently:
// momentum is conserved pair by pair, but kinetic energy is NOT when an atom has several
// contacts in a step (a ball landing on four others gives its normal speed away four times).
// The dense-cluster study measures that error.
//
// The kernel file that imports this module defines
//   fn pair_exchange(ca: vec3<f32>, cb: vec3<f32>, va: vec3<f32>, vb: vec3<f32>) -> array<vec3<f32>, 2>
// giving the new speeds of a (lower index) and b. Both atoms of a pair evaluate it in that
// canonical orientation, so they apply the same exchange.


// The new speed of atom i from its contact with j, both read from speed_prev.
fn exchange_for(i: u32, j: u32) -> vec3<f32> {
    let ci = load_pos(i);
    let vi = load_speed_prev(i);
    let cj = load_pos(j);
    let vj = load_speed_prev(j);
    if (i < j) {
        return pair_exchange(ci, cj, vi, vj)[0];
    }
    return pair_exchange(cj, ci, vj, vi)[1];
}

// Sequential scheme, second half of a round: resolve the pair if both atoms picked it.
fn apply_matched(i: u32) {
    let j = choice[i];
    if (j == NO_PARTNER || choice[j] != i) {
        return;
    }
    store_speed(i, exchange_for(i, j));
    // Each contact is resolved at most once per step: drop it from this atom's own list.
    let count = min(atomicLoad(&flags[i]), params.contact_capacity);
    for (var k = 0u; k < count; k++) {
        if (contacts[i * params.contact_capacity + k] == j) {
            contacts[i * params.contact_capacity + k] = NO_PARTNER;
        }
    }
}

@compute @workgroup_size(WG)
fn main(@builtin(workgroup_id) wg_id: vec3<u32>, @builtin(num_workgroups) n_wg: vec3<u32>,
        @builtin(local_invocation_index) local: u32) {
    let i = linear_id(wg_id, n_wg, local);
    if (i >= params.n_atoms) {
        return;
    }
    if (params.contact_scheme == 0u) {
        apply_matched(i);
        return;
    }
    // The count doubles as the collision flag; detection clears it at the next step.
    let count = atomicLoad(&flags[i]);
    if (count == 0u) {
        return;
    }
    let m = min(min(count, params.contact_capacity), MAX_CONTACTS);
    var list: array<u32, MAX_CONTACTS>;
    for (var k = 0u; k < m; k++) {
        list[k] = contacts[i * params.contact_capacity + k];
    }
    // Insertion sort: lists are short.
    for (var k = 1u; k < m; k++) {
        let key = list[k];
        var p = k;
        while (p > 0u && list[p - 1u] > key) {
            list[p] = list[p - 1u];
            p = p - 1u;
        }
        list[p] = key;
    }
    let ci = load_pos(i);
    let vi = load_speed_prev(i);
    var dv = vec3<f32>(0.0);
    for (var k = 0u; k < m; k++) {
        let j = list[k];
        let cj = load_pos(j);
        let vj = load_speed_prev(j);
        if (i < j) {
            if (params.approach_test == 0u || approaching(ci, cj, vi, vj)) {
                let out = pair_exchange(ci, cj, vi, vj);
                dv += out[0] - vi;
            }
        } else {
            if (params.approach_test == 0u || approaching(cj, ci, vj, vi)) {
                let out = pair_exchange(cj, ci, vj, vi);
                dv += out[1] - vi;
            }
        }
    }
    store_speed(i, vi + dv);
}
