//! atoms-bench: a headless benchmarking harness for GPU particle-simulation kernels.
//!
//! A scene (`scene`) becomes GPU buffers (`gpu`), WGSL kernels run on them (`kernels`), and
//! every result is checked against an f64 CPU twin (`cpu`) that never calls wgpu.

pub mod bench;
pub mod cli;
pub mod cpu;
pub mod fault;
pub mod gpu;
pub mod grid;
pub mod io;
pub mod kernels;
pub mod mesh;
pub mod render;
pub mod scene;
pub mod sim;
pub mod suite;
pub mod vec3;

/// The wgpu version this build links (recorded in every result file).
pub const WGPU_VERSION: &str = "30.0.2";
