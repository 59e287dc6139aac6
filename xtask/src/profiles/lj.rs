//! The paragraph of `report/profiles.md` on why lj-v2 loses to lj-v1, from a call that timed and
//! profiled the lj-v2 transcription with its two variants: `lj-v2-no-j-sums` (the same kernel
//! without the per-slot sums in workgroup memory) and `lj-v2-shared-add` (the sums with CUDA's
//! own f32 atomicAdd on shared memory).

use super::{CudaTime, Waits};
use crate::stats::{fmt_n, fmt_ratio, fmt_time_ns};

/// SASS instructions that show how a kernel's workgroup-memory atomics compiled.
const SHARED_ATOMICS: [&str; 3] = ["ATOMS.CAS", "ATOMS.CAST.SPIN", "ATOMS.ADD"];

/// How often each of [`SHARED_ATOMICS`] appears in the SASS of the function whose mangled name
/// starts with `function` (cuobjdump prints `Function : NAME` before each).
fn shared_atomics_in(sass: &str, function: &str) -> Vec<(&'static str, usize)> {
    let mut body = String::new();
    let mut inside = false;
    for line in sass.lines() {
        if let Some(name) = line.trim().strip_prefix("Function : ") {
            inside = name.starts_with(function);
        } else if inside {
            body.push_str(line);
            body.push('\n');
        }
    }
    SHARED_ATOMICS
        .iter()
        .map(|op| {
            let n = body
                .split(|c: char| c.is_whitespace() || c == ';')
                .filter(|w| w == op)
                .count();
            (*op, n)
        })
        .filter(|(_, n)| *n > 0)
        .collect()
}

/// Forces of a transcription within this of lj-v1's (relative to the largest force): the
/// transcription computes the same thing, and its counters may be read.
const SAME_FORCES: f64 = 1e-4;

/// The paragraph, or None where the call lacks what it rests on: lj-v2-native's WGSL time
/// within the page's agreement, its raw page, its forces checked against lj-v1's, lj-v1's and
/// both variants' times at the profiled N. Each further sentence is written only where the
/// data bear it out.
pub fn why_v2_loses(
    rows: &[CudaTime],
    waits: &Waits<'_>,
    wgsl_ns: impl Fn(&str, u64) -> Option<f64>,
    sass: Option<&str>,
) -> Option<String> {
    let (native, (between, stalls), atomics) =
        waits.iter().find(|(r, _, _)| r.kernel == "lj-v2-native")?;
    let n = native.n;
    let at = |k: &str| rows.iter().find(|r| r.kernel == k && r.n == n);
    let (v1, bare, shared_add) = (
        at("lj-v1")?,
        at("lj-v2-no-j-sums")?,
        at("lj-v2-shared-add")?,
    );
    let ns = |r: &CudaTime| r.median_us * 1e3;
    let wgsl = wgsl_ns(&native.kernel, n)?;
    let agree = wgsl / ns(native);
    // A call whose forces were not all finite (an early layout with overlapping atoms)
    // printed no difference for some kernel, and 0 for others: its check is not trusted.
    if [v1, bare, shared_add].iter().any(|r| r.vs_v1.is_none()) {
        return None;
    }
    let forces = native.vs_v1.filter(|d| *d <= SAME_FORCES)?;
    if (agree - 1.0).abs() > super::AGREE {
        return None;
    }
    let (reason, cycles) = stalls.first()?;
    let mut s = format!(
        "**Why lj-v2 is slower than lj-v1.** At N = {}, the transcription of lj-v2-native \
         takes {} against its lj-v1's {}, and the WGSL kernel {} in the same call (WGSL / CUDA \
         {}); its forces are those of its lj-v1 to {forces:.1e} of the largest. Its warps \
         spend {cycles:.1} of the {between:.1} cycles between their instructions in `{reason}` \
         stalls, waiting on {}.",
        fmt_n(n),
        fmt_time_ns(ns(native)),
        fmt_time_ns(ns(v1)),
        fmt_time_ns(wgsl),
        fmt_ratio(agree),
        super::stall_meaning(reason),
    );
    if let (Some((per_pair, conflicts)), true) = (atomics, reason == "short_scoreboard") {
        s.push_str(&format!(
            " Its workgroup-memory compare-exchange, which sums each pair's force into the \
             slot of atom j, runs {per_pair:.2} times a pair (3 would be one per force \
             component, each succeeding at its first try)"
        ));
        match conflicts {
            Some(c) => s.push_str(&format!(
                ", and {:.0}% of its wavefronts are bank conflicts.",
                100.0 * c
            )),
            None => s.push('.'),
        }
    }
    if ns(bare) < ns(native) {
        s.push_str(&format!(
            " Without those sums the same kernel (lj-v2-no-j-sums, whose forces on j are wrong \
             by design) takes {}, {}× less.",
            fmt_time_ns(ns(bare)),
            fmt_ratio(ns(native) / ns(bare)),
        ));
    }
    let ops = sass
        .map(|t| shared_atomics_in(t, "_Z5lj_v2ILi1E"))
        .unwrap_or_default();
    let loop_again = ops.iter().any(|(op, _)| op.starts_with("ATOMS.CAS"));
    if ns(shared_add) >= ns(native) {
        s.push_str(&format!(
            " CUDA's f32 atomicAdd on shared memory, which WGSL lacks, does not help on this \
             card: lj-v2-shared-add takes {}",
            fmt_time_ns(ns(shared_add))
        ));
        if loop_again {
            let list: Vec<String> = ops.iter().map(|(op, k)| format!("{k} × `{op}`")).collect();
            s.push_str(&format!(
                ", and its SASS holds {} where the add would be: a compare-exchange loop again.",
                list.join(", ")
            ));
        } else {
            s.push('.');
        }
    }
    if ns(v1) < ns(native) && ns(bare) < ns(v1) {
        s.push_str(
            " So the symmetric kernel loses its halved force count to the sums into \
             workgroup memory, and would win without them; a form without atomics (each \
             thread keeping its j sums in registers and passing them round the subgroup) is \
             what the counters point to.",
        );
    }
    s.push('\n');
    Some(s)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn row(kernel: &str, us: f64) -> CudaTime {
        CudaTime {
            kernel: kernel.into(),
            n: 65536,
            median_us: us,
            work: 2.0e9,
            unit: "pair-interactions".into(),
            vs_v1: Some(if kernel == "lj-v2-no-j-sums" {
                1.0
            } else {
                9e-6
            }),
        }
    }

    #[test]
    fn the_paragraph_says_only_what_the_data_bear_out() {
        let rows = vec![
            row("lj-v1", 3700.0),
            row("lj-v2-native", 11200.0),
            row("lj-v2-shared-add", 14900.0),
            row("lj-v2-no-j-sums", 1800.0),
        ];
        let stalls = vec![("short_scoreboard".to_string(), 36.0)];
        let waits: Waits<'_> = vec![(&rows[1], (43.0, stalls), Some((3.01, Some(0.39))))];
        let sass = "Function : _Z5lj_v2ILi1EEv\n ATOMS.CAST.SPIN P0, [R2], R4, R5 ;\n";
        let p = why_v2_loses(&rows, &waits, |_, _| Some(10.3e6), Some(sass)).unwrap();
        for want in [
            "3.01 times a pair",
            "39% of its wavefronts",
            "6.22× less",
            "does not help",
            "1 × `ATOMS.CAST.SPIN`",
            "would win without them",
        ] {
            assert!(p.contains(want), "lacks {want:?}: {p}");
        }
        // Times that disagree with the WGSL kernel's: no paragraph.
        assert!(why_v2_loses(&rows, &waits, |_, _| Some(5.0e6), Some(sass)).is_none());
        // Nor where a kernel's forces could not be compared (not finite).
        let mut unchecked = rows.clone();
        unchecked[3].vs_v1 = None;
        let w: Waits<'_> = vec![(&unchecked[1], waits[0].1.clone(), waits[0].2)];
        assert!(why_v2_loses(&unchecked, &w, |_, _| Some(10.3e6), Some(sass)).is_none());
        // A faster shared add, and a bare kernel slower than lj-v1: those claims are left out.
        let mut other = rows.clone();
        other[2].median_us = 9000.0;
        other[3].median_us = 5000.0;
        let waits: Waits<'_> = vec![(&other[1], waits[0].1.clone(), waits[0].2)];
        let p = why_v2_loses(&other, &waits, |_, _| Some(10.3e6), Some(sass)).unwrap();
        assert!(
            !p.contains("does not help") && !p.contains("would win"),
            "{p}"
        );
    }

    #[test]
    fn sass_atomics_are_counted_in_the_named_function_only() {
        let sass = "\t\tFunction : _Z5lj_v2ILi0EEvPKf\n /*0010*/ ATOMS.CAS R1, [R2], R3, R4 ;\n\
                    \t\tFunction : _Z5lj_v2ILi1EEvPKf\n /*0010*/ ATOMS.CAST.SPIN P0, [R2], R4, R5 ;\n\
                    /*0020*/ ATOMS.CAST.SPIN P0, [R2], R4, R5 ;\n\
                    \t\tFunction : _Z5lj_v1PKf\n /*0010*/ ATOMS.CAS R1, [R2], R3, R4 ;\n";
        assert_eq!(
            shared_atomics_in(sass, "_Z5lj_v2ILi1E"),
            vec![("ATOMS.CAST.SPIN", 2)]
        );
        assert_eq!(
            shared_atomics_in(sass, "_Z5lj_v2ILi0E"),
            vec![("ATOMS.CAS", 1)]
        );
    }
}
