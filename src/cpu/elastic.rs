//! Twins of `shaders/elastic_rotation.wgsl` and `elastic_projection.wgsl` with the per-atom
//! contact-list scheme of `elastic_common.wgsl`, in f64.

use super::CpuState;
use crate::vec3::{add, dot, normalize, scale, sub};

pub use crate::vec3::V3 as Vec3;

/// Which exchange a pair uses.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Method {
    Rotation,
    Projection,
}

/// The assignment's rotation: rows r0 = i, r1, r2 of M; swap the first rotated components;
/// rotate back with M^T. Identity M when i is collinear with x (also for i = -x).
pub fn rotation_exchange(ca: Vec3, cb: Vec3, va: Vec3, vb: Vec3) -> (Vec3, Vec3) {
    let i = normalize(sub(cb, ca));
    let (mut r0, mut r1, mut r2) = ([1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]);
    let one_plus_x = 1.0 + i[0];
    if one_plus_x > 0.0 && !(i[1] == 0.0 && i[2] == 0.0) {
        let k = 1.0 / one_plus_x;
        r0 = i;
        r1 = [-i[1], i[0] + i[2] * i[2] * k, -i[1] * i[2] * k];
        r2 = [-i[2], -i[1] * i[2] * k, i[0] + i[1] * i[1] * k];
    }
    let a = [dot(r0, va), dot(r1, va), dot(r2, va)];
    let b = [dot(r0, vb), dot(r1, vb), dot(r2, vb)];
    let back = |c0: f64, c1: f64, c2: f64| add(add(scale(r0, c0), scale(r1, c1)), scale(r2, c2));
    (back(b[0], a[1], a[2]), back(a[0], b[1], b[2]))
}

/// Projection on the line of centres: delta = ((va - vb) . n) n.
pub fn projection_exchange(ca: Vec3, cb: Vec3, va: Vec3, vb: Vec3) -> (Vec3, Vec3) {
    let n = normalize(sub(cb, ca));
    let delta = scale(n, dot(sub(va, vb), n));
    (sub(va, delta), add(vb, delta))
}

pub fn exchange(method: Method, ca: Vec3, cb: Vec3, va: Vec3, vb: Vec3) -> (Vec3, Vec3) {
    match method {
        Method::Rotation => rotation_exchange(ca, cb, va, vb),
        Method::Projection => projection_exchange(ca, cb, va, vb),
    }
}

pub fn approaching(ca: Vec3, cb: Vec3, va: Vec3, vb: Vec3) -> bool {
    dot(sub(vb, va), sub(cb, ca)) < 0.0
}

/// Per-atom resolution: each atom sums, over its contacts in increasing partner order, the
/// speed change each contact alone would give it, from the speeds at the start of the step.
/// Each pair is evaluated lower index first by both of its atoms. `contacts[i]` must be
/// sorted; lists longer than `capacity` are cut as on the GPU (the rest are dropped).
pub fn resolve(
    s: &mut CpuState,
    contacts: &[Vec<u32>],
    method: Method,
    approach_test: bool,
    capacity: usize,
) {
    let prev = s.speed.clone();
    for (i, list) in contacts.iter().enumerate() {
        if list.is_empty() {
            continue;
        }
        let (ci, vi) = (s.pos[i], prev[i]);
        let mut dv = [0.0; 3];
        for &j in list.iter().take(capacity) {
            let j = j as usize;
            let (cj, vj) = (s.pos[j], prev[j]);
            let new_vi = if i < j {
                if approach_test && !approaching(ci, cj, vi, vj) {
                    continue;
                }
                exchange(method, ci, cj, vi, vj).0
            } else {
                if approach_test && !approaching(cj, ci, vj, vi) {
                    continue;
                }
                exchange(method, cj, ci, vj, vi).1
            };
            dv = add(dv, sub(new_vi, vi));
        }
        s.speed[i] = add(vi, dv);
    }
}

/// The partner marker of dropped contacts, as on the GPU.
pub const NO_PARTNER: u32 = u32::MAX;

fn pair_key(i: u32, j: u32) -> (u32, u32) {
    (i.min(j), i.max(j))
}

/// First half of a round of the sequential scheme (`shaders/contact_select.wgsl`): each atom's
/// smallest approaching pair, or NO_PARTNER.
pub fn select(s: &CpuState, contacts: &[Vec<u32>], approach_test: bool) -> Vec<u32> {
    contacts
        .iter()
        .enumerate()
        .map(|(i, list)| {
            let i32_ = i as u32;
            list.iter()
                .copied()
                .filter(|&j| j != NO_PARTNER)
                .filter(|&j| {
                    let (a, b) = pair_key(i32_, j);
                    let (a, b) = (a as usize, b as usize);
                    !approach_test || approaching(s.pos[a], s.pos[b], s.speed[a], s.speed[b])
                })
                .min_by_key(|&j| pair_key(i32_, j))
                .unwrap_or(NO_PARTNER)
        })
        .collect()
}

/// Second half of a round (`elastic_common.wgsl`, `apply_matched`): pairs picked from both
/// sides exchange, from the speeds at the start of the round, and leave both lists.
pub fn apply_matched(s: &mut CpuState, contacts: &mut [Vec<u32>], choice: &[u32], method: Method) {
    let prev = s.speed.clone();
    for i in 0..contacts.len() {
        let j = choice[i];
        if j == NO_PARTNER || choice[j as usize] != i as u32 {
            continue;
        }
        let ju = j as usize;
        s.speed[i] = if i < ju {
            exchange(method, s.pos[i], s.pos[ju], prev[i], prev[ju]).0
        } else {
            exchange(method, s.pos[ju], s.pos[i], prev[ju], prev[i]).1
        };
        for c in contacts[i].iter_mut() {
            if *c == j {
                *c = NO_PARTNER;
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn head_on_exchange_swaps_speeds_for_both_methods() {
        for m in [Method::Rotation, Method::Projection] {
            let (a, b) = exchange(
                m,
                [0.0, 0.0, 0.0],
                [0.4, 0.0, 0.0],
                [0.05, 0.0, 0.0],
                [0.0, 0.0, 0.0],
            );
            assert_eq!(a, [0.0, 0.0, 0.0], "{m:?}");
            assert_eq!(b, [0.05, 0.0, 0.0], "{m:?}");
        }
    }

    #[test]
    fn oblique_exchange_conserves_momentum_and_energy_and_methods_agree() {
        let (ca, cb) = ([0.1, 0.2, 0.3], [0.35, 0.4, 0.1]);
        let (va, vb) = ([0.03, -0.01, 0.02], [-0.02, 0.015, 0.0]);
        let (ra, rb) = rotation_exchange(ca, cb, va, vb);
        let (pa, pb) = projection_exchange(ca, cb, va, vb);
        for c in 0..3 {
            assert!((ra[c] + rb[c] - va[c] - vb[c]).abs() < 1e-15);
            assert!((ra[c] - pa[c]).abs() < 1e-15 && (rb[c] - pb[c]).abs() < 1e-15);
        }
        let e = |x: Vec3| dot(x, x);
        assert!((e(ra) + e(rb) - e(va) - e(vb)).abs() < 1e-15);
    }

    #[test]
    fn rotation_is_the_identity_along_minus_x_and_still_exchanges() {
        let (a, b) = rotation_exchange(
            [1.0, 0.0, 0.0],
            [0.6, 0.0, 0.0],
            [-0.02, 0.01, 0.0],
            [0.03, 0.0, 0.0],
        );
        assert_eq!(a, [0.03, 0.01, 0.0]);
        assert_eq!(b, [-0.02, 0.0, 0.0]);
    }
}
