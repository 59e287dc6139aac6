//! Twins of the Lennard-Jones kernels (`shaders/lj_v1.wgsl`, `lj_v2_*.wgsl`) and of the
//! integrator kernels (`lj_kick.wgsl`, `drift.wgsl`), in f64, all pairs.

use super::CpuState;

/// The pair potential's parameters as the kernels see them.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct LjConfig {
    pub sigma: f64,
    pub epsilon: f64,
    pub cutoff: Option<f64>,
    pub attraction_only: bool,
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
    let s2 = cfg.sigma * cfg.sigma / r2;
    let s6 = s2 * s2 * s2;
    let (f, e) = if cfg.attraction_only {
        (-s6 / r2, -s6)
    } else {
        (s6 * (2.0 * s6 - 1.0) / r2, s6 * (s6 - 1.0))
    };
    let f = 24.0 * cfg.epsilon * f;
    ([f * d[0], f * d[1], f * d[2]], 4.0 * cfg.epsilon * e)
}

/// Forces and per-atom potential energies (half of each pair's) of atoms `0..rows` from all
/// other atoms.
pub fn forces(pos: &[[f64; 3]], cfg: &LjConfig, rows: usize) -> (Vec<[f64; 3]>, Vec<f64>) {
    let rows = rows.min(pos.len());
    let mut f = vec![[0.0; 3]; rows];
    let mut e = vec![0.0; rows];
    for i in 0..rows {
        let mut acc = [0.0; 3];
        let mut ei = 0.0;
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
        }
        f[i] = acc;
        e[i] = ei;
    }
    (f, e)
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

    #[test]
    fn force_is_zero_at_the_minimum_and_energy_is_minus_epsilon() {
        let cfg = LjConfig {
            sigma: 1.0,
            epsilon: 2.0,
            cutoff: None,
            attraction_only: false,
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
        let cfg = LjConfig {
            sigma: 1.0,
            epsilon: 1.0,
            cutoff: Some(2.5),
            attraction_only: false,
            periodic: Some([5.0; 3]),
        };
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
