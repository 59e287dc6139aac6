//! f64 CPU twins of the GPU kernels: each computes *what* its kernel computes, one loop per
//! kernel, in double precision. Architecture invariant: nothing here calls wgpu.

pub mod collision;
pub mod elastic;
pub mod lj;
pub mod per_atom;
pub mod state;

pub use state::CpuState;
