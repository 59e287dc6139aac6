//! Where a point's span goes: its plan run with a begin and an end stamp around every kernel,
//! so that a detection + response step splits into detection, contact-select rounds and the
//! response kernels (the span also holds the gaps between passes, which no kernel owns).

use crate::bench::results::{KernelTime, KernelTimes};
use crate::bench::stats::median;
use crate::gpu::{read_buffer, GpuContext, GpuError};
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
    let query_set = ctx.device.create_query_set(&wgpu::QuerySetDescriptor {
        label: Some("atoms:kernel-times"),
        ty: wgpu::QueryType::Timestamp,
        count,
    });
    let resolve = ctx.device.create_buffer(&wgpu::BufferDescriptor {
        label: Some("atoms:kernel-times:resolve"),
        size: 8 * count as u64,
        usage: wgpu::BufferUsages::QUERY_RESOLVE | wgpu::BufferUsages::COPY_SRC,
        mapped_at_creation: false,
    });
    let period = ctx.caps.timestamp_period_ns as f64;
    let mut samples = vec![Vec::new(); plan.len()];
    let mut spans = Vec::new();
    for call in 0..=calls {
        let mut enc = ctx
            .device
            .create_command_encoder(&wgpu::CommandEncoderDescriptor {
                label: Some("atoms:kernel-times"),
            });
        pipelines.encode_plan_per_kernel(ctx, &mut enc, state, plan, &query_set)?;
        enc.resolve_query_set(&query_set, 0..count, &resolve, 0);
        ctx.queue.submit([enc.finish()]);
        // read_buffer copies in a later submission (reading in the same one can give zeros).
        let ticks = read_buffer::<u64>(ctx, &resolve, "kernel timestamps")?;
        if call == 0 {
            continue;
        }
        for (i, s) in samples.iter_mut().enumerate() {
            s.push(ticks[2 * i + 1].saturating_sub(ticks[2 * i]) as f64 * period);
        }
        spans.push(ticks[count as usize - 1].saturating_sub(ticks[0]) as f64 * period);
    }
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
