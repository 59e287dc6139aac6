// lj-v2: the N(N-1)/2 symmetric version. Workgroups own tile pairs (ti <= tj) of the upper
// triangle, balanced as in collision-v3. Thread l holds atom i = ti*WG + l; tile tj is staged
// in workgroup memory. Each pair's force is computed once and added to both atoms: to i in
// registers, to j in workgroup memory (staggered, thread l visits slot (l + k) mod WG at step
// k, so threads rarely meet on one slot, and added with a compare-exchange loop on u32 bit
// patterns, which works on every adapter). At the end each workgroup adds its partial sums to
// the global forces with atomics: the kernel file defines `global_add(index, value)` either
// with native f32 atomicAdd or with the same compare-exchange loop.
//
// Float addition is not associative and the atomics run in scheduling order, so the sums are
// NOT bitwise reproducible run to run; the sweep measures by how much they differ.

var<workgroup> tile: array<vec4<f32>, WG>;
var<workgroup> acc_j: array<atomic<u32>, 4 * WG>;

fn shared_add(index: u32, value: f32) {
    var old = atomicLoad(&acc_j[index]);
    loop {
        let r = atomicCompareExchangeWeak(&acc_j[index], old, bitcast<u32>(bitcast<f32>(old) + value));
        if (r.exchanged) {
            break;
        }
        old = r.old_value;
    }
}

fn add_to_slot(m: u32, f: vec4<f32>) {
    shared_add(4u * m, -f.x);
    shared_add(4u * m + 1u, -f.y);
    shared_add(4u * m + 2u, -f.z);
    if (WITH_ENERGY) {
        shared_add(4u * m + 3u, f.w);
    }
}

@compute @workgroup_size(WG)
fn main(@builtin(workgroup_id) wg_id: vec3<u32>, @builtin(num_workgroups) n_wg: vec3<u32>,
        @builtin(local_invocation_index) local: u32) {
    let w = linear_group(wg_id, n_wg);
    if (w >= params.n_tiles * (params.n_tiles + 1u) / 2u) {
        return;
    }
    let ab = triangle_coords(w);
    let tj = ab.x;
    let ti = ab.y;
    let n = params.n_atoms;
    let i = ti * WG + local;
    let j_load = tj * WG + local;
    let pi = own_atom(i, n);
    tile[local] = staged(j_load, n);
    for (var c = 0u; c < 4u; c++) {
        atomicStore(&acc_j[4u * local + c], 0u);
    }
    workgroupBarrier();
    var acc_i = vec4<f32>(0.0);
    if (ti == tj) {
        // Diagonal tile: only pairs with slot m > local (j > i).
        for (var k = 1u; k < WG; k++) {
            let m = (local + k) % WG;
            if (m > local) {
                let f = pair_force(pi, tile[m]);
                acc_i += f;
                add_to_slot(m, f);
            }
        }
    } else {
        for (var k = 0u; k < WG; k++) {
            let m = (local + k) % WG;
            let f = pair_force(pi, tile[m]);
            acc_i += f;
            add_to_slot(m, f);
        }
    }
    workgroupBarrier();
    let r = params.round_n;
    if (i < n) {
        global_add(i, params.lj_eps24 * acc_i.x);
        global_add(i + r, params.lj_eps24 * acc_i.y);
        global_add(i + 2u * r, params.lj_eps24 * acc_i.z);
        if (WITH_ENERGY) {
            global_add_energy(i, 0.5 * params.lj_eps4 * acc_i.w);
        }
    }
    if (j_load < n) {
        global_add(j_load, params.lj_eps24 * bitcast<f32>(atomicLoad(&acc_j[4u * local])));
        global_add(j_load + r, params.lj_eps24 * bitcast<f32>(atomicLoad(&acc_j[4u * local + 1u])));
        global_add(j_load + 2u * r, params.lj_eps24 * bitcast<f32>(atomicLoad(&acc_j[4u * local + 2u])));
        if (WITH_ENERGY) {
            global_add_energy(j_load, 0.5 * params.lj_eps4 * bitcast<f32>(atomicLoad(&acc_j[4u * local + 3u])));
        }
    }
}
