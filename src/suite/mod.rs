//! `atoms-bench suite`: every measurement the report draws, for the adapter at hand, in one
//! folder from one build: `plan` lists the items and fits them to a budget, `driver` runs them
//! and keeps the manifest.

pub mod driver;
pub mod plan;
