use clap::Args;

use super::CheckFailed;
use crate::bench::compare::{compare as compare_docs, Verdict};
use crate::bench::results::Document;

#[derive(Args, Debug)]
pub struct CompareArgs {
    pub base: std::path::PathBuf,
    pub new: std::path::PathBuf,
    /// Relative change below which no difference is called a change, whatever the noise.
    #[arg(long, default_value_t = 0.10)]
    pub threshold: f64,
}

pub fn compare(args: CompareArgs) -> anyhow::Result<i32> {
    let base = Document::load(&args.base)?;
    let new = Document::load(&args.new)?;
    let c = compare_docs(&base, &new, args.threshold);
    println!(
        "base: {} on {} ({})",
        args.base.display(),
        base.adapter.name,
        base.created_utc
    );
    println!(
        "new:  {} on {} ({})",
        args.new.display(),
        new.adapter.name,
        new.created_utc
    );
    if let Some(r) = c.reference_ratio {
        println!("reference calib-fma: new/base = {r:.3} (every ratio below is divided by it)");
    } else {
        println!("reference calib-fma missing from one run: raw times are compared");
    }
    println!("| point | new/base | verdict | note |\n| --- | ---: | --- | --- |");
    for r in &c.rows {
        println!(
            "| {} | {} | {:?} | {} |",
            r.id,
            r.ratio.map(|x| format!("{x:.3}")).unwrap_or("-".into()),
            r.verdict,
            r.note
        );
    }
    let slower = c
        .rows
        .iter()
        .filter(|r| r.verdict == Verdict::Slower)
        .count();
    let worse = c
        .rows
        .iter()
        .filter(|r| matches!(r.verdict, Verdict::Worse | Verdict::Missing))
        .count();
    if c.failed() {
        // Exit 1, as a regression gate: the reason is printed, not raised as an error.
        eprintln!(
            "regression: {}",
            CheckFailed(format!(
                "{slower} point(s) clearly slower, {worse} point(s) worse or missing"
            ))
        );
        return Ok(1);
    }
    println!("no clear regression");
    Ok(0)
}
