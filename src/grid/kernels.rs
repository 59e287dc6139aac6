//! The grid kernels' WGSL, bindings and overrides. Their sources are `ShaderSpec`s and they
//! compile through `gpu::shader::compile`, as every other kernel does.

use crate::gpu::shader::options;
use crate::gpu::shader::slot::*;
use crate::gpu::shader::{shader, ShaderChecks, ShaderSpec};
use crate::gpu::{GpuContext, GpuError};

/// Binding slots declared by `shaders/grid_common.wgsl` (and `grid_bin.wgsl`), after the
/// 0-15 of `common.wgsl`.
pub mod grid_slot {
    pub const GRID: u32 = 16;
    pub const SCAN: u32 = 17;
    pub const SCAN_DATA: u32 = 18;
    pub const SCAN_SUMS: u32 = 19;
    pub const CELL_START: u32 = 20;
    /// The same buffer as CELL_START, declared atomic by grid-bin.
    pub const CELL_COUNT: u32 = 21;
    pub const CELL_OF: u32 = 22;
    pub const RANK: u32 = 23;
    pub const UNSORTED: u32 = 24;
    pub const SORTED_INDEX: u32 = 25;
    pub const SORTED_POS: u32 = 26;
    /// Declared by `shaders/verlet_common.wgsl`.
    pub const VERLET: u32 = 27;
    pub const CTL: u32 = 28;
    pub const VCELL_COUNT: u32 = 29;
    pub const VCELL_ATOMS: u32 = 30;
    pub const NBR: u32 = 31;
    pub const NBR_COUNT: u32 = 32;
    pub const REF_POS: u32 = 33;
}
use grid_slot::*;

/// Every grid kernel, in the order one call runs them.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum GridKernel {
    Clear,
    Bin,
    Scan,
    ScanAdd,
    Scatter,
    Order,
    Collision,
    Lj,
    VerletCheck,
    VerletClear,
    VerletBin,
    VerletBuild,
    VerletLj,
}

impl GridKernel {
    pub const ALL: [GridKernel; 13] = [
        GridKernel::Clear,
        GridKernel::Bin,
        GridKernel::Scan,
        GridKernel::ScanAdd,
        GridKernel::Scatter,
        GridKernel::Order,
        GridKernel::Collision,
        GridKernel::Lj,
        GridKernel::VerletCheck,
        GridKernel::VerletClear,
        GridKernel::VerletBin,
        GridKernel::VerletBuild,
        GridKernel::VerletLj,
    ];

    pub fn name(self) -> &'static str {
        match self {
            GridKernel::Clear => "grid-clear",
            GridKernel::Bin => "grid-bin",
            GridKernel::Scan => "grid-scan",
            GridKernel::ScanAdd => "grid-scan-add",
            GridKernel::Scatter => "grid-scatter",
            GridKernel::Order => "grid-order",
            GridKernel::Collision => "grid-collision",
            GridKernel::Lj => "grid-lj",
            GridKernel::VerletCheck => "verlet-check",
            GridKernel::VerletClear => "verlet-clear",
            GridKernel::VerletBin => "verlet-bin",
            GridKernel::VerletBuild => "verlet-build",
            GridKernel::VerletLj => "lj-verlet",
        }
    }

    /// The kernel's WGSL: `common`, its shared modules, `grid_common` (and `verlet_common` for
    /// the Verlet passes), then its own file.
    pub fn shader(self) -> ShaderSpec {
        match self {
            GridKernel::Clear => shader!("grid_clear", ["common", "grid_common"]),
            GridKernel::Bin => shader!("grid_bin", ["common", "grid_common"]),
            GridKernel::Scan => shader!("grid_scan", ["common", "grid_common"]),
            GridKernel::ScanAdd => shader!("grid_scan_add", ["common", "grid_common"]),
            GridKernel::Scatter => shader!("grid_scatter", ["common", "grid_common"]),
            GridKernel::Order => shader!("grid_order", ["common", "grid_common"]),
            GridKernel::Collision => {
                shader!("grid_collision", ["common", "pair_test", "grid_common"])
            }
            GridKernel::Lj => shader!(
                "grid_lj",
                [
                    "common",
                    "lj_common",
                    "lj_force_plain",
                    "lj_store",
                    "grid_common"
                ]
            ),
            GridKernel::VerletCheck => shader!(
                "verlet_check",
                ["common", "lj_common", "grid_common", "verlet_common"]
            ),
            GridKernel::VerletClear => {
                shader!("verlet_clear", ["common", "grid_common", "verlet_common"])
            }
            GridKernel::VerletBin => {
                shader!("verlet_bin", ["common", "grid_common", "verlet_common"])
            }
            GridKernel::VerletBuild => shader!(
                "verlet_build",
                ["common", "lj_common", "grid_common", "verlet_common"]
            ),
            GridKernel::VerletLj => shader!(
                "lj_verlet",
                [
                    "common",
                    "lj_common",
                    "lj_force_plain",
                    "lj_store",
                    "grid_common",
                    "verlet_common"
                ]
            ),
        }
    }

    /// Whether the kernel belongs to the Verlet neighbour list (it imports verlet_common).
    pub fn is_verlet(self) -> bool {
        matches!(
            self,
            GridKernel::VerletCheck
                | GridKernel::VerletClear
                | GridKernel::VerletBin
                | GridKernel::VerletBuild
                | GridKernel::VerletLj
        )
    }

    /// The binding slots the entry point uses (the automatic layout has exactly these).
    pub fn bindings(self) -> &'static [u32] {
        match self {
            GridKernel::Clear => &[GRID, CELL_START],
            GridKernel::Bin => &[PARAMS, POS, GRID, CELL_COUNT, CELL_OF, RANK],
            GridKernel::Scan | GridKernel::ScanAdd => &[SCAN, SCAN_DATA, SCAN_SUMS],
            GridKernel::Scatter => &[GRID, CELL_START, CELL_OF, RANK, UNSORTED],
            GridKernel::Order => &[
                PARAMS,
                POS,
                GRID,
                CELL_START,
                CELL_OF,
                UNSORTED,
                SORTED_INDEX,
                SORTED_POS,
            ],
            GridKernel::Collision => &[
                PARAMS,
                FLAGS,
                PAIRS,
                COUNTERS,
                CONTACTS,
                GRID,
                CELL_START,
                SORTED_INDEX,
                SORTED_POS,
            ],
            GridKernel::Lj => &[
                PARAMS,
                FORCE,
                EPOT,
                GRID,
                CELL_START,
                SORTED_INDEX,
                SORTED_POS,
            ],
            GridKernel::VerletCheck => &[PARAMS, POS, VERLET, CTL, REF_POS],
            GridKernel::VerletClear => &[GRID, CTL, VCELL_COUNT],
            GridKernel::VerletBin => &[PARAMS, POS, GRID, VERLET, CTL, VCELL_COUNT, VCELL_ATOMS],
            GridKernel::VerletBuild => &[
                PARAMS,
                POS,
                GRID,
                VERLET,
                CTL,
                VCELL_COUNT,
                VCELL_ATOMS,
                NBR,
                NBR_COUNT,
                REF_POS,
            ],
            GridKernel::VerletLj => &[PARAMS, POS, FORCE, EPOT, VERLET, NBR, NBR_COUNT],
        }
    }

    /// Bytes of workgroup memory one workgroup of `wg` threads uses.
    pub fn workgroup_bytes(self, wg: u32) -> u32 {
        match self {
            GridKernel::Scan => 4 * wg,
            _ => 0,
        }
    }

    /// Pipeline overrides besides WG, as (name, bit of `kernels::options`); grid-lj always has
    /// the cutoff on.
    pub fn overrides(self) -> &'static [(&'static str, u32)] {
        match self {
            GridKernel::Lj | GridKernel::VerletLj => &[
                ("PERIODIC", options::PERIODIC),
                ("WITH_ENERGY", options::ENERGY),
                ("ATTRACTION_ONLY", options::ATTRACTION_ONLY),
            ],
            GridKernel::VerletCheck | GridKernel::VerletBuild => &[("PERIODIC", options::PERIODIC)],
            _ => &[],
        }
    }
}

/// Compiles one grid kernel at workgroup size `wg` with `options` bits (grid-lj only), after
/// checking the workgroup against the adapter's limits. WGSL and validation errors come back as
/// errors naming the pipeline, e.g. `atoms:pipeline:grid-scan:wg256:checked`.
pub fn compile(
    ctx: &GpuContext,
    kernel: GridKernel,
    wg: u32,
    checks: ShaderChecks,
    options: u32,
) -> Result<wgpu::ComputePipeline, GpuError> {
    // The grid kernels index only within bounds established by construction: cell
    // coordinates are clamped or wrapped into the grid, the counting sort gives every atom one
    // slot below N (cell_start is the exclusive scan of the counts it was binned with, in the
    // same call), and scan indices are tested against the level's length. tests/it/grid.rs
    // runs them unchecked at odd sizes, tiny grids and atoms outside the box.
    let mut constants = vec![("WG", wg as f64)];
    if matches!(kernel, GridKernel::Lj | GridKernel::VerletLj) {
        constants.push(("USE_CUTOFF", 1.0));
    }
    for &(name, bit) in kernel.overrides() {
        constants.push((name, if options & bit != 0 { 1.0 } else { 0.0 }));
    }
    let opts = (!kernel.overrides().is_empty()).then_some(options);
    crate::gpu::shader::compile(
        ctx,
        kernel.name(),
        &kernel.shader(),
        kernel.bindings(),
        wg,
        kernel.workgroup_bytes(wg),
        checks,
        opts,
        &constants,
    )
}

/// Records one dispatch of `groups` workgroups (folded into 2-D past the per-dimension limit)
/// with a bind group holding, for each slot of `kernel.bindings()`, the buffer `resolve` names.
pub fn dispatch<'b>(
    ctx: &GpuContext,
    pass: &mut wgpu::ComputePass<'_>,
    kernel: GridKernel,
    pipeline: &wgpu::ComputePipeline,
    resolve: impl Fn(u32) -> &'b wgpu::Buffer,
    groups: u64,
) -> Result<(), GpuError> {
    let dims = ctx.fold_dispatch(kernel.name(), groups)?;
    if dims[0] == 0 {
        return Ok(());
    }
    let layout = pipeline.get_bind_group_layout(0);
    let entries: Vec<wgpu::BindGroupEntry> = kernel
        .bindings()
        .iter()
        .map(|&binding| wgpu::BindGroupEntry {
            binding,
            resource: resolve(binding).as_entire_binding(),
        })
        .collect();
    let bind_group = ctx.device.create_bind_group(&wgpu::BindGroupDescriptor {
        label: Some(&format!("atoms:bind:{}", kernel.name())),
        layout: &layout,
        entries: &entries,
    });
    pass.set_pipeline(pipeline);
    pass.set_bind_group(0, &bind_group, &[]);
    pass.dispatch_workgroups(dims[0], dims[1], dims[2]);
    Ok(())
}
