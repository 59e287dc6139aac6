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
    /// Whether `unchecked` (trusted) modules may be used: only kernels whose indexing the
    /// contract tests cover at odd sizes and tile edges.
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
