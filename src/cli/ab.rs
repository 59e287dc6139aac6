//! `atoms-bench ab`: an A/B measurement of two builds on this machine. Both binaries sweep
//! the same flags in interleaved rounds (A B, then B A, ...), so that drift of the machine and
//! an effect of running order hit both sides alike, and the rounds go to the paired compare.

use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};
use std::time::Instant;

use anyhow::Context;
use clap::Args;

use super::compare::{self as cli_compare, Loaded};
use super::{args, InputError};
use crate::bench::compare;
use crate::bench::results::Document;

/// The sweep exits 3 when a point failed or was unstable: its document is kept, and compare
/// reports the point's status.
const SWEEP_FAILED_POINTS: i32 = 3;

/// The exit codes of `ab`, shown by `--help`: those of `compare`, and a sweep's failure.
const EXIT_CODES: &str = "\
Exit codes:
  0  no regression
  1  a clear slowdown, or a point whose status or correctness check got worse (a sweep that
     exits 3, a failed point, is kept as a round); or a sweep that failed otherwise, whose
     stderr is shown. Points on one side only are listed and never fail
  2  bad input, before any sweep runs: fewer than 5 rounds, a missing or unexecutable binary,
     --out or --resume among the sweep flags; or a sweep that refused its flags";

#[derive(Args, Debug)]
#[command(after_help = EXIT_CODES)]
pub struct AbArgs {
    /// The base build's binary (a path): side A, whose documents are `a-rK.json`.
    #[arg(value_name = "BASE_BIN")]
    pub base_bin: PathBuf,
    /// The new build's binary (a path): side B, `b-rK.json`.
    #[arg(value_name = "NEW_BIN")]
    pub new_bin: PathBuf,
    /// Paired rounds, at least 5 (with R rounds the sign test's smallest p is 2^-R); odd
    /// rounds run the base first, even rounds the new one.
    #[arg(long, default_value_t = 5)]
    pub rounds: usize,
    /// Folder of the rounds' documents (`a-rK.json`, `b-rK.json`) and of each sweep's stderr
    /// (`a-rK.log`, `b-rK.log`); created if absent [default: atoms-bench-ab-PID in the
    /// system's temporary folder]
    #[arg(long, value_name = "DIR")]
    pub out: Option<PathBuf>,
    /// Relative change below which no difference is called a change (a fraction: 0.10 is 10%).
    #[arg(long, default_value_t = 0.10, allow_negative_numbers = true, value_parser = args::fraction)]
    pub threshold: f64,
    /// Significance of the paired sign test.
    #[arg(long, default_value_t = 0.05, allow_negative_numbers = true, value_parser = args::probability)]
    pub alpha: f64,
    /// KEY=VALUE set in the environment of NEW_BIN's sweeps only; repeatable. For example
    /// `--new-env ATOMS_BENCH_FAULT=slow-collision-v3`, a deliberate slowdown that ab must catch.
    #[arg(long, value_name = "KEY=VALUE", value_parser = env_pair)]
    pub new_env: Vec<(String, String)>,
    /// The flags of `sweep`, after `--`, given to both binaries alike; ab adds `--out` itself.
    #[arg(last = true, value_name = "SWEEP_ARGS")]
    pub sweep: Vec<String>,
}

fn env_pair(s: &str) -> Result<(String, String), String> {
    match s.split_once('=') {
        Some((k, v)) if !k.is_empty() => Ok((k.to_string(), v.to_string())),
        _ => Err(format!("{s:?} is not KEY=VALUE")),
    }
}

/// One side of the comparison.
struct Side<'a> {
    /// `a` or `b`: the prefix of its files.
    file: &'static str,
    /// `base` or `new`, for messages.
    name: &'static str,
    bin: PathBuf,
    env: &'a [(String, String)],
}

pub fn ab(a: AbArgs) -> anyhow::Result<i32> {
    // Everything is checked before the first sweep starts.
    let need = compare::min_rounds(a.alpha).max(5);
    if a.rounds < need {
        return Err(InputError(format!(
            "ab: --rounds {} is too few: a verdict needs at least {need} rounds a side (with R rounds the sign test's smallest p is 2^-R, and --alpha is {})",
            a.rounds, a.alpha
        ))
        .into());
    }
    for flag in &a.sweep {
        if let Some(own) = ["--out", "--resume"]
            .into_iter()
            .find(|f| flag == f || flag.starts_with(&format!("{f}=")))
        {
            return Err(InputError(format!(
                "ab: the sweep flags hold {own}: ab writes every round to its own document \
                 (--out DIR of ab, before `--`, chooses their folder)"
            ))
            .into());
        }
    }
    let sides = [
        Side {
            file: "a",
            name: "base",
            bin: executable("BASE_BIN", &a.base_bin)?,
            env: &[],
        },
        Side {
            file: "b",
            name: "new",
            bin: executable("NEW_BIN", &a.new_bin)?,
            env: &a.new_env,
        },
    ];
    let dir = a.out.clone().unwrap_or_else(|| {
        std::env::temp_dir().join(format!("atoms-bench-ab-{}", std::process::id()))
    });
    if dir.exists() && !dir.is_dir() {
        return Err(InputError(format!("ab: --out {}: is not a folder", dir.display())).into());
    }
    std::fs::create_dir_all(&dir).map_err(|e| {
        InputError(format!(
            "ab: --out {}: cannot create it: {e}",
            dir.display()
        ))
    })?;

    let new_env: Vec<String> = a.new_env.iter().map(|(k, v)| format!("{k}={v}")).collect();
    println!(
        "ab: base {}, new {}{}",
        sides[0].bin.display(),
        sides[1].bin.display(),
        match new_env.is_empty() {
            true => String::new(),
            false => format!(" (with {})", new_env.join(" ")),
        }
    );
    println!(
        "ab: {} interleaved rounds of `sweep {}`, documents in {}",
        a.rounds,
        a.sweep.join(" "),
        dir.display()
    );
    let t0 = Instant::now();
    for round in 1..=a.rounds {
        let t = Instant::now();
        // Odd rounds run the base first, even rounds the new one, so that an effect of
        // running order (a warmer machine for the second) cancels.
        let order = if round % 2 == 1 { [0, 1] } else { [1, 0] };
        let mut failed = Vec::new();
        for &i in &order {
            if sweep(&sides[i], round, &dir, &a.sweep)? == SWEEP_FAILED_POINTS {
                failed.push(sides[i].name);
            }
        }
        eprintln!(
            "ab: round {round} of {} done in {:.1} s ({} then {}){}",
            a.rounds,
            t.elapsed().as_secs_f64(),
            sides[order[0]].name,
            sides[order[1]].name,
            if failed.is_empty() {
                String::new()
            } else {
                format!(
                    "; a point failed in the {} sweep (exit 3)",
                    failed.join(" and ")
                )
            }
        );
    }
    eprintln!(
        "ab: {} rounds in {:.1} s",
        a.rounds,
        t0.elapsed().as_secs_f64()
    );

    let load = |side: &Side| -> anyhow::Result<Vec<Loaded>> {
        (1..=a.rounds)
            .map(|r| {
                let p = document(&dir, side, r);
                Ok((p.display().to_string(), Document::load(&p)?))
            })
            .collect()
    };
    let (base, new) = (load(&sides[0])?, load(&sides[1])?);
    let list = |v: &[Loaded]| {
        v.iter()
            .map(|(p, _)| p.as_str())
            .collect::<Vec<_>>()
            .join(",")
    };
    println!(
        "ab: the same verdicts again: atoms-bench compare --threshold {} --alpha {} {} {}",
        a.threshold,
        a.alpha,
        list(&base),
        list(&new)
    );
    cli_compare::paired(&base, &new, a.threshold, a.alpha)
}

/// `path` as an absolute path, if it is an executable file (so that a bare name is not
/// looked up in PATH instead).
fn executable(what: &str, path: &Path) -> Result<PathBuf, InputError> {
    let refuse = |why: String| {
        InputError(format!(
            "ab: {what} {}: {why}; give the path of an atoms-bench binary, e.g. target/release/atoms-bench",
            path.display()
        ))
    };
    let meta = std::fs::metadata(path).map_err(|e| refuse(e.to_string()))?;
    if !meta.is_file() {
        return Err(refuse("is not a file".into()));
    }
    #[cfg(unix)]
    {
        use std::os::unix::fs::PermissionsExt;
        if meta.permissions().mode() & 0o111 == 0 {
            return Err(refuse("is not executable".into()));
        }
    }
    std::fs::canonicalize(path).map_err(|e| refuse(e.to_string()))
}

fn document(dir: &Path, side: &Side, round: usize) -> PathBuf {
    dir.join(format!("{}-r{round}.json", side.file))
}

/// Runs one side's sweep of one round, its stderr into `X-rK.log`; returns its exit code, 0
/// or 3. Any other ending is fatal, with the sweep's stderr in the error: a sweep that
/// refused its flags (exit 2) is bad input.
fn sweep(side: &Side, round: usize, dir: &Path, flags: &[String]) -> anyhow::Result<i32> {
    let out = document(dir, side, round);
    let log = dir.join(format!("{}-r{round}.log", side.file));
    let log_file =
        std::fs::File::create(&log).with_context(|| format!("creating {}", log.display()))?;
    let status = Command::new(&side.bin)
        .arg("sweep")
        .args(flags)
        .arg("--out")
        .arg(&out)
        .envs(side.env.iter().map(|(k, v)| (k, v)))
        .stdin(Stdio::null())
        .stdout(Stdio::null())
        .stderr(log_file)
        .status()
        .with_context(|| format!("starting {}", side.bin.display()))?;
    match status.code() {
        Some(code @ (0 | SWEEP_FAILED_POINTS)) => Ok(code),
        code => {
            let stderr = std::fs::read_to_string(&log).unwrap_or_default();
            let how = code.map_or("was killed by a signal".to_string(), |c| {
                format!("exited {c}")
            });
            let what = format!(
                "ab: the {} sweep of round {round} ({} sweep {} --out {}) {how}; its stderr ({}):\n{}",
                side.name,
                side.bin.display(),
                flags.join(" "),
                out.display(),
                log.display(),
                stderr.trim_end()
            );
            Err(match code {
                Some(2) => InputError(what).into(),
                _ => anyhow::anyhow!(what),
            })
        }
    }
}
