//! Calls timed stamp by stamp: one query set of `count` timestamps written by every call, each
//! call in its own submission and its stamps read back in a later one (reading them in the
//! same submission can give zeros, wgpu #6406). The phase and kernel splits use it; the sweep's
//! batched span timing (`bench::timing`) does not, since it writes many calls per submission.

use super::{read_buffer, GpuContext, GpuError};

/// One timed call's stamps, in ticks of the adapter's timestamp period.
pub struct CallStamps {
    ticks: Vec<u64>,
    period_ns: f64,
}

impl CallStamps {
    /// Nanoseconds from stamp `begin` to stamp `end` (0 where the GPU wrote them out of order).
    pub fn ns(&self, begin: usize, end: usize) -> f64 {
        self.ticks[end].saturating_sub(self.ticks[begin]) as f64 * self.period_ns
    }

    /// Nanoseconds from the first stamp to the last.
    pub fn span_ns(&self) -> f64 {
        self.ns(0, self.ticks.len() - 1)
    }
}

/// A query set of `count` timestamps and the buffer its values resolve into (to be copied
/// out in a later submission).
pub fn timestamp_queries(
    ctx: &GpuContext,
    label: &str,
    count: u32,
) -> (wgpu::QuerySet, wgpu::Buffer) {
    let query_set = ctx.device.create_query_set(&wgpu::QuerySetDescriptor {
        label: Some(label),
        ty: wgpu::QueryType::Timestamp,
        count,
    });
    let resolve = ctx.device.create_buffer(&wgpu::BufferDescriptor {
        label: Some(label),
        size: 8 * count as u64,
        usage: wgpu::BufferUsages::QUERY_RESOLVE | wgpu::BufferUsages::COPY_SRC,
        mapped_at_creation: false,
    });
    (query_set, resolve)
}

/// Runs `calls` calls after one warm-up call, each recorded by `encode` into a fresh encoder
/// with the query set of `count` stamps, and returns the stamps of every timed call. `what`
/// names the timing in errors and in the labels of the objects it makes.
pub fn time_calls<F>(
    ctx: &GpuContext,
    what: &str,
    count: u32,
    calls: u32,
    mut encode: F,
) -> Result<Vec<CallStamps>, GpuError>
where
    F: FnMut(&mut wgpu::CommandEncoder, &wgpu::QuerySet) -> Result<(), GpuError>,
{
    if !ctx.caps.timestamps {
        return Err(GpuError::Limit {
            what: what.into(),
            limit: "feature TIMESTAMP_QUERY",
            needed: 1,
            available: 0,
        });
    }
    let label = format!("atoms:{what}");
    let (query_set, resolve) = timestamp_queries(ctx, &label, count);
    let period_ns = ctx.caps.timestamp_period_ns as f64;
    let mut out = Vec::with_capacity(calls as usize);
    for call in 0..=calls {
        let mut enc = ctx
            .device
            .create_command_encoder(&wgpu::CommandEncoderDescriptor {
                label: Some(&label),
            });
        encode(&mut enc, &query_set)?;
        enc.resolve_query_set(&query_set, 0..count, &resolve, 0);
        ctx.queue.submit([enc.finish()]);
        // read_buffer copies the values out in a later submission.
        let ticks = read_buffer::<u64>(ctx, &resolve, what)?;
        if call > 0 {
            out.push(CallStamps { ticks, period_ns });
        }
    }
    Ok(out)
}
