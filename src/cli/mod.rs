//! Command-line interface: `list`, `run`, `sweep`, `compare`, `ab`, `study`, `render`.

mod ab;
pub mod args;
mod compare;
mod list;
mod render;
mod run;
mod study;
mod suite;
mod sweep;
mod table;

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
    /// Compare sweeps: paired rounds give verdicts (exit 1 on a clear slowdown), one document a
    /// side indicative ratios; exit 1 on a worse status or check.
    Compare(compare::CompareArgs),
    /// Sweep two binaries in interleaved rounds on this machine and compare the rounds
    /// (`ab BASE_BIN NEW_BIN -- <sweep args>`); exit 1 on a clear slowdown or a worse check.
    Ab(ab::AbArgs),
    /// Render one frame of a scene after some steps into a PNG.
    Render(render::RenderArgs),
    /// Measure every family of the report on this adapter, into one folder of one build
    /// (resumable, sized to a time budget).
    Suite(suite::SuiteArgs),
    /// Run a stability study (singularity, tunnelling, clusters, sticking, all of those four,
    /// lj-stability, lj-attraction); write JSON.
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
        || matches!(
            err.downcast_ref::<crate::gpu::GpuError>(),
            Some(crate::gpu::GpuError::Limit { .. } | crate::gpu::GpuError::AdapterNotFound { .. })
        )
    {
        2
    } else if err.downcast_ref::<CheckFailed>().is_some() {
        3
    } else {
        1
    }
}

/// Mesa's Vulkan drivers print "error: XDG_RUNTIME_DIR is invalid or not set" when they probe
/// for a Wayland display. A headless benchmark has none; a private runtime folder keeps that
/// probe quiet, so that no line starting with "error" appears on a run that went well.
fn quiet_display_probe() {
    let valid = std::env::var_os("XDG_RUNTIME_DIR")
        .map(std::path::PathBuf::from)
        .is_some_and(|d| d.is_dir());
    if valid {
        return;
    }
    let dir = std::env::temp_dir().join("atoms-bench-runtime");
    if std::fs::create_dir_all(&dir).is_ok() {
        #[cfg(unix)]
        {
            use std::os::unix::fs::PermissionsExt;
            let _ = std::fs::set_permissions(&dir, std::fs::Permissions::from_mode(0o700));
        }
        // Set before any thread starts: nothing else reads the environment yet.
        std::env::set_var("XDG_RUNTIME_DIR", dir);
    }
}

pub fn main() -> anyhow::Result<i32> {
    let cli = Cli::parse();
    crate::fault::check_env().map_err(InputError)?;
    quiet_display_probe();
    match cli.command {
        Command::List => list::list(),
        Command::Run(args) => run::run(args),
        Command::Sweep(args) => sweep::sweep(args),
        Command::Compare(args) => compare::compare(args),
        Command::Ab(args) => ab::ab(args),
        Command::Study(args) => study::study(args),
        Command::Suite(args) => suite::suite(args),
        Command::Render(args) => render::render(args),
    }
}
