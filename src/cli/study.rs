//! `atoms-bench study NAME`: runs one stability study (or all four) at its standard size and
//! writes its study document (format: `src/bench/study.rs`).

use std::path::PathBuf;

use anyhow::Context;
use clap::Args;

use super::InputError;
use crate::bench::study::{self, StudyDocument, StudyName};
use crate::gpu::GpuContext;

#[derive(Args, Debug)]
pub struct StudyArgs {
    /// The study: singularity, tunnelling, clusters, sticking (elastic collisions), all (those
    /// four), or lj-stability, lj-attraction (Lennard-Jones).
    pub name: String,
    /// Atoms of the LJ studies (lj-stability: the liquid; lj-attraction: the gas), at least 2.
    #[arg(long, value_parser = clap::value_parser!(u64).range(2..=1 << 22))]
    pub atoms: Option<u64>,
    /// Output file (default out/study-NAME.json). With `all`, a directory that gets one
    /// study-NAME.json per study (default out).
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// The adapter: an index that `atoms-bench list` prints, or a substring of its name or
    /// backend (vulkan, gl, ...). Default: the first native adapter.
    #[arg(long)]
    pub adapter: Option<String>,
    /// Seed of the studies' random placements and speeds.
    #[arg(long, default_value_t = 1)]
    pub seed: u64,
}

/// Every study name `study` takes, for its help and its errors.
const NAMES: &str =
    "singularity, tunnelling, clusters, sticking, all (those four), lj-stability or lj-attraction";

pub fn study(args: StudyArgs) -> anyhow::Result<i32> {
    let (names, targets): (Vec<StudyName>, Vec<PathBuf>) = if args.name == "all" {
        let dir = args.out.clone().unwrap_or_else(|| PathBuf::from("out"));
        if dir.extension().is_some_and(|e| e == "json") {
            return Err(InputError(format!(
                "--out {}: `study all` writes one file per study; give a directory",
                dir.display()
            ))
            .into());
        }
        StudyName::ALL
            .iter()
            .map(|n| (*n, dir.join(format!("study-{n}.json"))))
            .unzip()
    } else {
        let name: StudyName = args
            .name
            .parse()
            .map_err(|_| InputError(format!("unknown study {:?}: expected {NAMES}", args.name)))?;
        let out = args
            .out
            .clone()
            .unwrap_or_else(|| PathBuf::from(format!("out/study-{name}.json")));
        (vec![name], vec![out])
    };
    if let Some(n) = args.atoms.filter(|_| !StudyName::LJ.contains(&names[0])) {
        return Err(InputError(format!(
            "--atoms {n}: only the LJ studies (lj-stability, lj-attraction) take a size; {} runs at its standard size",
            args.name
        ))
        .into());
    }
    for out in &targets {
        crate::io::prepare_output("--out", out).map_err(InputError)?;
    }
    let ctx = GpuContext::new(args.adapter.as_deref())?;
    let command_line: Vec<String> = std::env::args().collect();
    for (name, out) in names.into_iter().zip(targets) {
        eprintln!(
            "study {name} on {} ({}), results in {}",
            ctx.record.name,
            ctx.record.backend,
            out.display()
        );
        let t0 = std::time::Instant::now();
        let outcome = study::run_standard(&ctx, name, args.seed, args.atoms.map(|n| n as usize))?;
        let doc = StudyDocument::new(&ctx, outcome, command_line.clone());
        doc.save(&out)
            .with_context(|| format!("writing {}", out.display()))?;
        print!("{}", doc.text_summary());
        println!("  ({:.1} s)", t0.elapsed().as_secs_f64());
    }
    Ok(0)
}
