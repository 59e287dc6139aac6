use anyhow::Context;
use clap::Args;

use super::{CheckFailed, InputError};
use crate::gpu::GpuContext;
use crate::kernels::shader::ShaderChecks;
use crate::kernels::{parse_kernel_list, KernelId};
use crate::scene::{self, Response};
use crate::sim::{self, SimOptions, Simulation};

#[derive(Args, Debug)]
pub struct RunArgs {
    /// A builtin scene (default, bounce, collide, plan, huge), a .conf path, or a generator such as gas:n=4096.
    #[arg(default_value = "default")]
    pub scene: String,
    #[arg(long, default_value_t = 100)]
    pub steps: u32,
    /// Detection kernel used by the collision response (collision-v1, v2 or v3).
    #[arg(long)]
    pub kernels: Option<String>,
    #[arg(long, default_value_t = 1)]
    pub seed: u64,
    /// Compare with the f64 CPU twin after the same steps; exit 3 beyond the tolerance.
    #[arg(long)]
    pub check: bool,
    /// Write the summary (and check) as JSON.
    #[arg(long)]
    pub json: Option<std::path::PathBuf>,
    /// Write the final state as a .conf scene (S = 1) with its .toml physics beside it.
    #[arg(long)]
    pub dump: Option<std::path::PathBuf>,
    #[arg(long)]
    pub adapter: Option<String>,
    /// Override the scene's collision response (none, freeze, elastic-rotation, elastic-projection).
    #[arg(long)]
    pub response: Option<Response>,
    /// Override gravity (speed change per step on vy; the assignment uses 0.005).
    #[arg(long)]
    pub gravity: Option<f64>,
    /// Turn the eating demo on.
    #[arg(long)]
    pub eating: bool,
    #[arg(long, default_value_t = 64)]
    pub workgroup: u32,
    #[arg(long, default_value = "checked")]
    pub shader_checks: ShaderChecks,
}

pub fn run(args: RunArgs) -> anyhow::Result<i32> {
    let mut scene = scene::load(&args.scene, args.seed)?;
    let mut physics = scene.physics;
    if let Some(r) = args.response {
        physics.response = r;
    }
    if let Some(g) = args.gravity {
        if !g.is_finite() {
            return Err(InputError(format!("--gravity {g} is not finite")).into());
        }
        physics.gravity = g;
    }
    if args.eating {
        physics.eating = true;
    }
    scene.set_physics(physics);
    let detection = match &args.kernels {
        None => KernelId::CollisionV3,
        Some(list) => {
            let ks = parse_kernel_list(list).map_err(InputError)?;
            match ks.as_slice() {
                [k] if k.family() == "collision" => *k,
                _ => return Err(InputError(format!("--kernels {list:?}: run takes one detection kernel (collision-v1, collision-v2 or collision-v3)")).into()),
            }
        }
    };
    let ctx = GpuContext::new(args.adapter.as_deref())?;
    let opts = SimOptions { detection, workgroup: args.workgroup, checks: args.shader_checks, ..SimOptions::default() };
    let mut simulation = Simulation::new(&ctx, &scene, opts)?;
    let kernels = simulation.kernels.clone();
    let t0 = std::time::Instant::now();
    let mut twin_check = None;
    let soa = if args.check {
        let (soa, check) = sim::run_checked(&ctx, &mut simulation, &scene, args.steps)?;
        twin_check = Some(check);
        soa
    } else {
        simulation.run(args.steps)?;
        simulation.state.read_soa(&ctx)?
    };
    let wall = t0.elapsed().as_secs_f64();
    let summary = sim::summarize(&soa, simulation.step);

    println!("scene      {} ({}), N = {}, seed {}", scene.name, scene.origin, scene.n_atoms(), scene.seed);
    println!("adapter    {} ({}, {})", ctx.record.name, ctx.record.backend, ctx.record.driver_info);
    println!("kernels    {}", kernels.iter().map(|k| k.name()).collect::<Vec<_>>().join(" -> "));
    println!("steps      {} in {:.3} s wall (including submission and readback{})", args.steps, wall, if args.check { ", one step per submission for the check" } else { "" });
    println!("checksum   {}", summary.checksum);
    println!("kinetic E  {:.9e}", summary.kinetic_energy);
    println!("momentum   [{:.6e}, {:.6e}, {:.6e}]", summary.momentum[0], summary.momentum[1], summary.momentum[2]);
    println!(
        "bbox       [{:.4}, {:.4}, {:.4}] .. [{:.4}, {:.4}, {:.4}]",
        summary.bbox_min[0], summary.bbox_min[1], summary.bbox_min[2], summary.bbox_max[0], summary.bbox_max[1], summary.bbox_max[2]
    );
    if summary.non_finite > 0 {
        println!("UNSTABLE   {} atoms have NaN or inf", summary.non_finite);
    }
    let mut failed = None;
    if let Some(c) = &twin_check {
        println!(
            "check      lockstep (twin restarted from the GPU state every step): max one-step deviation {:.3e} at step {}, tolerance {:.2e} -> {}",
            c.lockstep_max,
            c.lockstep_worst_step,
            c.lockstep_tolerance,
            if c.lockstep_ok { "AGREES" } else { "DISAGREES" }
        );
        println!(
            "check      free run (twin on its own from step 0): agrees within {:.2e}/step for {} of {} steps; final max |pos - twin| = {:.3e}{}",
            c.free_tolerance_per_step,
            c.free_agrees_until,
            c.steps,
            c.free_final.max_pos,
            if c.free_agrees_until < c.steps { " (a discrete event fell on another step in f32 than in f64; see ARCHITECTURE.md)" } else { "" }
        );
        if !c.lockstep_ok {
            failed = Some(format!("GPU step deviates from the CPU twin by {:.3e} (> {:.2e}) at step {}", c.lockstep_max, c.lockstep_tolerance, c.lockstep_worst_step));
        }
    }
    let check_json = serde_json::to_value(&twin_check)?;
    if let Some(path) = &args.json {
        let doc = serde_json::json!({
            "command_line": std::env::args().collect::<Vec<_>>(),
            "scene": { "name": scene.name, "origin": scene.origin, "n_atoms": scene.n_atoms(), "seed": scene.seed, "physics": scene.physics },
            "adapter": ctx.record,
            "wgpu_version": crate::WGPU_VERSION,
            "kernels": kernels.iter().map(|k| k.name()).collect::<Vec<_>>(),
            "steps": args.steps,
            "summary": summary,
            "check": check_json,
        });
        crate::io::write_atomic(path, serde_json::to_string_pretty(&doc)?.as_bytes())
            .with_context(|| format!("writing {}", path.display()))?;
    }
    if let Some(path) = &args.dump {
        let mut out = scene.clone();
        out.pos = soa.pos_aos();
        out.speed = soa.speed_aos();
        out.speeds_given = true;
        crate::io::write_atomic(path, out.to_conf_string().as_bytes()).with_context(|| format!("writing {}", path.display()))?;
        let sidecar = path.with_extension("toml");
        crate::io::write_atomic(&sidecar, out.physics_toml().as_bytes()).with_context(|| format!("writing {}", sidecar.display()))?;
        println!("dumped     {} (+ {})", path.display(), sidecar.display());
    }
    if let Some(msg) = failed {
        return Err(CheckFailed(msg).into());
    }
    Ok(0)
}
