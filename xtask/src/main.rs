//! Workspace tasks. `cargo xtask report [--check]` (the alias runs this crate in release).
//!
//! - `report`: reads `report/data/*.json` (and the run documents in `report/data/runs/`) and
//!   the frames in `report/frames/`, and writes `report/README.md` and
//!   `report/figures/*.{svg,png}`.
//! - `report --check`: regenerates in memory and exits 1, listing the files under `report/`
//!   that differ from what the data would produce, are missing, or are stale figures or pages.
//!
//! `--data DIR` and `--out DIR` override the default directories (for experiments).
//!
//! Layout: `data` (serde model of the results schema, the study document and the run document),
//! `model` (devices, machines = files of one adapter, families, variants, rankings), `stats`
//! (statistics and fixed-precision formatting), `peers` (programs outside atoms-bench timed in the
//! same device call as the atoms-bench documents they name, set against them on the LJ page),
//! `figures` (plot descriptions and the plotters renderer), `text` (README.md, with the
//! assignment's questions answered from the detail pages), `report` (`generate`, `check`, `write`),
//! and the analyses: `targets` (the issues' performance targets and the sweep overhead),
//! `calibration` (one compact table of the calibration points), `roofline` (every modelled kernel
//! against the machine's roofs), `collision` (the v1/v2/v3 question), `elastic` (responses against
//! detection alone), `lj` (v1 against v2, atomics, run-to-run differences, error growth, speed
//! against accuracy), `grid` (grid against all pairs, `auto`, phases, run documents), `study` (the
//! stability studies, `kind: "study"`) and `frames` (the PNGs in `report/frames/`). A
//! family-specific analysis is registered in `text::analysis_for`; to draw a new kind of data file
//! (a top-level `kind` other than `sweep` and `study`, listed as "not yet drawn" for now), extend
//! `data::DataFile` and `report::plan`.

mod calibration;
mod collision;
mod data;
mod elastic;
mod figures;
mod frames;
mod grid;
mod lj;
mod model;
mod peers;
mod precision;
mod profiles;
mod reliability;
mod repeats;
mod report;
mod roofline;
mod scenes;
mod spirv;
mod stats;
mod study;
mod targets;
mod text;

#[cfg(test)]
mod tests;

use std::path::PathBuf;
use std::process::ExitCode;

use anyhow::{bail, Result};

pub use report::generate;

const USAGE: &str = "usage: cargo xtask report [--check] [--data DIR] [--series DIR]... [--out DIR]\n       (--series: a device folder of `atoms-bench suite --out DIR`, drawn beside the data)\n       cargo xtask reliability [--bin PATH] [--data DIR]";

/// The workspace's `report/` directory.
pub fn default_report_dir() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .parent()
        .map(|p| p.join("report"))
        .unwrap_or_else(|| PathBuf::from("report"))
}

fn run() -> Result<ExitCode> {
    let mut args = std::env::args().skip(1);
    let Some(cmd) = args.next() else {
        bail!("{USAGE}");
    };
    if cmd == "-h" || cmd == "--help" || cmd == "help" {
        println!("{USAGE}");
        return Ok(ExitCode::SUCCESS);
    }
    if cmd == "reliability" {
        let root = default_report_dir()
            .parent()
            .map(PathBuf::from)
            .unwrap_or_default();
        let mut bin = root.join("target/release/atoms-bench");
        let mut data = default_report_dir().join("data");
        while let Some(a) = args.next() {
            match (a.as_str(), args.next()) {
                ("--bin", Some(v)) => bin = v.into(),
                ("--data", Some(v)) => data = v.into(),
                _ => bail!("unknown or incomplete argument `{a}`\n{USAGE}"),
            }
        }
        let path = reliability::measure(&bin, &root, &data)?;
        println!("reliability: wrote {}", path.display());
        return Ok(ExitCode::SUCCESS);
    }
    if cmd != "report" {
        bail!("unknown task `{cmd}`\n{USAGE}");
    }
    let mut check = false;
    let mut out: Option<PathBuf> = None;
    let mut data_dir: Option<PathBuf> = None;
    let mut series: Vec<PathBuf> = Vec::new();
    while let Some(a) = args.next() {
        match a.as_str() {
            "--check" => check = true,
            "--series" => match args.next() {
                Some(v) if std::path::Path::new(&v).is_dir() => series.push(v.into()),
                Some(v) => bail!(
                    "--series {v}: not a folder (give the --out of `atoms-bench suite`)\n{USAGE}"
                ),
                None => bail!("--series needs a directory\n{USAGE}"),
            },
            "--out" => match args.next() {
                Some(v) => out = Some(v.into()),
                None => bail!("--out needs a directory\n{USAGE}"),
            },
            "--data" => match args.next() {
                Some(v) => data_dir = Some(v.into()),
                None => bail!("--data needs a directory\n{USAGE}"),
            },
            "-h" | "--help" => {
                println!("{USAGE}");
                return Ok(ExitCode::SUCCESS);
            }
            other => bail!("unknown argument `{other}`\n{USAGE}"),
        }
    }
    let out = out.unwrap_or_else(default_report_dir);
    let data_dir = data_dir.unwrap_or_else(|| out.join("data"));
    if check {
        let problems = report::check(&data_dir, &series, &out)?;
        if problems.is_empty() {
            println!(
                "{} is up to date with {}",
                out.display(),
                data_dir.display()
            );
            Ok(ExitCode::SUCCESS)
        } else {
            eprintln!(
                "{} is out of date with {} (run `cargo xtask report`):",
                out.display(),
                data_dir.display()
            );
            for p in &problems {
                eprintln!("  {p}");
            }
            Ok(ExitCode::from(1))
        }
    } else {
        let (written, removed) = report::write(&data_dir, &series, &out)?;
        println!(
            "report: {} file(s) written, {} stale file(s) removed, in {}",
            written,
            removed,
            out.display()
        );
        Ok(ExitCode::SUCCESS)
    }
}

fn main() -> ExitCode {
    match run() {
        Ok(c) => c,
        Err(e) => {
            eprintln!("error: {e:#}");
            ExitCode::from(2)
        }
    }
}
