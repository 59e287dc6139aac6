//! Value parsers for the flags: each one refuses a value outside its bounds at parse time,
//! before any GPU work, with a message that names the value and what is allowed (clap turns
//! the refusal into exit code 2).

/// The largest workgroup any kernel is written for; the adapter's own limit is checked once it
/// is known.
pub const MAX_WORKGROUP: u32 = 1024;
/// The largest atom count: indices are u32 in the shaders and three SoA blocks must fit.
pub const MAX_ATOMS: u64 = 1 << 30;

fn number(s: &str) -> Result<f64, String> {
    let v: f64 = s
        .trim()
        .parse()
        .map_err(|_| format!("{s:?} is not a number"))?;
    if !v.is_finite() {
        return Err(format!("{s} is not finite"));
    }
    Ok(v)
}

/// A relative change: finite, > 0 and at most 10 (1000%).
pub fn fraction(s: &str) -> Result<f64, String> {
    let v = number(s)?;
    if v <= 0.0 || v > 10.0 {
        return Err(format!(
            "{v} is outside (0, 10]: a relative change, e.g. 0.10 for 10%"
        ));
    }
    Ok(v)
}

/// A probability strictly between 0 and 1.
pub fn probability(s: &str) -> Result<f64, String> {
    let v = number(s)?;
    if v <= 0.0 || v >= 1.0 {
        return Err(format!("{v} is outside (0, 1)"));
    }
    Ok(v)
}

/// A finite number > 0.
pub fn positive(s: &str) -> Result<f64, String> {
    let v = number(s)?;
    if v <= 0.0 {
        return Err(format!("{v} must be > 0"));
    }
    Ok(v)
}

/// A finite number >= 0.
pub fn non_negative(s: &str) -> Result<f64, String> {
    let v = number(s)?;
    if v < 0.0 {
        return Err(format!("{v} must be >= 0"));
    }
    Ok(v)
}

/// A finite number of any sign.
pub fn finite(s: &str) -> Result<f64, String> {
    number(s)
}

/// A workgroup size: 1 to [`MAX_WORKGROUP`].
pub fn workgroup(s: &str) -> Result<u32, String> {
    let v: u32 = s
        .trim()
        .parse()
        .map_err(|_| format!("{s:?} is not a workgroup size (an integer 1..={MAX_WORKGROUP})"))?;
    if v == 0 || v > MAX_WORKGROUP {
        return Err(format!("workgroup size {v} is outside 1..={MAX_WORKGROUP}"));
    }
    Ok(v)
}

/// A comma-separated list of workgroup sizes.
pub fn workgroups(s: &str) -> Result<Vec<u32>, String> {
    s.split(',').map(workgroup).collect()
}

/// An integer count of at least 1 (steps, samples).
pub fn at_least_one(s: &str) -> Result<u32, String> {
    let v: u32 = s
        .trim()
        .parse()
        .map_err(|_| format!("{s:?} is not an integer 1..={}", u32::MAX))?;
    if v == 0 {
        return Err("0 is not allowed: at least 1".into());
    }
    Ok(v)
}

/// The default clock warm-up of a point on a GPU adapter: on the H100 a point measured after
/// seconds of CPU-side checking ran at up to 9x its loaded time with 3 warm-up calls alone
/// (lj-cell at N = 4096: 1.69 and 1.35 ms as `auto`'s point, 0.19 ms as its own, in the 0fd0388
/// `h100-grid-liquid.json` and its round 2, since replaced).
const GPU_WARMUP_S: f64 = 0.2;
/// Longer than the 200 ms between the clock steps of an H100 or H200 under load.
const GPU_WARMUP_SETTLE_S: f64 = 0.3;

/// The clock warm-up (minimum, settle time) of `sweep` and `run`: the flags where given, else
/// the defaults of a GPU adapter, or none on a CPU one.
pub(crate) fn clock_warmup(
    ctx: &crate::gpu::GpuContext,
    min_s: Option<f64>,
    settle_s: Option<f64>,
) -> (f64, f64) {
    let gpu = ctx.record.device_type != "Cpu";
    (
        min_s.unwrap_or(if gpu { GPU_WARMUP_S } else { 0.0 }),
        settle_s.unwrap_or(if gpu { GPU_WARMUP_SETTLE_S } else { 0.0 }),
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_parser_refuses_its_bounds_and_names_the_value() {
        for bad in ["nan", "inf", "-1", "0", "11", "x"] {
            let e = fraction(bad).unwrap_err();
            assert!(
                e.contains(bad) || e.contains("number") || e.contains("finite"),
                "{e}"
            );
        }
        assert_eq!(fraction("0.25"), Ok(0.25));
        assert!(probability("1").is_err() && probability("0").is_err());
        assert_eq!(probability("0.05"), Ok(0.05));
        assert!(positive("0").unwrap_err().contains('0'));
        assert!(positive("-inf").is_err());
        assert_eq!(non_negative("0"), Ok(0.0));
        assert!(non_negative("-0.5").unwrap_err().contains("-0.5"));
        assert!(finite("nan").is_err());
        assert!(workgroup("0").unwrap_err().contains("1..=1024"));
        assert!(workgroup("2048").unwrap_err().contains("2048"));
        assert_eq!(workgroup("256"), Ok(256));
        assert!(workgroups("64,0").is_err());
        assert_eq!(workgroups("64,128"), Ok(vec![64, 128]));
        assert!(at_least_one("0").is_err());
        assert_eq!(at_least_one("7"), Ok(7));
    }
}
