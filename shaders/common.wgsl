// Shared declarations for every atoms-bench kernel. The host prepends this module to each
// kernel (see src/kernels/shader.rs); a kernel binds only the resources it uses, because
// pipelines use the automatic layout.
//
// Data layout (the assignment's): positions and speeds are structure-of-arrays, an x block,
// a y block, then a z block, each ROUND(N) = (N + 15) & !15 floats long. Component c of atom i
// lives at buf[i + c * round_n]. Speeds are displacements per step.

struct Params {
    n_atoms: u32,
    round_n: u32,
    vertices_per_atom: u32,
    step: u32,
    min_ext: vec4<f32>,
    max_ext: vec4<f32>,
    radius: f32,
    gravity: f32,
    pair_capacity: u32,
    half_rows: u32,
    n_tiles: u32,
    eating_amplitude: f32,
    eating_period: u32,
    // Contacts kept per atom for the elastic response (at most MAX_CONTACTS).
    contact_capacity: u32,
    // 1: a pair responds only while approaching; 0: always (the sticking study).
    approach_test: u32,
    // 0: sequential matching rounds (energy-conserving); 1: one Jacobi pass (simultaneous impulses).
    contact_scheme: u32,
    pad1: u32,
    pad2: u32,
    // Lennard-Jones: sigma^2, 24 epsilon, 4 epsilon, cutoff^2 (reduced or assignment units).
    lj_sigma2: f32,
    lj_eps24: f32,
    lj_eps4: f32,
    lj_rc2: f32,
    // Periodic box lengths (xyz) for the minimum image; w unused.
    box_len: vec4<f32>,
    // Integrator: drift factor (pos += speed * dt) and kick factor (speed += force * kick).
    dt: f32,
    kick: f32,
    // E(rc) / (4 eps) of a shifted LJ potential (0: plain truncation).
    lj_eshift: f32,
    pad4: u32,
}

// Workgroup size (and tile size for tiled kernels), set per pipeline by the host.
override WG: u32 = 64u;

// Coordinate p on axis c folded into the periodic box [min_ext, min_ext + box_len).
fn wrap_into_box(p: f32, c: u32) -> f32 {
    let l = params.box_len[c];
    return p - l * floor((p - params.min_ext[c]) / l);
}

@group(0) @binding(0) var<uniform> params: Params;
@group(0) @binding(1) var<storage, read_write> pos: array<f32>;
@group(0) @binding(2) var<storage, read_write> speed: array<f32>;
@group(0) @binding(3) var<storage, read_write> vbo: array<f32>;
// Per atom: the number of contacts found this step (non-zero: the atom collided).
@group(0) @binding(4) var<storage, read_write> flags: array<atomic<u32>>;
// Colliding pairs (i, j) with i < j, appended in scheduling order; the host sorts them.
@group(0) @binding(5) var<storage, read_write> pairs: array<vec2<u32>>;
// counters[0]: number of pairs found (may exceed pair_capacity: the host then reports overflow).
// counters[1]: contacts dropped because an atom had more than contact_capacity of them.
@group(0) @binding(6) var<storage, read_write> counters: array<atomic<u32>>;
// Scratch buffers of the calibration kernels (calib-fma, calib-copy).
@group(0) @binding(7) var<storage, read_write> scratch_a: array<vec4<f32>>;
@group(0) @binding(8) var<storage, read_write> scratch_b: array<vec4<f32>>;
// Speeds at the start of the response pass: every atom reads its partners' speeds from here,
// so no thread reads a speed another thread is writing.
@group(0) @binding(9) var<storage, read> speed_prev: array<f32>;
// Per-atom contact lists: atom i's partners at contacts[i * contact_capacity + k].
@group(0) @binding(10) var<storage, read_write> contacts: array<u32>;
// Per atom, the partner it selected in the current matching round (NO_PARTNER: none).
@group(0) @binding(11) var<storage, read_write> choice: array<u32>;

const NO_PARTNER: u32 = 0xffffffffu;

// Linear invocation index of a dispatch that the host may have folded into 2-D.
fn linear_id(wg_id: vec3<u32>, n_wg: vec3<u32>, local: u32) -> u32 {
    return (wg_id.x + wg_id.y * n_wg.x) * WG + local;
}

// Linear workgroup index of a folded dispatch.
fn linear_group(wg_id: vec3<u32>, n_wg: vec3<u32>) -> u32 {
    return wg_id.x + wg_id.y * n_wg.x;
}

fn load_pos(i: u32) -> vec3<f32> {
    let r = params.round_n;
    return vec3<f32>(pos[i], pos[i + r], pos[i + 2u * r]);
}

// The one sentinel convention of the tiled kernels. A staged slot past the last atom holds a
// position FAR on every axis and w = 0; a thread past the last atom holds -FAR and w = 0. Every
// squared distance between them and real atoms stays finite in f32 ((2 FAR)^2 * 3 = 1.1e38 <
// 3.4e38), so a pair test is false and an LJ pair weighted by w is zero, with no inf or NaN.
const FAR: f32 = 3.0e18;

// Atom j as a tile stages it: (position, 1), or (FAR, FAR, FAR, 0) past n.
fn staged(j: u32, n: u32) -> vec4<f32> {
    if (j < n) {
        return vec4<f32>(load_pos(j), 1.0);
    }
    return vec4<f32>(FAR, FAR, FAR, 0.0);
}

// A thread's own atom i: (position, 1), or (-FAR, -FAR, -FAR, 0) past n.
fn own_atom(i: u32, n: u32) -> vec4<f32> {
    if (i < n) {
        return vec4<f32>(load_pos(i), 1.0);
    }
    return vec4<f32>(-FAR, -FAR, -FAR, 0.0);
}

fn load_speed(i: u32) -> vec3<f32> {
    let r = params.round_n;
    return vec3<f32>(speed[i], speed[i + r], speed[i + 2u * r]);
}

fn load_speed_prev(i: u32) -> vec3<f32> {
    let r = params.round_n;
    return vec3<f32>(speed_prev[i], speed_prev[i + r], speed_prev[i + 2u * r]);
}

fn store_speed(i: u32, v: vec3<f32>) {
    let r = params.round_n;
    speed[i] = v.x;
    speed[i + r] = v.y;
    speed[i + 2u * r] = v.z;
}
