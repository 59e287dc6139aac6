//! Timing one kernel call: GPU timestamp queries around its pass(es), resolved and read back
//! in a later submission (reading them in the same one can give zeros, wgpu #6406), or the
//! host clock around submit + wait where the adapter has no timestamps.

use std::time::{Duration, Instant};

use super::stats::Samples;
use crate::gpu::shader::PassTimestamps;
use crate::gpu::{map_and_read, GpuContext, GpuError};

#[derive(Clone, Debug, serde::Serialize, serde::Deserialize, PartialEq)]
pub struct TimingSettings {
    /// Calls made and discarded before sampling (pipeline compilation, caches, clocks).
    pub warmup: u32,
    /// After those, warm-up goes on in growing batches of calls until this much wall time has
    /// passed: a GPU idle during the CPU-side work between points drops to its idle clock and
    /// needs tens of milliseconds of load to ramp up again (0 for none; documents from before
    /// it read as 0).
    #[serde(default)]
    pub warmup_s: f64,
    pub min_samples: u32,
    pub max_samples: u32,
    /// Sampling stops once the relative noise of the median is below this.
    pub target_rel_noise: f64,
    /// Sampling stops once this much wall time was spent on the point, in seconds.
    pub budget_s: f64,
}

impl Default for TimingSettings {
    fn default() -> Self {
        Self {
            warmup: 3,
            warmup_s: 0.0,
            min_samples: 10,
            max_samples: 2000,
            target_rel_noise: 0.005,
            budget_s: 2.0,
        }
    }
}

#[derive(Clone, Copy, Debug, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum TimingMethod {
    GpuTimestamp,
    WallClock,
}

impl TimingMethod {
    /// The name the documents write.
    pub fn as_str(self) -> &'static str {
        match self {
            TimingMethod::GpuTimestamp => "gpu-timestamp",
            TimingMethod::WallClock => "wall-clock",
        }
    }
}

/// What one measurement produced.
pub struct Measured {
    pub method: TimingMethod,
    pub samples: Samples,
    pub n_invalid: u32,
    /// Wall time of the sampling loop (warm-up excluded).
    pub loop_wall_s: f64,
}

/// Timestamp queries per submission: two per call.
const MAX_BATCH: u32 = 64;

/// Measures `encode_call`, which records one complete call into the encoder: untimed
/// preparation first (clears), then its pass(es), writing `begin` at the start of the first
/// timed pass and `end` at the end of the last one.
/// Warm-up calls in batches that double (up to 1024 calls per submission) until `seconds` of
/// wall time have passed, so that the GPU is at its loaded clock when sampling starts.
fn warm_up_for<F>(ctx: &GpuContext, seconds: f64, encode_call: &mut F) -> Result<(), GpuError>
where
    F: FnMut(&mut wgpu::CommandEncoder, Option<PassTimestamps<'_>>) -> Result<(), GpuError>,
{
    if seconds.is_nan() || seconds <= 0.0 {
        return Ok(());
    }
    let until = Instant::now() + Duration::from_secs_f64(seconds);
    let mut batch = 1u32;
    while Instant::now() < until {
        let mut enc = ctx.device.create_command_encoder(&Default::default());
        for _ in 0..batch {
            encode_call(&mut enc, None)?;
        }
        ctx.queue.submit([enc.finish()]);
        ctx.wait()?;
        batch = (batch * 2).min(1024);
    }
    Ok(())
}

pub fn measure<F>(
    ctx: &GpuContext,
    settings: &TimingSettings,
    force_wall_clock: bool,
    mut encode_call: F,
) -> Result<Measured, GpuError>
where
    F: FnMut(&mut wgpu::CommandEncoder, Option<PassTimestamps<'_>>) -> Result<(), GpuError>,
{
    let use_ts = ctx.caps.timestamps && !force_wall_clock;
    // Warm-up: complete calls, waited for, not recorded.
    for _ in 0..settings.warmup {
        let mut enc = ctx.device.create_command_encoder(&Default::default());
        encode_call(&mut enc, None)?;
        ctx.queue.submit([enc.finish()]);
        ctx.wait()?;
    }
    warm_up_for(ctx, settings.warmup_s, &mut encode_call)?;
    let budget = Duration::from_secs_f64(settings.budget_s.max(0.0));
    let start = Instant::now();
    let mut samples = Samples::default();
    let mut n_invalid = 0u32;
    let done = |s: &Samples| {
        let n = s.len() as u32;
        if n >= settings.max_samples {
            return true;
        }
        if n >= settings.min_samples {
            if let Some(sum) = s.summary() {
                if sum.rel_noise <= settings.target_rel_noise {
                    return true;
                }
            }
        }
        start.elapsed() >= budget && n >= 1
    };
    if !use_ts {
        while !done(&samples) {
            let mut enc = ctx.device.create_command_encoder(&Default::default());
            encode_call(&mut enc, None)?;
            let t = Instant::now();
            ctx.queue.submit([enc.finish()]);
            ctx.wait()?;
            if !samples.push(t.elapsed().as_nanos() as f64) {
                n_invalid += 1;
            }
            if start.elapsed() >= budget * 4 {
                break;
            }
        }
        return Ok(Measured {
            method: TimingMethod::WallClock,
            samples,
            n_invalid,
            loop_wall_s: start.elapsed().as_secs_f64(),
        });
    }
    let query_set = ctx.device.create_query_set(&wgpu::QuerySetDescriptor {
        label: Some("atoms:timestamps"),
        ty: wgpu::QueryType::Timestamp,
        count: 2 * MAX_BATCH,
    });
    let bytes = 2 * MAX_BATCH as u64 * 8;
    let resolve = ctx.device.create_buffer(&wgpu::BufferDescriptor {
        label: Some("atoms:timestamps:resolve"),
        size: bytes,
        usage: wgpu::BufferUsages::QUERY_RESOLVE | wgpu::BufferUsages::COPY_SRC,
        mapped_at_creation: false,
    });
    let readback = ctx.device.create_buffer(&wgpu::BufferDescriptor {
        label: Some("atoms:timestamps:readback"),
        size: bytes,
        usage: wgpu::BufferUsages::MAP_READ | wgpu::BufferUsages::COPY_DST,
        mapped_at_creation: false,
    });
    let period = ctx.caps.timestamp_period_ns as f64;
    let mut batch = 1u32;
    while !done(&samples) {
        let batch_start = Instant::now();
        let mut enc = ctx.device.create_command_encoder(&Default::default());
        for c in 0..batch {
            let ts = PassTimestamps {
                query_set: &query_set,
                begin: Some(2 * c),
                end: Some(2 * c + 1),
            };
            encode_call(&mut enc, Some(ts))?;
        }
        enc.resolve_query_set(&query_set, 0..2 * batch, &resolve, 0);
        ctx.queue.submit([enc.finish()]);
        // A later submission copies the resolved values out.
        let mut copy = ctx.device.create_command_encoder(&Default::default());
        copy.copy_buffer_to_buffer(&resolve, 0, &readback, 0, 2 * batch as u64 * 8);
        ctx.queue.submit([copy.finish()]);
        let ticks: Vec<u64> = map_and_read(ctx, &readback, "timestamps")?;
        for c in 0..batch as usize {
            let (b, e) = (ticks[2 * c], ticks[2 * c + 1]);
            if b == 0 || e == 0 || e <= b || !samples.push((e - b) as f64 * period) {
                n_invalid += 1;
            }
        }
        // Aim for about 20 ms of GPU work per submission so that submission overhead stays small.
        let took = batch_start.elapsed().as_secs_f64();
        let per_call = took / batch as f64;
        batch = ((0.02 / per_call.max(1e-9)) as u32).clamp(1, MAX_BATCH);
        if start.elapsed() >= budget * 4 {
            break;
        }
    }
    Ok(Measured {
        method: TimingMethod::GpuTimestamp,
        samples,
        n_invalid,
        loop_wall_s: start.elapsed().as_secs_f64(),
    })
}
