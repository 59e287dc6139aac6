//! The grid kernels' WGSL, bindings and overrides. Their sources are `ShaderSpec`s and they
//! compile through `gpu::shader::compile`, as every other kernel does.

use crate::gpu::bind::BindGroupCache;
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
    /// The per-cell atom counts, declared atomic by grid-bin: CELL_START's buffer, or a buffer
    /// of their own on a grid small enough for grid-scatter-scan.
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

/// The most entries of `cell_start` (cells + 1) that grid-scatter-scan scans in one
/// workgroup's memory (`SCATTER_SCAN_CELLS` in its WGSL; a naga test checks the bytes): 12 KiB,
/// which with 4 bytes a thread fits WebGPU's 16 KiB at every workgroup size up to 1024.
pub const SCATTER_SCAN_CELLS: u32 = 3072;

/// Every grid kernel, in the order one call runs them.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum GridKernel {
    Clear,
    Bin,
    Scan,
    ScanAdd,
    Scatter,
    ScatterScan,
    Order,
    Collision,
    Lj,
    VerletCheck,
    VerletClear,
    VerletBin,
    VerletSort,
    VerletBuild,
    VerletLj,
}

/// Everything the host knows about one grid pass: one row of [`GRID_KERNELS`].
pub struct GridKernelFacts {
    pub kernel: GridKernel,
    pub name: &'static str,
    /// `common`, its shared modules, `grid_common` (and `verlet_common` for the Verlet passes,
    /// then `verlet_max` for verlet-sort and verlet-build), then its own file.
    pub shader: ShaderSpec,
    /// The binding slots its entry point uses (its explicit layout has exactly these).
    pub bindings: &'static [u32],
    pub workgroup_bytes_per_thread: u32,
    /// Workgroup memory besides the per-thread bytes (grid-scatter-scan's counts, the word of
    /// verlet_max).
    pub workgroup_bytes_fixed: u32,
    /// Pipeline overrides besides WG, as (WGSL name, bit of `gpu::shader::options`).
    pub overrides: &'static [(&'static str, u32)],
    /// Compiled with the cutoff on (`USE_CUTOFF = 1`): the LJ searches.
    pub cutoff: bool,
    /// Belongs to the Verlet neighbour list (it imports verlet_common).
    pub verlet: bool,
}

/// A row with the common defaults: no workgroup memory, no overrides, no cutoff.
const fn pass(
    kernel: GridKernel,
    name: &'static str,
    shader: ShaderSpec,
    bindings: &'static [u32],
) -> GridKernelFacts {
    GridKernelFacts {
        kernel,
        name,
        shader,
        bindings,
        workgroup_bytes_per_thread: 0,
        workgroup_bytes_fixed: 0,
        overrides: &[],
        cutoff: false,
        verlet: false,
    }
}

const LJ_OVERRIDES: &[(&str, u32)] = &[
    ("PERIODIC", options::PERIODIC),
    ("WITH_ENERGY", options::ENERGY),
    ("ATTRACTION_ONLY", options::ATTRACTION_ONLY),
];
const GRID_LJ_OVERRIDES: &[(&str, u32)] = &[
    ("PERIODIC", options::PERIODIC),
    ("WITH_ENERGY", options::ENERGY),
    ("ATTRACTION_ONLY", options::ATTRACTION_ONLY),
    ("KICK_DRIFT", options::KICK_DRIFT),
];

/// verlet_max.wgsl's `wg_max`, the one workgroup word of verlet-sort and verlet-build.
const VERLET_MAX_BYTES: u32 = 4;

/// One row per grid pass, in [`GridKernel`] order (a test checks the order).
pub const GRID_KERNELS: &[GridKernelFacts] = &[
    pass(
        GridKernel::Clear,
        "grid-clear",
        shader!("grid_clear", ["common", "grid_common"]),
        &[GRID, CELL_START],
    ),
    pass(
        GridKernel::Bin,
        "grid-bin",
        shader!("grid_bin", ["common", "grid_common"]),
        &[PARAMS, POS, GRID, CELL_COUNT, CELL_OF, RANK],
    ),
    GridKernelFacts {
        workgroup_bytes_per_thread: 4,
        ..pass(
            GridKernel::Scan,
            "grid-scan",
            shader!("grid_scan", ["common", "grid_common", "workgroup_scan"]),
            &[SCAN, SCAN_DATA, SCAN_SUMS],
        )
    },
    pass(
        GridKernel::ScanAdd,
        "grid-scan-add",
        shader!("grid_scan_add", ["common", "grid_common"]),
        &[SCAN, SCAN_DATA, SCAN_SUMS],
    ),
    pass(
        GridKernel::Scatter,
        "grid-scatter",
        shader!("grid_scatter", ["common", "grid_common"]),
        &[PARAMS, POS, GRID, CELL_START, CELL_OF, RANK, UNSORTED],
    ),
    GridKernelFacts {
        workgroup_bytes_per_thread: 4,
        workgroup_bytes_fixed: SCATTER_SCAN_CELLS * 4,
        ..pass(
            GridKernel::ScatterScan,
            "grid-scatter-scan",
            shader!(
                "grid_scatter_scan",
                ["common", "grid_common", "workgroup_scan"]
            ),
            &[
                PARAMS, POS, GRID, CELL_START, CELL_COUNT, CELL_OF, RANK, UNSORTED,
            ],
        )
    },
    pass(
        GridKernel::Order,
        "grid-order",
        shader!("grid_order", ["common", "grid_common"]),
        &[
            PARAMS,
            GRID,
            CELL_START,
            CELL_COUNT,
            UNSORTED,
            SORTED_INDEX,
            SORTED_POS,
        ],
    ),
    GridKernelFacts {
        overrides: &[
            ("RECORD_CONTACTS", options::CONTACTS),
            ("SKIP_PAIRS", options::NO_PAIR_LIST),
        ],
        ..pass(
            GridKernel::Collision,
            "grid-collision",
            shader!("grid_collision", ["common", "pair_test", "grid_common"]),
            &[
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
        )
    },
    GridKernelFacts {
        overrides: GRID_LJ_OVERRIDES,
        cutoff: true,
        // The partial sums of an atom's SPLIT threads.
        workgroup_bytes_per_thread: 16,
        ..pass(
            GridKernel::Lj,
            "grid-lj",
            shader!(
                "grid_lj",
                [
                    "common",
                    "lj_common",
                    "lj_force_plain",
                    "lj_store",
                    "grid_common"
                ]
            ),
            &[
                PARAMS,
                POS,
                SPEED,
                FORCE,
                EPOT,
                GRID,
                CELL_START,
                CELL_OF,
                SORTED_INDEX,
                SORTED_POS,
            ],
        )
    },
    GridKernelFacts {
        overrides: &[
            ("PERIODIC", options::PERIODIC),
            ("KICK_DRIFT", options::KICK_DRIFT),
        ],
        verlet: true,
        ..pass(
            GridKernel::VerletCheck,
            "verlet-check",
            shader!(
                "verlet_check",
                [
                    "common",
                    "lj_common",
                    "lj_force_plain",
                    "grid_common",
                    "verlet_common"
                ]
            ),
            &[PARAMS, POS, SPEED, FORCE, VERLET, CTL, REF_POS],
        )
    },
    GridKernelFacts {
        verlet: true,
        ..pass(
            GridKernel::VerletClear,
            "verlet-clear",
            shader!("verlet_clear", ["common", "grid_common", "verlet_common"]),
            &[GRID, CTL, VCELL_COUNT],
        )
    },
    GridKernelFacts {
        verlet: true,
        ..pass(
            GridKernel::VerletBin,
            "verlet-bin",
            shader!("verlet_bin", ["common", "grid_common", "verlet_common"]),
            &[PARAMS, POS, GRID, VERLET, CTL, VCELL_COUNT, VCELL_ATOMS],
        )
    },
    GridKernelFacts {
        verlet: true,
        workgroup_bytes_fixed: VERLET_MAX_BYTES,
        ..pass(
            GridKernel::VerletSort,
            "verlet-sort",
            shader!(
                "verlet_sort",
                ["common", "grid_common", "verlet_common", "verlet_max"]
            ),
            &[GRID, VERLET, CTL, VCELL_COUNT, VCELL_ATOMS],
        )
    },
    GridKernelFacts {
        overrides: &[("PERIODIC", options::PERIODIC)],
        verlet: true,
        workgroup_bytes_fixed: VERLET_MAX_BYTES,
        ..pass(
            GridKernel::VerletBuild,
            "verlet-build",
            shader!(
                "verlet_build",
                [
                    "common",
                    "lj_common",
                    "grid_common",
                    "verlet_common",
                    "verlet_max"
                ]
            ),
            &[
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
        )
    },
    GridKernelFacts {
        overrides: LJ_OVERRIDES,
        cutoff: true,
        verlet: true,
        ..pass(
            GridKernel::VerletLj,
            "lj-verlet",
            shader!(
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
            &[PARAMS, POS, FORCE, EPOT, VERLET, NBR, NBR_COUNT],
        )
    },
];

impl GridKernel {
    pub const ALL: [GridKernel; GRID_KERNELS.len()] = {
        let mut all = [GridKernel::Clear; GRID_KERNELS.len()];
        let mut i = 0;
        while i < GRID_KERNELS.len() {
            all[i] = GRID_KERNELS[i].kernel;
            i += 1;
        }
        all
    };

    /// This pass's row of [`GRID_KERNELS`].
    pub const fn facts(self) -> &'static GridKernelFacts {
        &GRID_KERNELS[self as usize]
    }

    pub fn name(self) -> &'static str {
        self.facts().name
    }

    pub fn shader(self) -> ShaderSpec {
        self.facts().shader
    }

    pub fn is_verlet(self) -> bool {
        self.facts().verlet
    }

    pub fn bindings(self) -> &'static [u32] {
        self.facts().bindings
    }

    /// Bytes of workgroup memory one workgroup of `wg` threads uses.
    pub fn workgroup_bytes(self, wg: u32) -> u32 {
        self.facts().workgroup_bytes_per_thread * wg + self.facts().workgroup_bytes_fixed
    }

    pub fn overrides(self) -> &'static [(&'static str, u32)] {
        self.facts().overrides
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
    compile_with(ctx, kernel, wg, checks, options, &[])
}

/// [`compile`] with further override values (grid-lj's SPLIT).
pub fn compile_with(
    ctx: &GpuContext,
    kernel: GridKernel,
    wg: u32,
    checks: ShaderChecks,
    options: u32,
    extra: &[(&str, f64)],
) -> Result<wgpu::ComputePipeline, GpuError> {
    // The grid kernels index only within bounds established by construction: cell
    // coordinates are clamped or wrapped into the grid (grid-order recomputes grid-bin's cell
    // from the same position bits; non-finite coordinates are decided on their bits, so the
    // two agree), the counting sort gives every atom one slot below N (cell_start is the exclusive scan of the counts it was binned with, in the
    // same call), and scan indices are tested against the level's length. tests/it/grid.rs
    // runs them unchecked at odd sizes, tiny grids and atoms outside the box.
    let mut constants = vec![("WG", wg as f64)];
    if kernel.facts().cutoff {
        constants.push(("USE_CUTOFF", 1.0));
    }
    for &(name, bit) in kernel.overrides() {
        constants.push((name, if options & bit != 0 { 1.0 } else { 0.0 }));
    }
    constants.extend_from_slice(extra);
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
/// with the bind group of `cache` holding, for each slot of `kernel.bindings()`, the buffer
/// `resolve` names (made on the first call over those buffers).
pub fn dispatch<'b>(
    ctx: &GpuContext,
    pass: &mut wgpu::ComputePass<'_>,
    cache: &BindGroupCache,
    kernel: GridKernel,
    pipeline: &wgpu::ComputePipeline,
    resolve: impl Fn(u32) -> &'b wgpu::Buffer,
    groups: u64,
) -> Result<(), GpuError> {
    let dims = ctx.fold_dispatch(kernel.name(), groups)?;
    if dims[0] == 0 {
        return Ok(());
    }
    let bind_group = cache.get(ctx, kernel.name(), pipeline, kernel.bindings(), resolve);
    pass.set_pipeline(pipeline);
    pass.set_bind_group(0, &bind_group, &[]);
    pass.dispatch_workgroups(dims[0], dims[1], dims[2]);
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn rows_are_in_grid_kernel_order() {
        for (i, k) in GRID_KERNELS.iter().enumerate() {
            assert_eq!(k.kernel as usize, i, "row {i} is {:?}", k.kernel);
        }
    }
}
