//! Timing one kernel call: GPU timestamp queries around its pass(es), resolved and read back
//! in a later submission (reading them in the same one can give zeros, wgpu #6406), or the
//! host clock around submit + wait where the adapter has no timestamps.

use std::time::{Duration, Instant};

use super::stats::Samples;
use crate::gpu::shader::PassTimestamps;
use crate::gpu::stamps::timestamp_queries;
use crate::gpu::{map_and_read_after, GpuContext, GpuError};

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
    /// And on until the wall time per warm-up call has not improved by more than
    /// [`SETTLE_GAIN`] for this long (0: no such rule; documents from before it read as 0).
    /// The clock of an NVIDIA H100 or H200 steps up from idle about every 200 ms under load,
    /// and a point sampled before the last step ran 2-3x slow, kernel and launch gap alike
    /// (report/archive/probes/README.md); a fixed warm-up of 0.2 s caught some points mid-ramp.
    #[serde(default)]
    pub warmup_settle_s: f64,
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
            warmup_settle_s: 0.0,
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
    /// GPU time between consecutive calls of one submission, from one call's end stamp to
    /// the next one's begin stamp (the next call's untimed preparation included), in ns.
    pub gaps_ns: Vec<f64>,
    /// Host time spent recording and submitting the timed calls, per call, in ns.
    pub host_ns_per_call: Option<f64>,
}

/// Calls per submission at most (two timestamp queries each).
const MAX_BATCH: u32 = 256;

/// A batch goes to the GPU in submissions of this many calls, so that the GPU starts on the
/// first calls while the host records the rest.
const SUBMIT_CALLS: u32 = 16;

/// GPU work aimed at per submission, in seconds: enough that submitting and reading back cost
/// little beside it.
const BATCH_S: f64 = 0.02;

/// Calls per submission for calls of about `per_call_s` each.
fn batch_for(per_call_s: f64) -> u32 {
    if per_call_s.is_finite() && per_call_s > 0.0 {
        (BATCH_S / per_call_s).clamp(1.0, MAX_BATCH as f64) as u32
    } else {
        1
    }
}

/// A warm-up batch that improves the time per call by more than this is progress.
pub const SETTLE_GAIN: f64 = 0.02;

/// The longest the settle rule may run past the minimum warm-up.
const WARMUP_MAX_S: f64 = 5.0;

/// Warm-up batches stop doubling once one takes this long.
const WARMUP_BATCH_S: f64 = 0.01;

/// Warm-up calls in batches that double (up to 1024 calls, or until a batch takes
/// WARMUP_BATCH_S) for at least `seconds` of wall time, and then until the wall time per call
/// has not improved by more than SETTLE_GAIN for `settle_s` (at most WARMUP_MAX_S longer), so
/// that the GPU is at its loaded clock when sampling starts. Returns the wall time per call of
/// the last batch (None when it made none).
fn warm_up_for<F>(
    ctx: &GpuContext,
    seconds: f64,
    settle_s: f64,
    encode_call: &mut F,
) -> Result<Option<f64>, GpuError>
where
    F: FnMut(&mut wgpu::CommandEncoder, Option<PassTimestamps<'_>>) -> Result<(), GpuError>,
{
    let (seconds, settle_s) = (seconds.max(0.0), settle_s.max(0.0));
    if !(seconds > 0.0 || settle_s > 0.0) {
        return Ok(None);
    }
    let start = Instant::now();
    let mut batch = 1u32;
    let mut per_call = None;
    let mut settle = Settle::default();
    while !settle.done(start.elapsed().as_secs_f64(), seconds, settle_s) {
        let t = Instant::now();
        let mut enc = ctx.device.create_command_encoder(&Default::default());
        for _ in 0..batch {
            encode_call(&mut enc, None)?;
        }
        ctx.queue.submit([enc.finish()]);
        ctx.wait()?;
        let wall = t.elapsed().as_secs_f64();
        let this = wall / batch as f64;
        settle.record(start.elapsed().as_secs_f64(), this);
        per_call = Some(this);
        if wall < WARMUP_BATCH_S {
            batch = (batch * 2).min(1024);
        }
    }
    Ok(per_call)
}

/// Brings the GPU to its loaded clock before work that cannot warm up on itself (the steps of
/// `run`, which change the state): calib-fma on its own scratch state, by the warm-up rule of
/// the sweep's points (at least `min_s`, then until the time per call stops improving for
/// `settle_s`). Returns the seconds it took.
pub fn warm_clock(ctx: &GpuContext, min_s: f64, settle_s: f64) -> Result<f64, GpuError> {
    use crate::gpu::shader::ShaderChecks;
    use crate::kernels::pipelines::{DeviceState, PipelineKey, Pipelines};
    use crate::kernels::KernelId;
    let t = Instant::now();
    if !(min_s > 0.0 || settle_s > 0.0) {
        return Ok(0.0);
    }
    let key = PipelineKey::new(KernelId::CalibFma, 256, ShaderChecks::Checked);
    let mut state = DeviceState::new(crate::gpu::GpuState::calibration(ctx, 1 << 20)?);
    state.set_params(ctx, key.workgroup, 0);
    let mut pipelines = Pipelines::new();
    pipelines.get(ctx, key)?;
    warm_up_for(ctx, min_s, settle_s, &mut |enc, ts| {
        pipelines.encode(ctx, enc, &mut state, key, ts)
    })?;
    Ok(t.elapsed().as_secs_f64())
}

/// The warm-up's stop rule: the time per call at the last progress, and when that was. A time
/// more than SETTLE_GAIN below the reference is progress and becomes the reference, so a clock
/// that speeds up by 1% a batch still counts once its gains add up to SETTLE_GAIN.
#[derive(Default)]
struct Settle {
    reference: Option<f64>,
    progress_at: f64,
}

impl Settle {
    fn record(&mut self, elapsed_s: f64, per_call_s: f64) {
        match self.reference {
            Some(r) if per_call_s >= r * (1.0 - SETTLE_GAIN) => {}
            _ => {
                self.reference = Some(per_call_s);
                self.progress_at = elapsed_s;
            }
        }
    }

    /// Whether warm-up may stop at `elapsed_s`: at least `min_s` passed and no progress for
    /// `settle_s`; or the settle rule has run WARMUP_MAX_S past `min_s` (the cap bounds the
    /// settling, never the minimum a caller asked for).
    fn done(&self, elapsed_s: f64, min_s: f64, settle_s: f64) -> bool {
        elapsed_s >= min_s
            && (elapsed_s - self.progress_at >= settle_s || elapsed_s >= min_s + WARMUP_MAX_S)
    }
}

/// One query set with its resolve and readback buffers. Two alternate: the GPU runs one batch
/// of calls while the host reads the stamps of the batch before, so that the GPU does not idle
/// through each readback.
struct StampSet {
    query_set: wgpu::QuerySet,
    resolve: wgpu::Buffer,
    readback: wgpu::Buffer,
    /// Calls of the batch in flight (0: none).
    calls: u32,
    /// The submission that copies the batch's stamps into `readback`.
    copied: Option<wgpu::SubmissionIndex>,
}

impl StampSet {
    fn new(ctx: &GpuContext) -> Self {
        let (query_set, resolve) = timestamp_queries(ctx, "atoms:timestamps", 2 * MAX_BATCH);
        Self {
            query_set,
            resolve,
            readback: ctx.device.create_buffer(&wgpu::BufferDescriptor {
                label: Some("atoms:timestamps:readback"),
                size: 2 * MAX_BATCH as u64 * 8,
                usage: wgpu::BufferUsages::MAP_READ | wgpu::BufferUsages::COPY_DST,
                mapped_at_creation: false,
            }),
            calls: 0,
            copied: None,
        }
    }

    /// Records `batch` calls writing this set's stamps and submits them, then, in a later
    /// submission (reading them in the same one can give zeros, wgpu #6406), the copy out.
    /// Returns the host time it took.
    fn submit<F>(
        &mut self,
        ctx: &GpuContext,
        batch: u32,
        encode_call: &mut F,
    ) -> Result<Duration, GpuError>
    where
        F: FnMut(&mut wgpu::CommandEncoder, Option<PassTimestamps<'_>>) -> Result<(), GpuError>,
    {
        let t = Instant::now();
        let mut enc = ctx.device.create_command_encoder(&Default::default());
        for c in 0..batch {
            let ts = PassTimestamps {
                query_set: &self.query_set,
                begin: Some(2 * c),
                end: Some(2 * c + 1),
            };
            encode_call(&mut enc, Some(ts))?;
            if (c + 1) % SUBMIT_CALLS == 0 && c + 1 < batch {
                let full = std::mem::replace(
                    &mut enc,
                    ctx.device.create_command_encoder(&Default::default()),
                );
                ctx.queue.submit([full.finish()]);
            }
        }
        enc.resolve_query_set(&self.query_set, 0..2 * batch, &self.resolve, 0);
        ctx.queue.submit([enc.finish()]);
        let mut copy = ctx.device.create_command_encoder(&Default::default());
        copy.copy_buffer_to_buffer(&self.resolve, 0, &self.readback, 0, 2 * batch as u64 * 8);
        self.copied = Some(ctx.queue.submit([copy.finish()]));
        self.calls = batch;
        Ok(t.elapsed())
    }

    /// Waits for the batch in flight and returns its stamps, two per call.
    fn read(&mut self, ctx: &GpuContext) -> Result<Vec<u64>, GpuError> {
        let mut ticks: Vec<u64> =
            map_and_read_after(ctx, &self.readback, "timestamps", self.copied.take())?;
        ticks.truncate(2 * self.calls as usize);
        self.calls = 0;
        Ok(ticks)
    }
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
    let mut per_call_s = f64::INFINITY;
    for _ in 0..settings.warmup {
        let t = Instant::now();
        let mut enc = ctx.device.create_command_encoder(&Default::default());
        encode_call(&mut enc, None)?;
        ctx.queue.submit([enc.finish()]);
        ctx.wait()?;
        per_call_s = per_call_s.min(t.elapsed().as_secs_f64());
    }
    if let Some(t) = warm_up_for(
        ctx,
        settings.warmup_s,
        settings.warmup_settle_s,
        &mut encode_call,
    )? {
        per_call_s = t;
    }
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
            gaps_ns: Vec::new(),
            host_ns_per_call: None,
        });
    }
    let period = ctx.caps.timestamp_period_ns as f64;
    let mut sets = [StampSet::new(ctx), StampSet::new(ctx)];
    // The first batch is sized from the warm-up's wall time per call, an upper bound. A batch
    // ramp (4, 8, 16, ... calls; 4ed5f5e) made many small readbacks whose fixed costs the
    // points that stop early counted as overhead (the H200's gravity at 2^24: 0.39 -> 0.76,
    // report/archive/probes/README.md); submissions of SUBMIT_CALLS keep batches large without the GPU
    // idling while the host records the first one.
    let mut batch = batch_for(per_call_s);
    let mut cur = 0;
    let (mut gaps_ns, mut host_s, mut host_calls) = (Vec::new(), 0.0, 0u32);
    loop {
        // sets[cur] is free here; sets[older] may hold the batch in flight, whose samples
        // count toward max_samples, and which may run past the budget on its own: then the
        // budget ends the point when it is read, and nothing more is submitted (a point of one
        // long call makes one call, not two).
        let older = 1 - cur;
        let in_flight = sets[older].calls;
        let n = samples.len() as u32;
        let room = settings.max_samples.saturating_sub(n + in_flight);
        let ends_point = in_flight > 0
            && start.elapsed().as_secs_f64() + in_flight as f64 * per_call_s
                >= budget.as_secs_f64();
        let more = !done(&samples) && start.elapsed() < budget * 4 && room > 0 && !ends_point;
        if more {
            let calls = batch.min(room);
            host_s += sets[cur]
                .submit(ctx, calls, &mut encode_call)?
                .as_secs_f64();
            host_calls += calls;
        }
        // Read the older batch while the new one runs; with none, stop.
        if in_flight == 0 {
            if !more {
                break;
            }
            cur = older;
            continue;
        }
        let ticks = sets[older].read(ctx)?;
        let (mut gpu_s, mut valid) = (0.0, 0usize);
        for pair in ticks.chunks_exact(2) {
            let (b, e) = (pair[0], pair[1]);
            let ns = e.saturating_sub(b) as f64 * period;
            if b == 0 || e == 0 || e <= b || !samples.push(ns) {
                n_invalid += 1;
            } else {
                gpu_s += ns * 1e-9;
                valid += 1;
            }
        }
        gaps_ns.extend(call_gaps(&ticks, SUBMIT_CALLS).map(|t| t as f64 * period));
        if valid > 0 {
            per_call_s = gpu_s / valid as f64;
        }
        batch = batch_for(per_call_s);
        cur = older;
    }
    Ok(Measured {
        method: TimingMethod::GpuTimestamp,
        samples,
        n_invalid,
        loop_wall_s: start.elapsed().as_secs_f64(),
        gaps_ns,
        host_ns_per_call: (host_calls > 0).then(|| host_s * 1e9 / host_calls as f64),
    })
}

/// The ticks between each call's end stamp and the next call's begin stamp in one batch's
/// stamps (begin, end per call) whose calls went to the GPU `per_submission` at a time: only
/// pairs within one submission (a pair across two holds the submission's own latency), and
/// none with a missing or out-of-order stamp.
fn call_gaps(ticks: &[u64], per_submission: u32) -> impl Iterator<Item = u64> + '_ {
    let per = per_submission.max(1) as usize;
    ticks
        .chunks_exact(2)
        .zip(ticks.chunks_exact(2).skip(1))
        .enumerate()
        .filter(move |(c, _)| (c + 1) % per != 0)
        .filter_map(|(_, (a, b))| {
            let (end, next) = (a[1], b[0]);
            (a[0] != 0 && end != 0 && next >= end).then(|| next - end)
        })
}

#[cfg(test)]
mod tests {
    use super::{call_gaps, Settle, WARMUP_MAX_S};

    #[test]
    fn warm_up_goes_on_while_the_time_per_call_still_improves() {
        let mut s = Settle::default();
        assert!(!s.done(0.0, 0.2, 0.3), "nothing measured yet");
        // A clock at a third of its loaded speed, then a step up at 0.4 s.
        for (t, per_call) in [(0.05, 3.0), (0.1, 3.0), (0.2, 2.99), (0.4, 1.0)] {
            s.record(t, per_call);
        }
        assert!(!s.done(0.45, 0.2, 0.3), "0.05 s after the step");
        s.record(0.6, 0.995);
        assert!(
            !s.done(0.65, 0.2, 0.3),
            "a 0.5% gain is noise, not progress"
        );
        assert!(s.done(0.71, 0.2, 0.3), "0.31 s without progress");
        // Without a settle time, the minimum alone; with one, a cap.
        assert!(!Settle::default().done(0.1, 0.2, 0.0));
        assert!(Settle::default().done(0.2, 0.2, 0.0));
        let mut slow = Settle::default();
        for k in 0..100 {
            slow.record(k as f64 * 0.1, 10.0 - k as f64 * 0.09);
        }
        assert!(slow.done(0.2 + WARMUP_MAX_S, 0.2, 0.3), "capped");
        assert!(
            !slow.done(WARMUP_MAX_S, 0.2, 0.3),
            "the cap counts from the minimum"
        );
        // A longer minimum than the cap is kept.
        assert!(!Settle::default().done(WARMUP_MAX_S + 1.0, WARMUP_MAX_S + 2.0, 0.0));
        // Gains of 1% a batch are progress once they add up to 2%.
        let mut creep = Settle::default();
        for k in 0..10 {
            creep.record(0.1 * k as f64, 0.99f64.powi(k));
        }
        assert!(!creep.done(0.95, 0.2, 0.3), "still creeping at 0.8 s");
        assert!(creep.done(1.25, 0.2, 0.3));
    }

    #[test]
    fn gaps_run_from_one_calls_end_to_the_next_calls_begin() {
        // Calls at [10, 20], [25, 40], [40, 41]; a zero stamp drops the gaps beside it.
        let gaps: Vec<u64> = call_gaps(&[10, 20, 25, 40, 40, 41], 16).collect();
        assert_eq!(gaps, [5, 0]);
        let gaps: Vec<u64> = call_gaps(&[10, 0, 25, 40, 45, 50], 16).collect();
        assert_eq!(gaps, [5]);
        // A begin stamp before the previous end (a clock that went back) is not a gap.
        assert_eq!(call_gaps(&[10, 20, 15, 30], 16).count(), 0);
        assert_eq!(call_gaps(&[10, 20], 16).count(), 0);
        // Two calls a submission: the pair across submissions (110 -> 112) is left out.
        let gaps: Vec<u64> = call_gaps(&[10, 20, 100, 110, 112, 120], 2).collect();
        assert_eq!(gaps, [80]);
        let gaps: Vec<u64> = call_gaps(&[10, 20, 22, 30, 100, 110, 113, 120], 2).collect();
        assert_eq!(gaps, [2, 3]);
    }
}
