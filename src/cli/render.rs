//! `render`: one frame of a scene after some steps, and the frame options that `run --frames`
//! and `sweep --frames` share with it. The camera and size options replace the assignment's
//! mouse and `<`/`>` keys.

use std::path::{Path, PathBuf};

use anyhow::Context;
use clap::{Args, ValueEnum};

use super::InputError;
use crate::gpu::{GpuContext, GpuState};
use crate::render::{
    self, Camera, ColorBy, FrameOptions, Image, RenderError, RenderMode, Renderer,
};
use crate::scene::{self, Response};
use crate::sim::{SimOptions, Simulation};

#[derive(Clone, Copy, Debug, PartialEq, Eq, ValueEnum)]
pub enum ModeArg {
    /// Spheres up to 20 000 atoms (and when the scene has a sphere mesh), points above.
    Auto,
    Spheres,
    Points,
}

#[derive(Clone, Copy, Debug, PartialEq, Eq, ValueEnum)]
pub enum ColorArg {
    Speed,
    State,
}

/// Frame options shared by `render`, `run --frames` and `sweep --frames`.
#[derive(Args, Debug, Clone)]
pub struct FrameArgs {
    /// Image width in pixels (1 to 16384).
    #[arg(long, default_value_t = 640, value_parser = clap::value_parser!(u32).range(1..=16384))]
    pub width: u32,
    /// Image height in pixels (1 to 16384).
    #[arg(long, default_value_t = 480, value_parser = clap::value_parser!(u32).range(1..=16384))]
    pub height: u32,
    /// Camera angle around the vertical axis, in degrees from +z toward +x (default 35).
    #[arg(long, allow_negative_numbers = true)]
    pub azimuth: Option<f32>,
    /// Camera angle above the floor, in degrees, within +-89 (default 24).
    #[arg(long, allow_negative_numbers = true)]
    pub elevation: Option<f32>,
    /// Magnification about the centre of the box (default 1: the box fills the frame).
    #[arg(long)]
    pub zoom: Option<f32>,
    /// How atoms are drawn.
    #[arg(long, value_enum, default_value = "auto")]
    pub mode: ModeArg,
    /// Colour atoms by speed (a ramp from the slowest to the fastest) or by state (frozen or moving).
    #[arg(long = "color-by", value_enum, default_value = "speed")]
    pub color_by: ColorArg,
}

impl FrameArgs {
    /// The options of one frame of `state`, with the given legend lines.
    pub fn options(&self, state: &GpuState, legend: Vec<String>) -> FrameOptions {
        let d = Camera::default();
        FrameOptions {
            width: self.width,
            height: self.height,
            camera: Camera {
                azimuth_deg: self.azimuth.unwrap_or(d.azimuth_deg),
                elevation_deg: self.elevation.unwrap_or(d.elevation_deg),
                zoom: self.zoom.unwrap_or(d.zoom),
            },
            mode: match self.mode {
                ModeArg::Auto => RenderMode::auto_for(state),
                ModeArg::Spheres => RenderMode::Spheres,
                ModeArg::Points => RenderMode::Points,
            },
            color_by: match self.color_by {
                ColorArg::Speed => ColorBy::Speed,
                ColorArg::State => ColorBy::State,
            },
            legend,
        }
    }
}

/// Render errors caused by the options become input errors (exit code 2).
pub fn render_error(e: RenderError) -> anyhow::Error {
    if e.is_input() {
        InputError(e.to_string()).into()
    } else {
        e.into()
    }
}

/// Renders the simulation's current state with its legend.
pub fn frame(
    ctx: &GpuContext,
    renderer: &mut Renderer,
    sim: &Simulation<'_>,
    scene: &scene::Scene,
    args: &FrameArgs,
) -> anyhow::Result<Image> {
    let legend = render::legend_lines(&scene.name, scene.n_atoms(), sim.step, &sim.kernels);
    let opts = args.options(&sim.state, legend);
    renderer
        .render(ctx, &sim.state, scene.min_ext, scene.max_ext, &opts)
        .map_err(render_error)
}

pub fn write_png(image: &Image, path: &Path) -> anyhow::Result<()> {
    image
        .write_png(path)
        .with_context(|| format!("writing {}", path.display()))
}

#[derive(Args, Debug)]
pub struct RenderArgs {
    /// A builtin scene (default, bounce, collide, plan, huge), a .conf path, or a generator such as gas:n=4096.
    #[arg(default_value = "default")]
    pub scene: String,
    /// Steps to run before the frame.
    #[arg(long, default_value_t = 0)]
    pub steps: u32,
    /// The PNG to write.
    #[arg(long)]
    pub out: PathBuf,
    /// Seed of a generated scene's random placements and speeds.
    #[arg(long, default_value_t = 1)]
    pub seed: u64,
    /// Override the scene's collision response (none, freeze, elastic-rotation, elastic-projection).
    #[arg(long)]
    pub response: Option<Response>,
    /// The adapter: an index that `atoms-bench list` prints, or a substring of its name or
    /// backend (vulkan, gl, ...). Default: the first native adapter.
    #[arg(long)]
    pub adapter: Option<String>,
    #[command(flatten)]
    pub frame: FrameArgs,
}

/// Refuses an output path whose extension is not `.png`: the frames are PNG data, and a file
/// named `x.jpg` holding PNG bytes would mislead every program that opens it.
pub fn require_png(flag: &str, path: &Path) -> Result<(), InputError> {
    match path.extension().and_then(|e| e.to_str()) {
        Some(e) if e.eq_ignore_ascii_case("png") => Ok(()),
        _ => Err(InputError(format!(
            "{flag} {}: frames are written as PNG; give a path ending in .png",
            path.display()
        ))),
    }
}

pub fn render(args: RenderArgs) -> anyhow::Result<i32> {
    crate::io::prepare_output("--out", &args.out).map_err(super::InputError)?;
    require_png("--out", &args.out)?;
    let mut scene = scene::load(&args.scene, args.seed)?;
    if let Some(r) = args.response {
        let mut p = scene.physics;
        p.response = r;
        scene.set_physics(p);
    }
    let ctx = GpuContext::new(args.adapter.as_deref())?;
    let mut sim = Simulation::new(&ctx, &scene, SimOptions::default())?;
    sim.run(args.steps)?;
    let mut renderer =
        Renderer::new(&ctx, args.frame.width, args.frame.height).map_err(render_error)?;
    let image = frame(&ctx, &mut renderer, &sim, &scene, &args.frame)?;
    write_png(&image, &args.out)?;
    println!(
        "wrote {} ({}x{}, step {}, {} atoms)",
        args.out.display(),
        image.width,
        image.height,
        sim.step,
        scene.n_atoms()
    );
    Ok(0)
}

/// Frames in one animated preview at most: each frame is held in memory until the file is
/// written (1.2 MB at 640x480).
pub const MAX_PREVIEW_FRAMES: u64 = 400;

/// Display time of one preview frame, in milliseconds.
pub const PREVIEW_DELAY_MS: u16 = 80;

/// Runs `steps` steps, rendering the state at the start, every `every` steps and at the end:
/// into `dir` as `frame_STEP.png` (STEP zero-padded to 6 digits) and/or into `preview` as an
/// animated PNG. Rendering happens between submissions, so it does not change the results,
/// only the wall time.
#[allow(clippy::too_many_arguments)]
pub fn run_with_frames(
    ctx: &GpuContext,
    sim: &mut Simulation<'_>,
    scene: &scene::Scene,
    steps: u32,
    every: u32,
    dir: Option<&Path>,
    preview: Option<&Path>,
    args: &FrameArgs,
) -> anyhow::Result<()> {
    if every == 0 {
        return Err(InputError("--every 0: frames need a positive step interval".into()).into());
    }
    let count = steps.div_ceil(every) as u64 + 1;
    if preview.is_some() && count > MAX_PREVIEW_FRAMES {
        return Err(InputError(format!(
            "--preview with --steps {steps} --every {every} makes {count} frames; at most {MAX_PREVIEW_FRAMES} fit in one animation, raise --every"
        ))
        .into());
    }
    if let Some(d) = dir {
        std::fs::create_dir_all(d).with_context(|| format!("creating {}", d.display()))?;
    }
    let mut renderer = Renderer::new(ctx, args.width, args.height).map_err(render_error)?;
    let mut frames = Vec::new();
    let end = sim.step + steps;
    loop {
        let image = frame(ctx, &mut renderer, sim, scene, args)?;
        if let Some(d) = dir {
            write_png(&image, &d.join(format!("frame_{:06}.png", sim.step)))?;
        }
        if preview.is_some() {
            frames.push(image);
        }
        if sim.step >= end {
            break;
        }
        sim.run(every.min(end - sim.step))?;
    }
    // On stderr, which `run --json -` keeps free of the document.
    if let Some(d) = dir {
        eprintln!(
            "wrote      {} frames into {} (frame_STEP.png)",
            count,
            d.display()
        );
    }
    if let Some(p) = preview {
        render::write_apng(&frames, PREVIEW_DELAY_MS, p)
            .with_context(|| format!("writing {}", p.display()))?;
        eprintln!(
            "wrote      {} ({} frames, animated PNG)",
            p.display(),
            frames.len()
        );
    }
    Ok(())
}
