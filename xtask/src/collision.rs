//! The collision family's question from the assignment: is v2 really faster than v1, why or
//! why not, and how would one avoid the problem? Also v3 against v1. The verdicts and every
//! number come from the data; the explanation picks its sentences from what was measured.

use std::fmt::Write as _;

use crate::model::{standings, Family, Report, Row};
use crate::stats::{fmt_n, fmt_ratio, fmt_time_ns};

mod ablation;
mod why;

use why::why;

/// A difference counts only beyond this relative size, whatever the sampling noise says:
/// points are measured minutes apart, and clocks and temperature drift in between.
pub const NOISE_FLOOR: f64 = 0.05;
/// ... and beyond this many combined standard errors of the two medians.
pub const NOISE_K: f64 = 3.0;

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Verdict {
    /// The second kernel is faster than the first beyond the noise.
    Faster,
    /// The second kernel is slower beyond the noise.
    Slower,
    /// Within the noise.
    Same,
}

impl Verdict {
    fn word(self, who: &str) -> String {
        match self {
            Verdict::Faster => format!("{who} faster"),
            Verdict::Slower => format!("{who} slower"),
            Verdict::Same => "within noise".into(),
        }
    }
}

/// The first kernel's median over the second's at one N.
pub struct Ratio<'r, 'a> {
    pub n: u64,
    pub a: &'r Row<'a>,
    pub b: &'r Row<'a>,
    pub ratio: f64,
    pub verdict: Verdict,
}

pub fn compare<'r, 'a>(n: u64, a: &'r Row<'a>, b: &'r Row<'a>) -> Ratio<'r, 'a> {
    let ratio = a.median() / b.median();
    let sa = a.rel_noise.unwrap_or(0.0);
    let sb = b.rel_noise.unwrap_or(0.0);
    let threshold = (NOISE_K * (sa * sa + sb * sb).sqrt()).max((1.0 + NOISE_FLOOR).ln());
    let l = ratio.ln();
    let verdict = if l > threshold {
        Verdict::Faster
    } else if l < -threshold {
        Verdict::Slower
    } else {
        Verdict::Same
    };
    Ratio {
        n,
        a,
        b,
        ratio,
        verdict,
    }
}

/// The family's kernel whose name ends in `-vK`.
fn kernel(fam: &Family, k: u32) -> Option<String> {
    let suffix = format!("-v{k}");
    fam.variants
        .iter()
        .map(|v| &v.kernel)
        .find(|name| name.ends_with(&suffix))
        .cloned()
}

/// Atom counts as text, grouping runs that are consecutive in `all`: `2^10 – 2^13, 2^18`.
pub fn n_list(ns: &[u64], all: &[u64]) -> String {
    let mut groups: Vec<(u64, u64)> = Vec::new();
    let mut prev_idx: Option<usize> = None;
    for n in ns {
        let idx = all.iter().position(|x| x == n);
        match (groups.last_mut(), prev_idx, idx) {
            (Some(g), Some(p), Some(i)) if i == p + 1 => g.1 = *n,
            _ => groups.push((*n, *n)),
        }
        prev_idx = idx;
    }
    let parts: Vec<String> = groups
        .iter()
        .map(|(a, b)| {
            if a == b {
                fmt_n(*a)
            } else {
                format!("{} – {}", fmt_n(*a), fmt_n(*b))
            }
        })
        .collect();
    match parts.len() {
        0 => "—".into(),
        1 => parts[0].clone(),
        _ => format!(
            "{} and {}",
            parts[..parts.len() - 1].join(", "),
            parts[parts.len() - 1]
        ),
    }
}

fn range_of(rs: &[Ratio]) -> (f64, u64, f64, u64) {
    let mut lo = (f64::INFINITY, 0);
    let mut hi = (f64::NEG_INFINITY, 0);
    for r in rs {
        if r.ratio < lo.0 {
            lo = (r.ratio, r.n);
        }
        if r.ratio > hi.0 {
            hi = (r.ratio, r.n);
        }
    }
    (lo.0, lo.1, hi.0, hi.1)
}

/// `goes from 0.71 (N = 2^10) to 0.99 (N = 2^16)`, or `= 1.15 at every N` when they print the same.
fn range_text(rs: &[Ratio]) -> String {
    let (lo, nlo, hi, nhi) = range_of(rs);
    if fmt_ratio(lo) == fmt_ratio(hi) {
        if rs.len() == 1 {
            format!("= {} (N = {})", fmt_ratio(lo), fmt_n(nlo))
        } else {
            format!("= {} at every N", fmt_ratio(lo))
        }
    } else {
        format!(
            "goes from {} (N = {}) to {} (N = {})",
            fmt_ratio(lo),
            fmt_n(nlo),
            fmt_ratio(hi),
            fmt_n(nhi)
        )
    }
}

fn best_cell(r: Option<&Row>) -> String {
    match r {
        Some(r) => format!("{} ({})", fmt_time_ns(r.median()), r.variant.settings()),
        None => "—".into(),
    }
}

struct DeviceCmp<'r, 'a> {
    label: String,
    file: String,
    is_cpu: bool,
    cpu_threads: usize,
    ns: Vec<u64>,
    v12: Vec<Ratio<'r, 'a>>,
    v13: Vec<Ratio<'r, 'a>>,
    /// v1 over collision-v1-reversed (its rows in the opposite order), where both were swept.
    reversed: Vec<Ratio<'r, 'a>>,
}

impl DeviceCmp<'_, '_> {
    fn ns_where(&self, which: &[Ratio], v: Verdict) -> Vec<u64> {
        which
            .iter()
            .filter(|r| r.verdict == v)
            .map(|r| r.n)
            .collect()
    }
}

pub fn write_section(s: &mut String, report: &Report, fam: &Family) {
    v2_question(s, report, fam);
    if ablation::has_data(fam) {
        ablation::write(s, report, fam);
    }
    if let Err(e) = crate::spirv::write_section(s) {
        let _ = writeln!(
            s,
            "### What naga's checks add to the pair loops\n\nNot read: {e:#}.\n"
        );
    }
}

/// The assignment's question, with v3 against v1 after it.
fn v2_question(s: &mut String, report: &Report, fam: &Family) {
    s.push_str("### Is v2 really faster than v1?\n\n");
    let (Some(k1), Some(k2)) = (kernel(fam, 1), kernel(fam, 2)) else {
        s.push_str(
            "The data has no v1 and v2 kernels of this family to compare yet; sweep \
             `--kernels collision-v1,v2,v3` and regenerate the report.\n\n",
        );
        return;
    };
    let k3 = kernel(fam, 3);
    let _ = writeln!(
        s,
        "Method: at each N, each kernel at its fastest measured settings (workgroup size and \
         shader mode); the ratio is median({k1}) / median({k2}), so a ratio above 1 means v2 is \
         faster. A difference counts only when |ln ratio| exceeds both {} times the combined \
         relative noise of the two medians and ln(1 + {:.2}) — {:.0}% allowed for drift between \
         points measured minutes apart.\n",
        NOISE_K,
        NOISE_FLOOR,
        NOISE_FLOOR * 100.0
    );

    let devs = device_comparisons(s, report, fam, &k1, &k2, &k3);
    let measured: Vec<&DeviceCmp> = devs.iter().filter(|d| !d.v12.is_empty()).collect();
    if measured.is_empty() {
        s.push_str(
            "No device has ok v1 and v2 points at the same N yet, so the question stays open.\n\n",
        );
        return;
    }

    answer(s, &measured);
    why(s, &measured);
    v3_against_v1(s, fam, &devs, &k3);
}

/// The per-device tables: each N with the best v1, v2 (and v3) times and their ratios.
fn device_comparisons<'r, 'a>(
    out: &mut String,
    report: &Report,
    fam: &'r Family<'a>,
    k1: &String,
    k2: &String,
    k3: &Option<String>,
) -> Vec<DeviceCmp<'r, 'a>> {
    let mut devs: Vec<DeviceCmp> = Vec::new();
    for df in &fam.per_device {
        let dev = &report.devices[df.device];
        let st = standings(df.rows.iter(), |r| r.point.kernel.clone());
        let mut d = DeviceCmp {
            label: dev.label.clone(),
            file: dev.file.to_string(),
            is_cpu: dev.doc.adapter.device_type.eq_ignore_ascii_case("cpu"),
            cpu_threads: dev.doc.host.cpu_threads,
            ns: Vec::new(),
            v12: Vec::new(),
            v13: Vec::new(),
            reversed: Vec::new(),
        };
        // The table goes to the page only if the file compares something (a file of v3 and
        // the grid alone has nothing to say about v1).
        let mut t = String::new();
        let s = &mut t;
        let _ = writeln!(s, "**{}** (`{}`):\n", dev.label, dev.file);
        s.push_str("| N | v1 | v2 | v1 / v2 | v2 vs v1 |");
        if k3.is_some() {
            s.push_str(
                " v3 | v1 / v3 | v3 vs v1 |\n| --- | --- | --- | --- | --- | --- | --- | --- |\n",
            );
        } else {
            s.push_str("\n| --- | --- | --- | --- | --- |\n");
        }
        let rev = crate::data::KernelId::CollisionV1Reversed
            .name()
            .to_string();
        for x in &st {
            if let (Some(a), Some(b)) = (x.get(k1), x.get(&rev)) {
                d.reversed.push(compare(x.n, a, b));
            }
            let r1 = x.get(k1);
            let r2 = x.get(k2);
            let r3 = k3.as_ref().and_then(|k| x.get(k));
            if r1.is_none() || (r2.is_none() && r3.is_none()) {
                continue;
            }
            d.ns.push(x.n);
            let c12 = match (r1, r2) {
                (Some(a), Some(b)) => Some(compare(x.n, a, b)),
                _ => None,
            };
            let c13 = match (r1, r3) {
                (Some(a), Some(b)) => Some(compare(x.n, a, b)),
                _ => None,
            };
            let fmt = |c: &Option<Ratio>, who: &str| match c {
                Some(c) => (fmt_ratio(c.ratio), c.verdict.word(who)),
                None => ("—".into(), "—".into()),
            };
            let (q12, w12) = fmt(&c12, "v2");
            let _ = write!(
                s,
                "| {} | {} | {} | {} | {} |",
                fmt_n(x.n),
                best_cell(r1),
                best_cell(r2),
                q12,
                w12
            );
            if k3.is_some() {
                let (q13, w13) = fmt(&c13, "v3");
                let _ = write!(s, " {} | {} | {} |", best_cell(r3), q13, w13);
            }
            s.push('\n');
            d.v12.extend(c12);
            d.v13.extend(c13);
        }
        s.push('\n');
        if !(d.v12.is_empty() && d.v13.is_empty()) {
            out.push_str(&t);
        }
        devs.push(d);
    }

    devs
}

/// The answer to the v2 question over every device with both kernels.
fn answer(s: &mut String, measured: &[&DeviceCmp]) {
    let faster: usize = measured
        .iter()
        .map(|d| d.ns_where(&d.v12, Verdict::Faster).len())
        .sum();
    let slower: usize = measured
        .iter()
        .map(|d| d.ns_where(&d.v12, Verdict::Slower).len())
        .sum();
    let total: usize = measured.iter().map(|d| d.v12.len()).sum();
    let same = total - faster - slower;
    let headline = if faster == 0 && slower == 0 {
        "**Answer: no, not measurably.** At every N measured, v1 / v2 stays within the noise of 1."
    } else if faster == 0 {
        "**Answer: no.** v2 is never faster than v1 beyond the noise, and at some N it is slower."
    } else if faster == total {
        "**Answer: yes**, at every N measured."
    } else {
        "**Answer: only in part.** v2 is faster than v1 at some N, but not at others."
    };
    let mut labels: Vec<&str> = measured.iter().map(|d| d.label.as_str()).collect();
    labels.sort();
    labels.dedup();
    let plural = |n: usize, w: &str| format!("{n} {w}{}", if n == 1 { "" } else { "s" });
    let _ = writeln!(
        s,
        "{headline} Of the {total} comparisons (one per sweep file and N: {} on {}), v2 is \
         faster in {faster}, slower in {slower} and within the noise in {same}.\n",
        plural(measured.len(), "file"),
        plural(labels.len(), "device")
    );
    for d in measured {
        let mut line = format!(
            "- {} (`{}`): v1 / v2 {}",
            d.label,
            d.file,
            range_text(&d.v12)
        );
        let all = &d.ns;
        for (v, what) in [
            (Verdict::Faster, "v2 faster"),
            (Verdict::Slower, "v2 slower"),
            (Verdict::Same, "within the noise"),
        ] {
            let ns = d.ns_where(&d.v12, v);
            if !ns.is_empty() {
                let _ = write!(line, "; {what} at N = {}", n_list(&ns, all));
            }
        }
        line.push_str(".\n");
        s.push_str(&line);
    }
    s.push('\n');
}

/// v3 against v1.
fn v3_against_v1(s: &mut String, fam: &Family, devs: &[DeviceCmp], k3: &Option<String>) {
    let with3: Vec<&DeviceCmp> = devs.iter().filter(|d| !d.v13.is_empty()).collect();
    if let Some(k3) = &k3 {
        if with3.is_empty() {
            let _ = writeln!(s, "There are no {k3} points to compare with v1 yet.\n");
        } else {
            s.push_str("**v3 against v1.** ");
            let mut parts = Vec::new();
            for d in &with3 {
                let big: Vec<&Ratio> = d.v13.iter().filter(|r| r.n >= 4096).collect();
                let target = if big.is_empty() {
                    "no N ≥ 4096 measured".to_string()
                } else if big.iter().all(|r| r.verdict == Verdict::Faster) {
                    "faster than v1 at every N ≥ 4096 measured".to_string()
                } else {
                    let miss: Vec<u64> = big
                        .iter()
                        .filter(|r| r.verdict != Verdict::Faster)
                        .map(|r| r.n)
                        .collect();
                    format!(
                        "**not** faster than v1 beyond the noise at N = {}",
                        n_list(&miss, &d.ns)
                    )
                };
                parts.push(format!(
                    "on {}, v1 / v3 {}; v3 is {}",
                    d.label,
                    range_text(&d.v13),
                    target
                ));
            }
            let _ = writeln!(s, "{}.\n", capitalize(&parts.join("; ")));
            if ablation::has_data(fam) {
                s.push_str(
                    "v3 differs from v1 in its launch and in its tiles; the ablation below \
                     measures which of the two gives what.\n\n",
                );
            } else {
                s.push_str(
                    "v3 differs from v1 in its launch (one balanced workgroup per tile pair, many \
                     more workgroups) and in its tiles in workgroup memory. Which of the two gives \
                     the difference is not measured on these devices: that needs \
                     `collision-v1-tiled` and `collision-v3-untiled` in the same sweep (the \
                     ablation).\n\n",
                );
            }
        }
    }

    s.push_str(
        "**How to avoid the problem.** Balance the work per *workgroup*, not per thread, and \
         keep many workgroups in flight so that the hardware can even out the rest:\n\n\
         - split the triangle of pairs into equal pieces: launch one workgroup per B×B tile of \
           the upper triangle (t(t + 1)/2 tiles for t = ⌈N/B⌉), or give each thread an equal \
           slice of the linear pair index 0 … N(N − 1)/2 − 1 and decode (i, j) from it;\n\
         - or test the full square: every thread scans all N − 1 partners, twice the tests but \
           identical rows and no folding, which costs little when loads rather than tests \
           limit the kernel;\n\
         - at small N keep the thread count up (smaller workgroups, or several threads per \
           row reducing into the flags) instead of halving it as v2 does;\n\
         - and measure where the time goes before choosing, as the ablation of v3's launch \
           and tiles does.\n\n",
    );
}

pub fn capitalize(s: &str) -> String {
    let mut c = s.chars();
    match c.next() {
        Some(f) => f.to_uppercase().collect::<String>() + c.as_str(),
        None => String::new(),
    }
}
