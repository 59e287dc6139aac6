// Point (impostor) mode, for large N: one instanced quad per atom, read straight from the
// SoA position and speed buffers, ray-traced against the atom's sphere in the fragment
// shader, which writes the hit point's depth so that impostors intersect correctly. The
// quad faces the eye (perpendicular to the line of sight to the centre), where the sphere's
// silhouette cone is a circle of radius r * d / sqrt(d^2 - r^2), so it covers it exactly.
// Atoms smaller than a pixel get a one-pixel quad and are drawn as flat dots, so that a
// million-atom frame does not lose atoms between pixel centres.

@group(0) @binding(3) var<storage, read> pos: array<f32>;

struct PointOut {
    @builtin(position) clip: vec4<f32>,
    // View-space point on the quad: the direction of this fragment's ray from the eye.
    @location(0) quad_v: vec3<f32>,
    @location(1) @interpolate(flat) center_v: vec3<f32>,
    @location(2) @interpolate(flat) color: vec3<f32>,
    // 1 when the atom is smaller than a pixel and is drawn as a dot.
    @location(3) @interpolate(flat) tiny: f32,
}

struct PointFragment {
    @location(0) color: vec4<f32>,
    @builtin(frag_depth) depth: f32,
}

@vertex
fn vs_main(@builtin(vertex_index) vertex: u32, @builtin(instance_index) atom: u32) -> PointOut {
    var corners = array<vec2<f32>, 6>(
        vec2<f32>(-1.0, -1.0), vec2<f32>(1.0, -1.0), vec2<f32>(-1.0, 1.0),
        vec2<f32>(-1.0, 1.0), vec2<f32>(1.0, -1.0), vec2<f32>(1.0, 1.0),
    );
    let r = frame.counts.y;
    let p = vec3<f32>(pos[atom], pos[atom + r], pos[atom + 2u * r]);
    let c = (frame.view * vec4<f32>(p, 1.0)).xyz;
    let radius = frame.viewport.z;
    var out: PointOut;
    out.center_v = c;
    out.color = atom_color(atom);
    out.tiny = 0.0;
    let d2 = dot(c, c);
    // The eye inside the atom, or the atom behind the eye: nothing to draw (clipped away).
    if (d2 <= radius * radius * 1.0001 || c.z >= 0.0) {
        out.clip = vec4<f32>(0.0, 0.0, 2.0, 1.0);
        out.quad_v = c;
        return out;
    }
    let dist = sqrt(d2);
    var half = radius * dist / sqrt(d2 - radius * radius);
    // Size of one pixel, in view units, at this depth.
    let pixel = 2.0 * (-c.z) / (frame.proj[1][1] * frame.viewport.y);
    if (half < pixel) {
        half = pixel;
        out.tiny = 1.0;
    }
    let w = c / dist;
    var up = vec3<f32>(0.0, 1.0, 0.0);
    if (abs(w.y) > 0.99) {
        up = vec3<f32>(1.0, 0.0, 0.0);
    }
    let u = normalize(cross(w, up));
    let v = cross(u, w);
    let k = corners[vertex % 6u];
    let q = c + half * (k.x * u + k.y * v);
    out.quad_v = q;
    out.clip = frame.proj * vec4<f32>(q, 1.0);
    return out;
}

@fragment
fn fs_main(in: PointOut) -> PointFragment {
    let radius = frame.viewport.z;
    let d = normalize(in.quad_v);
    let c = in.center_v;
    // Ray from the eye (the view-space origin) along d. The closest approach of the ray to
    // the centre is c - b d; measuring the miss distance there (rather than b^2 - |c|^2 + r^2)
    // keeps the test accurate far from the eye.
    let b = dot(d, c);
    let miss = c - b * d;
    let h2 = radius * radius - dot(miss, miss);
    var hit: vec3<f32>;
    var n: vec3<f32>;
    if (h2 < 0.0) {
        if (in.tiny < 0.5) {
            discard;
        }
        n = -normalize(c);
        hit = c + radius * n;
    } else {
        hit = (b - sqrt(h2)) * d;
        n = (hit - c) / radius;
    }
    let clip = frame.proj * vec4<f32>(hit, 1.0);
    var out: PointFragment;
    out.depth = clamp(clip.z / clip.w, 0.0, 1.0);
    out.color = vec4<f32>(shade(in.color, n, frame.light_view.xyz), 1.0);
    return out;
}
