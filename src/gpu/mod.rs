//! wgpu plumbing: the device context and the state buffers.

pub mod bind;
mod context;
pub mod shader;
mod soa;
pub mod stamps;
mod state;

pub use context::*;
pub use soa::*;
pub use state::*;
