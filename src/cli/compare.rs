use clap::Args;

use super::{args, CheckFailed, InputError};
use crate::bench::compare::{self, Comparison, Verdict};
use crate::bench::results::Document;

/// The exit codes of `compare`, shown by `--help`.
const EXIT_CODES: &str = "\
Exit codes:
  0  no regression
  1  a clear slowdown in paired rounds, or a point whose status or correctness check got worse
     (points on one side only are listed and never fail)
  2  bad input: an unreadable document, too few rounds, rounds from two machines";

#[derive(Args, Debug)]
#[command(after_help = EXIT_CODES)]
pub struct CompareArgs {
    /// The base sweep document, or a comma-separated list of the base side's rounds
    /// (`a1.json,a2.json,...`): then NEW lists as many rounds, each measured beside its base
    /// round on the same machine, and the verdicts come from a paired sign test. With one
    /// document a side the ratios are only indicative (`atoms-bench ab` measures rounds).
    #[arg(value_name = "BASE")]
    pub base: String,
    /// The new sweep document, or the new side's rounds in the same order as BASE's.
    #[arg(value_name = "NEW")]
    pub new: String,
    /// Relative change below which no difference is called a change, whatever the noise
    /// (a fraction: 0.10 is 10%; rounds only).
    #[arg(long, default_value_t = 0.10, allow_negative_numbers = true, value_parser = args::fraction)]
    pub threshold: f64,
    /// Significance of the paired sign test (rounds only).
    #[arg(long, default_value_t = 0.05, allow_negative_numbers = true, value_parser = args::probability)]
    pub alpha: f64,
}

/// A document and the path it was read from, for messages.
pub(super) type Loaded = (String, Document);

fn load_all(list: &str) -> anyhow::Result<Vec<Loaded>> {
    list.split(',')
        .map(|p| {
            let doc = Document::load(std::path::Path::new(p))?;
            Ok((p.to_string(), doc))
        })
        .collect()
}

pub fn compare(a: CompareArgs) -> anyhow::Result<i32> {
    let base = load_all(&a.base)?;
    let new = load_all(&a.new)?;
    if base.len() == 1 && new.len() == 1 {
        Ok(one_a_side(&base[0], &new[0]))
    } else {
        paired(&base, &new, a.threshold, a.alpha)
    }
}

/// One document a side: indicative ratios, and exit 1 only on a worse status or check.
fn one_a_side(base: &Loaded, new: &Loaded) -> i32 {
    let c = compare::compare(&base.1, &new.1);
    for (side, (path, d)) in [("base", base), ("new: ", new)] {
        println!("{side} {path} on {} ({})", d.adapter.name, d.created_utc);
    }
    if base.1.host.hostname != new.1.host.hostname {
        println!(
            "note: the two documents come from different hosts ({} and {}): timings from two \
             machines differ for reasons the code does not control",
            base.1.host.hostname, new.1.host.hostname
        );
    }
    match c.reference_ratio {
        Some(r) => {
            println!("reference calib-fma: new/base = {r:.3} (every ratio below is divided by it)")
        }
        None => println!("reference calib-fma missing from one run: raw times are compared"),
    }
    println!(
        "indicative only, no verdict of speed: one process a side, so the noise between \
         processes is unknown. For a verdict: `atoms-bench ab BASE_BIN NEW_BIN -- <sweep args>`, \
         or `atoms-bench compare A1,..,AK B1,..,BK` on K >= 5 paired rounds"
    );
    print_rows(&c);
    exit_code(&c)
}

/// Paired rounds, checked to be comparable (as many a side, each pair from one machine,
/// enough rounds for the sign test to reach `alpha`), then their verdicts printed; returns
/// the exit code. `ab` calls it on the rounds it measured.
pub(super) fn paired(
    base: &[Loaded],
    new: &[Loaded],
    threshold: f64,
    alpha: f64,
) -> anyhow::Result<i32> {
    if base.len() != new.len() {
        return Err(InputError(format!(
            "compare: BASE lists {} round(s) and NEW {}; paired rounds need as many on each side",
            base.len(),
            new.len()
        ))
        .into());
    }
    let need = compare::min_rounds(alpha);
    if base.len() < need {
        return Err(InputError(format!(
            "compare: {} paired rounds cannot reach a sign test's p < {alpha} (the smallest p of R rounds is 2^-R); give at least {need}",
            base.len(),
        ))
        .into());
    }
    for ((bp, b), (np, n)) in base.iter().zip(new) {
        if b.host.hostname != n.host.hostname || b.adapter.name != n.adapter.name {
            return Err(InputError(format!(
                "compare: {bp} ({} on {}) and {np} ({} on {}) were measured on different machines; a round pairs two runs on one machine",
                b.adapter.name, b.host.hostname, n.adapter.name, n.host.hostname
            ))
            .into());
        }
    }
    println!(
        "{} paired rounds on {} ({})",
        base.len(),
        base[0].1.adapter.name,
        base[0].1.host.hostname
    );
    let docs = |v: &[Loaded]| v.iter().map(|(_, d)| d.clone()).collect::<Vec<_>>();
    let c = compare::compare_rounds(&docs(base), &docs(new), threshold, alpha);
    print_rows(&c);
    Ok(exit_code(&c))
}

fn print_rows(c: &Comparison) {
    println!("| point | new/base | verdict | note |\n| --- | ---: | --- | --- |");
    for r in &c.rows {
        println!(
            "| {} | {} | {} | {} |",
            r.id,
            r.ratio.map(|x| format!("{x:.3}")).unwrap_or("-".into()),
            r.verdict.label(),
            r.note
        );
    }
    for (v, what) in [
        (Verdict::OnlyInBase, "only in base (not counted)"),
        (Verdict::OnlyInNew, "only in new"),
        (
            Verdict::StatusChanged,
            "with a status that changed without getting worse",
        ),
    ] {
        match c.count(v) {
            0 => {}
            k => println!("{k} point(s) {what}"),
        }
    }
}

/// 1 on a clear slowdown or a worse status or check, the reason on stderr; 0 otherwise.
fn exit_code(c: &Comparison) -> i32 {
    if c.failed() {
        // Exit 1, as a regression gate: the reason is printed, not raised as an error.
        eprintln!(
            "regression: {}",
            CheckFailed(format!(
                "{} point(s) clearly slower, {} point(s) whose status or check got worse",
                c.count(Verdict::Slower),
                c.count(Verdict::Worse)
            ))
        );
        return 1;
    }
    match c.threshold {
        Some(_) => println!("no clear regression"),
        None => println!("no status or check got worse"),
    }
    0
}
