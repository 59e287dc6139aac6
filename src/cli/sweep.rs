use std::path::PathBuf;

use anyhow::Context;
use clap::Args;

use super::{args, InputError};
use crate::bench::results::{Document, Status};
use crate::bench::sweep::{self, PointSpec, SweepConfig};
use crate::bench::timing::TimingSettings;
use crate::gpu::shader::ShaderChecks;
use crate::gpu::GpuContext;
use crate::kernels::pipelines::Pipelines;
use crate::kernels::{parse_kernel_list, Family, KernelId, Twin};

#[derive(Args, Debug)]
pub struct SweepArgs {
    /// Kernels to sweep; `collision-v1,v2,v3` continues the family for a bare vK.
    #[arg(long, default_value = "collision-v1,v2,v3")]
    pub kernels: String,
    /// Atom counts: a list (`1k,4k,16k`, k = 1024) or a power-of-two range (`2^10..2^20`).
    #[arg(long, default_value = "2^8..2^12")]
    pub atoms: String,
    /// Scene generator whose size follows --atoms (gas, fcc, lj-liquid), or a fixed scene with
    /// `--atoms scene`. The default is a gas snapshot with overlapping pairs, so that detection
    /// kernels have pairs to find and the pair-set check is not vacuous.
    #[arg(long, default_value = "gas:layout=random")]
    pub scene: String,
    /// Workgroup (tile) sizes, a comma-separated list of 1 to 1024 (the adapter's own limit
    /// is checked before anything runs).
    #[arg(long, default_value = "64", value_delimiter = ',', value_parser = args::workgroup)]
    pub workgroup: Vec<u32>,
    /// Shader-check modes, a list: checked (wgpu's default: bounds checks and loop bounding),
    /// bounds-only (bounds checks, no loop bounding), unchecked (neither). The trusted modes
    /// apply to the detection and LJ force kernels; the rest run checked only.
    #[arg(long, default_value = "checked")]
    pub shader_checks: String,
    /// The results document, rewritten after every point; its folder is created. A lock file
    /// beside it (`F.lock`) keeps a second sweep from writing the same file.
    #[arg(long, default_value = "out/sweep.json")]
    pub out: PathBuf,
    /// Continue an interrupted sweep in --out: finished points are kept, the rest run.
    #[arg(long)]
    pub resume: bool,
    /// Seed of the generated scenes' random placements and speeds.
    #[arg(long, default_value_t = 1)]
    pub seed: u64,
    /// Untimed calls before sampling.
    #[arg(long, default_value_t = 3)]
    pub warmup: u32,
    /// Then untimed calls until this many seconds have passed, so that a GPU idle between
    /// points is back at its loaded clock [default: 0.2 on a GPU adapter, 0 on a CPU one]
    #[arg(long, allow_negative_numbers = true, value_parser = args::non_negative)]
    pub warmup_s: Option<f64>,
    /// And on until the time per warm-up call has not improved by more than 2% for this many
    /// seconds (a clock that steps up under load), at most 5 s past --warmup-s [default: 0.3
    /// on a GPU adapter, 0 on a CPU one]
    #[arg(long, allow_negative_numbers = true, value_parser = args::non_negative)]
    pub warmup_settle_s: Option<f64>,
    /// Samples taken before the noise test may stop a point (at least 1).
    #[arg(long, default_value_t = 10, value_parser = args::at_least_one)]
    pub min_samples: u32,
    /// Samples after which a point stops whatever its noise (at least 1).
    #[arg(long, default_value_t = 2000, value_parser = args::at_least_one)]
    pub max_samples: u32,
    /// Stop sampling once the relative noise of the median is below this (a fraction > 0).
    #[arg(long, default_value_t = 0.005, allow_negative_numbers = true, value_parser = args::fraction)]
    pub target_noise: f64,
    /// Time budget per point, in seconds (> 0).
    #[arg(long, default_value_t = 2.0, allow_negative_numbers = true, value_parser = args::positive)]
    pub budget_s: f64,
    /// Check per-atom kernels on at most this many atoms; pair sets use the all-pairs twin up to
    /// this N and the exhaustive grid twin above.
    #[arg(long, default_value_t = 8192)]
    pub check_cap: u64,
    /// Skip sizes predicted to take longer than this per call, in seconds (> 0).
    #[arg(long, default_value_t = 2.0, allow_negative_numbers = true, value_parser = args::positive)]
    pub max_call_s: f64,
    /// Time with the host clock even when the adapter has timestamps.
    #[arg(long)]
    pub wall_clock: bool,
    /// The cells of collision-grid and lj-cell are at least (V / (N · this))^(1/3) wide as well
    /// as the interaction range: at most this many cells per atom (fewer, wider cells cost the
    /// binning and the scan less and the search more; lj-verlet's list keeps 8) [default: 1 on
    /// a GPU adapter, 8 on a CPU one]
    #[arg(long, allow_negative_numbers = true, value_parser = args::positive)]
    pub cells_per_atom: Option<f64>,
    /// The adapter: an index that `atoms-bench list` prints, or a substring of its name or
    /// backend (vulkan, gl, ...). Default: the first native adapter.
    #[arg(long)]
    pub adapter: Option<String>,
    /// Write sanity frames (PNG) of each scene's input and of each point's final state here.
    #[arg(long)]
    pub frames: Option<PathBuf>,
    /// Responses timed together with each detection kernel: none (detection alone), freeze,
    /// elastic-rotation, elastic-projection; a list sweeps them.
    #[arg(long, default_value = "none")]
    pub response: String,
}

/// Parses `1k,4k,16k`, `1000,2000`, `2^10..2^20` (every power of two) or `2^10..2^20:2` (every
/// other power).
pub fn parse_atoms(s: &str) -> Result<Vec<u64>, String> {
    let one = |t: &str| -> Result<u64, String> {
        let t = t.trim();
        let v = if let Some(e) = t.strip_prefix("2^") {
            let e: u32 = e.parse().map_err(|_| format!("bad exponent in {t:?}"))?;
            if e > 63 {
                return Err(format!("{t:?} is too large"));
            }
            1u64 << e
        } else if let Some(k) = t.strip_suffix(['k', 'K']) {
            k.parse::<u64>()
                .map_err(|_| format!("bad atom count {t:?}"))?
                * 1024
        } else if let Some(m) = t.strip_suffix(['m', 'M']) {
            m.parse::<u64>()
                .map_err(|_| format!("bad atom count {t:?}"))?
                << 20
        } else {
            t.parse()
                .map_err(|_| format!("bad atom count {t:?}: expected e.g. 4096, 4k, 1M or 2^12"))?
        };
        if v == 0 {
            return Err("an atom count must be at least 1".into());
        }
        if v > args::MAX_ATOMS {
            return Err(format!(
                "{t} = {v} atoms is more than {} (2^30), the most that u32 indices over three \
                 coordinate blocks can address",
                args::MAX_ATOMS
            ));
        }
        Ok(v)
    };
    if let Some((a, b)) = s.split_once("..") {
        let (b, stride) = match b.split_once(':') {
            Some((b, st)) => (
                b,
                st.parse::<u32>()
                    .map_err(|_| format!("bad stride in {s:?}"))?
                    .max(1),
            ),
            None => (b, 1),
        };
        let (lo, hi) = (one(a)?, one(b)?);
        if !lo.is_power_of_two() || !hi.is_power_of_two() || lo > hi {
            return Err(format!(
                "range {s:?}: expected powers of two lo..hi with lo <= hi, e.g. 2^10..2^20"
            ));
        }
        let mut out = Vec::new();
        let mut e = lo.trailing_zeros();
        while e <= hi.trailing_zeros() {
            out.push(1u64 << e);
            e += stride;
        }
        return Ok(out);
    }
    s.split(',').map(one).collect()
}

fn parse_list<T: std::str::FromStr<Err = E>, E: std::fmt::Display>(
    flag: &str,
    s: &str,
) -> Result<Vec<T>, InputError> {
    s.split(',')
        .map(|t| {
            t.trim()
                .parse::<T>()
                .map_err(|e| InputError(format!("--{flag} {s:?}: {e}")))
        })
        .collect()
}

pub fn sweep(args: SweepArgs) -> anyhow::Result<i32> {
    let cfg = config(&args)?;
    let specs = sweep::expand(&cfg)?;
    crate::io::prepare_output("--out", &args.out).map_err(InputError)?;
    let _lock = crate::io::OutputLock::acquire(&args.out).map_err(InputError)?;
    let ctx = GpuContext::new(args.adapter.as_deref())?;
    let mut cfg = cfg;
    (cfg.timing.warmup_s, cfg.timing.warmup_settle_s) =
        args::clock_warmup(&ctx, args.warmup_s, args.warmup_settle_s);
    cfg.cells_per_atom = args
        .cells_per_atom
        .unwrap_or_else(|| crate::grid::default_cells_per_atom(&ctx.record.device_type));
    // Every point must fit the adapter before the first one runs: a limit found at the last
    // point would waste the whole sweep.
    check_fits(&ctx, &specs)?;
    let mut doc = open_document(&args, &ctx, &cfg)?;
    eprintln!(
        "sweep: {} points on {} ({}), timing by {}, results in {}",
        specs.len(),
        ctx.record.name,
        ctx.record.backend,
        if ctx.caps.timestamps && !cfg.wall_clock {
            "GPU timestamps"
        } else {
            "wall clock"
        },
        args.out.display()
    );
    eprintln!("sweep: interrupted? the same command with --resume measures only what is missing");
    // Off a terminal the bar draws nothing: a line per finished point instead.
    let lines = !std::io::IsTerminal::is_terminal(&std::io::stderr());
    let bar = indicatif::ProgressBar::new(specs.len() as u64);
    bar.set_style(
        indicatif::ProgressStyle::with_template(
            "{elapsed_precise} [{bar:30}] {pos}/{len} ETA {eta} {msg}",
        )
        .unwrap_or_else(|_| indicatif::ProgressStyle::default_bar()),
    );
    let mut pipelines = Pipelines::new();
    let mut twins = sweep::TwinCache::new();
    let mut frames = frame_sink(&args)?;
    let mut ran = 0;
    for spec in &specs {
        let id = spec.id();
        bar.set_message(id.clone());
        if doc
            .points
            .iter()
            .any(|p| p.id == id && p.status != Status::Failed)
        {
            bar.inc(1);
            continue;
        }
        if let Some(why) = ctx.lost_reason() {
            // Nothing more can run on this device: the point is recorded as failed, and the
            // document stays a valid record of what was measured.
            doc.points.retain(|p| p.id != id);
            doc.points.push(sweep::failed_point(
                &cfg,
                spec,
                format!("device lost before this point: {why}"),
            ));
            doc.save(&args.out)
                .with_context(|| format!("saving {}", args.out.display()))?;
            bar.inc(1);
            continue;
        }
        doc.points.retain(|p| p.id != id);
        let predicted = predict_from_done(&doc, spec);
        let point = sweep::run_point(
            &ctx,
            &cfg,
            spec,
            &mut pipelines,
            &mut twins,
            frames.as_mut(),
            predicted,
        );
        // A point during which the device was lost measured nothing trustworthy.
        let point = match ctx.lost_reason() {
            Some(why) => {
                sweep::failed_point(&cfg, spec, format!("device lost during this point: {why}"))
            }
            None => point,
        };
        if !point.status.is_timed() {
            bar.println(format!(
                "{id}: {:?}: {}",
                point.status,
                point.reason.clone().unwrap_or_default()
            ));
        }
        if lines {
            let t = point.timing.as_ref().map_or(String::new(), |t| {
                format!(
                    ", median {:.4e} ns over {} samples",
                    t.median_ns, t.n_samples
                )
            });
            eprintln!(
                "[{}/{}] {id}: {}{t}",
                bar.position() + 1,
                specs.len(),
                point.status
            );
        }
        doc.points.push(point);
        sweep::update_ceilings(&mut doc);
        doc.save(&args.out)
            .with_context(|| format!("saving {}", args.out.display()))?;
        bar.inc(1);
        ran += 1;
        if crate::fault::active() == Some(crate::fault::Fault::LoseDeviceAfter(ran)) {
            ctx.lose_device(&format!("{}=lose-device-after={ran}", crate::fault::ENV));
        }
    }
    bar.finish_and_clear();
    println!("{}", super::table::markdown_table(&doc));
    print!("{}", super::table::conclusions(&doc));
    if let Some(why) = ctx.lost_reason() {
        return Err(anyhow::anyhow!(
            "the device was lost ({why}); the points after it are marked failed in {}; rerun with --resume to measure them",
            args.out.display()
        ));
    }
    let bad = doc
        .points
        .iter()
        .filter(|p| matches!(p.status, Status::Failed | Status::Unstable))
        .count();
    if bad > 0 {
        eprintln!(
            "{bad} point(s) failed or were unstable; see the table and {}",
            args.out.display()
        );
        return Ok(3);
    }
    Ok(0)
}

/// The sweep's configuration from its flags, every one checked before the device opens.
fn config(args: &SweepArgs) -> anyhow::Result<SweepConfig> {
    // `auto` adds a point per size whose kernel (all pairs or grid) the runner chooses.
    let auto = args.kernels.split(',').any(|k| k.trim() == "auto");
    let rest: Vec<&str> = args
        .kernels
        .split(',')
        .filter(|k| k.trim() != "auto")
        .collect();
    let kernels = if rest.is_empty() {
        Vec::new()
    } else {
        parse_kernel_list(&rest.join(",")).map_err(InputError)?
    };
    if let Some(k) = kernels.iter().find(|k| k.is_verlet()) {
        return Err(InputError(format!(
            "--kernels: sweep does not time {}: its cost depends on how often the list is rebuilt, \
             which only a trajectory shows; time whole steps with \
             `atoms-bench run lj-liquid:n=N --lj-kernel {} --json FILE` (the rebuild count is recorded)",
            k.name(),
            k.name()
        ))
        .into());
    }
    refuse_unsweepable(&kernels)?;
    if let Some(size) = crate::scene::size_key(&args.scene).filter(|_| args.atoms != "scene") {
        return Err(InputError(format!(
            "--scene {} sets its own size ({size}), and --atoms {} sizes the sweep: drop {size} \
             from the scene to sweep it at --atoms, or pass --atoms scene to run it at its own size",
            args.scene, args.atoms
        ))
        .into());
    }
    let atoms = if args.atoms == "scene" {
        Vec::new()
    } else {
        parse_atoms(&args.atoms).map_err(|e| InputError(format!("--atoms: {e}")))?
    };
    let workgroups = args.workgroup.clone();
    let checks: Vec<ShaderChecks> = parse_list("shader-checks", &args.shader_checks)?;
    refuse_checked_only(&kernels, &checks, &args.shader_checks)?;
    if args.max_samples < args.min_samples {
        return Err(InputError(format!(
            "--max-samples {} is below --min-samples {}",
            args.max_samples, args.min_samples
        ))
        .into());
    }
    Ok(SweepConfig {
        kernels,
        atoms,
        scene: args.scene.clone(),
        workgroups,
        checks,
        seed: args.seed,
        timing: TimingSettings {
            warmup: args.warmup,
            // Resolved against the adapter in `sweep`.
            warmup_s: args.warmup_s.unwrap_or(0.0),
            warmup_settle_s: args.warmup_settle_s.unwrap_or(0.0),
            min_samples: args.min_samples,
            max_samples: args.max_samples,
            target_rel_noise: args.target_noise,
            budget_s: args.budget_s,
        },
        check_cap: args.check_cap,
        // Resolved against the adapter in `sweep`.
        cells_per_atom: args
            .cells_per_atom
            .unwrap_or(crate::grid::MAX_CELLS_PER_ATOM),
        wall_clock: args.wall_clock,
        max_call_s: args.max_call_s,
        out: args.out.clone(),
        resume: args.resume,
        command_line: std::env::args().collect(),
        responses: parse_list("response", &args.response)?,
        auto,
    })
}

/// Kernels that allow no trusted module run checked whatever the list says; a list of trusted
/// modes alone would leave them without a single point, so it is refused, not run without them.
fn refuse_checked_only(
    kernels: &[KernelId],
    checks: &[ShaderChecks],
    list: &str,
) -> anyhow::Result<()> {
    if checks.iter().any(|c| !c.is_trusted()) {
        return Ok(());
    }
    let checked_only: Vec<&str> = kernels
        .iter()
        .filter(|k| k.family() != Family::Calibration && !k.allows_unchecked())
        .map(|k| k.name())
        .collect();
    if checked_only.is_empty() {
        return Ok(());
    }
    Err(InputError(format!(
        "--shader-checks {list}: {} run only as checked modules, so none of their points would \
         run; add checked to the list (--shader-checks checked,{list}) or leave them out of \
         --kernels",
        checked_only.join(", ")
    ))
    .into())
}

/// Kernels the sweep cannot check on their own: refused here, not failed point by point.
fn refuse_unsweepable(kernels: &[KernelId]) -> anyhow::Result<()> {
    for k in kernels {
        let why = match k.facts().twin {
            Twin::ContactSelect => Some(
                "it is one round of the sequential contact scheme, which runs inside the elastic \
                 responses: time them with `--kernels collision-v3 --response elastic-rotation`"
                    .to_string(),
            ),
            Twin::Elastic(_) => Some(format!(
                "it is a collision response, which needs a detection before it: time it with \
                 `--kernels collision-v3 --response {}`",
                k.name()
            )),
            Twin::NoStateChange if k.family() != Family::Calibration => Some(
                "it changes no state that a twin could check; `atoms-bench run --energy-every K` \
                 uses it"
                    .to_string(),
            ),
            _ => None,
        };
        if let Some(why) = why {
            let msg = format!("--kernels: sweep does not time {} alone: {why}", k.name());
            return Err(InputError(msg).into());
        }
    }
    Ok(())
}

/// Every point's workgroup and atom count against the adapter's limits.
fn check_fits(ctx: &GpuContext, specs: &[PointSpec]) -> anyhow::Result<()> {
    for spec in specs {
        ctx.check_workgroup(&spec.kernel_name(), spec.workgroup, 0)?;
        if let Some(n) = spec.n_atoms {
            crate::gpu::check_atoms_fit(ctx, n, spec.needs_mesh(), spec.needs_contact_lists())
                .map_err(|e| match e {
                    crate::gpu::GpuError::Limit {
                        what,
                        limit,
                        needed,
                        available,
                    } => crate::gpu::GpuError::Limit {
                        what: format!("sweep point {}: {what}", spec.id()),
                        limit,
                        needed,
                        available,
                    },
                    other => other,
                })?;
        }
    }
    Ok(())
}

/// The document the points go into: the one being resumed (same adapter and timing settings),
/// or a new one.
fn open_document(
    args: &SweepArgs,
    ctx: &GpuContext,
    cfg: &SweepConfig,
) -> anyhow::Result<Document> {
    Ok(if args.resume && args.out.exists() {
        let d = Document::load(&args.out)?;
        if d.adapter.name != ctx.record.name || d.adapter.backend != ctx.record.backend {
            return Err(InputError(format!(
                "--resume: {} was measured on {} ({}), this run would use {} ({}); pick that adapter or another --out",
                args.out.display(),
                d.adapter.name,
                d.adapter.backend,
                ctx.record.name,
                ctx.record.backend
            ))
            .into());
        }
        let axes = |line: &[String]| -> Vec<String> {
            // The command without the program, --resume, and the output it names.
            let mut out = Vec::new();
            let mut it = line.iter().skip(1);
            while let Some(a) = it.next() {
                match a.as_str() {
                    "--resume" => {}
                    "--out" => {
                        it.next();
                    }
                    a if a.starts_with("--out=") => {}
                    _ => out.push(a.to_string()),
                }
            }
            out
        };
        let now: Vec<String> = std::env::args().collect();
        if axes(&d.command_line) != axes(&now) {
            return Err(InputError(format!(
                "--resume: {} was made by `{}`; --resume goes on with the same arguments (other axes would make a document that no command line describes): use those, or another --out",
                args.out.display(),
                d.command_line.join(" ")
            ))
            .into());
        }
        if d.settings.timing != cfg.timing || d.settings.wall_clock != cfg.wall_clock {
            return Err(InputError(format!("--resume: {} was measured with other timing settings; use the same flags or another --out", args.out.display())).into());
        }
        d
    } else {
        if args.out.exists() && !args.resume {
            eprintln!(
                "note: replacing {} (use --resume to continue it)",
                args.out.display()
            );
        }
        sweep::new_document(ctx, cfg)
    })
}

/// The sink of `--frames`: a renderer on its own device, so that a lost render device cannot
/// end the sweep.
fn frame_sink(args: &SweepArgs) -> anyhow::Result<Option<sweep::FrameSink>> {
    Ok(match &args.frames {
        Some(dir) => {
            std::fs::create_dir_all(dir).with_context(|| format!("creating {}", dir.display()))?;
            let render_ctx = GpuContext::new(args.adapter.as_deref())?;
            let renderer = crate::render::Renderer::new(&render_ctx, 480, 360)
                .map_err(|e| anyhow::anyhow!("renderer: {e}"))?;
            Some(sweep::FrameSink {
                ctx: render_ctx,
                renderer,
                dir: dir.clone(),
                seen: Default::default(),
            })
        }
        None => None,
    })
}

/// A time per call predicted from the largest finished smaller size of the same variant.
fn predict_from_done(doc: &Document, spec: &PointSpec) -> Option<f64> {
    let prefix = format!(
        "{}/",
        if spec.auto {
            "auto".to_string()
        } else {
            spec.kernel_name()
        }
    );
    let suffix = format!("/wg={}/{}", spec.workgroup, spec.checks);
    spec.n_atoms.and_then(|n| {
        doc.points
            .iter()
            .filter(|p| {
                p.id.starts_with(&prefix)
                    && p.id.ends_with(&suffix)
                    && p.status.is_timed()
                    && p.n_atoms < n
            })
            .max_by_key(|p| p.n_atoms)
            .and_then(|p| sweep::predict(p, spec.kernel, n))
    })
}

#[cfg(test)]
mod tests {
    use super::parse_atoms;

    #[test]
    fn atom_axes_parse() {
        assert_eq!(parse_atoms("1k,4k,16k").unwrap(), vec![1024, 4096, 16384]);
        assert_eq!(parse_atoms("2^10..2^12").unwrap(), vec![1024, 2048, 4096]);
        assert_eq!(
            parse_atoms("2^10..2^14:2").unwrap(),
            vec![1024, 4096, 16384]
        );
        assert_eq!(parse_atoms("1000,1M").unwrap(), vec![1000, 1 << 20]);
        assert!(parse_atoms("0").is_err());
        assert!(parse_atoms("2^12..2^10").is_err());
        assert!(parse_atoms("abc").unwrap_err().contains("abc"));
    }
}
