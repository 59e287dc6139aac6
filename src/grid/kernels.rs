//! The grid kernels' WGSL, bindings and compilation. A grid kernel's source is `common.wgsl`,
//! the shared modules it imports (from `gpu::shader::MODULES`), `grid_common.wgsl`, then
//! its own file: the same import idea as `ShaderSpec`, with no text substitution; per-pipeline
//! values are WGSL overrides (`WG`, the Lennard-Jones options).

use crate::gpu::shader::options;
use crate::gpu::shader::slot::*;
use crate::gpu::shader::{ShaderChecks, MODULES};
use crate::gpu::{GpuContext, GpuError};

/// The shared grid module, loaded here rather than listed in `gpu::shader::MODULES`.
pub const GRID_COMMON: &str = include_str!("../../shaders/grid_common.wgsl");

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

    fn body(self) -> &'static str {
        match self {
            GridKernel::Clear => include_str!("../../shaders/grid_clear.wgsl"),
            GridKernel::Bin => include_str!("../../shaders/grid_bin.wgsl"),
            GridKernel::Scan => include_str!("../../shaders/grid_scan.wgsl"),
            GridKernel::ScanAdd => include_str!("../../shaders/grid_scan_add.wgsl"),
            GridKernel::Scatter => include_str!("../../shaders/grid_scatter.wgsl"),
            GridKernel::Order => include_str!("../../shaders/grid_order.wgsl"),
            GridKernel::Collision => include_str!("../../shaders/grid_collision.wgsl"),
            GridKernel::Lj => include_str!("../../shaders/grid_lj.wgsl"),
            GridKernel::VerletCheck => include_str!("../../shaders/verlet_check.wgsl"),
            GridKernel::VerletClear => include_str!("../../shaders/verlet_clear.wgsl"),
            GridKernel::VerletBin => include_str!("../../shaders/verlet_bin.wgsl"),
            GridKernel::VerletBuild => include_str!("../../shaders/verlet_build.wgsl"),
            GridKernel::VerletLj => include_str!("../../shaders/lj_verlet.wgsl"),
        }
    }

    /// The file stem under `shaders/`.
    pub fn file(self) -> &'static str {
        match self {
            GridKernel::Clear => "grid_clear",
            GridKernel::Bin => "grid_bin",
            GridKernel::Scan => "grid_scan",
            GridKernel::ScanAdd => "grid_scan_add",
            GridKernel::Scatter => "grid_scatter",
            GridKernel::Order => "grid_order",
            GridKernel::Collision => "grid_collision",
            GridKernel::Lj => "grid_lj",
            GridKernel::VerletCheck => "verlet_check",
            GridKernel::VerletClear => "verlet_clear",
            GridKernel::VerletBin => "verlet_bin",
            GridKernel::VerletBuild => "verlet_build",
            GridKernel::VerletLj => "lj_verlet",
        }
    }

    /// The shared modules of `gpu::shader::MODULES` imported between `common` and
    /// `grid_common`.
    pub fn imports(self) -> &'static [&'static str] {
        match self {
            GridKernel::Collision => &["pair_test"],
            GridKernel::Lj | GridKernel::VerletLj => &["lj_common", "lj_force_plain", "lj_store"],
            GridKernel::VerletCheck | GridKernel::VerletBuild => &["lj_common"],
            _ => &[],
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

    /// The full WGSL handed to wgpu/naga: common, the imports, grid_common, the kernel.
    pub fn source(self) -> String {
        let mut out = String::new();
        for import in std::iter::once(&"common").chain(self.imports()) {
            let (_, text) = MODULES
                .iter()
                .find(|(name, _)| name == import)
                .unwrap_or_else(|| {
                    panic!(
                        "grid kernel {} imports unknown module {import}",
                        self.name()
                    )
                });
            out.push_str(&format!("// ---- module {import} ----\n"));
            out.push_str(text);
            out.push('\n');
        }
        out.push_str("// ---- module grid_common ----\n");
        out.push_str(GRID_COMMON);
        out.push('\n');
        if self.is_verlet() {
            let (_, text) = MODULES
                .iter()
                .find(|(name, _)| *name == "verlet_common")
                .expect("verlet_common is in gpu::shader::MODULES");
            out.push_str("// ---- module verlet_common ----\n");
            out.push_str(text);
            out.push('\n');
        }
        out.push_str(&format!("// ---- kernel {} ----\n", self.file()));
        out.push_str(self.body());
        out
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
    let name = kernel.name();
    if wg == 0 || wg > ctx.caps.max_invocations_per_workgroup.min(1024) {
        return Err(GpuError::Limit {
            what: format!("kernel {name} with workgroup size {wg}"),
            limit: "max_compute_invocations_per_workgroup",
            needed: wg as u64,
            available: ctx.caps.max_invocations_per_workgroup.min(1024) as u64,
        });
    }
    ctx.check_workgroup(name, wg, kernel.workgroup_bytes(wg))?;
    let source = kernel.source();
    let mut label = format!("atoms:pipeline:{name}:wg{wg}:{checks}");
    if !kernel.overrides().is_empty() {
        label.push_str(&format!(":opt{options}"));
    }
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
    crate::gpu::shader::build_pipeline(ctx, label, source, checks, &constants)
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
