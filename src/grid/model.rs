//! When the grid pays: the crossover model against all pairs, and the timing of the grid's phases.

use super::*;
use crate::gpu::stamps::time_calls;

/// Whether the grid should beat all pairs on a discrete GPU for `n_atoms` atoms at number
/// density `density` (atoms per unit volume) and interaction range `range` (2 radii, or the
/// cutoff), for `pairs`. See [`CrossoverModel`] for the reasoning.
pub fn recommended(pairs: Pairs, n_atoms: usize, density: f64, range: f64) -> bool {
    CrossoverModel::for_device("DiscreteGpu", pairs).recommended(n_atoms, density, range)
}

/// What the pairs are for: the model's unit is one all-pairs test of that kind, and an LJ
/// interaction costs two to three times a collision test.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Pairs {
    Detection,
    Lj,
}

/// A cost model of grid against all pairs, in units of one all-pairs pair test.
///
/// All pairs tests about N/2 partners per atom (collision-v3, lj-v2; lj-v1 tests N, which only
/// moves the crossover down). The grid tests the candidates in the 27 cells around an atom,
/// 27 · ρ · w³ of them for cells of width w = max(range, (ρ · MAX_CELLS_PER_ATOM)^(-1/3)) (the
/// default width), each costing `candidate_cost` tests (an irregular load, where all pairs
/// streams tiles through workgroup memory), plus `atom_cost` per atom for binning, sorting and
/// walking the 9 cell ranges. And it has a fixed cost of 3 passes and about 10 dispatches, which
/// only enough atoms amortise: `min_atoms`. So the grid wins when
///
///   N >= min_atoms  and  N / 2 > candidate_cost · 27 ρ w³ + atom_cost,
///
/// which for short ranges is "N above a few hundred times the atoms per cell" and otherwise the
/// fixed-cost bound. Candidates: the assignment's gas (ρ = 0.8, 2r = 0.4) has w = 0.54 and 3.4
/// per atom; the LJ liquid (ρ = 0.8442, rc = 2.5) 356.
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct CrossoverModel {
    pub candidate_cost: f64,
    pub atom_cost: f64,
    pub min_atoms: usize,
}

impl CrossoverModel {
    /// Measured on lavapipe (llvmpipe, 2 cores, `grid_phase_timings`): a grid candidate costs
    /// about one all-pairs test (7.5 ns against 7 to 9 ns) and an atom about 100 tests; the grid
    /// won from N = 256 on the gas (1.3x; 35x at 8192) and between 500 and 864 on the LJ liquid
    /// against lj-v1 (0.8x at 500, 1.9x at 864, 9x at 4000).
    ///
    /// Recalibrated after detection stopped recording contact lists it does not need (which
    /// made collision-v3 twice as fast on lavapipe): on the gas at N = 256 collision-v3 took
    /// 0.125 ms against the grid's 0.40 ms, at 1024 2.8 ms against 1.2 ms; on the liquid at
    /// 1024 lj-v1-x2 took 2.4 ms against lj-cell's 3.0 ms, at 4096 36 ms against 7.9 ms. The
    /// grid's fixed cost (about ten dispatches) decides the small end: min_atoms = 512.
    pub const LAVAPIPE: CrossoverModel = CrossoverModel {
        candidate_cost: 1.0,
        atom_cost: 100.0,
        min_atoms: 512,
    };

    /// Detection on a discrete GPU, calibrated on the H100 (`report/data/h100-grid-gas.json`,
    /// the gas at 2^12 and 2^16, with the clock warmed up): the grid cost 10,481 collision-v3
    /// tests per atom at 2^12, where its ten dispatches dominate, and 3,013 at 2^16, nearly all
    /// of it per atom (binning and sorting), with only 3.4 candidates; the curves cross near
    /// N = 13,000. The candidate cost stays the first guess (a global load against a tiled
    /// broadcast), since one scene cannot tell it from the atom cost.
    /// Those data, and this model's candidates, are at MAX_CELLS_PER_ATOM (8). A GPU now builds
    /// at most GPU_CELLS_PER_ATOM (1) cells an atom, 27 candidates on the gas, which this model
    /// does not see: its crossover there stays the `min_atoms` bound (3 · 27 + 3000 tests an
    /// atom cross at N = 6,162).
    pub const GPU_DETECTION: CrossoverModel = CrossoverModel {
        candidate_cost: 3.0,
        atom_cost: 3000.0,
        min_atoms: 13_000,
    };

    /// LJ forces on a discrete GPU, calibrated on the H100 (`report/data/h100-grid-liquid.json`
    /// and `h100-grid-liquid-small.json`, the liquid from 256 to 2^20 atoms): lj-cell was
    /// faster than lj-v1-x2 at every N measured, 1.11x at 256 and 1.82x at 864, where both are
    /// mostly their fixed costs. The model is fitted to that decision. At 256 atoms all pairs
    /// costs N/2 = 128 tests per atom, so the grid's cost must stay below that: 0.3 x 356
    /// candidates = 107. At 2^20 the grid cost 284 tests per atom, which bounds the candidate
    /// cost by 0.80. Below 256 nothing is measured, so `min_atoms` stops there.
    pub const GPU_LJ: CrossoverModel = CrossoverModel {
        candidate_cost: 0.3,
        atom_cost: 0.0,
        min_atoms: 256,
    };

    /// The model for an adapter of this `device_type` (as wgpu names it) and these pairs:
    /// lavapipe's for `Cpu` (one model fits both kinds there), the H100's for the others.
    pub fn for_device(device_type: &str, pairs: Pairs) -> CrossoverModel {
        match (device_type, pairs) {
            ("Cpu", _) => CrossoverModel::LAVAPIPE,
            (_, Pairs::Detection) => CrossoverModel::GPU_DETECTION,
            (_, Pairs::Lj) => CrossoverModel::GPU_LJ,
        }
    }

    /// The grid's cost per atom, in all-pairs pair tests: `candidate_cost · candidates +
    /// atom_cost`. The grid wins (above `min_atoms`) where this is below N/2.
    pub fn grid_cost_per_atom(&self, density: f64, range: f64) -> f64 {
        self.candidate_cost * Self::candidates(density, range) + self.atom_cost
    }

    /// Candidates per atom the grid tests at the default cell width.
    pub fn candidates(density: f64, range: f64) -> f64 {
        let w = range.max((density * MAX_CELLS_PER_ATOM).recip().cbrt());
        27.0 * density * w.powi(3)
    }

    pub fn recommended(&self, n_atoms: usize, density: f64, range: f64) -> bool {
        if !(density.is_finite() && density > 0.0 && range.is_finite() && range > 0.0) {
            return false;
        }
        n_atoms >= self.min_atoms && n_atoms as f64 / 2.0 > self.grid_cost_per_atom(density, range)
    }
}

/// Median GPU times of the grid's phases, in nanoseconds.
#[derive(Clone, Copy, Debug, Default, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct PhaseTimes {
    pub binning_ns: f64,
    pub sort_ns: f64,
    pub search_ns: f64,
    /// From the binning's begin to the search's end.
    pub total_ns: f64,
}

/// Times `calls` calls (after one warm-up call) of `search` on `state` with timestamp queries,
/// one phase per pass; collision calls clear the detection buffers first, outside the passes.
/// Needs an adapter with timestamp queries.
pub fn measure_phases(
    ctx: &GpuContext,
    pipelines: &mut GridPipelines,
    state: &GpuState,
    grid: &GridState,
    search: GridSearch,
    calls: u32,
) -> Result<PhaseTimes, GpuError> {
    let calls = calls.max(1);
    let stamps = time_calls(
        ctx,
        "timing the grid's phases",
        6,
        calls,
        |enc, query_set| {
            if matches!(search, GridSearch::Collision(_)) {
                state.encode_clear_detection(enc);
            }
            let ts = PhaseTimestamps {
                query_set,
                phases: [(0, 1), (2, 3), (4, 5)],
            };
            pipelines.encode_call(ctx, enc, state, grid, search, Some(&Writes::phases(&ts)))
        },
    )?;
    let mut samples: [Vec<f64>; 4] = Default::default();
    for t in &stamps {
        samples[0].push(t.ns(0, 1));
        samples[1].push(t.ns(2, 3));
        samples[2].push(t.ns(4, 5));
        samples[3].push(t.span_ns());
    }
    let median = |v: &mut Vec<f64>| {
        v.sort_by(f64::total_cmp);
        v[v.len() / 2]
    };
    Ok(PhaseTimes {
        binning_ns: median(&mut samples[0]),
        sort_ns: median(&mut samples[1]),
        search_ns: median(&mut samples[2]),
        total_ns: median(&mut samples[3]),
    })
}
