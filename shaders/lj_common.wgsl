// Shared by the Lennard-Jones kernels: the pair force and energy, the minimum image, and
// the compile-time options (pipeline overrides, so a kernel pays for no option it does not use).
//
// E(d) = 4 eps ((sigma/d)^12 - (sigma/d)^6);  F_i = 24 eps (2 (sigma/d)^12 - (sigma/d)^6) / d^2 * (r_i - r_j).
// Kernels accumulate s6 (2 s6 - 1) / d^2 * (r_i - r_j) and multiply by 24 eps once per atom.

override USE_CUTOFF: bool = false;
override PERIODIC: bool = false;
override WITH_ENERGY: bool = false;
// Drop the repulsive (sigma/d)^12 term, as the assignment suggests once elastic collisions
// handle contact: F = 24 eps (-(sigma/d)^6) / d^2 (attraction only).
override ATTRACTION_ONLY: bool = false;

// Per-atom potential energy (half of each pair's energy goes to each atom).
@group(0) @binding(13) var<storage, read_write> epot: array<f32>;

fn minimum_image(d: vec3<f32>) -> vec3<f32> {
    if (PERIODIC) {
        let l = params.box_len.xyz;
        return d - l * round(d / l);
    }
    return d;
}

// Returns (scalar factor f such that the force on i from j is 24 eps * f * (r_i - r_j),
// pair energy / (4 eps)) for separation vector d = r_i - r_j with r2 = |d|^2 > 0.
fn lj_pair(r2: f32) -> vec2<f32> {
    let inv = 1.0 / r2;
    let s2 = params.lj_sigma2 * inv;
    let s6 = s2 * s2 * s2;
    var f: f32;
    var e: f32;
    if (ATTRACTION_ONLY) {
        f = -s6 * inv;
        e = -s6;
    } else {
        f = s6 * (2.0 * s6 - 1.0) * inv;
        e = s6 * (s6 - 1.0);
    }
    if (USE_CUTOFF) {
        let inside = r2 < params.lj_rc2;
        f = select(0.0, f, inside);
        e = select(0.0, e - params.lj_eshift, inside);
    }
    return vec2<f32>(f, e);
}

// The force factor times the separation (xyz) and the pair energy / (4 eps) (w) on atom i
// from j; w of each position is 1 for a real atom and 0 for tile padding. With periodic
// boundaries padding is masked by select, not by a product: a folded sentinel can land at
// distance 0, where the pair terms are inf.
fn pair_force(pi: vec4<f32>, pj: vec4<f32>) -> vec4<f32> {
    let d = minimum_image(pi.xyz - pj.xyz);
    var fe = lj_pair(dot(d, d));
    if (PERIODIC) {
        fe = select(vec2<f32>(0.0), fe, pi.w * pj.w > 0.0);
    }
    return vec4<f32>(fe.x * d, fe.y);
}

// The fused velocity-Verlet step of atom i (run's KICK_DRIFT): two half kicks with the force f
// (24 eps folded in, what the force buffer holds), then the drift, wrapped when PERIODIC. The
// arithmetic of lj-kick, lj-kick and drift, so that a fused run ends where the plan does.
fn kick_kick_drift(i: u32, f: vec3<f32>) {
    let r = params.round_n;
    for (var c = 0u; c < 3u; c++) {
        let k = i + c * r;
        var v = speed[k] + f[c] * params.kick;
        v = v + f[c] * params.kick;
        speed[k] = v;
        var p = pos[k] + v * params.dt;
        if (PERIODIC) {
            p = wrap_into_box(p, c);
        }
        pos[k] = p;
    }
}
