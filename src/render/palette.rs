//! The colours of a frame, sRGB-encoded (as they appear in the PNG). The GPU linearises them
//! before shading; the legend on the CPU uses them as they are.

/// The speed ramp: viridis at nine evenly spaced stops, dark purple (slowest) to yellow
/// (fastest). It is perceptually uniform and reads in greyscale and for most colour-blind
/// viewers.
pub const RAMP: [[u8; 3]; 9] = [
    [68, 1, 84],
    [71, 45, 123],
    [59, 82, 139],
    [44, 114, 142],
    [33, 145, 140],
    [40, 174, 128],
    [94, 201, 98],
    [173, 220, 48],
    [253, 231, 37],
];

/// Colour by state: frozen atoms (speed exactly zero) are a cool grey-blue, moving ones a
/// warm orange, so that a freeze response shows at a glance.
pub const FROZEN: [u8; 3] = [112, 136, 170];
pub const MOVING: [u8; 3] = [236, 126, 40];

/// The scenery: a light background, a light two-tone checker floor and a dark box outline,
/// so that every ramp colour stands out against them.
pub const BACKGROUND: [u8; 3] = [236, 238, 242];
pub const FLOOR_A: [u8; 3] = [208, 212, 218];
pub const FLOOR_B: [u8; 3] = [188, 193, 201];
pub const LINE: [u8; 3] = [52, 56, 66];

/// The legend: dark text on a translucent white panel.
pub const LEGEND_PANEL: [u8; 4] = [255, 255, 255, 210];
pub const LEGEND_TEXT: [u8; 4] = [24, 26, 32, 255];

/// The ramp colour at `t` in 0..=1 (clamped), interpolated between the sRGB stops the way
/// `ramp()` in `shaders/render_common.wgsl` does.
pub fn ramp(t: f32) -> [u8; 3] {
    let x = if t.is_finite() {
        t.clamp(0.0, 1.0)
    } else {
        0.0
    } * (RAMP.len() - 1) as f32;
    let i = (x.floor() as usize).min(RAMP.len() - 2);
    let f = x - i as f32;
    let mut out = [0u8; 3];
    for (c, o) in out.iter_mut().enumerate() {
        let a = RAMP[i][c] as f32;
        let b = RAMP[i + 1][c] as f32;
        *o = (a + (b - a) * f).round() as u8;
    }
    out
}

/// An sRGB byte colour as 0..1 floats with alpha 1, the form the uniforms carry.
pub fn unit(c: [u8; 3]) -> [f32; 4] {
    [
        c[0] as f32 / 255.0,
        c[1] as f32 / 255.0,
        c[2] as f32 / 255.0,
        1.0,
    ]
}

/// Decodes one sRGB-encoded channel (0..1) to linear light, for the clear colour, which wgpu
/// takes in the render target's linear space.
pub fn srgb_to_linear(c: f32) -> f64 {
    let c = c as f64;
    if c <= 0.04045 {
        c / 12.92
    } else {
        ((c + 0.055) / 1.055).powf(2.4)
    }
}
