//! `atoms-bench suite --out DIR`: the report's measurements on this adapter, into one folder
//! (see `crate::suite`).

use std::path::PathBuf;
use std::time::Instant;

use clap::Args;

use super::InputError;
use crate::gpu::GpuContext;
use crate::suite::driver::{self, ItemStatus, Manifest, MANIFEST};

#[derive(Args, Debug)]
pub struct SuiteArgs {
    /// The folder of this device's documents (created). `cargo xtask report --series DIR`
    /// draws it beside the committed devices.
    #[arg(long)]
    pub out: PathBuf,
    /// Minutes the suite may take: sweeps sample for less time per point first, and the least
    /// important items are left out past that (the manifest lists them).
    #[arg(long, default_value_t = 30.0, value_parser = super::args::positive)]
    pub budget_min: f64,
    /// Go on with the suite in --out after an interruption: items already done are kept. The
    /// build and the adapter must be the ones that started it.
    #[arg(long)]
    pub resume: bool,
    /// List the items and their estimates, and run nothing.
    #[arg(long)]
    pub dry_run: bool,
    /// The adapter: an index that `atoms-bench list` prints, or a substring of its name or
    /// backend (vulkan, gl, ...). Default: the first native adapter.
    #[arg(long)]
    pub adapter: Option<String>,
}

pub fn suite(args: SuiteArgs) -> anyhow::Result<i32> {
    let manifest_path = args.out.join(MANIFEST);
    if args.out.exists() && !args.out.is_dir() {
        return Err(InputError(format!("--out {}: is not a folder", args.out.display())).into());
    }
    let existing = manifest_path.is_file();
    if existing && !args.resume && !args.dry_run {
        return Err(InputError(format!(
            "--out {} already holds a suite ({MANIFEST}); add --resume to go on with it, or give another folder",
            args.out.display()
        ))
        .into());
    }
    if args.resume && !existing {
        return Err(InputError(format!(
            "--resume: {} holds no {MANIFEST} to go on with",
            args.out.display()
        ))
        .into());
    }
    crate::io::prepare_output_dir("--out", &args.out).map_err(InputError)?;
    let ctx = GpuContext::new(args.adapter.as_deref())?;
    let mut manifest = if args.resume {
        let old = Manifest::load(&manifest_path).map_err(InputError)?;
        if let Some(why) = driver::resume_conflict(&old, &ctx.record) {
            return Err(InputError(format!(
                "--resume: {} cannot be resumed: {why}",
                args.out.display()
            ))
            .into());
        }
        let mut m = old;
        // Items cut short or left out by an earlier budget run again, within this one.
        for r in &mut m.items {
            if r.status != ItemStatus::Done {
                r.status = ItemStatus::Pending;
            }
        }
        m.budget_min = args.budget_min;
        m
    } else {
        driver::new_manifest(&ctx.record, args.budget_min)
    };
    drop(ctx);
    let planned = manifest
        .items
        .iter()
        .filter(|r| r.status == ItemStatus::Pending)
        .count();
    eprintln!(
        "suite: {} ({}, {:?} profile) into {}: {planned} of {} items, about {:.0} s for {:.0} min of budget, sweeps at {:.0}% of their per-point budget",
        manifest.adapter.name,
        manifest.adapter.backend,
        manifest.profile,
        args.out.display(),
        manifest.items.len(),
        manifest.estimated_s,
        manifest.budget_min,
        100.0 * manifest.scale
    );
    if args.dry_run {
        for r in &manifest.items {
            println!(
                "{:<12} {:<48} {:>6.0} s  {}",
                driver::status_word(r.status),
                r.item.name,
                r.item.est_at(manifest.scale),
                r.item.args.join(" ")
            );
        }
        return Ok(0);
    }
    eprintln!(
        "suite: interrupted? `atoms-bench suite --out {} --resume` goes on where it stopped",
        args.out.display()
    );
    // The items run a copy of this binary, so that a rebuild while the suite runs cannot mix
    // two builds into one series.
    let exe = args.out.join("logs").join(".atoms-bench");
    std::fs::create_dir_all(args.out.join("logs"))?;
    std::fs::copy(std::env::current_exe()?, &exe)?;
    let ran = driver::run_items(&exe, &args.out, &mut manifest, Instant::now());
    let _ = std::fs::remove_file(&exe);
    ran?;
    let count = |s: ItemStatus| manifest.items.iter().filter(|r| r.status == s).count();
    println!(
        "suite: {} done, {} check failed, {} failed, {} timed out, {} over budget; manifest {}",
        count(ItemStatus::Done),
        count(ItemStatus::CheckFailed),
        count(ItemStatus::Failed),
        count(ItemStatus::Timeout),
        count(ItemStatus::OverBudget),
        manifest_path.display()
    );
    let broken = count(ItemStatus::Failed) + count(ItemStatus::Timeout);
    Ok(if broken > 0 {
        1
    } else if count(ItemStatus::CheckFailed) > 0 {
        3
    } else {
        0
    })
}
