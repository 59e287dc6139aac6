//! The host copy of an f32 state in the assignment's structure-of-arrays layout.

use super::round_n;

/// Host copy of an f32 state in SoA layout, as it lives on the GPU.
#[derive(Clone, Debug, PartialEq)]
pub struct SoaState {
    pub n_atoms: usize,
    pub pos: Vec<f32>,
    pub speed: Vec<f32>,
}

impl SoaState {
    /// Rounds atom positions/speeds (f64 AoS) to f32 SoA with ROUND(N) padding.
    pub fn from_aos(pos: &[[f64; 3]], speed: &[[f64; 3]]) -> Self {
        let n = pos.len();
        let r = round_n(n);
        let mut p = vec![0.0f32; 3 * r];
        let mut v = vec![0.0f32; 3 * r];
        for i in 0..n {
            for c in 0..3 {
                p[i + c * r] = pos[i][c] as f32;
                v[i + c * r] = speed[i][c] as f32;
            }
        }
        Self {
            n_atoms: n,
            pos: p,
            speed: v,
        }
    }
    pub fn pos_of(&self, i: usize) -> [f32; 3] {
        let r = round_n(self.n_atoms);
        [self.pos[i], self.pos[i + r], self.pos[i + 2 * r]]
    }
    pub fn speed_of(&self, i: usize) -> [f32; 3] {
        let r = round_n(self.n_atoms);
        [self.speed[i], self.speed[i + r], self.speed[i + 2 * r]]
    }
    pub fn pos_aos(&self) -> Vec<[f64; 3]> {
        (0..self.n_atoms)
            .map(|i| self.pos_of(i).map(|x| x as f64))
            .collect()
    }
    pub fn speed_aos(&self) -> Vec<[f64; 3]> {
        (0..self.n_atoms)
            .map(|i| self.speed_of(i).map(|x| x as f64))
            .collect()
    }
}
