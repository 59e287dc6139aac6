//! Where a point's span goes: its plan run with a begin and an end stamp around every kernel,
//! so that a detection + response step splits into detection, contact-select rounds and the
//! response kernels (the span also holds the gaps between passes, which no kernel owns).

use crate::bench::results::{KernelTime, KernelTimes};
use crate::bench::stats::median;
use crate::gpu::stamps::{time_calls, CallStamps};
use crate::gpu::{GpuContext, GpuError};
use crate::kernels::pipelines::{DeviceState, PipelineKey, Pipelines};

/// Times `calls` calls of `plan` (after one warm-up call) kernel by kernel: the median span,
/// and per kernel, in plan order, the number of its passes and the sum of their median times.
pub(super) fn measure(
    ctx: &GpuContext,
    pipelines: &mut Pipelines,
    state: &mut DeviceState,
    plan: &[PipelineKey],
    calls: u32,
) -> Result<KernelTimes, GpuError> {
    let count = 2 * plan.len() as u32;
    let stamps = time_calls(ctx, "kernel times", count, calls, |enc, query_set| {
        pipelines.encode_plan_per_kernel(ctx, enc, state, plan, query_set)
    })?;
    let mut samples = vec![Vec::new(); plan.len()];
    for t in &stamps {
        for (i, s) in samples.iter_mut().enumerate() {
            s.push(t.ns(2 * i, 2 * i + 1));
        }
    }
    let mut spans: Vec<f64> = stamps.iter().map(CallStamps::span_ns).collect();
    let mut out: Vec<KernelTime> = Vec::new();
    for (key, s) in plan.iter().zip(samples.iter_mut()) {
        s.sort_by(f64::total_cmp);
        let m = median(s);
        match out.iter_mut().find(|k| k.kernel == key.kernel.name()) {
            Some(k) => {
                k.passes += 1;
                k.median_ns += m;
            }
            None => out.push(KernelTime {
                kernel: key.kernel.name().into(),
                passes: 1,
                median_ns: m,
            }),
        }
    }
    spans.sort_by(f64::total_cmp);
    Ok(KernelTimes {
        calls,
        span_ns: median(&spans),
        kernels: out,
    })
}
