//! A small deterministic random number generator (SplitMix64).
//!
//! The scenes must be reproducible forever from a seed: a benchmark result
//! records the seed, and re-running it years later must rebuild the same
//! atoms bit for bit.  Depending on the `rand` crate would tie the stream to
//! its version, so the generator is written here.  SplitMix64 (Steele, Lea and
//! Flood, 2014) is tiny, passes BigCrush and needs no warm-up.
//!
//! The only platform dependence left is the C library behind `sin`, `cos`,
//! `ln` and `sqrt` used by [`random_speed`] and [`SplitMix64::gaussian`]:
//! these are correctly rounded or within one ulp on every mainstream libm.

use std::f64::consts::{FRAC_PI_2, PI};

/// The golden-ratio increment of SplitMix64.
const GAMMA: u64 = 0x9E37_79B9_7F4A_7C15;

/// Stream tags, so that the positions and the speeds of a generated scene are
/// drawn from independent streams: changing the jitter of the positions does
/// not change the speeds, and vice versa.
pub const STREAM_SPEEDS: u64 = 1;
/// Stream tag for the positions (jitter, site choice) of generated scenes.
pub const STREAM_POSITIONS: u64 = 2;

/// The SplitMix64 generator: a 64-bit counter advanced by a fixed odd
/// increment and passed through a bijective mixing function.
#[derive(Clone, Debug, PartialEq)]
pub struct SplitMix64 {
    state: u64,
    /// The second value of the last Box–Muller pair, kept so that no random
    /// number is wasted and the stream stays easy to reason about.
    spare_gaussian: Option<f64>,
}

/// The SplitMix64 output function; also used to derive stream seeds.
pub fn mix64(mut z: u64) -> u64 {
    z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
    z ^ (z >> 31)
}

impl SplitMix64 {
    /// Starts the generator from `seed`; the first output is `mix64(seed + GAMMA)`.
    pub fn new(seed: u64) -> Self {
        SplitMix64 {
            state: seed,
            spare_gaussian: None,
        }
    }

    /// Starts an independent stream for `(seed, tag)`, so that different
    /// uses of one user seed do not share random numbers.
    pub fn stream(seed: u64, tag: u64) -> Self {
        Self::new(mix64(seed ^ mix64(tag.wrapping_mul(GAMMA))))
    }

    /// Returns the next 64 uniformly distributed bits.
    pub fn next_u64(&mut self) -> u64 {
        self.state = self.state.wrapping_add(GAMMA);
        mix64(self.state)
    }

    /// Returns a uniform number in [0, 1) with 53 random bits (every value
    /// is a multiple of 2⁻⁵³, so the mapping is exact).
    pub fn next_f64(&mut self) -> f64 {
        (self.next_u64() >> 11) as f64 * (1.0 / (1u64 << 53) as f64)
    }

    /// Returns a uniform number in [lo, hi) (hi itself can only be reached
    /// through rounding).
    pub fn uniform(&mut self, lo: f64, hi: f64) -> f64 {
        lo + (hi - lo) * self.next_f64()
    }

    /// Returns a uniform integer in [0, n) by the multiply-high method; the
    /// bias is below n / 2⁶⁴, far below anything a scene can show.
    /// `n` must be positive.
    pub fn below(&mut self, n: u64) -> u64 {
        ((self.next_u64() as u128 * n as u128) >> 64) as u64
    }

    /// Returns a standard normal number (mean 0, variance 1) by the
    /// Box–Muller transform; the two values of each pair are used in turn.
    pub fn gaussian(&mut self) -> f64 {
        if let Some(g) = self.spare_gaussian.take() {
            return g;
        }
        // 1 - u is in (0, 1], so the logarithm is finite.
        let u1 = 1.0 - self.next_f64();
        let u2 = self.next_f64();
        let r = (-2.0 * u1.ln()).sqrt();
        let theta = 2.0 * PI * u2;
        self.spare_gaussian = Some(r * theta.sin());
        r * theta.cos()
    }
}

/// Draws one random speed by the assignment's rule for `S = 0` scenes, in
/// displacement per step: magnitude s uniform in [0.01, 0.04], latitude
/// uniform in [−π/2, π/2], longitude uniform in [0, 2π], then
/// vx = cos(lon)·cos(lat)·s, vy = sin(lat)·s, vz = −sin(lon)·cos(lat)·s.
/// The three numbers are drawn in the order s, latitude, longitude.
pub fn random_speed(rng: &mut SplitMix64) -> [f64; 3] {
    let s = rng.uniform(0.01, 0.04);
    let lat = rng.uniform(-FRAC_PI_2, FRAC_PI_2);
    let lon = rng.uniform(0.0, 2.0 * PI);
    [
        lon.cos() * lat.cos() * s,
        lat.sin() * s,
        -lon.sin() * lat.cos() * s,
    ]
}

/// Draws `n` speeds with [`random_speed`] from the speed stream of `seed`.
/// Both `.conf` files with `S = 0` and the generators use this, so a gas of N
/// atoms and a file of N atoms with `S = 0` get the same speeds for one seed.
pub fn random_speeds(n: usize, seed: u64) -> Vec<[f64; 3]> {
    let mut rng = SplitMix64::stream(seed, STREAM_SPEEDS);
    (0..n).map(|_| random_speed(&mut rng)).collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The reference values of SplitMix64 for seed 1234567 (from the
    /// original C implementation by Vigna), so the stream can never drift.
    #[test]
    fn matches_reference_stream() {
        let mut rng = SplitMix64::new(1234567);
        let expected: [u64; 5] = [
            6457827717110365317,
            3203168211198807973,
            9817491932198370423,
            4593380528125082431,
            16408922859458223821,
        ];
        for e in expected {
            assert_eq!(rng.next_u64(), e);
        }
    }

    #[test]
    fn uniform_stays_in_range() {
        let mut rng = SplitMix64::new(7);
        for _ in 0..10_000 {
            let u = rng.next_f64();
            assert!((0.0..1.0).contains(&u));
            assert!(rng.below(10) < 10);
        }
    }
}
