//! The columns of the kernel registry: what a row of [`super::KERNELS`] says about a kernel
//! (its family, role, thread shape, passes, work model and twin).

use super::KernelId;
use crate::gpu::shader::ShaderSpec;

/// How many threads a kernel launches, in terms of the state it runs on.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Threads {
    /// One per atom.
    Atoms,
    /// One per float of the padded SoA buffer: 3 * round_n.
    SoaFloats,
    /// One per float of the vertex buffer: 3 * vertices_per_atom * N.
    VertexFloats,
    /// One per vertex: vertices_per_atom * N.
    Vertices,
    /// ceil(N / k), k atoms a thread, strided by the dispatch's thread count (gravity: 4, so
    /// that each thread has several loads in flight).
    AtomsPerThread(u32),
    /// ceil(N / 2), two atoms a thread: collision-v2's balanced row pairs, lj-v1-x2's
    /// register blocking.
    HalfRows,
    /// One workgroup per pair of tiles (ti <= tj): T(T+1)/2 workgroups of WG threads, each
    /// thread holding `atoms_per_thread` atoms of its tile, so a tile has WG·atoms_per_thread
    /// atoms and T = ceil(N / tile).
    TilePairs { atoms_per_thread: u32 },
}

/// The family a kernel belongs to: kernels of one family compute the same thing and are
/// compared with each other. `CollisionResponse` is a result's family, not a kernel's: a
/// detection kernel timed together with a response (`collision-v3+elastic-rotation`).
#[derive(
    Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord, Hash, serde::Serialize, serde::Deserialize,
)]
#[serde(rename_all = "kebab-case")]
pub enum Family {
    Calibration,
    PerAtom,
    Integrator,
    Response,
    Collision,
    CollisionResponse,
    Grid,
    Lj,
}

impl Family {
    pub const ALL: [Family; 8] = [
        Family::Calibration,
        Family::PerAtom,
        Family::Integrator,
        Family::Response,
        Family::Collision,
        Family::CollisionResponse,
        Family::Grid,
        Family::Lj,
    ];

    /// The name results and the report use.
    pub const fn name(self) -> &'static str {
        match self {
            Family::Calibration => "calibration",
            Family::PerAtom => "per-atom",
            Family::Integrator => "integrator",
            Family::Response => "response",
            Family::Collision => "collision",
            Family::CollisionResponse => "collision-response",
            Family::Grid => "grid",
            Family::Lj => "lj",
        }
    }
}

impl std::fmt::Display for Family {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.name())
    }
}

/// What a kernel is for, beyond its family: the roles the step plan and the drivers ask about.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Role {
    Plain,
    /// Finds colliding pairs (feeds the collision responses).
    Detection,
    /// Computes Lennard-Jones forces.
    LjForce,
}

/// How a kernel is dispatched: one pipeline, the cell lists' passes (`src/grid/`), or the
/// Verlet list's (`src/grid/verlet.rs`).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Passes {
    One,
    Grid,
    Verlet,
}

/// Everything the host knows about one kernel: one row of [`KERNELS`].
pub struct KernelFacts {
    pub id: KernelId,
    pub name: &'static str,
    pub family: Family,
    pub description: &'static str,
    /// Its WGSL: the shared modules, then its own file (for multi-pass kernels, the last pass).
    pub shader: ShaderSpec,
    /// The binding slots its entry point uses (the automatic layout has exactly these).
    pub bindings: &'static [u32],
    pub threads: Threads,
    /// Bytes of workgroup memory per thread of a workgroup.
    pub workgroup_bytes_per_thread: u32,
    /// Whether trusted modules (`unchecked`, `bounds-only`) may be used: only kernels whose
    /// indexing the contract tests cover at odd sizes and tile edges, and whose loops all end.
    pub allows_unchecked: bool,
    /// Pipeline overrides beyond WG, as (WGSL name, bit of `PipelineKey::options`).
    pub overrides: &'static [(&'static str, u32)],
    pub role: Role,
    pub passes: Passes,
    /// Accumulates into the force buffer with atomics (it must be cleared first).
    pub accumulates_forces: bool,
    /// Reads `speed_prev`, refreshed from `speed` before its pass.
    pub needs_speed_snapshot: bool,
    /// The useful work of one call, in the unit its throughput is reported in.
    pub work: Work,
    /// What its f64 twin in `src/cpu/` computes, run by `sim::run_twin`.
    pub twin: Twin,
}

/// The f64 twin of a kernel: which function of `src/cpu/` reproduces its effect on the state.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Twin {
    /// No row may keep this: `row` starts with it so that a forgotten twin fails the
    /// registry test.
    Missing,
    /// Changes no simulated state (reductions, calibration).
    NoStateChange,
    UpdatePosition,
    Border,
    Gravity,
    MoveVertices,
    Eating,
    Freeze,
    /// The colliding pair set (all pairs, or the exhaustive grid above 4096 atoms) and the
    /// per-atom contact lists it implies.
    PairSet,
    ContactSelect,
    Elastic(crate::cpu::elastic::Method),
    LjForces,
    LjKick,
    Drift,
}

/// The work model of a kernel: the unit of its throughput and how much of it one call does.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Work {
    /// N(N-1)/2 pair tests: each unordered pair once.
    PairTests,
    /// N(N-1) pair interactions: each pair once per atom of it.
    PairInteractions,
    /// N(N-1)/2 pair interactions: each pair once, both atoms updated.
    SymmetricPairInteractions,
    /// N atom-steps; the bytes one call moves per atom and per vertex of the sphere mesh,
    /// where the access pattern fixes them.
    AtomSteps { bytes: Option<(f64, f64)> },
    /// Calibration: FMAs, 4 chains x 4 lanes x 256 iterations per thread.
    Fma,
    /// Calibration: bytes copied, 32 per thread (read and written).
    Bytes,
}

impl Work {
    pub(super) const fn atoms() -> Work {
        Work::AtomSteps { bytes: None }
    }
    pub(super) const fn atoms_moving(per_atom: f64) -> Work {
        Work::AtomSteps {
            bytes: Some((per_atom, 0.0)),
        }
    }

    /// (unit, work per call, bytes per call where known) for `n` atoms and `threads` threads.
    pub fn per_call(self, n: u64, threads: u64) -> (&'static str, f64, Option<f64>) {
        let nf = n as f64;
        let vertices = crate::mesh::VERTICES_PER_ATOM as f64 * nf;
        match self {
            Work::PairTests => ("pair-tests", nf * (nf - 1.0) / 2.0, None),
            Work::PairInteractions => ("pair-interactions", nf * (nf - 1.0), None),
            Work::SymmetricPairInteractions => ("pair-interactions", nf * (nf - 1.0) / 2.0, None),
            Work::AtomSteps { bytes } => {
                ("atom-steps", nf, bytes.map(|(a, v)| a * nf + v * vertices))
            }
            Work::Fma => ("fma", threads as f64 * 4.0 * 4.0 * 256.0, None),
            Work::Bytes => ("bytes", threads as f64 * 32.0, Some(threads as f64 * 32.0)),
        }
    }
}

/// FP32 ALU instructions of one collision pair test (`pair_test.wgsl`: 3 subtractions, a dot
/// product as a multiply and 2 FMAs, 1 comparison).
pub const PAIR_TEST_ALU: f64 = 7.0;
/// FP32 ALU instructions of one Lennard-Jones interaction without cutoff in an open box
/// (`lj_common.wgsl`: 3 subtractions, r² in 3, 1/r², (σ²/r²)³ in 3, the force factor in 3,
/// and the force added in 3 FMAs; the reciprocal counted as one instruction).
pub const LJ_PAIR_ALU: f64 = 16.0;
/// The symmetric kernels also subtract the force from the partner's sum: 3 more adds, and the
/// force factor times d no longer fuses into the accumulation (3 more multiplies).
pub const LJ_SYMMETRIC_PAIR_ALU: f64 = LJ_PAIR_ALU + 6.0;
/// Bytes of one position read from global memory: three f32 of the SoA buffer (`load_pos`;
/// a staged tile's vec4 is built in the shader and lives in workgroup memory), and of one
/// atom's force sum written back by the symmetric kernels (an atomic add counted as a write).
const ATOM_BYTES: f64 = 12.0;

/// Where a kernel sits on a roofline: FP32 ALU instructions and bytes requested from global
/// memory per unit of its work, counted from its WGSL and its launch (the bytes before any
/// cache, so a kernel can run above the DRAM roof when its reads hit L1 or L2). Pair kernels are
/// modelled for the open box without cutoff (the gas scene); per-atom kernels, the grid and
/// the responses have no model here (their time goes to memory, atomics or divergence). A row
/// stages tiles when it has workgroup memory and a pair work model (energy-reduce's workgroup
/// memory is a reduction, and its work is atom-steps).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Roofline {
    pub alu_per_unit: f64,
    pub bytes_per_unit: f64,
}

impl Roofline {
    /// ALU instructions per byte.
    pub fn intensity(&self) -> f64 {
        self.alu_per_unit / self.bytes_per_unit
    }
}

impl KernelFacts {
    /// The roofline model at workgroup size `wg`, where the kernel has one.
    pub fn roofline(&self, wg: u32) -> Option<Roofline> {
        let wg = wg.max(1) as f64;
        let staged = self.workgroup_bytes_per_thread > 0;
        // Bytes per pair. A tile pair of S atoms each reads both tiles for S x S pairs. A row
        // kernel (one workgroup per WG rows, all tiles) reads each tile of WG atoms once for
        // rows x WG pairs, rows = WG atoms per thread. Unstaged, every pair reads its
        // partner's position.
        let pair_bytes = match self.threads {
            Threads::TilePairs { atoms_per_thread } if staged => {
                2.0 * ATOM_BYTES / (wg * atoms_per_thread as f64)
            }
            Threads::HalfRows if staged => ATOM_BYTES / (2.0 * wg),
            Threads::Atoms if staged => ATOM_BYTES / wg,
            _ => ATOM_BYTES,
        };
        let (alu_per_unit, bytes_per_unit) = match self.work {
            Work::PairTests => (PAIR_TEST_ALU, pair_bytes),
            Work::PairInteractions => (LJ_PAIR_ALU, pair_bytes),
            // The force sums of both tiles go back to global memory once per tile pair.
            Work::SymmetricPairInteractions => (LJ_SYMMETRIC_PAIR_ALU, 2.0 * pair_bytes),
            // 4 x 4 x 256 FMAs per thread, one vec4 of 16 bytes written.
            Work::Fma => (1.0, 16.0 / 4096.0),
            Work::AtomSteps { .. } | Work::Bytes => return None,
        };
        Some(Roofline {
            alu_per_unit,
            bytes_per_unit,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The all-pairs kernels are on the roofline, with the staged tiles' reads shrinking as the
    /// tile grows; kernels without a pair model are not.
    #[test]
    fn roofline_models_follow_the_launch() {
        let v1 = KernelId::CollisionV1.roofline(256).unwrap();
        assert_eq!(v1.bytes_per_unit, ATOM_BYTES);
        assert_eq!(v1.intensity(), PAIR_TEST_ALU / ATOM_BYTES);
        for wg in [64, 256] {
            let v3 = KernelId::CollisionV3.roofline(wg).unwrap();
            assert_eq!(v3.intensity(), PAIR_TEST_ALU * wg as f64 / 24.0);
            // Two atoms a thread: tiles twice as long, half the bytes per test.
            let x2 = KernelId::CollisionV3x2.roofline(wg).unwrap();
            assert_eq!(x2.bytes_per_unit, v3.bytes_per_unit / 2.0);
            // The ablations: v3's launch without tiles reads like v1, v1 with tiles like a tile.
            assert_eq!(KernelId::CollisionV3Untiled.roofline(wg), Some(v1));
            let tiled = KernelId::CollisionV1Tiled.roofline(wg).unwrap();
            assert_eq!(tiled.bytes_per_unit, ATOM_BYTES / wg as f64);
            let lj1 = KernelId::LjV1.roofline(wg).unwrap();
            let lj2 = KernelId::LjV2Native.roofline(wg).unwrap();
            assert_eq!(lj1.alu_per_unit, LJ_PAIR_ALU);
            assert_eq!(lj2.bytes_per_unit, 2.0 * v3.bytes_per_unit);
            assert!(lj2.alu_per_unit > lj1.alu_per_unit);
        }
        for k in [
            KernelId::CollisionGrid,
            KernelId::LjCell,
            KernelId::UpdatePosition,
            KernelId::ElasticRotation,
            KernelId::CalibCopy,
        ] {
            assert_eq!(k.roofline(256), None, "{}", k.name());
        }
    }
}
