//! Twins of the per-atom kernels (`shaders/update_position.wgsl`, `border.wgsl`,
//! `gravity.wgsl`, `move_vertices.wgsl`, `eating.wgsl`, `freeze.wgsl`).

use super::{CpuState, Edge};

/// update-position: pos += speed.
pub fn update_position(s: &mut CpuState) {
    for (p, v) in s.pos.iter_mut().zip(&s.speed) {
        for c in 0..3 {
            p[c] += v[c];
        }
    }
}

/// border: flip a speed component when the centre is within `radius` of a wall of
/// [min_ext, max_ext] and the atom moves toward that wall.
pub fn border(
    s: &mut CpuState,
    min_ext: [f64; 3],
    max_ext: [f64; 3],
    radius: f64,
    scale: f64,
    edge: Edge,
) -> usize {
    // The GPU's `p - min_ext` carries half an ulp of the coordinates: an atom that close to
    // the band's edge may flip or not.
    let band = f32::EPSILON as f64 * scale;
    let mut on_edge = 0;
    let mut near = |gap: f64| {
        if (gap - radius).abs() <= band {
            on_edge += 1;
            match edge {
                Edge::AsComputed => gap < radius,
                Edge::Inside => true,
                Edge::Outside => false,
            }
        } else {
            gap < radius
        }
    };
    for (p, v) in s.pos.iter().zip(s.speed.iter_mut()) {
        for c in 0..3 {
            let near_min = v[c] < 0.0 && near(p[c] - min_ext[c]);
            let near_max = v[c] > 0.0 && near(max_ext[c] - p[c]);
            if near_min || near_max {
                v[c] = -v[c];
            }
        }
    }
    on_edge
}

/// gravity: vy -= g.
pub fn gravity(s: &mut CpuState, g: f64) {
    for v in &mut s.speed {
        v[1] -= g;
    }
}

/// move-vertices: every vertex of atom i moves by speed[i].
pub fn move_vertices(s: &mut CpuState) {
    let vpa = crate::mesh::VERTICES_PER_ATOM;
    for (k, vert) in s.vbo.iter_mut().enumerate() {
        let v = s.speed[k / vpa];
        for c in 0..3 {
            vert[c] += v[c];
        }
    }
}

/// eating: even atoms' north vertices move by +amplitude in y and south ones by -amplitude
/// (reversed on odd half-periods), equator fixed.
pub fn eating(s: &mut CpuState, amplitude: f64, period: u32) {
    let vpa = crate::mesh::VERTICES_PER_ATOM;
    let direction = if (s.step / period.max(1)) % 2 == 1 {
        -1.0
    } else {
        1.0
    };
    for (k, vert) in s.vbo.iter_mut().enumerate() {
        if !(k / vpa).is_multiple_of(2) {
            continue;
        }
        vert[1] += crate::mesh::hemisphere(k % vpa) * direction * amplitude;
    }
}

/// freeze: atoms that took part in a collision stop.
pub fn freeze(s: &mut CpuState, flagged: &[bool]) {
    for (v, &f) in s.speed.iter_mut().zip(flagged) {
        if f {
            *v = [0.0; 3];
        }
    }
}
