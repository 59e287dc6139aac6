// The scenery around the atoms: the floor (the y = min_ext.y face of the box, with a
// checker of `floor_info.y` length units) and the box outline (its 12 edges as lines).
// Both are generated from the uniforms alone, so they need no vertex buffers.

struct FloorOut {
    @builtin(position) clip: vec4<f32>,
    @location(0) world: vec3<f32>,
}

@vertex
fn vs_floor(@builtin(vertex_index) vertex: u32) -> FloorOut {
    var corners = array<vec2<f32>, 6>(
        vec2<f32>(0.0, 0.0), vec2<f32>(1.0, 0.0), vec2<f32>(0.0, 1.0),
        vec2<f32>(0.0, 1.0), vec2<f32>(1.0, 0.0), vec2<f32>(1.0, 1.0),
    );
    let k = corners[vertex % 6u];
    let r = frame.floor_rect;
    let world = vec3<f32>(mix(r.x, r.z, k.x), frame.floor_info.x, mix(r.y, r.w, k.y));
    var out: FloorOut;
    out.world = world;
    out.clip = frame.view_proj * vec4<f32>(world, 1.0);
    return out;
}

@fragment
fn fs_floor(in: FloorOut) -> @location(0) vec4<f32> {
    let cell = max(frame.floor_info.y, 1e-6);
    let u = floor((in.world.x - frame.floor_rect.x) / cell);
    let v = floor((in.world.z - frame.floor_rect.y) / cell);
    let odd = (i32(u) + i32(v)) & 1;
    var base = frame.floor_a.rgb;
    if (odd == 1) {
        base = frame.floor_b.rgb;
    }
    // Lit like the atoms, but seen from below it is as bright as from above.
    let n = vec3<f32>(0.0, 1.0, 0.0);
    let l = frame.light_world.xyz;
    return vec4<f32>(shade(srgb_to_linear(base), n, vec3<f32>(l.x, abs(l.y), l.z)), 1.0);
}

// Box corner i (0..8): bit 0 picks max x, bit 1 max y, bit 2 max z.
fn box_corner(i: u32) -> vec3<f32> {
    let m = vec3<bool>((i & 1u) != 0u, (i & 2u) != 0u, (i & 4u) != 0u);
    return select(frame.min_ext.xyz, frame.max_ext.xyz, m);
}

@vertex
fn vs_box(@builtin(vertex_index) vertex: u32) -> @builtin(position) vec4<f32> {
    var edges = array<u32, 24>(
        0u, 1u, 2u, 3u, 4u, 5u, 6u, 7u,
        0u, 2u, 1u, 3u, 4u, 6u, 5u, 7u,
        0u, 4u, 1u, 5u, 2u, 6u, 3u, 7u,
    );
    var clip = frame.view_proj * vec4<f32>(box_corner(edges[vertex % 24u]), 1.0);
    // Pull the lines a hair toward the eye so that the bottom edges, which lie in the floor
    // plane, win the depth test against it instead of flickering.
    clip.z = clip.z - 2e-4 * clip.w;
    return clip;
}

@fragment
fn fs_line() -> @location(0) vec4<f32> {
    return vec4<f32>(srgb_to_linear(frame.line_color.rgb), 1.0);
}
