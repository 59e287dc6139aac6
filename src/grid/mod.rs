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
//!    scatter gives every atom a slot of its cell (writing its position with its index, so that
//!    the next pass reads in slot order), and grid-order sorts each cell's atoms by index, which
//!    makes the order deterministic, while copying positions into cell order (`sorted_pos`; for
//!    periodic forces, folded into the image of their cell) so that the search reads
//!    neighbouring memory. A grid of at most
//!    [`kernels::SCATTER_SCAN_CELLS`] entries counts into a buffer of its own and sorts in two
//!    passes (`grid_scatter_scan.wgsl`: every workgroup scans the counts itself; grid-order then
//!    zeroes them for the next call), without the clear and the scan: on a GPU each pass costs
//!    several microseconds whatever its work.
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
use kernels::{compile, compile_with, dispatch, grid_slot, GridKernel};
use scan::{ScanPlan, Scanner, SCAN_WG};

mod model;
mod pipelines;

pub use model::*;
pub use pipelines::*;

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

/// The most cells per atom of the cell lists on a GPU adapter. On an H200 the 4M gas's
/// collision-grid took 1.55 ms a call at 1 cell per atom, 1.67 ms at 2, 2.02 ms at 4 and
/// 2.57 ms at 8 (`report/archive/probes/h200-grid-gas-4m-cells-*.json`, `sweep --cells-per-atom`):
/// clearing and scanning 8 cells an atom cost more there than testing the 27 candidates an atom
/// that 1 cell gives. A CPU adapter keeps [`MAX_CELLS_PER_ATOM`], measured on lavapipe.
pub const GPU_CELLS_PER_ATOM: f64 = 1.0;

/// The default most cells per atom for an adapter of this `device_type` (as wgpu names it).
pub fn default_cells_per_atom(device_type: &str) -> f64 {
    if device_type == "Cpu" {
        MAX_CELLS_PER_ATOM
    } else {
        GPU_CELLS_PER_ATOM
    }
}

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
    /// The atoms counted into each cell, apart from `cell_start`, for a grid small enough for
    /// grid-scatter-scan (at most [`kernels::SCATTER_SCAN_CELLS`] entries); None for the
    /// others, which count into `cell_start` and scan it in place.
    cell_count: Option<wgpu::Buffer>,
    /// Sort with grid-scatter-scan (only with `cell_count`; tests turn it off to compare).
    scan_in_scatter: bool,
    cell_of: wgpu::Buffer,
    rank: wgpu::Buffer,
    unsorted: wgpu::Buffer,
    sorted_index: wgpu::Buffer,
    sorted_pos: wgpu::Buffer,
    scan: ScanPlan,
    /// The bind groups of its passes (binning, sort, searches).
    bind_groups: crate::gpu::bind::BindGroupCache,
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
        Self::with_cells_per_atom(
            ctx,
            state,
            range,
            MAX_CELLS_PER_ATOM,
            min_ext,
            max_ext,
            periodic,
        )
    }

    /// The same grid with at most `cells_per_atom` cells per atom in place of
    /// MAX_CELLS_PER_ATOM (cells at least [`GridState::width_for`] wide).
    pub fn with_cells_per_atom(
        ctx: &GpuContext,
        state: &GpuState,
        range: f64,
        cells_per_atom: f64,
        min_ext: [f64; 3],
        max_ext: [f64; 3],
        periodic: bool,
    ) -> Result<Self, GpuError> {
        let volume: f64 = (0..3).map(|c| max_ext[c] - min_ext[c]).product();
        let width = Self::width_for(state.n_atoms as usize, volume, range, cells_per_atom);
        Self::with_width(ctx, state, range, width, min_ext, max_ext, periodic)
    }

    /// The default cell width for N atoms in `volume` at interaction range `range`:
    /// max(range, (volume / (N · MAX_CELLS_PER_ATOM))^(1/3)).
    pub fn default_width(n_atoms: usize, volume: f64, range: f64) -> f64 {
        Self::width_for(n_atoms, volume, range, MAX_CELLS_PER_ATOM)
    }

    /// The same with at most `cells_per_atom` cells per atom in place of MAX_CELLS_PER_ATOM
    /// (`sweep --cells-per-atom`).
    pub fn width_for(n_atoms: usize, volume: f64, range: f64, cells_per_atom: f64) -> f64 {
        let sparse = if n_atoms > 0 && volume.is_finite() && volume > 0.0 && cells_per_atom > 0.0 {
            (volume / (n_atoms as f64 * cells_per_atom)).cbrt()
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
            &format!("cell-sorted positions (and the scatter's staged atoms) of {n} atoms"),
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
            cell_count: (n_cells < kernels::SCATTER_SCAN_CELLS)
                .then(|| storage("atoms:grid:cell-count", (n_cells as u64 + 1) * 4)),
            scan_in_scatter: n_cells < kernels::SCATTER_SCAN_CELLS,
            cell_of: storage("atoms:grid:cell-of", n.max(1) * 4),
            rank: storage("atoms:grid:rank", n.max(1) * 4),
            unsorted: storage("atoms:grid:unsorted", n.max(1) * 16),
            sorted_index: storage("atoms:grid:sorted-index", n.max(1) * 4),
            sorted_pos: storage("atoms:grid:sorted-pos", n.max(1) * 16),
            scan,
            bind_groups: Default::default(),
        })
    }

    /// Bind groups made so far for its passes and its scan.
    pub fn bind_groups_made(&self) -> usize {
        self.bind_groups.len() + self.scan.bind_groups_made()
    }

    /// Whether a call sorts with grid-scatter-scan: a grid of at most
    /// [`kernels::SCATTER_SCAN_CELLS`] entries skips the clear and the scan passes.
    pub fn scans_in_scatter(&self) -> bool {
        self.scan_in_scatter
    }

    /// Turns grid-scatter-scan off (or back on, where the grid is small enough), so that tests
    /// can compare both sorts on one grid. Returns whether it is on.
    pub fn set_scan_in_scatter(&mut self, on: bool) -> bool {
        self.scan_in_scatter = on && self.cell_count.is_some();
        self.scan_in_scatter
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
            grid_slot::CELL_START => &self.cell_start,
            grid_slot::CELL_COUNT => match (&self.cell_count, self.scan_in_scatter) {
                (Some(counts), true) => counts,
                _ => &self.cell_start,
            },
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
    /// Collision detection with these `kernels::options` bits (CONTACTS, NO_PAIR_LIST).
    Collision(u32),
    /// Lennard-Jones with these `kernels::options` bits.
    Lj(u32),
}
