//! ncu's raw page (`--page raw --csv`): every metric a section collected, one column each,
//! among them the stall reasons behind the Warp State chart and the shared-memory atomics of
//! the memory tables.

use super::csv_fields;

/// One launch of ncu's raw page (`--page raw --csv`): a header of metric names, a row of units
/// and a row of values, one column per metric.
pub struct RawLaunch {
    metrics: Vec<(String, f64)>,
}

impl RawLaunch {
    pub fn parse(text: &str) -> Option<RawLaunch> {
        let mut lines = text.lines().filter(|l| l.starts_with('"'));
        let header = csv_fields(lines.next()?);
        let _units = lines.next()?;
        let values = csv_fields(lines.next()?);
        let metrics: Vec<(String, f64)> = header
            .into_iter()
            .zip(values)
            .filter_map(|(h, v)| Some((h, v.replace(',', "").parse::<f64>().ok()?)))
            .collect();
        (!metrics.is_empty()).then_some(RawLaunch { metrics })
    }

    pub fn get(&self, name: &str) -> Option<f64> {
        self.metrics
            .iter()
            .find(|(n, _)| n == name)
            .map(|(_, v)| *v)
    }

    /// (cycles between a warp's instructions, its stalls), for the page's wait table.
    pub(super) fn clone_stalls(&self) -> (f64, Vec<(String, f64)>) {
        let between = self
            .get("smsp__average_warp_latency_per_inst_issued.ratio")
            .unwrap_or(f64::NAN);
        (between, self.stalls())
    }

    /// The cycles a warp spends, on average per issued instruction, in each stall reason
    /// (`smsp__average_warps_issue_stalled_{reason}_per_issue_active.ratio`), largest first;
    /// `selected` (the cycle of the issue itself) is left out.
    pub fn stalls(&self) -> Vec<(String, f64)> {
        const PREFIX: &str = "smsp__average_warps_issue_stalled_";
        const SUFFIX: &str = "_per_issue_active.ratio";
        let mut v: Vec<(String, f64)> = self
            .metrics
            .iter()
            .filter_map(|(n, x)| {
                let reason = n.strip_prefix(PREFIX)?.strip_suffix(SUFFIX)?;
                (reason != "selected" && *x > 0.0).then(|| (reason.to_string(), *x))
            })
            .collect();
        v.sort_by(|a, b| b.1.total_cmp(&a.1));
        v
    }
}

/// What a stall reason waits on, in words.
pub(super) fn stall_meaning(reason: &str) -> &'static str {
    match reason {
        "short_scoreboard" => "the result of a shared-memory or special-function (MIO) operation",
        "long_scoreboard" => "a global or local memory load",
        "barrier" => "a workgroup barrier",
        "wait" => "a fixed-latency dependency",
        "mio_throttle" => "room in the MIO (shared memory) queue",
        "lg_throttle" => "room in the global-memory queue",
        "math_pipe_throttle" => "a busy math pipe",
        "branch_resolving" => "a branch target",
        "not_selected" => "nothing: eligible, another warp issued",
        "membar" => "a memory barrier",
        "no_instruction" => "an instruction fetch",
        _ => "another cause",
    }
}

/// A stall reason that takes more than this share of the cycles between a warp's instructions
/// names what binds a launch that is not issue-bound.
pub(super) const STALL_BOUND_SHARE: f64 = 0.5;
