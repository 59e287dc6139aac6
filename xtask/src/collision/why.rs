//! The explanation after the v2 answer: why v2 is or is not faster than v1 on each device,
//! with the sentences chosen from what was measured.

use super::*;

/// Why v2 is or is not faster: where it is slower, and where it wins.
pub(super) fn why(s: &mut String, measured: &[&DeviceCmp]) {
    s.push_str("**Why.** ");
    s.push_str(
        "In v1, thread i tests the pairs (i, j) for j > i, so its row holds N − 1 − i tests: \
         from N − 1 for the first thread down to none for the last, (N − 1) / 2 on average. \
         v2 folds row N − 1 − i onto row i, so each of its ⌈N/2⌉ threads does about N − 1 tests. \
         Both kernels do the same N(N − 1)/2 tests in all, so v2 can only win if v1's time is \
         set by its longest threads rather than by its total work.\n\n",
    );
    why_not_at_large_n(s, measured);
    why_slower(s, measured);
    why_faster(s, measured);
}

/// Where v2 is not faster at the largest N: the hardware scheduler already hides v1's
/// imbalance between workgroups.
fn why_not_at_large_n(s: &mut String, measured: &[&DeviceCmp]) {
    let not_faster_large: Vec<(&DeviceCmp, &Ratio)> = measured
        .iter()
        .filter_map(|d| d.v12.last().map(|r| (*d, r)))
        .filter(|(_, r)| r.verdict != Verdict::Faster)
        .collect();
    if !not_faster_large.is_empty() {
        let examples: Vec<String> = not_faster_large
            .iter()
            .map(|(d, r)| {
                let wg = r.a.variant.workgroup.max(1);
                format!(
                    "on {} at N = {}, v1 / v2 = {} with v1 launching {} workgroups of {}",
                    d.label,
                    fmt_n(r.n),
                    fmt_ratio(r.ratio),
                    r.n.div_ceil(wg),
                    wg
                )
            })
            .collect();
        let _ = writeln!(
            s,
            "At the largest N measured it is not: {}. v1's imbalance lies almost entirely \
             *between* workgroups — neighbouring threads have rows that differ by one test, so \
             the lanes of one workgroup finish nearly together. The device does not wait for \
             its slowest workgroup: it keeps as many workgroups running as it has room for and \
             starts a new one whenever one finishes, so with many more workgroups than fit at \
             once, the time is the total work divided by the throughput, the same for both \
             kernels. Balancing each thread, as v2 does, removes a cost that the hardware \
             scheduler had already removed, and v2 pays for it with two inner loops per thread \
             and more index arithmetic.\n",
            examples.join("; ")
        );
        order(s, measured);
    }
}

/// Whether the order of v1's rows matters: collision-v1-reversed hands the shortest rows to
/// the first workgroups. If workgroups start roughly in index order and v1 gains from its
/// longest rows starting first (longest job first), reversing them leaves a tail of long rows.
fn order(s: &mut String, measured: &[&DeviceCmp]) {
    let with: Vec<&&DeviceCmp> = measured.iter().filter(|d| !d.reversed.is_empty()).collect();
    if with.is_empty() {
        s.push_str(
            "Whether the order of the rows matters too (workgroups starting roughly in index \
             order, so that v1's longest rows run first, as in longest-job-first scheduling) is \
             not measured on these devices: WGSL has no clock to time workgroups by, and the \
             experiment that tests it, `collision-v1-reversed` (v1 with the shortest rows in \
             the first workgroups), was not swept.\n\n",
        );
        return;
    }
    let mut parts = Vec::new();
    for d in with {
        let slower = d.ns_where(&d.reversed, Verdict::Slower);
        let same = d.ns_where(&d.reversed, Verdict::Same);
        let faster = d.ns_where(&d.reversed, Verdict::Faster);
        let mut p = format!(
            "on {}, v1 / v1-reversed {}",
            d.label,
            range_text(&d.reversed)
        );
        for (ns, what) in [
            (&slower, "reversed slower"),
            (&same, "within the noise"),
            (&faster, "reversed faster"),
        ] {
            if !ns.is_empty() {
                let all: Vec<u64> = d.reversed.iter().map(|r| r.n).collect();
                let _ = write!(p, "; {what} at N = {}", n_list(ns, &all));
            }
        }
        parts.push(p);
    }
    let all = measured.iter().flat_map(|d| d.reversed.iter());
    let (slower, total) = all.fold((0, 0), |(s, t), r| {
        (s + usize::from(r.verdict == Verdict::Slower), t + 1)
    });
    let verdict = if slower == total {
        "The order matters at every N measured: the longest rows gain from starting first \
         (longest job first), which is consistent with workgroups starting roughly in index \
         order."
    } else if slower > 0 {
        "The order matters only where the reversed rows are slower (listed above); at the other \
         N the hand-out of workgroups evens the imbalance out whatever the order, so longest \
         job first explains at most part of v1's behaviour."
    } else {
        "Reversing the rows changes nothing beyond the noise, so the order in which rows start \
         does not matter here: the hand-out of workgroups evens the imbalance out whatever the \
         order."
    };
    let _ = writeln!(
        s,
        "Does the order of the rows matter? `collision-v1-reversed` is v1 with the shortest rows \
         in the first workgroups: {}. {verdict}\n",
        parts.join("; ")
    );
}

/// Where v2 is slower: at small N (too few threads), or per test (at large N).
fn why_slower(s: &mut String, measured: &[&DeviceCmp]) {
    let mut small_examples = Vec::new();
    let mut large_examples = Vec::new();
    for d in measured {
        let mid =
            d.ns.first()
                .zip(d.ns.last())
                .map(|(a, b)| ((*a as f64) * (*b as f64)).sqrt());
        for r in d.v12.iter().filter(|r| r.verdict == Verdict::Slower) {
            if mid.is_some_and(|m| (r.n as f64) <= m) {
                if small_examples
                    .iter()
                    .any(|(l, _): &(String, String)| l == &d.label)
                {
                    continue;
                }
                let wg1 = r.a.variant.workgroup.max(1);
                let wg2 = r.b.variant.workgroup.max(1);
                let t2 = r.n.div_ceil(2);
                small_examples.push((
                    d.label.clone(),
                    format!(
                        "on {} at N = {} (v1 / v2 = {}), v2 runs {} threads in {} workgroups of \
                         {} where v1 runs {} in {} workgroups of {}",
                        d.label,
                        fmt_n(r.n),
                        fmt_ratio(r.ratio),
                        t2,
                        t2.div_ceil(wg2),
                        wg2,
                        r.n,
                        r.n.div_ceil(wg1),
                        wg1
                    ),
                ));
            } else {
                large_examples.push(format!(
                    "{} at N = {} (v1 / v2 = {})",
                    d.label,
                    fmt_n(r.n),
                    fmt_ratio(r.ratio)
                ));
            }
        }
    }
    if !small_examples.is_empty() {
        let ex: Vec<String> = small_examples.into_iter().map(|(_, e)| e).collect();
        let _ = writeln!(
            s,
            "Where v2 is slower at small N, it has halved the parallelism: {}. When there are \
             too few threads to fill the device, each core has fewer threads to switch between \
             while it waits for memory (lower occupancy), and each thread's work doubles, so the \
             kernel takes longer although no thread is idle.\n",
            ex.join("; ")
        );
    }
    if !large_examples.is_empty() {
        let _ = writeln!(
            s,
            "v2 is also slower at large N, where both kernels have threads to spare: {}. There \
             the cost is per test, not parallelism: two inner loops per thread with different \
             bounds, the extra index arithmetic and the odd-N middle row.\n",
            large_examples.join("; ")
        );
    }
}

/// Where v2 is faster, per device: the imbalance that the scheduler did not hide.
fn why_faster(s: &mut String, measured: &[&DeviceCmp]) {
    let wins: Vec<(&DeviceCmp, Vec<&Ratio>)> = measured
        .iter()
        .map(|d| {
            let w: Vec<&Ratio> = d
                .v12
                .iter()
                .filter(|r| r.verdict == Verdict::Faster)
                .collect();
            (*d, w)
        })
        .filter(|(_, w)| !w.is_empty())
        .collect();
    for (d, w) in &wins {
        let ns: Vec<u64> = w.iter().map(|r| r.n).collect();
        let ratios: Vec<Ratio> = w.iter().map(|r| compare(r.n, r.a, r.b)).collect();
        let (lo, _, hi, _) = range_of(&ratios);
        let ratio = if fmt_ratio(lo) == fmt_ratio(hi) {
            format!("v1 / v2 = {}", fmt_ratio(lo))
        } else {
            format!("v1 / v2 = {} – {}", fmt_ratio(lo), fmt_ratio(hi))
        };
        let first = w[0];
        let wg = first.a.variant.workgroup.max(1);
        let grid = format!(
            "at N = {}, v1 launches {} workgroups of {}",
            fmt_n(first.n),
            first.n.div_ceil(wg),
            wg
        );
        let why = if d.is_cpu {
            let threads = format!(" (the host has {} CPU threads)", d.cpu_threads);
            format!(
                "This device is a CPU implementation: a workgroup runs as a loop over its \
                 invocations on one of only a few CPU threads{threads}, and {grid}. With few, \
                 long workgroups per thread, the end of the dispatch — a heavy workgroup still \
                 running while the other threads have run out of work, or a fixed split that \
                 hands the first threads the longest rows — is a sizeable share of the time, \
                 and equal rows shorten it."
            )
        } else {
            format!(
                "Here the imbalance is not fully hidden ({grid}): either there are too few \
                 workgroups per core for the dynamic hand-out to even it out, or the longest \
                 workgroups do not start first, so the dispatch ends with a tail of busy and \
                 idle cores that equal rows shorten."
            )
        };
        let _ = writeln!(
            s,
            "On {}, v2 is faster at N = {} ({ratio}). {why}\n",
            d.label,
            n_list(&ns, &d.ns),
        );
    }
}
