use clap::Args;

use super::{args, CheckFailed, InputError};
use crate::bench::compare::{self, Comparison, Verdict};
use crate::bench::results::Document;

#[derive(Args, Debug)]
pub struct CompareArgs {
    /// The base sweep document, or a comma-separated list of the base side's rounds
    /// (`a1.json,a2.json,...`): then NEW lists as many rounds, each measured just after its
    /// base round on the same machine, and the verdicts come from a paired sign test.
    #[arg(value_name = "BASE")]
    pub base: String,
    /// The new sweep document, or the new side's rounds in the same order as BASE's.
    #[arg(value_name = "NEW")]
    pub new: String,
    /// Relative change below which no difference is called a change, whatever the noise
    /// (a fraction: 0.10 is 10%).
    #[arg(long, default_value_t = 0.10, allow_negative_numbers = true, value_parser = args::fraction)]
    pub threshold: f64,
    /// Significance of the paired sign test (rounds only).
    #[arg(long, default_value_t = 0.05, allow_negative_numbers = true, value_parser = args::probability)]
    pub alpha: f64,
}

fn load_all(list: &str) -> anyhow::Result<Vec<(String, Document)>> {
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
    let c = if base.len() == 1 && new.len() == 1 {
        let c = compare::compare(&base[0].1, &new[0].1, a.threshold);
        for (side, (path, d)) in [("base", &base[0]), ("new: ", &new[0])] {
            println!("{side} {path} on {} ({})", d.adapter.name, d.created_utc);
        }
        if base[0].1.host.hostname != new[0].1.host.hostname {
            println!(
                "note: the two documents come from different hosts ({} and {}): timings from two \
                 machines differ for reasons the code does not control; measure both sides in \
                 paired rounds on one machine (BASE and NEW as lists) for a verdict to trust",
                base[0].1.host.hostname, new[0].1.host.hostname
            );
        }
        match c.reference_ratio {
            Some(r) => println!(
                "reference calib-fma: new/base = {r:.3} (every ratio below is divided by it)"
            ),
            None => println!("reference calib-fma missing from one run: raw times are compared"),
        }
        c
    } else {
        paired(&a, &base, &new)?
    };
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
    let count = |f: &dyn Fn(Verdict) -> bool| c.rows.iter().filter(|r| f(r.verdict)).count();
    let slower = count(&|v| v == Verdict::Slower);
    let worse = count(&|v| matches!(v, Verdict::Worse | Verdict::Missing));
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

/// Paired rounds: the same count on both sides, each pair from one host and adapter, and
/// enough of them that the sign test can reach `alpha` at all.
fn paired(
    a: &CompareArgs,
    base: &[(String, Document)],
    new: &[(String, Document)],
) -> anyhow::Result<Comparison> {
    if base.len() != new.len() {
        return Err(InputError(format!(
            "compare: BASE lists {} round(s) and NEW {}; paired rounds need as many on each side",
            base.len(),
            new.len()
        ))
        .into());
    }
    let need = compare::min_rounds(a.alpha);
    if base.len() < need {
        return Err(InputError(format!(
            "compare: {} paired rounds cannot reach a sign test's p < {} (the smallest p of R rounds is 2^-R); give at least {need}",
            base.len(),
            a.alpha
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
        "{} paired rounds on {} ({}), base then new in each round",
        base.len(),
        base[0].1.adapter.name,
        base[0].1.host.hostname
    );
    let docs = |v: &[(String, Document)]| v.iter().map(|(_, d)| d.clone()).collect::<Vec<_>>();
    Ok(compare::compare_rounds(
        &docs(base),
        &docs(new),
        a.threshold,
        a.alpha,
    ))
}
