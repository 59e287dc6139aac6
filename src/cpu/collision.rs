//! Twin of the detection kernels (`collision_v1/v2/v3.wgsl`): the set of pairs (i < j)
//! whose centres are closer than 2 * radius, computed in f64 from the same f32 inputs.

/// Half-width of the band around the threshold, relative to (2r)^2, inside which f32 and f64
/// may legitimately disagree. The GPU evaluates d^2 = dx^2 + dy^2 + dz^2 in f32 with five
/// rounded operations (three subtractions are exact or half an ulp each, then the squares and
/// sums), so its relative error is below 4 * 2^-24 of d^2; the band is that bound, i.e. a
/// few ulps of d^2, which is within 2 ulps of the distance d itself.
pub const AMBIGUOUS_REL: f64 = 4.0 * f32::EPSILON as f64 / 2.0;

#[derive(Clone, Debug, Default, PartialEq, Eq)]
pub struct PairSets {
    /// Pairs clearly inside the threshold: the GPU must find every one.
    pub certain: Vec<(u32, u32)>,
    /// Pairs within the ambiguity band: either answer is accepted, and they are counted apart.
    pub ambiguous: Vec<(u32, u32)>,
}

/// All pairs (i < j) among the first `limit_rows` rows (`i < limit_rows`), tested against all j.
pub fn colliding_pairs(pos: &[[f64; 3]], radius: f64, limit_rows: usize) -> PairSets {
    let threshold2 = (2.0 * radius) * (2.0 * radius);
    let band = AMBIGUOUS_REL * threshold2;
    let mut out = PairSets::default();
    let n = pos.len();
    for i in 0..limit_rows.min(n) {
        let a = pos[i];
        for (j, b) in pos.iter().enumerate().skip(i + 1) {
            let d2 = (b[0] - a[0]).powi(2) + (b[1] - a[1]).powi(2) + (b[2] - a[2]).powi(2);
            if (d2 - threshold2).abs() <= band {
                out.ambiguous.push((i as u32, j as u32));
            } else if d2 < threshold2 {
                out.certain.push((i as u32, j as u32));
            }
        }
    }
    out
}

/// Verdict of comparing a GPU pair list with the twin's sets.
#[derive(Clone, Debug, Default, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
pub struct PairCheck {
    /// Certain pairs the GPU did not report.
    pub missing: u64,
    /// Reported pairs that are neither certain nor ambiguous.
    pub extra: u64,
    /// Ambiguous pairs (whichever way the GPU decided).
    pub ambiguous: u64,
    /// Duplicate reports of the same pair (a pair must be tested exactly once).
    pub duplicates: u64,
}

impl PairCheck {
    pub fn ok(&self) -> bool {
        self.missing == 0 && self.extra == 0 && self.duplicates == 0
    }
}

/// Compares sorted GPU pairs (restricted to rows i < limit_rows) with the twin's sets.
pub fn check_pairs(gpu_sorted: &[(u32, u32)], twin: &PairSets, limit_rows: usize) -> PairCheck {
    use std::collections::HashSet;
    let certain: HashSet<_> = twin.certain.iter().copied().collect();
    let ambiguous: HashSet<_> = twin.ambiguous.iter().copied().collect();
    let mut seen = HashSet::new();
    let mut check = PairCheck {
        ambiguous: twin.ambiguous.len() as u64,
        ..Default::default()
    };
    for &p in gpu_sorted.iter().filter(|p| (p.0 as usize) < limit_rows) {
        if !seen.insert(p) {
            check.duplicates += 1;
            continue;
        }
        if !certain.contains(&p) && !ambiguous.contains(&p) {
            check.extra += 1;
        }
    }
    check.missing = certain.iter().filter(|p| !seen.contains(p)).count() as u64;
    check
}

/// The same sets as [`colliding_pairs`] over all rows, found through a uniform grid of cells
/// at least one threshold wide, so that large N can be checked exhaustively in O(N). Only the
/// search is different: every candidate pair goes through the same f64 test.
pub fn colliding_pairs_grid(pos: &[[f64; 3]], radius: f64) -> PairSets {
    use std::collections::HashMap;
    let threshold2 = (2.0 * radius) * (2.0 * radius);
    let band = AMBIGUOUS_REL * threshold2;
    // Wide enough that every pair within the band of the threshold is in neighbouring cells.
    let cell = (threshold2 + band).sqrt() * (1.0 + 1e-9);
    let key = |p: &[f64; 3]| {
        [
            (p[0] / cell).floor() as i64,
            (p[1] / cell).floor() as i64,
            (p[2] / cell).floor() as i64,
        ]
    };
    let mut grid: HashMap<[i64; 3], Vec<u32>> = HashMap::new();
    for (i, p) in pos.iter().enumerate() {
        grid.entry(key(p)).or_default().push(i as u32);
    }
    let mut out = PairSets::default();
    for (i, a) in pos.iter().enumerate() {
        let k = key(a);
        for dx in -1..=1 {
            for dy in -1..=1 {
                for dz in -1..=1 {
                    let Some(cell_atoms) = grid.get(&[k[0] + dx, k[1] + dy, k[2] + dz]) else {
                        continue;
                    };
                    for &j in cell_atoms {
                        if (j as usize) <= i {
                            continue;
                        }
                        let b = pos[j as usize];
                        let d2 =
                            (b[0] - a[0]).powi(2) + (b[1] - a[1]).powi(2) + (b[2] - a[2]).powi(2);
                        if (d2 - threshold2).abs() <= band {
                            out.ambiguous.push((i as u32, j));
                        } else if d2 < threshold2 {
                            out.certain.push((i as u32, j));
                        }
                    }
                }
            }
        }
    }
    out.certain.sort_unstable();
    out.ambiguous.sort_unstable();
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn grid_search_finds_the_same_sets_as_all_pairs() {
        let mut rng = crate::scene::SplitMix64::new(11);
        for n in [0usize, 1, 2, 50, 700] {
            let side = (n as f64 / 3.0).cbrt().max(0.5);
            let pos: Vec<[f64; 3]> = (0..n)
                .map(|_| {
                    [
                        rng.next_f64() * side - 0.3,
                        rng.next_f64() * side,
                        rng.next_f64() * side,
                    ]
                })
                .collect();
            let a = colliding_pairs(&pos, 0.2, usize::MAX);
            let b = colliding_pairs_grid(&pos, 0.2);
            assert_eq!(a, b, "n = {n}");
            if n == 700 {
                assert!(a.certain.len() > 100);
            }
        }
    }

    #[test]
    fn pairs_on_the_threshold_are_ambiguous_and_accepted_either_way() {
        let pos = [
            [0.0, 0.0, 0.0],
            [0.4, 0.0, 0.0],
            [2.0, 0.0, 0.0],
            [2.3, 0.0, 0.0],
        ];
        let s = colliding_pairs(&pos, 0.2, usize::MAX);
        assert_eq!(s.ambiguous, vec![(0, 1)]);
        assert_eq!(s.certain, vec![(2, 3)]);
        assert!(check_pairs(&[(0, 1), (2, 3)], &s, usize::MAX).ok());
        assert!(check_pairs(&[(2, 3)], &s, usize::MAX).ok());
        let missing = check_pairs(&[(0, 1)], &s, usize::MAX);
        assert_eq!(missing.missing, 1);
        let extra = check_pairs(&[(0, 2), (2, 3)], &s, usize::MAX);
        assert_eq!(extra.extra, 1);
        let dup = check_pairs(&[(2, 3), (2, 3)], &s, usize::MAX);
        assert_eq!(dup.duplicates, 1);
    }
}
