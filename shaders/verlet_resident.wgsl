// verlet-resident: many velocity-Verlet steps of lj-verlet in one dispatch, for systems small
// enough that a step's passes cost more than its pairs (src/grid/resident.rs). Every
// workgroup must be resident at once: the steps are separated by a barrier across the whole
// dispatch, made of one atomic counter (the grid-wide sync of RUMD and gamdpy). The host proves
// residency for this pipeline and its workgroup count with a probe before it uses it; a wait
// that gives up sets RES_TIMEOUT instead of hanging, and the host refuses the result.
//
// One dispatch goes from a state whose positions are drifted and whose list is valid (the
// fused lj-verlet's state before its forces) to one of the same kind, or to the call's last
// forces: per step, each thread
//   B: sums its atoms' forces over the list from the current positions (lj-verlet's loop), and
//   A: finishes the step and starts the next (kicked_drift: lj-verlet's fused check pass),
//      writing the new positions into the *other* buffer (pos or pos_alt), so that no thread
//      moves an atom that another may still be reading, and checks its atoms against the
//      positions of the last build;
// then all meet at the grid barrier. It leaves when the call's steps are done, or when an atom
// has moved more than skin / 2: then it asks for a rebuild (ctl[CTL_REBUILD]) and the host's
// verlet-clear, -bin, -sort and -build passes that follow it rebuild the list before the next
// dispatch goes on. Positions always end in pos. The arithmetic is lj-verlet's, pair by pair
// and atom by atom, so the trajectory is bitwise that of the fused steps.

@group(0) @binding(34) var<storage, read_write> pos_alt: array<f32>;
@group(0) @binding(35) var<storage, read_write> resident: array<atomic<u32>>;

// Words of `resident` (RES_WORDS in src/grid/resident.rs).
// Arrivals at the grid barrier, ever: barrier k of a call is passed once it reaches k * groups.
const RES_COUNT: u32 = 0u;
// RES_COUNT when the dispatch started (written by the last dispatch's first workgroup).
const RES_BASE: u32 = 1u;
// Steps done in this call (A's), and steps to do (set by the host).
const RES_DONE: u32 = 2u;
const RES_TARGET: u32 = 3u;
// The latest step at which an atom moved more than skin / 2.
const RES_MOVED: u32 = 4u;
// Set when a wait gave up: some workgroup was not resident, and the call's results are void.
const RES_TIMEOUT: u32 = 5u;
// Nonzero: a probe of residency (this many barriers, no steps).
const RES_PROBE: u32 = 6u;

// Polls of one wait before it gives up: far more than any barrier of resident workgroups needs.
const MAX_POLLS: u32 = 4000000u;

var<workgroup> wg_word: u32;

// Word w of `resident`, read by one thread and given to the workgroup as a uniform value.
fn uniform_word(local: u32, w: u32) -> u32 {
    workgroupBarrier();
    if (local == 0u) {
        wg_word = atomicLoad(&resident[w]);
    }
    return workgroupUniformLoad(&wg_word);
}

// The barrier across every workgroup of the dispatch. storageBarrier is a device-scope
// acquire-release fence on storage memory (naga: OpControlBarrier with Device memory scope), so
// the writes before it are seen by the reads after it in every workgroup. Returns the arrival
// count this barrier completes.
fn grid_sync(local: u32, groups: u32, base: u32) -> u32 {
    let goal = base + groups;
    storageBarrier();
    if (local == 0u) {
        atomicAdd(&resident[RES_COUNT], 1u);
        var polls = 0u;
        loop {
            // Wrapping comparison: the counter runs on past 2^32 arrivals.
            if (bitcast<i32>(atomicLoad(&resident[RES_COUNT]) - goal) >= 0) {
                break;
            }
            polls += 1u;
            if (polls > MAX_POLLS || atomicLoad(&resident[RES_TIMEOUT]) != 0u) {
                atomicStore(&resident[RES_TIMEOUT], 1u);
                break;
            }
        }
    }
    storageBarrier();
    return goal;
}

fn pos_in(j: u32, alt: bool) -> vec3<f32> {
    if (alt) {
        let r = params.round_n;
        return vec3<f32>(pos_alt[j], pos_alt[j + r], pos_alt[j + 2u * r]);
    }
    return load_pos(j);
}

fn store_pos_in(i: u32, p: vec3<f32>, alt: bool) {
    let r = params.round_n;
    if (alt) {
        pos_alt[i] = p.x;
        pos_alt[i + r] = p.y;
        pos_alt[i + 2u * r] = p.z;
    } else {
        pos[i] = p.x;
        pos[i + r] = p.y;
        pos[i + 2u * r] = p.z;
    }
}

// lj-verlet's sum for atom i, from the positions in pos (alt false) or pos_alt.
fn list_force(i: u32, alt: bool) -> vec4<f32> {
    let pi = pos_in(i, alt);
    let n = nbr_count[i];
    var acc = vec4<f32>(0.0);
    for (var k = 0u; k < n; k++) {
        let j = nbr[k * verlet.stride + i];
        let d = minimum_image(pi - pos_in(j, alt));
        let fe = lj_pair(dot(d, d));
        acc = acc + vec4<f32>(fe.x * d, fe.y);
    }
    return acc;
}

@compute @workgroup_size(WG)
fn main(@builtin(workgroup_id) wg_id: vec3<u32>, @builtin(num_workgroups) n_wg: vec3<u32>,
        @builtin(local_invocation_index) local: u32) {
    let groups = n_wg.x * n_wg.y;
    let g = linear_group(wg_id, n_wg);
    let first = g == 0u && local == 0u;
    let stride = groups * WG;
    let n = params.n_atoms;
    let target_steps = uniform_word(local, RES_TARGET);
    let probe = uniform_word(local, RES_PROBE);
    var done = uniform_word(local, RES_DONE);
    var base = uniform_word(local, RES_BASE);
    if (first) {
        // Only this thread writes the flag in a dispatch, and only at its end.
        atomicStore(&ctl[CTL_REBUILD], 0u);
    }
    if (probe != 0u) {
        for (var k = 0u; k < probe; k++) {
            base = grid_sync(local, groups, base);
        }
        if (first) {
            atomicStore(&resident[RES_BASE], base);
        }
        return;
    }
    var alt = false;
    loop {
        // B: the forces at the current positions.
        for (var i = g * WG + local; i < n; i += stride) {
            store_force(i, list_force(i, alt));
        }
        if (done >= target_steps) {
            break;
        }
        // A: the step's closing kick, the next one's opening kick and drift, and the check.
        let s = done + 1u;
        for (var i = g * WG + local; i < n; i += stride) {
            let p = kicked_drift(i, load_force(i), pos_in(i, alt));
            store_pos_in(i, p, !alt);
            let d = minimum_image(p - ref_pos[i].xyz);
            if (dot(d, d) > verlet.half_skin2) {
                atomicMax(&resident[RES_MOVED], s);
            }
        }
        base = grid_sync(local, groups, base);
        done = s;
        alt = !alt;
        let moved = uniform_word(local, RES_MOVED) == s;
        if (moved || uniform_word(local, RES_TIMEOUT) != 0u) {
            break;
        }
    }
    if (alt) {
        for (var i = g * WG + local; i < n; i += stride) {
            store_pos_in(i, pos_in(i, true), false);
        }
    }
    if (first) {
        // Every workgroup read RES_DONE and RES_BASE before the first barrier, which this
        // thread has passed.
        atomicStore(&resident[RES_DONE], done);
        atomicStore(&resident[RES_BASE], base);
        if (done < target_steps) {
            atomicStore(&ctl[CTL_REBUILD], 1u);
        }
    }
}
