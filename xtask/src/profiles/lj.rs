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

/// The paragraph, or None where the call lacks lj-v2-native's WGSL time, raw page, or either
/// variant at the profiled N.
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
    let bare = at("lj-v2-no-j-sums")?;
    let shared_add = at("lj-v2-shared-add")?;
    let wgsl = wgsl_ns(&native.kernel, n)?;
    let (reason, cycles) = stalls.first()?;
    let ns = |r: &CudaTime| r.median_us * 1e3;
    let mut s = format!(
        "**Why lj-v2 loses to lj-v1.** At N = {}, the transcription of lj-v2-native takes {} \
         and the WGSL kernel {} in the same call (WGSL / CUDA {}). Its warps spend {cycles:.1} \
         of the {between:.1} cycles between their instructions in `{reason}` stalls, waiting on \
         {}.",
        fmt_n(n),
        fmt_time_ns(ns(native)),
        fmt_time_ns(wgsl),
        fmt_ratio(wgsl / ns(native)),
        super::stall_meaning(reason),
    );
    if let Some((per_pair, conflicts)) = atomics {
        s.push_str(&format!(
            " Those operations are the sums of each pair's force into its slot of workgroup \
             memory: {per_pair:.2} compare-exchange instructions a pair (one per force \
             component when the first try succeeds), {:.0}% of whose wavefronts are bank \
             conflicts.",
            100.0 * conflicts
        ));
    }
    s.push_str(&format!(
        " Without those sums the same kernel (lj-v2-no-j-sums, whose forces on j are wrong by \
         design) takes {}, {}× less. CUDA's f32 \
         atomicAdd on shared memory, which WGSL lacks, is no way out on this card: \
         lj-v2-shared-add takes {}",
        fmt_time_ns(ns(bare)),
        fmt_ratio(ns(native) / ns(bare)),
        fmt_time_ns(ns(shared_add)),
    ));
    let ops = sass
        .map(|t| shared_atomics_in(t, "_Z5lj_v2ILi1E"))
        .unwrap_or_default();
    if ops.is_empty() {
        s.push('.');
    } else {
        let list: Vec<String> = ops.iter().map(|(op, k)| format!("{k} × `{op}`")).collect();
        s.push_str(&format!(
            ", and its SASS holds {} where the add would be: a compare-exchange loop again.",
            list.join(", ")
        ));
    }
    s.push_str(
        " So the symmetric kernel pays for its halved force count with one dependent \
         workgroup-memory round trip per component and pair; a form without atomics (each \
         thread keeping its j sums in registers and passing them round the subgroup) is what \
         the counters point to.\n",
    );
    Some(s)
}

#[cfg(test)]
mod tests {
    use super::*;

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
