//! Benchmarking: statistics, GPU timing, the sweep, its results document, and comparison.

pub mod compare;
pub mod results;
pub mod stats;
pub mod study;
pub mod sweep;
pub mod timing;
