//! The legend in the top-left corner: the caller's lines (scene, N, step, kernel) and a
//! colour key, drawn on the CPU with the bitmap font after readback.

use super::font::{self, draw_text, text_width, ADVANCE, GLYPH_H, LINE_H};
use super::image::Image;
use super::palette;
use crate::kernels::KernelId;

/// What the colours of a frame mean, for the key under the legend's text.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum ColorKey {
    /// Colour by speed from `min` (ramp start) to `max` (ramp end), in length per step.
    Speed { min: f32, max: f32 },
    /// Colour by state: frozen and moving swatches.
    State,
}

/// Gap between the image edge and the panel, and between the panel edge and its text, in
/// image pixels at scale 1.
const MARGIN: i64 = 4;
const PAD: i64 = 3;

/// The legend's lines for a frame: scene, atom count and step, and the kernels that define
/// its physics (see [`kernel_summary`]).
pub fn legend_lines(scene: &str, n_atoms: usize, step: u32, kernels: &[KernelId]) -> Vec<String> {
    vec![
        scene.to_string(),
        format!("N={n_atoms} step {step}"),
        format!("kernels: {}", kernel_summary(kernels)),
    ]
}

/// The kernels of a step plan beyond the ones every wall scene runs (border, update-position,
/// move-vertices), in order of first appearance and joined by `+`, a kernel that runs several
/// times per step (as the elastic responses' matching rounds do) once with its count, for
/// example `collision-v3+contact-select x6+elastic-rotation x6`; `walls only` when there are
/// none. The base kernels would crowd the legend without telling scenes apart.
pub fn kernel_summary(kernels: &[KernelId]) -> String {
    let mut extra: Vec<(&str, usize)> = Vec::new();
    for k in kernels {
        if matches!(
            k,
            KernelId::Border
                | KernelId::UpdatePosition
                | KernelId::UpdatePositionAtom
                | KernelId::MoveVertices
        ) {
            continue;
        }
        match extra.iter_mut().find(|(name, _)| *name == k.name()) {
            Some((_, count)) => *count += 1,
            None => extra.push((k.name(), 1)),
        }
    }
    if extra.is_empty() {
        return "walls only".into();
    }
    extra
        .iter()
        .map(|(name, count)| {
            if *count > 1 {
                format!("{name} x{count}")
            } else {
                name.to_string()
            }
        })
        .collect::<Vec<_>>()
        .join("+")
}

/// A short form of a speed for the key: up to three significant digits, exponent notation
/// outside 0.001..10000.
pub fn format_speed(x: f32) -> String {
    if x == 0.0 {
        return "0".into();
    }
    if !x.is_finite() {
        return format!("{x}");
    }
    let a = x.abs();
    if (1e-3..1e4).contains(&a) {
        let digits = (2 - a.log10().floor() as i32).clamp(0, 5) as usize;
        let s = format!("{x:.digits$}");
        if s.contains('.') {
            s.trim_end_matches('0').trim_end_matches('.').to_string()
        } else {
            s
        }
    } else {
        format!("{x:.2e}")
    }
}

/// Splits `line` into pieces of at most `max_chars` characters, preferring to break after a
/// space, comma or `+`.
pub fn wrap(line: &str, max_chars: usize) -> Vec<String> {
    let max_chars = max_chars.max(1);
    let mut out = Vec::new();
    let mut rest: Vec<char> = line.chars().collect();
    while rest.len() > max_chars {
        let window = &rest[..=max_chars.min(rest.len() - 1)];
        let cut = window
            .iter()
            .rposition(|c| matches!(c, ' ' | ',' | '+'))
            .filter(|&i| i > 0)
            .map(|i| i + 1)
            .unwrap_or(max_chars)
            .min(max_chars);
        let head: String = rest[..cut].iter().collect();
        out.push(head.trim_end().to_string());
        rest = rest[cut..]
            .iter()
            .copied()
            .skip_while(|c| *c == ' ')
            .collect();
    }
    if !rest.is_empty() || out.is_empty() {
        out.push(rest.into_iter().collect());
    }
    out
}

/// Images at least this wide and high get the font at scale 2 (10x14-pixel glyphs); smaller
/// ones get scale 1, so that the legend covers little of the box.
pub const SCALE_2_MIN_SIZE: (u32, u32) = (560, 400);

/// Draws the legend panel onto `image`, in the top-left corner. Lines too wide for the image
/// are wrapped, and whatever still does not fit is clipped at the image edge.
pub fn draw_legend(image: &mut Image, lines: &[String], key: ColorKey) {
    let scale: u32 = if image.width >= SCALE_2_MIN_SIZE.0 && image.height >= SCALE_2_MIN_SIZE.1 {
        2
    } else {
        1
    };
    let s = scale as i64;
    let usable = (image.width as i64 - 2 * MARGIN - 2 * PAD * s).max(ADVANCE as i64 * s);
    let max_chars = ((usable + s) / (ADVANCE as i64 * s)).max(1) as usize;
    let mut text: Vec<String> = lines.iter().flat_map(|l| wrap(l, max_chars)).collect();
    let key_line = match key {
        ColorKey::Speed { min, max } => {
            format!("speed {} - {}", format_speed(min), format_speed(max))
        }
        // Two swatches of one glyph width each, drawn over the spaces reserved here.
        ColorKey::State => "   frozen    moving".to_string(),
    };
    text.push(key_line.clone());
    let line_h = LINE_H as i64 * s;
    let bar_h = 3 * s;
    let widest = text.iter().map(|t| text_width(t, scale)).max().unwrap_or(0) as i64;
    let inner_w = widest.max(40 * s);
    let inner_h = text.len() as i64 * line_h - 2 * s
        + if matches!(key, ColorKey::Speed { .. }) {
            bar_h + 2 * s
        } else {
            0
        };
    let (x0, y0) = (MARGIN, MARGIN);
    image.blend_rect(
        x0,
        y0,
        inner_w + 2 * PAD * s,
        inner_h + 2 * PAD * s,
        palette::LEGEND_PANEL,
    );
    let tx = x0 + PAD * s;
    let mut ty = y0 + PAD * s;
    for t in &text {
        draw_text(image, tx, ty, t, scale, palette::LEGEND_TEXT);
        ty += line_h;
    }
    let key_y = ty - line_h;
    match key {
        ColorKey::Speed { .. } => {
            let bar_y = key_y + GLYPH_H as i64 * s + 2 * s;
            for x in 0..inner_w {
                let c = palette::ramp(x as f32 / (inner_w - 1).max(1) as f32);
                image.blend_rect(tx + x, bar_y, 1, bar_h, [c[0], c[1], c[2], 255]);
            }
        }
        ColorKey::State => {
            let sw = font::GLYPH_W as i64 * s;
            let adv = ADVANCE as i64 * s;
            let f = palette::FROZEN;
            let m = palette::MOVING;
            image.blend_rect(
                tx + adv / 2,
                key_y,
                sw,
                GLYPH_H as i64 * s,
                [f[0], f[1], f[2], 255],
            );
            let moving_at = key_line.find("moving").unwrap_or(0) as i64 - 2;
            image.blend_rect(
                tx + moving_at * adv + adv / 2,
                key_y,
                sw,
                GLYPH_H as i64 * s,
                [m[0], m[1], m[2], 255],
            );
        }
    }
}
