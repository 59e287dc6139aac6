// Shared by every render pipeline (prepended to render_spheres, render_points and
// render_lines): the per-frame uniforms and the shading helpers. `Frame` mirrors
// `FrameUniforms` in src/render/pipelines.rs; a naga test checks every offset.

const RAMP_LEN: u32 = 9u;

struct Frame {
    view_proj: mat4x4<f32>,
    view: mat4x4<f32>,
    proj: mat4x4<f32>,
    // World-space camera position (w unused).
    eye: vec4<f32>,
    // Unit vector toward the light, in world and in view space.
    light_world: vec4<f32>,
    light_view: vec4<f32>,
    min_ext: vec4<f32>,
    max_ext: vec4<f32>,
    // Floor rectangle in world x/z: x0, z0, x1, z1.
    floor_rect: vec4<f32>,
    // Floor height (world y), checker cell size (length units), unused, unused.
    floor_info: vec4<f32>,
    // Speed colouring: slowest speed, 1 / (fastest - slowest) or 0 when all are equal,
    // the ramp position used when all are equal, colour mode (0 speed, 1 state).
    speed_map: vec4<f32>,
    // Viewport width and height in pixels, atom radius in length units, unused.
    viewport: vec4<f32>,
    // Atom count, ROUND(N) (the SoA block length), vertices per atom, unused.
    counts: vec4<u32>,
    // Colours are sRGB-encoded (as a colour picker gives them); the shaders linearise them.
    frozen_color: vec4<f32>,
    moving_color: vec4<f32>,
    line_color: vec4<f32>,
    floor_a: vec4<f32>,
    floor_b: vec4<f32>,
    ramp: array<vec4<f32>, RAMP_LEN>,
}

@group(0) @binding(0) var<uniform> frame: Frame;

// Share of the light that reaches surfaces facing away from it.
const AMBIENT: f32 = 0.32;

fn srgb_to_linear(c: vec3<f32>) -> vec3<f32> {
    let lo = c / 12.92;
    let hi = pow((c + vec3<f32>(0.055)) / 1.055, vec3<f32>(2.4));
    return select(hi, lo, c <= vec3<f32>(0.04045));
}

// Lambert plus ambient, in linear light: `base` is linear, `n` and `l` are unit vectors
// in the same space.
fn shade(base: vec3<f32>, n: vec3<f32>, l: vec3<f32>) -> vec3<f32> {
    return base * (AMBIENT + (1.0 - AMBIENT) * max(dot(n, l), 0.0));
}

// The perceptual ramp (viridis), interpolated between its sRGB stops and then linearised,
// so that equal steps in t look like equal steps in colour.
fn ramp(t: f32) -> vec3<f32> {
    let x = clamp(t, 0.0, 1.0) * f32(RAMP_LEN - 1u);
    let i = min(u32(floor(x)), RAMP_LEN - 2u);
    let f = x - f32(i);
    return srgb_to_linear(mix(frame.ramp[i].rgb, frame.ramp[i + 1u].rgb, f));
}
