//! Command-line interface: `list`, `run`, `sweep`, `compare`.

mod compare;
mod list;
mod render;
mod run;
mod study;
mod sweep;

use clap::{Parser, Subcommand};

#[derive(Parser, Debug)]
#[command(
    name = "atoms-bench",
    version,
    about = "Benchmark GPU particle-simulation kernels (wgpu + WGSL) against f64 CPU twins"
)]
pub struct Cli {
    #[command(subcommand)]
    pub command: Command,
}

#[derive(Subcommand, Debug)]
pub enum Command {
    /// Show the GPU adapters, kernels, scenes and generators.
    List,
    /// Run a scene's step pipeline for a number of steps.
    Run(run::RunArgs),
    /// Time kernels over atom counts, workgroup sizes and shader-check modes; write JSON.
    Sweep(sweep::SweepArgs),
    /// Compare two sweep results; exit 1 on a clear slowdown or worse correctness.
    Compare(compare::CompareArgs),
    /// Render one frame of a scene after some steps into a PNG.
    Render(render::RenderArgs),
    /// Run a stability study of the collision responses (singularity, tunnelling, clusters, sticking, all); write JSON.
    Study(study::StudyArgs),
}

/// Marks errors caused by the user's input (exit code 2).
#[derive(Debug, thiserror::Error)]
#[error("{0}")]
pub struct InputError(pub String);

/// Marks a failed correctness check (exit code 3).
#[derive(Debug, thiserror::Error)]
#[error("{0}")]
pub struct CheckFailed(pub String);

pub fn exit_code_for(err: &anyhow::Error) -> i32 {
    if err.downcast_ref::<crate::scene::SceneError>().is_some()
        || err.downcast_ref::<InputError>().is_some()
        || err
            .downcast_ref::<crate::bench::results::ResultsError>()
            .is_some()
    {
        2
    } else if err.downcast_ref::<CheckFailed>().is_some() {
        3
    } else {
        1
    }
}

pub fn main() -> anyhow::Result<i32> {
    let cli = Cli::parse();
    match cli.command {
        Command::List => list::list(),
        Command::Run(args) => run::run(args),
        Command::Sweep(args) => sweep::sweep(args),
        Command::Compare(args) => compare::compare(args),
        Command::Study(args) => study::study(args),
        Command::Render(args) => render::render(args),
    }
}
