//! Twins of the Lennard-Jones kernels (`shaders/lj_v1.wgsl`, `lj_v2_*.wgsl`, `grid_lj.wgsl`,
//! `lj_verlet.wgsl`) and of the integrator kernels (`lj_kick.wgsl`, `drift.wgsl`), in f64.

use super::{CpuState, Edge};

/// The pair potential's parameters as the kernels see them.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct LjConfig {
    pub sigma: f64,
    pub epsilon: f64,
    pub cutoff: Option<f64>,
    pub attraction_only: bool,
    /// Energy shifted by -E(rc) inside the cutoff (LAMMPS `pair_modify shift yes`).
    pub shift: bool,
    /// Periodic box lengths for the minimum image, or None for open space.
    pub periodic: Option<[f64; 3]>,
}

fn minimum_image(mut d: [f64; 3], periodic: Option<[f64; 3]>) -> [f64; 3] {
    if let Some(l) = periodic {
        for c in 0..3 {
            d[c] -= l[c] * (d[c] / l[c]).round();
        }
    }
    d
}

/// Force on atom i from j (d = r_i - r_j) and the pair's energy.
pub fn pair(d: [f64; 3], cfg: &LjConfig) -> ([f64; 3], f64) {
    let r2 = d[0] * d[0] + d[1] * d[1] + d[2] * d[2];
    if let Some(rc) = cfg.cutoff {
        if r2 >= rc * rc {
            return ([0.0; 3], 0.0);
        }
    }
    let (f, e) = pair_terms(r2, cfg);
    let e_cut = match cfg.cutoff {
        Some(rc) if cfg.shift => pair_terms(rc * rc, cfg).1,
        _ => 0.0,
    };
    let f = 24.0 * cfg.epsilon * f;
    (
        [f * d[0], f * d[1], f * d[2]],
        4.0 * cfg.epsilon * (e - e_cut),
    )
}

/// The force factor f (force = 24 eps f d) and the energy / (4 eps) at squared distance r2.
fn pair_terms(r2: f64, cfg: &LjConfig) -> (f64, f64) {
    let s2 = cfg.sigma * cfg.sigma / r2;
    let s6 = s2 * s2 * s2;
    if cfg.attraction_only {
        (-s6 / r2, -s6)
    } else {
        (s6 * (2.0 * s6 - 1.0) / r2, s6 * (s6 - 1.0))
    }
}

/// Forces and per-atom potential energies (half of each pair's) of atoms `0..rows` from all
/// other atoms.
pub fn forces(pos: &[[f64; 3]], cfg: &LjConfig, rows: usize) -> (Vec<[f64; 3]>, Vec<f64>) {
    let t = twin_forces(pos, cfg, rows);
    (t.force, t.energy)
}

/// What the f64 twin gives for atoms `0..rows`: the net force, the potential energy (half of
/// each pair's) and the force scale, the sum of the magnitudes of the pair forces. The f32
/// rounding error of a net force is a few ulps of its scale, not of the net force itself,
/// which nearly cancels in a liquid and vanishes on a lattice.
pub struct TwinForces {
    pub force: Vec<[f64; 3]>,
    pub energy: Vec<f64>,
    pub scale: Vec<f64>,
}

pub fn twin_forces(pos: &[[f64; 3]], cfg: &LjConfig, rows: usize) -> TwinForces {
    let rows = rows.min(pos.len());
    let mut out = TwinForces {
        force: vec![[0.0; 3]; rows],
        energy: vec![0.0; rows],
        scale: vec![0.0; rows],
    };
    for i in 0..rows {
        let mut acc = [0.0; 3];
        let (mut ei, mut si) = (0.0, 0.0);
        for (j, pj) in pos.iter().enumerate() {
            if j == i {
                continue;
            }
            let d = minimum_image(
                [pos[i][0] - pj[0], pos[i][1] - pj[1], pos[i][2] - pj[2]],
                cfg.periodic,
            );
            let (fij, eij) = pair(d, cfg);
            for c in 0..3 {
                acc[c] += fij[c];
            }
            ei += 0.5 * eij;
            si += (fij[0] * fij[0] + fij[1] * fij[1] + fij[2] * fij[2]).sqrt();
        }
        out.force[i] = acc;
        out.energy[i] = ei;
        out.scale[i] = si;
    }
    out
}

/// Half-width of the band around rc^2 in which f32 and f64 may put a pair on either side of
/// the cutoff. In a lockstep step the twin drifts in f64 what the GPU drifts and rounds to
/// f32, so each coordinate differs by up to half an ulp of the largest coordinate (`scale`):
/// d^2 then differs by up to 2 sqrt(3) rc eps scale, and the GPU's own squares and sums add a
/// few ulps of rc^2. The band is four times the first term and 12 ulps of rc^2.
pub fn cutoff_band(rc: f64, scale: f64) -> f64 {
    let eps = f32::EPSILON as f64;
    4.0 * eps * (2.0 * 3f64.sqrt() * rc * scale.max(rc) + 3.0 * rc * rc)
}

/// Forces of one evaluation, and the pairs on the cutoff's edge that it met.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct EdgeForces {
    pub force: Vec<[f64; 3]>,
    /// For each pair on the edge, twice: (atom, the pair's force on that atom), whichever way
    /// the evaluation counted it.
    pub on_edge: Vec<(u32, [f64; 3])>,
}

/// Forces on every atom, with the pairs on the cutoff's edge (within [`cutoff_band`] of it)
/// counted inside or outside as `edge` says. With a cutoff the candidates come from cells at
/// least rc wide, which makes the twin O(N); without one, from all pairs. Every candidate goes
/// through the same f64 [`pair`].
pub fn forces_edge(pos: &[[f64; 3]], cfg: &LjConfig, scale: f64, edge: Edge) -> EdgeForces {
    let mut f = vec![[0.0; 3]; pos.len()];
    let mut on_edge = Vec::new();
    let Some(rc) = cfg.cutoff else {
        return EdgeForces {
            force: forces(pos, cfg, usize::MAX).0,
            on_edge,
        };
    };
    let band = cutoff_band(rc, scale);
    let rc2 = rc * rc;
    let reach = (rc2 + band).sqrt() * (1.0 + 1e-9);
    let no_cut = LjConfig {
        cutoff: None,
        ..*cfg
    };
    for_each_candidate(pos, reach, cfg.periodic, |i, _, d| {
        let r2 = d[0] * d[0] + d[1] * d[1] + d[2] * d[2];
        let near = (r2 - rc2).abs() <= band;
        let counted = match edge {
            _ if !near => r2 < rc2,
            Edge::AsComputed => r2 < rc2,
            Edge::Inside => true,
            Edge::Outside => false,
        };
        if counted {
            let (fij, _) = pair(d, &no_cut);
            for c in 0..3 {
                f[i][c] += fij[c];
            }
        }
        if near {
            on_edge.push((i as u32, pair(d, &no_cut).0));
        }
    });
    EdgeForces { force: f, on_edge }
}

/// The pair virial W = sum over pairs i < j of r_ij . F_ij, in f64, with the same cutoff test
/// as the kernels: the configurational part of the pressure, P = (N T + W / 3) / V.
pub fn virial(pos: &[[f64; 3]], cfg: &LjConfig) -> f64 {
    let reach = cfg.cutoff.unwrap_or(f64::INFINITY);
    let mut w = 0.0;
    let visit = |_: usize, _: usize, d: [f64; 3]| {
        let (f, _) = pair(d, cfg);
        w += 0.5 * (d[0] * f[0] + d[1] * f[1] + d[2] * f[2]);
    };
    if reach.is_finite() {
        for_each_candidate(pos, reach * (1.0 + 1e-9), cfg.periodic, visit);
    } else {
        // No cutoff: all pairs (the cell search needs a finite reach).
        let mut visit = visit;
        for i in 0..pos.len() {
            for j in (0..pos.len()).filter(|&j| j != i) {
                visit(
                    i,
                    j,
                    minimum_image([0, 1, 2].map(|c| pos[i][c] - pos[j][c]), cfg.periodic),
                );
            }
        }
    }
    w
}

/// Calls `visit(i, j, d)` with d = r_i - r_j (minimum image) for every ordered pair i != j that
/// may lie within `reach`: through a grid of cells at least `reach` wide, or all pairs when
/// the periodic box holds fewer than three cells a side.
fn for_each_candidate(
    pos: &[[f64; 3]],
    reach: f64,
    periodic: Option<[f64; 3]>,
    mut visit: impl FnMut(usize, usize, [f64; 3]),
) {
    use std::collections::HashMap;
    let n = pos.len();
    let cells: [i64; 3] = match periodic {
        Some(l) => l.map(|len| (len / reach).floor() as i64),
        None => [i64::MAX; 3],
    };
    if cells.iter().any(|&m| m < 3) || n < 64 {
        for i in 0..n {
            for j in (0..n).filter(|&j| j != i) {
                let d = minimum_image([0, 1, 2].map(|c| pos[i][c] - pos[j][c]), periodic);
                visit(i, j, d);
            }
        }
        return;
    }
    let key = |p: &[f64; 3]| -> [i64; 3] {
        [0, 1, 2].map(|c| match periodic {
            Some(l) => ((p[c].rem_euclid(l[c]) / l[c] * cells[c] as f64) as i64).min(cells[c] - 1),
            None => (p[c] / reach).floor() as i64,
        })
    };
    let mut grid: HashMap<[i64; 3], Vec<usize>> = HashMap::new();
    for (i, p) in pos.iter().enumerate() {
        grid.entry(key(p)).or_default().push(i);
    }
    for (i, a) in pos.iter().enumerate() {
        let k = key(a);
        for dx in -1..=1 {
            for dy in -1..=1 {
                for dz in -1..=1 {
                    let mut nb = [
                        k[0].saturating_add(dx),
                        k[1].saturating_add(dy),
                        k[2].saturating_add(dz),
                    ];
                    if periodic.is_some() {
                        for c in 0..3 {
                            nb[c] = nb[c].rem_euclid(cells[c]);
                        }
                    }
                    for &j in grid.get(&nb).into_iter().flatten() {
                        if j != i {
                            let d = minimum_image([0, 1, 2].map(|c| a[c] - pos[j][c]), periodic);
                            visit(i, j, d);
                        }
                    }
                }
            }
        }
    }
}

/// lj-kick: speed += force * kick.
pub fn kick(s: &mut CpuState, kick: f64) {
    for (v, f) in s.speed.iter_mut().zip(&s.force) {
        for c in 0..3 {
            v[c] += f[c] * kick;
        }
    }
}

/// drift: pos += speed * dt, wrapped into [lo, lo + len) when periodic.
pub fn drift(s: &mut CpuState, dt: f64, periodic: Option<([f64; 3], [f64; 3])>) {
    for (p, v) in s.pos.iter_mut().zip(&s.speed) {
        for c in 0..3 {
            p[c] += v[c] * dt;
            if let Some((lo, len)) = periodic {
                p[c] -= len[c] * ((p[c] - lo[c]) / len[c]).floor();
            }
        }
    }
}

/// Relative L2 error and largest absolute error of `gpu` forces against `reference`.
/// The L2 norm of the force errors over the L2 norm of the force scales
/// ([`TwinForces::scale`]): sqrt(sum |f_gpu - f_ref|^2 / sum scale^2). Well conditioned where
/// the net forces cancel, unlike the relative error of [`force_errors`].
pub fn scaled_force_error(gpu: &[[f64; 3]], reference: &[[f64; 3]], scale: &[f64]) -> f64 {
    let mut num = 0.0f64;
    for (g, r) in gpu.iter().zip(reference) {
        num += (0..3).map(|c| (g[c] - r[c]) * (g[c] - r[c])).sum::<f64>();
    }
    let den: f64 = scale.iter().take(gpu.len()).map(|s| s * s).sum();
    if !num.is_finite() {
        return f64::INFINITY;
    }
    (num / den.max(f64::MIN_POSITIVE)).sqrt()
}

/// (relative L2 error sqrt(sum |f_gpu - f_ref|^2 / sum |f_ref|^2), largest error on an atom).
pub fn force_errors(gpu: &[[f64; 3]], reference: &[[f64; 3]]) -> (f64, f64) {
    let (mut num, mut den, mut max) = (0.0f64, 0.0f64, 0.0f64);
    for (g, r) in gpu.iter().zip(reference) {
        let mut d2 = 0.0;
        for c in 0..3 {
            let d = g[c] - r[c];
            d2 += d * d;
            den += r[c] * r[c];
        }
        num += d2;
        max = max.max(d2.sqrt());
    }
    if !num.is_finite() {
        return (f64::INFINITY, f64::INFINITY);
    }
    ((num / den.max(f64::MIN_POSITIVE)).sqrt(), max)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The LJ liquid's potential (sigma = epsilon = 1, rc = 2.5, unshifted) in a periodic cube.
    fn liquid(box_len: f64) -> LjConfig {
        LjConfig {
            sigma: 1.0,
            epsilon: 1.0,
            cutoff: Some(2.5),
            attraction_only: false,
            shift: false,
            periodic: Some([box_len; 3]),
        }
    }

    /// Issue 13, defect 3: on the lattice that `lj-liquid` starts from, the net forces vanish
    /// by symmetry, so the relative L2 error of a few-ulp f32 rounding is O(1) and meaningless;
    /// the error relative to the force scale stays a few ulps.
    #[test]
    fn a_lattice_start_gives_a_small_scaled_error_where_the_relative_error_blows_up() {
        let (k, h) = (6usize, 1.12);
        let l = k as f64 * h;
        let cfg = liquid(l);
        let pos: Vec<[f64; 3]> = (0..k * k * k)
            .map(|q| [q % k, q / k % k, q / (k * k)].map(|c| (c as f64 + 0.5) * h))
            .collect();
        let twin = twin_forces(&pos, &cfg, usize::MAX);
        let net = twin
            .force
            .iter()
            .flatten()
            .fold(0.0f64, |m, x| m.max(x.abs()));
        let scale = twin.scale.iter().fold(f64::INFINITY, |m, &x| m.min(x));
        assert!(net < 1e-9 * scale, "net {net:e} against scale {scale:e}");
        // What an f32 sum gives: each component off by a few ulps of the scale.
        let ulp = f32::EPSILON as f64;
        let gpu: Vec<[f64; 3]> = twin
            .force
            .iter()
            .zip(&twin.scale)
            .enumerate()
            .map(|(i, (f, s))| f.map(|x| x + (i % 5) as f64 * ulp * s))
            .collect();
        let scaled = scaled_force_error(&gpu, &twin.force, &twin.scale);
        let (rel, _) = force_errors(&gpu, &twin.force);
        assert!(
            scaled > ulp && scaled < 10.0 * ulp,
            "scaled error {scaled:e}"
        );
        assert!(rel > 1e3, "relative L2 error {rel:e}");
    }

    #[test]
    fn cells_give_the_all_pairs_forces_and_edge_pairs_go_either_way() {
        let l = 12.0;
        let cfg = liquid(l);
        // A jittered 7^3 lattice (no close overlaps), with atoms 0 and 1 moved onto the
        // cutoff across the periodic boundary.
        let mut rng = crate::scene::rng::SplitMix64::new(3);
        let h = l / 7.0;
        let mut pos: Vec<[f64; 3]> = (0..343)
            .map(|k| {
                [k % 7, k / 7 % 7, k / 49].map(|q| (q as f64 + 0.5) * h + rng.uniform(-0.3, 0.3))
            })
            .collect();
        pos[0] = [0.5, 6.0, 6.0];
        pos[1] = [0.5 + l - 2.5, 6.0, 6.0];
        let (a0, a1) = (pos[0], pos[1]);
        let far = |p: &[f64; 3], q: [f64; 3]| {
            let d = minimum_image([0, 1, 2].map(|c| p[c] - q[c]), cfg.periodic);
            d.iter().map(|x| x * x).sum::<f64>() > 1.5 * 1.5
        };
        let mut k = 0;
        pos.retain(|p| {
            k += 1;
            k <= 2 || (far(p, a0) && far(p, a1))
        });
        let (all, _) = forces(&pos, &cfg, usize::MAX);
        let (a, b) = (
            forces_edge(&pos, &cfg, l, Edge::Inside),
            forces_edge(&pos, &cfg, l, Edge::Outside),
        );
        assert!(
            !a.on_edge.is_empty() && a.on_edge == b.on_edge,
            "{:?}",
            a.on_edge
        );
        assert!(a.on_edge.iter().any(|e| e.0 == 0) && a.on_edge.iter().any(|e| e.0 == 1));
        let (inside, outside) = (a.force, b.force);
        for i in 0..pos.len() {
            if inside[i] == outside[i] {
                for c in 0..3 {
                    let (a, b) = (all[i][c], inside[i][c]);
                    assert!(
                        (a - b).abs() <= 1e-9 * a.abs().max(1.0),
                        "atom {i}: {a} {b}"
                    );
                }
            }
        }
        let no_cut = LjConfig {
            cutoff: None,
            ..cfg
        };
        let f_rc = pair([2.5, 0.0, 0.0], &no_cut).0[0];
        assert!((inside[0][0] - outside[0][0] - f_rc).abs() <= 1e-9 * f_rc.abs());
    }

    #[test]
    fn force_is_zero_at_the_minimum_and_energy_is_minus_epsilon() {
        let cfg = LjConfig {
            sigma: 1.0,
            epsilon: 2.0,
            cutoff: None,
            attraction_only: false,
            shift: false,
            periodic: None,
        };
        let rmin = 2f64.powf(1.0 / 6.0);
        let (f, e) = pair([rmin, 0.0, 0.0], &cfg);
        assert!(f[0].abs() < 1e-12);
        assert!((e + 2.0).abs() < 1e-12);
        let (f, _) = pair([0.9, 0.0, 0.0], &cfg);
        assert!(f[0] > 0.0, "repulsive inside sigma pushes i away from j");
    }

    #[test]
    fn forces_sum_to_zero_and_minimum_image_wraps() {
        let cfg = liquid(5.0);
        let pos = vec![[0.2, 0.1, 0.3], [4.4, 0.2, 0.1], [1.3, 1.1, 4.9]];
        let (f, _) = forces(&pos, &cfg, 3);
        let scale = f.iter().flatten().fold(0.0f64, |m, x| m.max(x.abs()));
        for c in 0..3 {
            assert!(
                (f[0][c] + f[1][c] + f[2][c]).abs() <= 1e-12 * scale,
                "{f:?}"
            );
        }
        assert!(
            f[0][0] != 0.0,
            "atoms 0 and 1 interact through the periodic boundary"
        );
    }
}
