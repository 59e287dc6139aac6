//! wgpu plumbing: the device context and the state buffers.

mod context;
mod state;

pub use context::*;
pub use state::*;
