//! Our own exclusive prefix scan of u32 arrays of any length, in WGSL
//! (`shaders/grid_scan.wgsl`, `grid_scan_add.wgsl`): the counting sort of the grid turns
//! per-cell atom counts into the first slot of every cell with it.
//!
//! One level scans blocks of `WG * SCAN_ITEMS` elements, one workgroup each, in place, and
//! writes each block's total to a sums array; the sums array is the next level's input, and so
//! on until a level has one block. The add-back passes then run from the top level down, each
//! adding the scanned block sums of the level above to its elements. Level lengths shrink by
//! the block size each time, so a scan of L elements takes 2·ceil(log_B(L)) − 1 dispatches.

use crate::gpu::bind::BindGroupCache;
use wgpu::util::DeviceExt;

use super::kernels::{compile, dispatch, grid_slot, GridKernel};
use crate::gpu::shader::ShaderChecks;
use crate::gpu::{read_buffer, GpuContext, GpuError};

/// Elements per scan thread; must equal `SCAN_ITEMS` in `shaders/grid_common.wgsl` (a naga
/// test checks it).
pub const SCAN_ITEMS: u32 = 16;

/// The workgroup size of the grid's own scan: fixed (and supported by every WebGPU adapter) so
/// that the scan buffers of a `GridState` do not depend on the workgroup size of the other grid
/// kernels. A scan block is then 4096 elements (SCAN_WG * SCAN_ITEMS).
pub const SCAN_WG: u32 = 256;

/// Mirror of `struct ScanParams` in `shaders/grid_common.wgsl`.
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, bytemuck::Pod, bytemuck::Zeroable, PartialEq, Eq)]
pub struct ScanParams {
    pub len: u32,
    pub n_blocks: u32,
    pub pad0: u32,
    pub pad1: u32,
}

struct ScanLevel {
    len: u32,
    n_blocks: u32,
    params: wgpu::Buffer,
    /// One total per block of this level: the data of the level above.
    sums: wgpu::Buffer,
}

/// The buffers of a scan of one length at one block size: the per-level uniforms and the block
/// sums. Made once (it allocates), used by every call.
pub struct ScanPlan {
    len: u32,
    block: u32,
    levels: Vec<ScanLevel>,
    /// The bind groups of its levels over each scanned buffer.
    bind_groups: BindGroupCache,
}

impl ScanPlan {
    /// A plan for `len` elements at scan workgroup size `wg`; `what` names the scanned array in
    /// limit errors.
    pub fn new(ctx: &GpuContext, len: u32, wg: u32, what: &str) -> Result<Self, GpuError> {
        let block = wg * SCAN_ITEMS;
        if len > u32::MAX - block {
            return Err(GpuError::Limit {
                what: format!("prefix scan of {what}"),
                limit: "u32 element indices of the scan",
                needed: len as u64,
                available: (u32::MAX - block) as u64,
            });
        }
        let mut levels = Vec::new();
        let mut level_len = len;
        while level_len > 0 {
            let n_blocks = level_len.div_ceil(block);
            let bytes = n_blocks as u64 * 4;
            ctx.check_storage_binding(
                &format!(
                    "block sums of the prefix scan of {what} (level {})",
                    levels.len()
                ),
                bytes,
            )?;
            let params = ctx
                .device
                .create_buffer_init(&wgpu::util::BufferInitDescriptor {
                    label: Some("atoms:grid:scan-params"),
                    contents: bytemuck::bytes_of(&ScanParams {
                        len: level_len,
                        n_blocks,
                        pad0: 0,
                        pad1: 0,
                    }),
                    usage: wgpu::BufferUsages::UNIFORM,
                });
            let sums = ctx.device.create_buffer(&wgpu::BufferDescriptor {
                label: Some("atoms:grid:scan-sums"),
                size: bytes,
                usage: wgpu::BufferUsages::STORAGE | wgpu::BufferUsages::COPY_SRC,
                mapped_at_creation: false,
            });
            levels.push(ScanLevel {
                len: level_len,
                n_blocks,
                params,
                sums,
            });
            if n_blocks == 1 {
                break;
            }
            level_len = n_blocks;
        }
        Ok(Self {
            len,
            block,
            levels,
            bind_groups: BindGroupCache::default(),
        })
    }

    /// Bind groups made so far for its levels.
    pub fn bind_groups_made(&self) -> usize {
        self.bind_groups.len()
    }

    /// Elements scanned.
    pub fn len(&self) -> u32 {
        self.len
    }

    pub fn is_empty(&self) -> bool {
        self.len == 0
    }

    /// Elements per block (scan workgroup size times SCAN_ITEMS).
    pub fn block(&self) -> u32 {
        self.block
    }

    /// Levels of the scan (1 when everything fits one block).
    pub fn levels(&self) -> usize {
        self.levels.len()
    }

    /// The level lengths, bottom first (for tests and reports).
    pub fn level_lengths(&self) -> Vec<u32> {
        self.levels.iter().map(|l| l.len).collect()
    }
}

/// The two scan pipelines at one workgroup size.
pub struct Scanner {
    wg: u32,
    scan: wgpu::ComputePipeline,
    add: wgpu::ComputePipeline,
}

impl Scanner {
    pub fn new(ctx: &GpuContext, wg: u32, checks: ShaderChecks) -> Result<Self, GpuError> {
        Ok(Self {
            wg,
            scan: compile(ctx, GridKernel::Scan, wg, checks, 0)?,
            add: compile(ctx, GridKernel::ScanAdd, wg, checks, 0)?,
        })
    }

    pub fn workgroup(&self) -> u32 {
        self.wg
    }

    /// A plan for `len` elements at this scanner's block size.
    pub fn plan(&self, ctx: &GpuContext, len: u32, what: &str) -> Result<ScanPlan, GpuError> {
        ScanPlan::new(ctx, len, self.wg, what)
    }

    /// Records the exclusive scan of the first `plan.len()` u32 of `data`, in place, into `pass`
    /// (one dispatch per level up, one per level down but the top).
    pub fn encode(
        &self,
        ctx: &GpuContext,
        pass: &mut wgpu::ComputePass<'_>,
        plan: &ScanPlan,
        data: &wgpu::Buffer,
    ) -> Result<(), GpuError> {
        if plan.block != self.wg * SCAN_ITEMS {
            return Err(GpuError::Kernel {
                kernel: GridKernel::Scan.name().into(),
                message: format!(
                    "scan plan made for blocks of {} elements, scanner has {}",
                    plan.block,
                    self.wg * SCAN_ITEMS
                ),
            });
        }
        if data.size() < plan.len as u64 * 4 {
            return Err(GpuError::Kernel {
                kernel: GridKernel::Scan.name().into(),
                message: format!(
                    "buffer of {} bytes is too small for a scan of {} elements",
                    data.size(),
                    plan.len
                ),
            });
        }
        let level_data = |k: usize| {
            if k == 0 {
                data
            } else {
                &plan.levels[k - 1].sums
            }
        };
        for (k, level) in plan.levels.iter().enumerate() {
            let resolve = |slot| match slot {
                grid_slot::SCAN => &level.params,
                grid_slot::SCAN_DATA => level_data(k),
                grid_slot::SCAN_SUMS => &level.sums,
                _ => unreachable!("grid-scan binds no slot {slot}"),
            };
            dispatch(
                ctx,
                pass,
                &plan.bind_groups,
                GridKernel::Scan,
                &self.scan,
                resolve,
                level.n_blocks as u64,
            )?;
        }
        for (k, level) in plan.levels.iter().enumerate().rev().skip(1) {
            let resolve = |slot| match slot {
                grid_slot::SCAN => &level.params,
                grid_slot::SCAN_DATA => level_data(k),
                grid_slot::SCAN_SUMS => &level.sums,
                _ => unreachable!("grid-scan-add binds no slot {slot}"),
            };
            dispatch(
                ctx,
                pass,
                &plan.bind_groups,
                GridKernel::ScanAdd,
                &self.add,
                resolve,
                level.n_blocks as u64,
            )?;
        }
        Ok(())
    }
}

/// The exclusive prefix scan of `values` on the GPU (wrapping u32 sums), uploaded, scanned and
/// read back: the scan on its own, for tests.
pub fn scan_exclusive(
    ctx: &GpuContext,
    scanner: &Scanner,
    values: &[u32],
) -> Result<Vec<u32>, GpuError> {
    if values.is_empty() {
        return Ok(Vec::new());
    }
    let len = u32::try_from(values.len()).map_err(|_| GpuError::Limit {
        what: "prefix scan".into(),
        limit: "u32 element indices of the scan",
        needed: values.len() as u64,
        available: u32::MAX as u64,
    })?;
    ctx.check_storage_binding(&format!("prefix scan of {len} elements"), len as u64 * 4)?;
    let plan = scanner.plan(ctx, len, "a test array")?;
    let data = ctx
        .device
        .create_buffer_init(&wgpu::util::BufferInitDescriptor {
            label: Some("atoms:grid:scan-test"),
            contents: bytemuck::cast_slice(values),
            usage: wgpu::BufferUsages::STORAGE | wgpu::BufferUsages::COPY_SRC,
        });
    let mut encoder = ctx
        .device
        .create_command_encoder(&wgpu::CommandEncoderDescriptor {
            label: Some("atoms:grid:scan-test"),
        });
    {
        let mut pass = encoder.begin_compute_pass(&wgpu::ComputePassDescriptor {
            label: Some("atoms:pass:grid-scan"),
            timestamp_writes: None,
        });
        scanner.encode(ctx, &mut pass, &plan, &data)?;
    }
    ctx.queue.submit([encoder.finish()]);
    let mut out = read_buffer::<u32>(ctx, &data, "scanned array")?;
    out.truncate(values.len());
    Ok(out)
}
