//! Uniform-grid cell lists: collision detection and Lennard-Jones forces in O(N) instead of the
//! all-pairs kernels' O(N²), with the same results.
//!
//! One call runs three phases, each one compute pass (so each can be timed on its own):
//!
//! 1. **Binning** (`grid_clear.wgsl`, `grid_bin.wgsl`): every atom's cell, and the number of
//!    atoms in every cell (an atomic histogram).
//! 2. **Sort** (`grid_scan.wgsl`, `grid_scan_add.wgsl`, `grid_scatter.wgsl`, `grid_order.wgsl`):
//!    a counting sort of the atoms by cell. Our own exclusive prefix scan (see [`scan`]) turns
//!    the counts into the first slot of every cell (`cell_start`, whose last entry is N), the
//!    scatter gives every atom a slot of its cell, and grid-order sorts each cell's atoms by
//!    index, which makes the order deterministic, while copying positions into cell order
//!    (`sorted_pos`) so that the search reads neighbouring memory.
//! 3. **Search** (`grid_collision.wgsl` or `grid_lj.wgsl`): one thread per sorted atom visits
//!    the distinct cells of the 3×3×3 block around its cell, as 9 contiguous ranges of sorted
//!    atoms. Walls drop the cells outside the grid; a periodic grid wraps, and an axis of fewer
//!    than 3 cells visits each of its cells once.
//!
//! Cells are at least the interaction range wide (2 radii for collisions, the cutoff rc for
//! Lennard-Jones; a margin of [`WIDTH_MARGIN`] covers f32 rounding), so every partner of an atom
//! is in the block. Collision detection records exactly the pairs of collision-v1/v2/v3
//! (`record_hit`, same f32 test, lower index first), so the freeze and elastic responses run
//! unchanged after it. Lennard-Jones writes `force` (and `epot`) at each atom's original index,
//! in lj-v1's layout and units, summing in a fixed order (cells by z, y, x offset; atoms in a
//! cell by index): the forces are bitwise reproducible from run to run, and equal lj-v1's with
//! the cutoff to f32 rounding (the same terms, added in another order).

pub mod kernels;
pub mod scan;
pub mod verlet;

use std::collections::HashMap;

use wgpu::util::DeviceExt;

use crate::gpu::shader::options;
use crate::gpu::shader::PassTimestamps;
use crate::gpu::shader::ShaderChecks;
use crate::gpu::{read_buffer, GpuContext, GpuError, GpuState};
use kernels::{compile, dispatch, grid_slot, GridKernel};
use scan::{ScanPlan, Scanner, SCAN_WG};

/// Cells are at least `range * (1 + WIDTH_MARGIN)` wide. Cell coordinates are computed in f32
/// as floor((p − origin) · cells per length); two atoms less than `range` apart then land at
/// most one cell apart as long as the relative rounding of that product (about 2^-22 times the
/// cell coordinate) stays below the margin: up to about 4000 cells per axis, beyond what the
/// cell count limit allows.
pub const WIDTH_MARGIN: f64 = 1e-3;

/// The default cell width is also at least (V / (N · MAX_CELLS_PER_ATOM))^(1/3): a sparse scene
/// (a gas, whose collision range is small next to the atom spacing) would otherwise have many
/// empty cells per atom, which the binning and the scan pay for while the search gains little.
/// Measured on lavapipe for the 64k random gas (2r = 0.4, ρ = 0.8): 20 cells per atom (cells of
/// 2r) took 124 ms per call, 7.5 cells per atom 70 ms, 1 cell per atom 137 ms (the search then
/// tests 27 candidates per atom instead of 3.4). See [`GridState::with_width`] to choose the
/// width yourself.
pub const MAX_CELLS_PER_ATOM: f64 = 8.0;

/// Mirror of `struct GridParams` in `shaders/grid_common.wgsl`; a naga test checks the layout.
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, bytemuck::Pod, bytemuck::Zeroable, PartialEq)]
pub struct GridParams {
    pub dims: [u32; 4],
    pub origin: [f32; 4],
    pub inv_width: [f32; 4],
    pub periodic: u32,
    pub n_atoms: u32,
    pub pad0: u32,
    pub pad1: u32,
}

/// The grid's phases, each one compute pass.
#[derive(
    Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord, serde::Serialize, serde::Deserialize,
)]
#[serde(rename_all = "kebab-case")]
pub enum Phase {
    /// Cell index of every atom and the per-cell histogram.
    Binning,
    /// Prefix scan, scatter, deterministic order and position reorder.
    Sort,
    /// The 27-cell pair search (collisions) or force sum (Lennard-Jones).
    Search,
}

impl Phase {
    pub const ALL: [Phase; 3] = [Phase::Binning, Phase::Sort, Phase::Search];

    /// Index into [`PhaseTimestamps::phases`].
    pub fn index(self) -> usize {
        self as usize
    }

    pub fn name(self) -> &'static str {
        match self {
            Phase::Binning => "binning",
            Phase::Sort => "sort",
            Phase::Search => "search",
        }
    }
}

/// Where to write timestamps: one (begin, end) pair of query indices per phase, indexed by
/// [`Phase::index`], so that the sweep can time the phases apart and the whole call (from the
/// binning's begin to the search's end).
pub struct PhaseTimestamps<'a> {
    pub query_set: &'a wgpu::QuerySet,
    pub phases: [(u32, u32); 3],
}

/// Timestamp writes of one call, per phase pass (the internal form of both kinds of request).
struct Writes<'a> {
    query_set: &'a wgpu::QuerySet,
    phases: [(Option<u32>, Option<u32>); 3],
}

impl<'a> Writes<'a> {
    fn phases(t: &PhaseTimestamps<'a>) -> Self {
        Self {
            query_set: t.query_set,
            phases: t.phases.map(|(b, e)| (Some(b), Some(e))),
        }
    }

    /// `begin` at the start of the binning, `end` at the end of the search.
    fn span(t: &PassTimestamps<'a>) -> Self {
        Self {
            query_set: t.query_set,
            phases: [(t.begin, None), (None, None), (None, t.end)],
        }
    }
}

/// The grid of one state: its geometry, the cell lists and the sorted copies of the atoms.
/// Buffers are sized for the state's atom count and the grid's cell count, checked against the
/// adapter's limits before anything is allocated.
pub struct GridState {
    n_atoms: u32,
    dims: [u32; 3],
    n_cells: u32,
    periodic: bool,
    range: f64,
    width: [f64; 3],
    min_ext: [f64; 3],
    max_ext: [f64; 3],
    params: GridParams,
    params_buf: wgpu::Buffer,
    cell_start: wgpu::Buffer,
    cell_of: wgpu::Buffer,
    rank: wgpu::Buffer,
    unsorted: wgpu::Buffer,
    sorted_index: wgpu::Buffer,
    sorted_pos: wgpu::Buffer,
    scan: ScanPlan,
}

/// The scan workgroup size on this adapter (SCAN_WG unless the adapter allows fewer threads).
fn scan_workgroup(ctx: &GpuContext) -> u32 {
    SCAN_WG.min(ctx.caps.max_invocations_per_workgroup).max(1)
}

fn grid_error(message: String) -> GpuError {
    GpuError::Kernel {
        kernel: "grid".into(),
        message,
    }
}

impl GridState {
    /// A grid over the box [min_ext, max_ext] (walls) or the periodic box of that extent, with
    /// cells at least `range` wide, and at least [`GridState::default_width`] wide.
    pub fn new(
        ctx: &GpuContext,
        state: &GpuState,
        range: f64,
        min_ext: [f64; 3],
        max_ext: [f64; 3],
        periodic: bool,
    ) -> Result<Self, GpuError> {
        let volume: f64 = (0..3).map(|c| max_ext[c] - min_ext[c]).product();
        let width = Self::default_width(state.n_atoms as usize, volume, range);
        Self::with_width(ctx, state, range, width, min_ext, max_ext, periodic)
    }

    /// The default cell width for N atoms in `volume` at interaction range `range`:
    /// max(range, (volume / (N · MAX_CELLS_PER_ATOM))^(1/3)).
    pub fn default_width(n_atoms: usize, volume: f64, range: f64) -> f64 {
        let sparse = if n_atoms > 0 && volume.is_finite() && volume > 0.0 {
            (volume / (n_atoms as f64 * MAX_CELLS_PER_ATOM)).cbrt()
        } else {
            0.0
        };
        range.max(sparse)
    }

    /// A grid whose cells are at least max(range, width) · (1 + WIDTH_MARGIN) wide: each axis of
    /// extent L gets floor(L / that) cells (at least 1), so cells fill the box exactly.
    pub fn with_width(
        ctx: &GpuContext,
        state: &GpuState,
        range: f64,
        width: f64,
        min_ext: [f64; 3],
        max_ext: [f64; 3],
        periodic: bool,
    ) -> Result<Self, GpuError> {
        let (dims, cell) = cell_geometry(range, width, min_ext, max_ext)?;
        let n_cells = dims[0] * dims[1] * dims[2];
        let n = state.n_atoms as u64;
        ctx.check_storage_binding(
            &format!("cell starts of a grid of {n_cells} cells"),
            (n_cells as u64 + 1) * 4,
        )?;
        ctx.check_storage_binding(
            &format!("cell-sorted positions of {n} atoms"),
            n.max(1) * 16,
        )?;
        ctx.check_storage_binding(&format!("cell indices of {n} atoms"), n.max(1) * 4)?;
        let scan = ScanPlan::new(
            ctx,
            n_cells + 1,
            scan_workgroup(ctx),
            &format!("the cell counts of {n_cells} cells"),
        )?;
        let params = grid_params(dims, cell, min_ext, periodic, state.n_atoms);
        let params_buf = ctx
            .device
            .create_buffer_init(&wgpu::util::BufferInitDescriptor {
                label: Some("atoms:grid:params"),
                contents: bytemuck::bytes_of(&params),
                usage: wgpu::BufferUsages::UNIFORM,
            });
        let storage = |label: &str, bytes: u64| {
            ctx.device.create_buffer(&wgpu::BufferDescriptor {
                label: Some(label),
                size: bytes,
                usage: wgpu::BufferUsages::STORAGE | wgpu::BufferUsages::COPY_SRC,
                mapped_at_creation: false,
            })
        };
        Ok(Self {
            n_atoms: state.n_atoms,
            dims,
            n_cells,
            periodic,
            range,
            width: cell,
            min_ext,
            max_ext,
            params,
            params_buf,
            cell_start: storage("atoms:grid:cell-start", (n_cells as u64 + 1) * 4),
            cell_of: storage("atoms:grid:cell-of", n.max(1) * 4),
            rank: storage("atoms:grid:rank", n.max(1) * 4),
            unsorted: storage("atoms:grid:unsorted", n.max(1) * 4),
            sorted_index: storage("atoms:grid:sorted-index", n.max(1) * 4),
            sorted_pos: storage("atoms:grid:sorted-pos", n.max(1) * 16),
            scan,
        })
    }

    /// Cells per axis.
    pub fn dims(&self) -> [u32; 3] {
        self.dims
    }

    pub fn n_cells(&self) -> u32 {
        self.n_cells
    }

    /// The cell width per axis, in length units.
    pub fn cell_width(&self) -> [f64; 3] {
        self.width
    }

    /// The interaction range the grid was built for.
    pub fn range(&self) -> f64 {
        self.range
    }

    pub fn periodic(&self) -> bool {
        self.periodic
    }

    pub fn n_atoms(&self) -> u32 {
        self.n_atoms
    }

    /// The box the grid covers.
    pub fn extent(&self) -> ([f64; 3], [f64; 3]) {
        (self.min_ext, self.max_ext)
    }

    /// The uniform as uploaded.
    pub fn params(&self) -> &GridParams {
        &self.params
    }

    /// Levels of the prefix scan over the cell counts.
    pub fn scan_levels(&self) -> usize {
        self.scan.levels()
    }

    /// Reads the cell lists back after a call.
    pub fn read_cells(&self, ctx: &GpuContext) -> Result<CellLists, GpuError> {
        let cell_start = read_buffer::<u32>(ctx, &self.cell_start, "grid cell starts")?;
        let mut cell_of = read_buffer::<u32>(ctx, &self.cell_of, "grid cell indices")?;
        let mut sorted_index = read_buffer::<u32>(ctx, &self.sorted_index, "grid sorted indices")?;
        cell_of.truncate(self.n_atoms as usize);
        sorted_index.truncate(self.n_atoms as usize);
        Ok(CellLists {
            cell_start,
            cell_of,
            sorted_index,
        })
    }

    /// Reads the cell-sorted positions back (xyzw per slot).
    pub fn read_sorted_pos(&self, ctx: &GpuContext) -> Result<Vec<[f32; 4]>, GpuError> {
        let raw = read_buffer::<f32>(ctx, &self.sorted_pos, "grid sorted positions")?;
        Ok(raw
            .chunks_exact(4)
            .take(self.n_atoms as usize)
            .map(|c| [c[0], c[1], c[2], c[3]])
            .collect())
    }

    fn resolve<'b>(&'b self, state: &'b GpuState) -> impl Fn(u32) -> &'b wgpu::Buffer {
        move |slot| match slot {
            grid_slot::GRID => &self.params_buf,
            grid_slot::CELL_START | grid_slot::CELL_COUNT => &self.cell_start,
            grid_slot::CELL_OF => &self.cell_of,
            grid_slot::RANK => &self.rank,
            grid_slot::UNSORTED => &self.unsorted,
            grid_slot::SORTED_INDEX => &self.sorted_index,
            grid_slot::SORTED_POS => &self.sorted_pos,
            _ => state.buffer(slot),
        }
    }
}

/// The cell lists of the last call, read back (for tests and studies).
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct CellLists {
    /// n_cells + 1 entries: the first slot of every cell, then N.
    pub cell_start: Vec<u32>,
    /// The cell of every atom (original index).
    pub cell_of: Vec<u32>,
    /// The atom in every slot: by cell, and by index within a cell.
    pub sorted_index: Vec<u32>,
}

/// The search a call ends with.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum GridSearch {
    Collision,
    /// Lennard-Jones with these `kernels::options` bits.
    Lj(u32),
}

/// The grid's compiled pipelines, at one workgroup size and shader-checks mode (the scan runs at
/// its own fixed workgroup size, [`SCAN_WG`]); Lennard-Jones variants are compiled once per
/// option set, on first use.
pub struct GridPipelines {
    workgroup: u32,
    checks: ShaderChecks,
    scanner: Scanner,
    clear: wgpu::ComputePipeline,
    bin: wgpu::ComputePipeline,
    scatter: wgpu::ComputePipeline,
    order: wgpu::ComputePipeline,
    collision: wgpu::ComputePipeline,
    lj: HashMap<u32, wgpu::ComputePipeline>,
}

/// Option bits grid-lj understands (CUTOFF is implied and accepted).
const LJ_OPTIONS: u32 =
    options::CUTOFF | options::PERIODIC | options::ENERGY | options::ATTRACTION_ONLY;

impl GridPipelines {
    pub fn new(ctx: &GpuContext, workgroup: u32, checks: ShaderChecks) -> Result<Self, GpuError> {
        Ok(Self {
            workgroup,
            checks,
            scanner: Scanner::new(ctx, scan_workgroup(ctx), checks)?,
            clear: compile(ctx, GridKernel::Clear, workgroup, checks, 0)?,
            bin: compile(ctx, GridKernel::Bin, workgroup, checks, 0)?,
            scatter: compile(ctx, GridKernel::Scatter, workgroup, checks, 0)?,
            order: compile(ctx, GridKernel::Order, workgroup, checks, 0)?,
            collision: compile(ctx, GridKernel::Collision, workgroup, checks, 0)?,
            lj: HashMap::new(),
        })
    }

    pub fn workgroup(&self) -> u32 {
        self.workgroup
    }

    pub fn checks(&self) -> ShaderChecks {
        self.checks
    }

    /// Compiles (once) the grid-lj variant for `options` and checks the bits.
    pub fn lj_pipeline(
        &mut self,
        ctx: &GpuContext,
        options: u32,
    ) -> Result<&wgpu::ComputePipeline, GpuError> {
        if options & !LJ_OPTIONS != 0 {
            return Err(GpuError::Kernel {
                kernel: GridKernel::Lj.name().into(),
                message: format!("unknown option bits {:#x} (grid-lj takes CUTOFF, PERIODIC, ENERGY, ATTRACTION_ONLY)", options & !LJ_OPTIONS),
            });
        }
        let key = options & !options::CUTOFF;
        if !self.lj.contains_key(&key) {
            let p = compile(ctx, GridKernel::Lj, self.workgroup, self.checks, key)?;
            self.lj.insert(key, p);
        }
        Ok(&self.lj[&key])
    }

    /// Collision detection through the grid, writing exactly what collision-v1/v2/v3 write:
    /// `record_hit(i, j)` for every pair i < j closer than 2 radii (flags, contact lists, pair
    /// list, counters), so the freeze and elastic responses run unchanged after it. The caller
    /// clears counters and flags first (`GpuState::encode_clear_detection`) and has uploaded
    /// `state.params`. The grid's range must be at least 2 · params.radius.
    pub fn encode_collision(
        &mut self,
        ctx: &GpuContext,
        encoder: &mut wgpu::CommandEncoder,
        state: &GpuState,
        grid: &GridState,
        timestamps: Option<&PhaseTimestamps>,
    ) -> Result<(), GpuError> {
        let writes = timestamps.map(Writes::phases);
        self.encode_call(
            ctx,
            encoder,
            state,
            grid,
            GridSearch::Collision,
            writes.as_ref(),
        )
    }

    /// Lennard-Jones forces with the cutoff through the grid, writing `state.force` (SoA, lj-v1's
    /// layout and units, 24 eps folded in) and, with ENERGY, `state.epot`, for every atom at its
    /// original index. `options` are `kernels::options` bits (PERIODIC, ENERGY, ATTRACTION_ONLY;
    /// CUTOFF is implied). Uses the uploaded `state.params` (lj_sigma2, lj_eps24, lj_eps4,
    /// lj_rc2, box_len); the grid's range must be at least the cutoff, and PERIODIC needs a
    /// periodic grid over the box of `params.box_len`. The sum order is fixed, so the forces are
    /// bitwise reproducible.
    pub fn encode_lj(
        &mut self,
        ctx: &GpuContext,
        encoder: &mut wgpu::CommandEncoder,
        state: &GpuState,
        grid: &GridState,
        options: u32,
        timestamps: Option<&PhaseTimestamps>,
    ) -> Result<(), GpuError> {
        let writes = timestamps.map(Writes::phases);
        self.encode_call(
            ctx,
            encoder,
            state,
            grid,
            GridSearch::Lj(options),
            writes.as_ref(),
        )
    }

    /// The same call as `encode_collision` / `encode_lj`, with one timestamp pair around the
    /// whole call (begin at the start of the binning, end at the end of the search), the form
    /// `bench::timing::measure` hands out.
    pub fn encode_spanned(
        &mut self,
        ctx: &GpuContext,
        encoder: &mut wgpu::CommandEncoder,
        state: &GpuState,
        grid: &GridState,
        search: GridSearch,
        timestamps: Option<PassTimestamps<'_>>,
    ) -> Result<(), GpuError> {
        let writes = timestamps.as_ref().map(Writes::span);
        self.encode_call(ctx, encoder, state, grid, search, writes.as_ref())
    }

    /// Only the binning and the sort: the cell lists and sorted positions of the current
    /// positions, for callers that run several searches on one sort (see `encode_search`).
    pub fn encode_build(
        &mut self,
        ctx: &GpuContext,
        encoder: &mut wgpu::CommandEncoder,
        state: &GpuState,
        grid: &GridState,
        timestamps: Option<&PhaseTimestamps>,
    ) -> Result<(), GpuError> {
        check_state(state, grid)?;
        let writes = timestamps.map(Writes::phases);
        self.encode_binning_and_sort(ctx, encoder, state, grid, writes.as_ref())
    }

    /// Only the search, on the cell lists of the last build of `grid` (whose positions must not
    /// have moved since).
    pub fn encode_search(
        &mut self,
        ctx: &GpuContext,
        encoder: &mut wgpu::CommandEncoder,
        state: &GpuState,
        grid: &GridState,
        search: GridSearch,
        timestamps: Option<&PhaseTimestamps>,
    ) -> Result<(), GpuError> {
        check_state(state, grid)?;
        check_search(state, grid, search)?;
        let writes = timestamps.map(Writes::phases);
        self.encode_search_pass(ctx, encoder, state, grid, search, writes.as_ref())
    }

    fn encode_call(
        &mut self,
        ctx: &GpuContext,
        encoder: &mut wgpu::CommandEncoder,
        state: &GpuState,
        grid: &GridState,
        search: GridSearch,
        writes: Option<&Writes>,
    ) -> Result<(), GpuError> {
        check_state(state, grid)?;
        check_search(state, grid, search)?;
        if let GridSearch::Lj(options) = search {
            // Compile (and check the options) before anything is recorded.
            self.lj_pipeline(ctx, options)?;
        }
        self.encode_binning_and_sort(ctx, encoder, state, grid, writes)?;
        self.encode_search_pass(ctx, encoder, state, grid, search, writes)
    }

    fn encode_binning_and_sort(
        &mut self,
        ctx: &GpuContext,
        encoder: &mut wgpu::CommandEncoder,
        state: &GpuState,
        grid: &GridState,
        writes: Option<&Writes>,
    ) -> Result<(), GpuError> {
        let wg = self.workgroup as u64;
        let atoms = (grid.n_atoms as u64).div_ceil(wg);
        let resolve = grid.resolve(state);
        {
            let mut pass = begin_pass(encoder, Phase::Binning, writes);
            dispatch(
                ctx,
                &mut pass,
                GridKernel::Clear,
                &self.clear,
                &resolve,
                (grid.n_cells as u64 + 1).div_ceil(wg),
            )?;
            dispatch(ctx, &mut pass, GridKernel::Bin, &self.bin, &resolve, atoms)?;
        }
        {
            let mut pass = begin_pass(encoder, Phase::Sort, writes);
            self.scanner
                .encode(ctx, &mut pass, &grid.scan, &grid.cell_start)?;
            dispatch(
                ctx,
                &mut pass,
                GridKernel::Scatter,
                &self.scatter,
                &resolve,
                atoms,
            )?;
            dispatch(
                ctx,
                &mut pass,
                GridKernel::Order,
                &self.order,
                &resolve,
                atoms,
            )?;
        }
        Ok(())
    }

    fn encode_search_pass(
        &mut self,
        ctx: &GpuContext,
        encoder: &mut wgpu::CommandEncoder,
        state: &GpuState,
        grid: &GridState,
        search: GridSearch,
        writes: Option<&Writes>,
    ) -> Result<(), GpuError> {
        let atoms = (grid.n_atoms as u64).div_ceil(self.workgroup as u64);
        let (kernel, pipeline) = match search {
            GridSearch::Collision => (GridKernel::Collision, &self.collision),
            GridSearch::Lj(options) => {
                self.lj_pipeline(ctx, options)?;
                (GridKernel::Lj, &self.lj[&(options & !options::CUTOFF)])
            }
        };
        let resolve = grid.resolve(state);
        let mut pass = begin_pass(encoder, Phase::Search, writes);
        dispatch(ctx, &mut pass, kernel, pipeline, &resolve, atoms)
    }
}

/// The cells of a grid over [min_ext, max_ext] at least max(range, width) · (1 + WIDTH_MARGIN)
/// wide: per axis, floor(extent / that) cells (at least 1) and their exact width.
pub(crate) fn cell_geometry(
    range: f64,
    width: f64,
    min_ext: [f64; 3],
    max_ext: [f64; 3],
) -> Result<([u32; 3], [f64; 3]), GpuError> {
    if !(range.is_finite() && range > 0.0) {
        return Err(grid_error(format!(
            "the interaction range must be finite and positive, not {range}"
        )));
    }
    let target = range.max(if width.is_finite() { width } else { 0.0 }) * (1.0 + WIDTH_MARGIN);
    let mut dims = [1u32; 3];
    let mut cell = [0.0f64; 3];
    let mut total = 1.0f64;
    for c in 0..3 {
        let extent = max_ext[c] - min_ext[c];
        if !(extent.is_finite() && extent > 0.0 && min_ext[c].is_finite()) {
            return Err(grid_error(format!(
                "the box must have a finite positive extent on every axis; axis {c} spans [{}, {}]",
                min_ext[c], max_ext[c]
            )));
        }
        let n = (extent / target).floor().max(1.0);
        total *= n;
        if total > (u32::MAX / 2) as f64 {
            return Err(GpuError::Limit {
                what: format!(
                    "a grid of cells {target} wide over the box [{min_ext:?}, {max_ext:?}]"
                ),
                limit: "u32 cell indices (cells of the grid)",
                needed: total as u64,
                available: (u32::MAX / 2) as u64,
            });
        }
        dims[c] = n as u32;
        cell[c] = extent / n;
    }
    Ok((dims, cell))
}

/// The grid uniform of `dims` cells of width `cell` from `min_ext`.
pub(crate) fn grid_params(
    dims: [u32; 3],
    cell: [f64; 3],
    min_ext: [f64; 3],
    periodic: bool,
    n_atoms: u32,
) -> GridParams {
    GridParams {
        dims: [dims[0], dims[1], dims[2], dims[0] * dims[1] * dims[2]],
        origin: [min_ext[0] as f32, min_ext[1] as f32, min_ext[2] as f32, 0.0],
        inv_width: [
            (1.0 / cell[0]) as f32,
            (1.0 / cell[1]) as f32,
            (1.0 / cell[2]) as f32,
            0.0,
        ],
        periodic: periodic as u32,
        n_atoms,
        pad0: 0,
        pad1: 0,
    }
}

fn begin_pass<'e>(
    encoder: &'e mut wgpu::CommandEncoder,
    phase: Phase,
    writes: Option<&Writes>,
) -> wgpu::ComputePass<'e> {
    let timestamp_writes = writes.and_then(|w| {
        let (b, e) = w.phases[phase.index()];
        (b.is_some() || e.is_some()).then_some(wgpu::ComputePassTimestampWrites {
            query_set: w.query_set,
            beginning_of_pass_write_index: b,
            end_of_pass_write_index: e,
        })
    });
    encoder.begin_compute_pass(&wgpu::ComputePassDescriptor {
        label: Some(&format!("atoms:pass:grid-{}", phase.name())),
        timestamp_writes,
    })
}

fn check_state(state: &GpuState, grid: &GridState) -> Result<(), GpuError> {
    if state.n_atoms != grid.n_atoms || state.params.n_atoms != grid.n_atoms {
        return Err(grid_error(format!(
            "the grid was built for {} atoms, the state has {} (params.n_atoms {})",
            grid.n_atoms, state.n_atoms, state.params.n_atoms
        )));
    }
    Ok(())
}

fn check_search(state: &GpuState, grid: &GridState, search: GridSearch) -> Result<(), GpuError> {
    let p = &state.params;
    let slack = 1.0 + 1e-6;
    match search {
        GridSearch::Collision => {
            let reach = 2.0 * p.radius as f64;
            if reach.is_nan() || reach > grid.range * slack {
                return Err(grid_error(format!("collisions act within 2 radii = {reach}, beyond the grid's range {}: build the grid with range >= 2 * radius", grid.range)));
            }
        }
        GridSearch::Lj(options) => {
            let rc = (p.lj_rc2 as f64).sqrt();
            if !(rc.is_finite() && rc <= grid.range * slack) {
                return Err(grid_error(format!(
                    "grid-lj needs a cutoff within the grid's range {}, and params.lj_rc2 = {} gives rc = {rc}: set the cutoff (apply_lj_params) and build the grid with range >= rc",
                    grid.range, p.lj_rc2
                )));
            }
            if options & options::PERIODIC != 0 {
                if !grid.periodic {
                    return Err(grid_error("PERIODIC forces need a periodic grid (atoms interact through the box faces)".into()));
                }
                for c in 0..3 {
                    let len = grid.max_ext[c] - grid.min_ext[c];
                    if (p.box_len[c] as f64 - len).abs() > 1e-6 * len {
                        return Err(grid_error(format!("params.box_len[{c}] = {} differs from the periodic grid's box length {len}", p.box_len[c])));
                    }
                }
            }
        }
    }
    Ok(())
}

/// Whether the grid should beat all pairs for `n_atoms` atoms at number density `density`
/// (atoms per unit volume) and interaction range `range` (2 radii, or the cutoff), by
/// [`CrossoverModel::GPU`]. See [`CrossoverModel`] for the reasoning.
pub fn recommended(n_atoms: usize, density: f64, range: f64) -> bool {
    CrossoverModel::GPU.recommended(n_atoms, density, range)
}

/// A cost model of grid against all pairs, in units of one all-pairs pair test.
///
/// All pairs tests about N/2 partners per atom (collision-v3, lj-v2; lj-v1 tests N, which only
/// moves the crossover down). The grid tests the candidates in the 27 cells around an atom,
/// 27 · ρ · w³ of them for cells of width w = max(range, (ρ · MAX_CELLS_PER_ATOM)^(-1/3)) (the
/// default width), each costing `candidate_cost` tests (an irregular load, where all pairs
/// streams tiles through workgroup memory), plus `atom_cost` per atom for binning, sorting and
/// walking the 9 cell ranges. And it has a fixed cost of 3 passes and about 10 dispatches, which
/// only enough atoms amortise: `min_atoms`. So the grid wins when
///
///   N >= min_atoms  and  N / 2 > candidate_cost · 27 ρ w³ + atom_cost,
///
/// which for short ranges is "N above a few hundred times the atoms per cell" and otherwise the
/// fixed-cost bound. Candidates: the assignment's gas (ρ = 0.8, 2r = 0.4) has w = 0.54 and 3.4
/// per atom; the LJ liquid (ρ = 0.8442, rc = 2.5) 356.
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct CrossoverModel {
    pub candidate_cost: f64,
    pub atom_cost: f64,
    pub min_atoms: usize,
}

impl CrossoverModel {
    /// Measured on lavapipe (llvmpipe, 2 cores, `grid_phase_timings`): a grid candidate costs
    /// about one all-pairs test (7.5 ns against 7 to 9 ns) and an atom about 100 tests; the grid
    /// won from N = 256 on the gas (1.3x; 35x at 8192) and between 500 and 864 on the LJ liquid
    /// against lj-v1 (0.8x at 500, 1.9x at 864, 9x at 4000).
    ///
    /// Recalibrated after detection stopped recording contact lists it does not need (which
    /// made collision-v3 twice as fast on lavapipe): on the gas at N = 256 collision-v3 took
    /// 0.125 ms against the grid's 0.40 ms, at 1024 2.8 ms against 1.2 ms; on the liquid at
    /// 1024 lj-v1-x2 took 2.4 ms against lj-cell's 3.0 ms, at 4096 36 ms against 7.9 ms. The
    /// grid's fixed cost (about ten dispatches) decides the small end: min_atoms = 512.
    pub const LAVAPIPE: CrossoverModel = CrossoverModel {
        candidate_cost: 1.0,
        atom_cost: 100.0,
        min_atoms: 512,
    };

    /// A first guess for discrete GPUs, to be calibrated by the sweep: candidates cost more than
    /// a tiled test (global loads against workgroup-memory broadcasts), and the fixed cost of
    /// about 10 dispatches (tens of microseconds) equals all pairs at a few thousand atoms.
    pub const GPU: CrossoverModel = CrossoverModel {
        candidate_cost: 3.0,
        atom_cost: 100.0,
        min_atoms: 4096,
    };

    /// Candidates per atom the grid tests at the default cell width.
    pub fn candidates(density: f64, range: f64) -> f64 {
        let w = range.max((density * MAX_CELLS_PER_ATOM).recip().cbrt());
        27.0 * density * w.powi(3)
    }

    pub fn recommended(&self, n_atoms: usize, density: f64, range: f64) -> bool {
        if !(density.is_finite() && density > 0.0 && range.is_finite() && range > 0.0) {
            return false;
        }
        let n = n_atoms as f64;
        n_atoms >= self.min_atoms
            && n / 2.0 > self.candidate_cost * Self::candidates(density, range) + self.atom_cost
    }
}

/// Median GPU times of the grid's phases, in nanoseconds.
#[derive(Clone, Copy, Debug, Default, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct PhaseTimes {
    pub binning_ns: f64,
    pub sort_ns: f64,
    pub search_ns: f64,
    /// From the binning's begin to the search's end.
    pub total_ns: f64,
}

/// Times `calls` calls (after one warm-up call) of `search` on `state` with timestamp queries,
/// one phase per pass; collision calls clear the detection buffers first, outside the passes.
/// Needs an adapter with timestamp queries.
pub fn measure_phases(
    ctx: &GpuContext,
    pipelines: &mut GridPipelines,
    state: &GpuState,
    grid: &GridState,
    search: GridSearch,
    calls: u32,
) -> Result<PhaseTimes, GpuError> {
    if !ctx.caps.timestamps {
        return Err(GpuError::Limit {
            what: "timing the grid's phases".into(),
            limit: "feature TIMESTAMP_QUERY",
            needed: 1,
            available: 0,
        });
    }
    let calls = calls.max(1);
    let query_set = ctx.device.create_query_set(&wgpu::QuerySetDescriptor {
        label: Some("atoms:grid:timestamps"),
        ty: wgpu::QueryType::Timestamp,
        count: 6,
    });
    let resolve = ctx.device.create_buffer(&wgpu::BufferDescriptor {
        label: Some("atoms:grid:timestamps:resolve"),
        size: 48,
        usage: wgpu::BufferUsages::QUERY_RESOLVE | wgpu::BufferUsages::COPY_SRC,
        mapped_at_creation: false,
    });
    let ts = PhaseTimestamps {
        query_set: &query_set,
        phases: [(0, 1), (2, 3), (4, 5)],
    };
    let mut samples: [Vec<f64>; 4] = Default::default();
    let period = ctx.caps.timestamp_period_ns as f64;
    for call in 0..=calls {
        let mut enc = ctx
            .device
            .create_command_encoder(&wgpu::CommandEncoderDescriptor {
                label: Some("atoms:grid:timed"),
            });
        if search == GridSearch::Collision {
            state.encode_clear_detection(&mut enc);
        }
        pipelines.encode_call(
            ctx,
            &mut enc,
            state,
            grid,
            search,
            Some(&Writes::phases(&ts)),
        )?;
        enc.resolve_query_set(&query_set, 0..6, &resolve, 0);
        ctx.queue.submit([enc.finish()]);
        // A later submission copies the values out (reading them in the same one can give zeros).
        let ticks = read_buffer::<u64>(ctx, &resolve, "grid timestamps")?;
        if call == 0 {
            continue;
        }
        let d = |b: usize, e: usize| ticks[e].saturating_sub(ticks[b]) as f64 * period;
        samples[0].push(d(0, 1));
        samples[1].push(d(2, 3));
        samples[2].push(d(4, 5));
        samples[3].push(d(0, 5));
    }
    let median = |v: &mut Vec<f64>| {
        v.sort_by(f64::total_cmp);
        v[v.len() / 2]
    };
    Ok(PhaseTimes {
        binning_ns: median(&mut samples[0]),
        sort_ns: median(&mut samples[1]),
        search_ns: median(&mut samples[2]),
        total_ns: median(&mut samples[3]),
    })
}
