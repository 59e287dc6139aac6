//! f64 CPU twins of the GPU kernels: each computes *what* its kernel computes, one loop per
//! kernel, in double precision. Architecture invariant: nothing here calls wgpu.

pub mod collision;
pub mod elastic;
pub mod lj;
pub mod per_atom;
pub mod state;

pub use state::CpuState;

/// Which way a twin decides a discrete event that sits on its threshold within f32 rounding (a
/// pair at the LJ cutoff, a contact at exactly 2r, an atom on a wall band's edge): the GPU may
/// decide it either way, so the check evaluates the twin both ways and accepts either.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Edge {
    /// By the f64 value itself (a contact pair within the band counts as a contact): the free
    /// run's twin, which follows one trajectory.
    AsComputed,
    Inside,
    Outside,
}
