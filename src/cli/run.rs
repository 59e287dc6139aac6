use std::io::Write;

use anyhow::Context;
use clap::Args;

use super::{CheckFailed, InputError};
use crate::bench::results::{self, EnergySample, RunDocument, RunEnergy, RunScene};
use crate::gpu::shader::ShaderChecks;
use crate::gpu::GpuContext;
use crate::kernels::{parse_kernel_list, KernelId};
use crate::scene::{self, Response};
use crate::sim::{self, SimOptions, Simulation, TwinCheck};

/// One line of the run's text to `out`: stdout, or stderr when the JSON goes to stdout.
macro_rules! say {
    ($out:expr, $($arg:tt)*) => {
        // A closed terminal must not fail a run whose results are already written.
        let _ = writeln!($out, $($arg)*);
    };
}

#[derive(Args, Debug)]
pub struct RunArgs {
    /// A builtin scene (default, bounce, collide, plan, huge), a .conf path, or a generator such as gas:n=4096.
    #[arg(default_value = "default")]
    pub scene: String,
    /// Steps to run (0 runs none and reports the initial state).
    #[arg(long, default_value_t = 100)]
    pub steps: u32,
    /// Detection kernel used by the collision response: collision-v1, collision-v2,
    /// collision-v3 or collision-grid; or `auto`: all pairs or the grid by N, density and range
    /// (the choice and its reason are printed and recorded).
    #[arg(long)]
    pub kernels: Option<String>,
    /// Seed of a generated scene's random placements and speeds.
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
    /// The adapter: an index that `atoms-bench list` prints, or a substring of its name or
    /// backend (vulkan, gl, ...). Default: the first native adapter.
    #[arg(long)]
    pub adapter: Option<String>,
    /// Override the scene's collision response (none, freeze, elastic-rotation, elastic-projection).
    #[arg(long)]
    pub response: Option<Response>,
    /// Override gravity (speed change per step on vy; the assignment uses 0.005).
    #[arg(long, allow_negative_numbers = true, value_parser = super::args::finite)]
    pub gravity: Option<f64>,
    /// Turn the eating demo on.
    #[arg(long)]
    pub eating: bool,
    /// Workgroup size of every kernel, 1 to 1024 (the adapter's own limit is checked too).
    #[arg(long, default_value_t = 64, value_parser = super::args::workgroup)]
    pub workgroup: u32,
    /// The runtime checks compiled into the shaders: checked (wgpu's bounds checks and loop
    /// bounding, the default), bounds-only, or unchecked (trusted modules, for the kernels whose
    /// indexing the contract tests cover; the others stay checked).
    #[arg(long, default_value = "checked")]
    pub shader_checks: ShaderChecks,
    /// Record the total energy every K steps (0: only at the start and the end); for an LJ
    /// scene also a thermo line (per-atom temperature, potential and total energy, pressure).
    #[arg(long, default_value_t = 0)]
    pub energy_every: u32,
    /// LJ force kernel: lj-v1, lj-v1-x2, lj-v2-native, lj-v2-cas, lj-cell or lj-verlet
    /// (`--kernels auto` chooses between all pairs and lj-cell instead) [default: lj-v1]. Only
    /// for a scene with Lennard-Jones forces.
    #[arg(long)]
    pub lj_kernel: Option<String>,
    /// Skin of lj-verlet's neighbour list, in length units: the list holds pairs within
    /// rc + skin and is rebuilt when an atom has moved more than skin / 2 [default: 0.3]. Only
    /// with lj-verlet.
    #[arg(long, allow_negative_numbers = true, value_parser = super::args::non_negative)]
    pub verlet_skin: Option<f64>,
    /// Run each velocity-Verlet step as the plan's kernels one by one. By default, where the
    /// plan is lj-kick, drift, F, lj-kick (velocity Verlet in a periodic box; walls add border
    /// and run unfused) with F lj-cell or lj-verlet, F also
    /// does the two half kicks and the drift of each atom between one step's forces and the
    /// next's: lj-cell's search after its forces, lj-verlet's check pass before them. Every
    /// step of a run call but one is then F alone; the call opens with lj-kick and drift and
    /// closes with lj-kick. The run document names the kernel in `fused_step`.
    #[arg(long)]
    pub unfused: bool,
    /// Contact scheme of the elastic response: sequential or jacobi.
    #[arg(long, default_value = "sequential")]
    pub contact_scheme: crate::sim::ContactScheme,
    /// Before the timed steps, calib-fma on a scratch state for at least this many seconds,
    /// so that the steps start at the GPU's loaded clock [default: 0.2 on a GPU adapter, 0 on a
    /// CPU one]
    #[arg(long, allow_negative_numbers = true, value_parser = super::args::non_negative)]
    pub warmup_s: Option<f64>,
    /// And on until its time per call has not improved by more than 2% for this many seconds
    /// (at most 5 s past --warmup-s) [default: 0.3 on a GPU adapter, 0 on a CPU one]
    #[arg(long, allow_negative_numbers = true, value_parser = super::args::non_negative)]
    pub warmup_settle_s: Option<f64>,
    /// Write a frame of the start, of every --every steps and of the end into this folder (frame_STEP.png).
    #[arg(long)]
    pub frames: Option<std::path::PathBuf>,
    /// Steps between frames of --frames and --preview.
    #[arg(long, default_value_t = 10)]
    pub every: u32,
    /// Write the same frames as one animated PNG (APNG).
    #[arg(long)]
    pub preview: Option<std::path::PathBuf>,
    #[command(flatten)]
    pub frame: super::render::FrameArgs,
}

pub fn run(args: RunArgs) -> anyhow::Result<i32> {
    for (flag, path) in [
        ("--json", &args.json),
        ("--dump", &args.dump),
        ("--preview", &args.preview),
    ] {
        let stdout = path.as_deref() == Some(std::path::Path::new("-"));
        if stdout && flag != "--json" {
            return Err(InputError(format!(
                "{flag} -: {flag} writes a file; only --json writes to stdout (-)"
            ))
            .into());
        }
        if let Some(p) = path.as_deref().filter(|_| !stdout) {
            crate::io::prepare_output(flag, p).map_err(InputError)?;
        }
    }
    if let Some(dir) = &args.frames {
        crate::io::prepare_output_dir("--frames", dir).map_err(InputError)?;
    }
    if let Some(p) = &args.preview {
        super::render::require_png("--preview", p)?;
    }
    let (ctx, scene, opts, auto_reason) = configure(&args)?;
    let mut simulation = Simulation::new(&ctx, &scene, opts)?;
    let (soa, doc) = execute(&args, &ctx, &scene, &mut simulation, auto_reason)?;
    // `--json -` sends the document to stdout and the lines for the reader to stderr.
    let json_to_stdout = args.json.as_deref() == Some(std::path::Path::new("-"));
    let mut text: Box<dyn Write> = if json_to_stdout {
        Box::new(std::io::stderr())
    } else {
        Box::new(std::io::stdout())
    };
    print_run(&mut *text, &doc);
    let failed = doc.check.as_ref().and_then(|c| print_check(&mut *text, c));
    if let Some(path) = &args.json {
        let json = serde_json::to_string_pretty(&doc)?;
        if json_to_stdout {
            println!("{json}");
        } else {
            crate::io::write_atomic(path, json.as_bytes())
                .with_context(|| format!("writing {}", path.display()))?;
            say!(text, "wrote      {} (the run document)", path.display());
        }
    }
    if let Some(path) = &args.dump {
        let mut out = scene.clone();
        out.pos = soa.pos_aos();
        out.speed = soa.speed_aos();
        out.speeds_given = true;
        crate::io::write_atomic(path, out.to_conf_string().as_bytes())
            .with_context(|| format!("writing {}", path.display()))?;
        let sidecar = path.with_extension("toml");
        crate::io::write_atomic(&sidecar, out.physics_toml().as_bytes())
            .with_context(|| format!("writing {}", sidecar.display()))?;
        say!(
            text,
            "wrote      {} (+ {}): the final state as a scene",
            path.display(),
            sidecar.display()
        );
    }
    if let Some(msg) = failed {
        return Err(CheckFailed(msg).into());
    }
    if let Some(step) = doc.unstable_at_step {
        return Err(CheckFailed(format!(
            "the run blew up at step {step} (see the UNSTABLE line); a smaller dt or another scene is needed"
        ))
        .into());
    }
    Ok(0)
}

/// The scene with the flags' overrides, the device, and the step's options; every flag is
/// validated before the device opens. The reason is `--kernels auto`'s choice.
fn configure(
    args: &RunArgs,
) -> anyhow::Result<(GpuContext, scene::Scene, SimOptions, Option<String>)> {
    let mut scene = scene::load(&args.scene, args.seed)?;
    let mut physics = scene.physics;
    if let Some(r) = args.response {
        physics.response = r;
    }
    if let Some(g) = args.gravity {
        physics.gravity = g;
    }
    if args.eating {
        physics.eating = true;
    }
    scene.set_physics(physics);
    let lj_name = args.lj_kernel.as_deref().unwrap_or(KernelId::LjV1.name());
    let named_lj_kernel = KernelId::from_name(lj_name)
        .filter(|k| k.is_lj_force())
        .ok_or_else(|| InputError(format!("--lj-kernel {lj_name:?}: expected lj-v1, lj-v1-x2, lj-v2-native, lj-v2-cas, lj-cell or lj-verlet")))?;
    refuse_inapplicable(args, &scene, named_lj_kernel)?;
    // Every flag is validated before the device opens: `None` here means `auto`.
    let fixed_detection = match args.kernels.as_deref() {
        None => Some(KernelId::CollisionV3),
        Some("auto") => None,
        Some(list) => {
            let ks = parse_kernel_list(list).map_err(InputError)?;
            match ks.as_slice() {
                [k] if k.is_detection() => Some(*k),
                _ => return Err(InputError(format!("--kernels {list:?}: run takes one detection kernel (collision-v1, collision-v2, collision-v3 or collision-grid) or auto")).into()),
            }
        }
    };
    let ctx = GpuContext::new(args.adapter.as_deref())?;
    ctx.check_workgroup("every kernel of the step", args.workgroup, 0)?;
    let (detection, lj_kernel, auto_reason) = match fixed_detection {
        Some(d) => (d, named_lj_kernel, None),
        None => {
            let (d, f, why) = sim::choose_auto(&scene, &ctx.record.device_type);
            (d, f, Some(why))
        }
    };
    let opts = SimOptions {
        detection,
        workgroup: args.workgroup,
        checks: args.shader_checks,
        lj_kernel,
        contact_scheme: args.contact_scheme,
        verlet_skin: args
            .verlet_skin
            .unwrap_or(crate::grid::verlet::DEFAULT_SKIN),
        fuse_steps: !args.unfused,
        // Nothing in a run reads the detected pairs.
        pair_list: false,
        ..SimOptions::default()
    };
    Ok((ctx, scene, opts, auto_reason))
}

/// Refuses a flag that would change nothing in this run, rather than ignoring it: an LJ kernel
/// on a scene without LJ forces (or beside `--kernels auto`, which chooses it), a Verlet skin
/// without lj-verlet, a detection kernel on a scene without a collision response.
fn refuse_inapplicable(
    args: &RunArgs,
    scene: &scene::Scene,
    lj_kernel: KernelId,
) -> Result<(), InputError> {
    let has_lj = scene.physics.lj.is_some();
    let auto = args.kernels.as_deref() == Some("auto");
    if let Some(k) = &args.lj_kernel {
        if !has_lj {
            return Err(InputError(format!(
                "--lj-kernel {k}: the scene {} has no Lennard-Jones forces ([lj] in its physics), so no LJ kernel runs",
                scene.name
            )));
        }
        if auto {
            return Err(InputError(format!(
                "--lj-kernel {k} with --kernels auto: auto chooses the LJ kernel itself; drop one of the two"
            )));
        }
    }
    if let Some(skin) = args.verlet_skin {
        if auto || lj_kernel != KernelId::LjVerlet || !has_lj {
            return Err(InputError(format!(
                "--verlet-skin {skin}: only lj-verlet keeps a neighbour list; add --lj-kernel lj-verlet on a scene with Lennard-Jones forces"
            )));
        }
    }
    if let Some(list) = args.kernels.as_deref().filter(|&l| l != "auto") {
        if scene.physics.response == Response::None {
            return Err(InputError(format!(
                "--kernels {list}: the scene {} has no collision response, so no detection kernel runs; set --response (freeze, elastic-rotation, elastic-projection) or drop --kernels",
                scene.name
            )));
        }
    }
    Ok(())
}

/// Runs the steps (with the twin check, the energy samples or the frames the flags ask for) and
/// records what they did: the final state and the run document.
fn execute(
    args: &RunArgs,
    ctx: &GpuContext,
    scene: &scene::Scene,
    simulation: &mut Simulation,
    auto_reason: Option<String>,
) -> anyhow::Result<(crate::gpu::SoaState, RunDocument)> {
    let kernels = simulation.kernels.clone();
    let (ke0, pe0) = simulation.energy()?;
    let mut energy_series = vec![(0u32, ke0, pe0)];
    // LAMMPS-style thermo lines at every energy sample of an LJ scene.
    let mut thermo = Vec::new();
    if args.energy_every > 0 {
        thermo.extend(sim::thermo(
            scene,
            &simulation.state.read_soa(ctx)?,
            ke0,
            pe0,
            0,
        ));
    }
    // The list's builds so far (Simulation::new and the energy call build it before any step).
    let builds_before = simulation.verlet_stats()?.map_or(0, |v| v.builds);
    // Last before the steps: an idle GPU drops its clock within a fraction of a second.
    let (min_s, settle_s) = super::args::clock_warmup(ctx, args.warmup_s, args.warmup_settle_s);
    let clock_warmup_s = crate::bench::timing::warm_clock(ctx, min_s, settle_s)?;
    let t0 = std::time::Instant::now();
    let (soa, twin_check, mut step_wall) = take_steps(
        args,
        ctx,
        scene,
        simulation,
        &mut energy_series,
        &mut thermo,
    )?;
    let wall = t0.elapsed().as_secs_f64();
    let summary = sim::summarize(&soa, simulation.step);
    let (ke1, pe1) = simulation.energy()?;
    let verlet = simulation.verlet_stats()?;
    let rebuilds = verlet.map(|v| v.builds.saturating_sub(builds_before));
    if energy_series.last().map(|e| e.0) != Some(args.steps) {
        energy_series.push((args.steps, ke1, pe1));
    }
    let e0 = ke0 + pe0;
    let energy = RunEnergy {
        series: energy_series
            .iter()
            .map(|&(step, kinetic, potential)| EnergySample {
                step,
                kinetic,
                potential,
                total: kinetic + potential,
            })
            .collect(),
        relative_drift: (ke1 + pe1 - e0) / e0.abs().max(f64::MIN_POSITIVE),
        max_relative_deviation: energy_series
            .iter()
            .map(|e| ((e.1 + e.2 - e0) / e0.abs().max(f64::MIN_POSITIVE)).abs())
            .fold(0.0, f64::max),
    };
    // A run that blew up is never a timing: its steps are replayed to name the first bad one.
    // The energy error relative to |KE| + |PE| at the start, as `first_unstable_step` takes it.
    let energy_scale = (ke0.abs() + pe0.abs()).max(f64::MIN_POSITIVE);
    let worst_error = energy_series
        .iter()
        .map(|e| (e.1 + e.2 - e0).abs() / energy_scale)
        .fold(0.0, f64::max);
    let blew_up = summary.non_finite > 0
        || (sim::conserves_energy(scene)
            && !(worst_error.is_finite() && worst_error <= crate::sim::thermo::BLOW_UP));
    let unstable_at = if blew_up {
        step_wall = None;
        sim::first_unstable_step(ctx, scene, simulation.opts.clone(), args.steps)?
            .or(Some(args.steps))
    } else {
        None
    };
    let doc = RunDocument {
        schema_version: results::SCHEMA_VERSION,
        kind: "run".into(),
        created_utc: Some(results::now_utc()),
        tool: results::tool(),
        host: results::host(),
        command_line: std::env::args().collect(),
        scene: RunScene {
            name: scene.name.clone(),
            origin: scene.origin.clone(),
            n_atoms: scene.n_atoms(),
            seed: scene.seed,
            physics: scene.physics,
        },
        adapter: ctx.record.clone(),
        wgpu_version: crate::WGPU_VERSION.into(),
        kernels: kernels.iter().map(|k| k.name().to_string()).collect(),
        auto_choice: auto_reason,
        steps: args.steps,
        status: match unstable_at {
            Some(_) => results::Status::Unstable,
            None => results::Status::Ok,
        },
        unstable_at_step: unstable_at,
        wall_s: step_wall.map(|w| w.0),
        host_s: step_wall.map(|w| w.1),
        wall_s_means: "from encoding the first batch of steps until the GPU is idle after the last, without readback; null when --check, --energy-every or frames add readbacks".into(),
        wall_total_s: wall,
        atom_steps_per_s: step_wall.map(|w| scene.n_atoms() as f64 * args.steps as f64 / w.0),
        steps_per_submit: simulation.opts.steps_per_submit,
        clock_warmup_s: Some(clock_warmup_s),
        fused_step: simulation
            .fused_force()
            .filter(|_| simulation.fused_steps > 0)
            .map(|k| k.name().to_string()),
        verlet: verlet.map(|stats| results::RunVerlet {
            skin: simulation.opts.verlet_skin,
            rebuilds_during_steps: rebuilds.unwrap_or(0),
            stats,
        }),
        summary,
        energy,
        check: twin_check,
        thermo,
    };
    Ok((soa, doc))
}

/// The steps themselves, with the readbacks the flags ask for: the final state, the twin check
/// (with --check) and, on the path without readbacks only, the wall time of the steps with the
/// host's part of it (until the last submission).
#[allow(clippy::type_complexity)]
fn take_steps(
    args: &RunArgs,
    ctx: &GpuContext,
    scene: &scene::Scene,
    simulation: &mut Simulation,
    energy_series: &mut Vec<(u32, f64, f64)>,
    thermo: &mut Vec<sim::Thermo>,
) -> anyhow::Result<(crate::gpu::SoaState, Option<TwinCheck>, Option<(f64, f64)>)> {
    // From encoding the first batch of steps until the GPU is idle after the last, on the plain
    // path only (the check, the energy samples and the frames add their own readbacks).
    let mut step_wall: Option<f64> = None;
    let mut host_s: Option<f64> = None;
    let t0 = std::time::Instant::now();
    let mut twin_check = None;
    let soa = if args.check {
        let (soa, check) = sim::run_checked_sampling(
            ctx,
            simulation,
            scene,
            args.steps,
            args.energy_every,
            &mut |sim, done| {
                let (ke, pe) = sim.energy()?;
                energy_series.push((done, ke, pe));
                if scene.physics.lj.is_some() {
                    let soa = sim.state.read_soa(ctx)?;
                    thermo.extend(crate::sim::thermo(scene, &soa, ke, pe, done));
                }
                Ok(())
            },
        )?;
        twin_check = Some(check);
        soa
    } else {
        if args.energy_every > 0 {
            let mut done = 0;
            while done < args.steps {
                let k = args.energy_every.min(args.steps - done);
                simulation.run(k)?;
                done += k;
                let (ke, pe) = simulation.energy()?;
                energy_series.push((done, ke, pe));
                if scene.physics.lj.is_some() {
                    let soa = simulation.state.read_soa(ctx)?;
                    thermo.extend(sim::thermo(scene, &soa, ke, pe, done));
                }
            }
        } else if args.frames.is_some() || args.preview.is_some() {
            super::render::run_with_frames(
                ctx,
                simulation,
                scene,
                args.steps,
                args.every,
                args.frames.as_deref(),
                args.preview.as_deref(),
                &args.frame,
            )?;
        } else {
            simulation.run(args.steps)?;
            host_s = Some(t0.elapsed().as_secs_f64());
            ctx.device
                .poll(wgpu::PollType::wait_indefinitely())
                .map_err(|e| {
                    anyhow::anyhow!("waiting for the GPU after {} steps: {e}", args.steps)
                })?;
            step_wall = Some(t0.elapsed().as_secs_f64());
        }
        simulation.state.read_soa(ctx)?
    };
    Ok((soa, twin_check, step_wall.zip(host_s)))
}

/// The run's lines for the terminal, from its document.
fn print_run(out: &mut dyn Write, doc: &RunDocument) {
    let (scene, summary) = (&doc.scene, &doc.summary);
    say!(
        out,
        "scene      {} ({}), N = {}, seed {}",
        scene.name,
        scene.origin,
        scene.n_atoms,
        scene.seed
    );
    say!(
        out,
        "adapter    {} ({}, {})",
        doc.adapter.name,
        doc.adapter.backend,
        doc.adapter.driver_info
    );
    say!(out, "kernels    {}", doc.kernels.join(" -> "));
    if let Some(why) = &doc.auto_choice {
        say!(out, "auto       {why}");
    }
    say!(
        out,
        "steps      {} in {:.3} s wall (including submission and readback{})",
        doc.steps,
        doc.wall_total_s,
        if doc.check.is_some() {
            ", one step per submission for the check"
        } else {
            ""
        }
    );
    if let Some(v) = &doc.verlet {
        let (r, st) = (v.rebuilds_during_steps, &v.stats);
        say!(
            out,
            "verlet     skin {}: {r} rebuilds in {} steps (one per {:.1} steps; {} builds in all), at most {} neighbours of {} slots, {} atoms in a cell of {} slots",
            v.skin,
            doc.steps,
            doc.steps as f64 / r.max(1) as f64,
            st.builds,
            st.max_neighbours,
            crate::grid::verlet::NBR_CAPACITY,
            st.max_cell_atoms,
            st.cell_capacity
        );
    }
    if let Some(k) = &doc.fused_step {
        say!(out, "fused      {k} also ends each step and starts the next (one pass a step; --unfused runs the plan's kernels)");
    }
    if let Some(w) = doc.clock_warmup_s.filter(|&w| w > 0.0) {
        say!(
            out,
            "warm-up    {w:.2} s of calib-fma before the steps (the GPU's loaded clock)"
        );
    }
    if let Some(w) = doc.wall_s {
        say!(
            out,
            "throughput {:.3e} atom-steps/s ({} atoms x {} steps in {:.3} s, encoding to GPU idle, {} steps per submission)",
            scene.n_atoms as f64 * doc.steps as f64 / w,
            scene.n_atoms,
            doc.steps,
            w,
            doc.steps_per_submit
        );
    }
    if doc.wall_s.is_none() && doc.steps > 0 {
        let why = if doc.unstable_at_step.is_some() {
            "the run blew up"
        } else if doc.check.is_some() {
            "--check runs one step per submission and reads each back"
        } else {
            "--energy-every or the frames read the state back between steps"
        };
        say!(
            out,
            "throughput not measured: {why}; run without --check, --energy-every, --frames and --preview for a timing"
        );
    }
    if let (Some(w), Some(h)) = (doc.wall_s, doc.host_s) {
        say!(
            out,
            "host       {:.1} us a step to encode and submit ({:.0}% of the wall time: {})",
            1e6 * h / doc.steps.max(1) as f64,
            100.0 * h / w,
            if h > 0.9 * w {
                "the GPU waited for the host"
            } else {
                "the host ran ahead of the GPU"
            }
        );
    }
    say!(out, "checksum   {}", summary.checksum);
    say!(
        out,
        "kinetic E  {:.9e} (|v|^2 / 2 with unit masses, summed in f64 on the host from the read-back speeds; the energy line's sums are the GPU's)",
        summary.kinetic_energy
    );
    say!(
        out,
        "momentum   [{:.6e}, {:.6e}, {:.6e}]",
        summary.momentum[0],
        summary.momentum[1],
        summary.momentum[2]
    );
    say!(
        out,
        "bbox       [{:.4}, {:.4}, {:.4}] .. [{:.4}, {:.4}, {:.4}]",
        summary.bbox_min[0],
        summary.bbox_min[1],
        summary.bbox_min[2],
        summary.bbox_max[0],
        summary.bbox_max[1],
        summary.bbox_max[2]
    );
    let max_dev = doc.energy.max_relative_deviation;
    if let Some(step) = doc.unstable_at_step {
        say!(
            out,
            "UNSTABLE   from step {step}: {} atoms not finite at the end, largest |dE/E| {max_dev:.3e} (limit {}); not timed",
            summary.non_finite,
            crate::sim::thermo::BLOW_UP
        );
    }
    let series = &doc.energy.series;
    if let (Some(a), Some(b)) = (series.first(), series.last()) {
        say!(
            out,
            "energy     kinetic {:.9e} -> {:.9e}, potential {:.9e} -> {:.9e}, total {:.9e} -> {:.9e} (relative drift {:+.3e}, largest |dE/E| over {} samples {max_dev:.3e}; GPU per-workgroup sums added in f64)",
            a.kinetic, b.kinetic, a.potential, b.potential, a.total, b.total,
            doc.energy.relative_drift,
            series.len()
        );
    }
    if !doc.thermo.is_empty() {
        say!(out, "thermo     per atom, reduced units (T from 3N-3 degrees of freedom; pressure from the virial, in f64 from the GPU's positions):");
        say!(
            out,
            "{:>10} {:>12} {:>12} {:>12} {:>12}",
            "Step",
            "Temp",
            "E_pair",
            "TotEng",
            "Press"
        );
        for t in &doc.thermo {
            say!(
                out,
                "{:>10} {:>12.7} {:>12.7} {:>12.7} {:>12.7}",
                t.step,
                t.temp,
                t.e_pair,
                t.tot_eng,
                t.press
            );
        }
    }
}

/// The twin check's lines; the failure, if the GPU's step deviates beyond the tolerance.
fn print_check(out: &mut dyn Write, c: &TwinCheck) -> Option<String> {
    let mut failed = None;
    say!(
            out,
            "check      lockstep (twin restarted from the GPU state every step): max one-step deviation {:.3e} at step {}, tolerance {:.2e} -> {}",
            c.lockstep_max,
            c.lockstep_worst_step,
            c.lockstep_tolerance,
            if c.lockstep_ok { "AGREES" } else { "DISAGREES" }
        );
    if c.lockstep_edge_events > 0 {
        say!(
            out,
                "check      ties: the twin met {} events on a threshold within f32 rounding (a pair on the cutoff, a contact at 2r, a wall band's edge) and evaluated each step both ways; {} atom-steps matched the GPU only the other way, which is a tie, not a failure",
                c.lockstep_edge_events, c.lockstep_ties
            );
    }
    say!(
            out,
            "check      free run (twin on its own from step 0): agrees within {:.2e}/step for {} of {} steps; final max |pos - twin| = {:.3e}{}",
            c.free_tolerance_per_step,
            c.free_agrees_until,
            c.steps,
            c.free_final.max_pos,
            if c.free_agrees_until < c.steps { " (a discrete event fell on another step in f32 than in f64; see ARCHITECTURE.md)" } else { "" }
        );
    if !c.lockstep_ok {
        failed = Some(format!(
            "GPU step deviates from the CPU twin by {:.3e} (> {:.2e}) at step {}",
            c.lockstep_max, c.lockstep_tolerance, c.lockstep_worst_step
        ));
    }
    failed
}
