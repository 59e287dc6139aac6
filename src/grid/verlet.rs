//! The Verlet neighbour list with a skin (`lj-verlet`): Lennard-Jones forces summed over a list
//! of each atom's neighbours within rc + skin, rebuilt only when some atom has moved more than
//! skin / 2 since the last build.
//!
//! Everything stays on the GPU: one call is one compute pass of six dispatches.
//!
//! 1. `verlet-check` sets a flag when any atom has moved more than skin / 2 (or no list exists).
//! 2. `verlet-clear`, `verlet-bin`, `verlet-sort` and `verlet-build` work only when the flag is
//!    set: every one of their threads reads it first. They bin the atoms, with their positions,
//!    into cells of a fixed capacity (at least rc + skin wide, on the geometry of
//!    [`super::cell_geometry`]), sort each cell by index, then give every atom its neighbours
//!    from the cells around it, read side by side, and record the positions of the build.
//! 3. `lj-verlet` sums the pair forces over the list from the current positions.
//!
//! A full cell or a full list loses pairs; both are counted on the GPU and [`VerletList::stats`]
//! reports them, so that a runner can refuse the result (see `sim::Simulation::verlet_stats`).
//! Whether the list pays depends on how often it is rebuilt, which only a trajectory shows:
//! `atoms-bench run SCENE --lj-kernel lj-verlet --json` measures whole steps and records the
//! rebuild count; `sweep` does not time it.

use std::collections::HashMap;

use wgpu::util::DeviceExt;

use super::kernels::{compile, dispatch, grid_slot, GridKernel};
use super::{cell_geometry, grid_error, grid_params, GridState};
use crate::gpu::bind::BindGroupCache;
use crate::gpu::shader::options;
use crate::gpu::shader::PassTimestamps;
use crate::gpu::shader::ShaderChecks;
use crate::gpu::{read_buffer, GpuContext, GpuError, GpuState};

/// Neighbours kept per atom; must equal `NBR_CAPACITY` in `shaders/verlet_common.wgsl` (a naga
/// test checks it). The LJ liquid (ρ = 0.8442) has about 78 neighbours within rc + skin = 2.8.
pub const NBR_CAPACITY: u32 = 128;

/// The default skin, in length units (LAMMPS's `in.lj` uses 0.3 σ).
pub const DEFAULT_SKIN: f64 = 0.3;

/// Bytes of one slot of a cell: the atom's position bits and its index (`vec4<u32>`).
const CELL_SLOT_BYTES: u64 = 16;

/// Words of the control buffer (`CTL_*` in `shaders/verlet_common.wgsl`, 7 used).
const CTL_WORDS: u64 = 8;

/// Mirror of `struct VerletParams` in `shaders/verlet_common.wgsl`.
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, bytemuck::Pod, bytemuck::Zeroable, PartialEq)]
pub struct VerletParams {
    pub list_range2: f32,
    pub half_skin2: f32,
    pub cell_capacity: u32,
    pub stride: u32,
}

/// What the GPU counted since the list was made.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
pub struct VerletStats {
    /// Builds of the list (the first call always builds).
    pub builds: u32,
    /// Atoms that found their cell full at a build: their pairs were lost.
    pub cell_overflow: u32,
    /// Neighbours beyond [`NBR_CAPACITY`] at a build: lost pairs.
    pub list_overflow: u32,
    /// The most neighbours any atom had at a build (before truncation).
    pub max_neighbours: u32,
    /// The most atoms any cell had at a build (before truncation).
    pub max_cell_atoms: u32,
    /// Slots per cell.
    pub cell_capacity: u32,
}

impl VerletStats {
    /// An error naming the limit when a build lost pairs.
    pub fn check(&self) -> Result<(), GpuError> {
        let lost = |message: String| GpuError::Kernel {
            kernel: "lj-verlet".into(),
            message,
        };
        if self.cell_overflow > 0 {
            return Err(lost(format!(
                "{} atoms found their cell of the list's grid full: a cell held {} atoms, it has \
                 {} slots (3 x the mean + 16, rounded up to 8), and their pairs were lost; the \
                 scene is too uneven for the list, use lj-cell",
                self.cell_overflow, self.max_cell_atoms, self.cell_capacity
            )));
        }
        if self.list_overflow > 0 {
            return Err(lost(format!(
                "{} neighbours did not fit: an atom had {} neighbours within rc + skin, the list \
                 holds {NBR_CAPACITY} (NBR_CAPACITY); use a smaller --verlet-skin or lj-cell",
                self.list_overflow, self.max_neighbours
            )));
        }
        Ok(())
    }
}

/// The list of one state: its cells, neighbours, reference positions and counters.
pub struct VerletList {
    n_atoms: u32,
    rc: f64,
    n_cells: u32,
    params: VerletParams,
    grid_buf: wgpu::Buffer,
    params_buf: wgpu::Buffer,
    ctl: wgpu::Buffer,
    cell_count: wgpu::Buffer,
    cell_atoms: wgpu::Buffer,
    nbr: wgpu::Buffer,
    nbr_count: wgpu::Buffer,
    ref_pos: wgpu::Buffer,
    /// The bind groups of its passes.
    bind_groups: BindGroupCache,
}

impl VerletList {
    /// A list for `state` with cutoff `rc` and `skin` over the box [min_ext, max_ext] (walls) or
    /// the periodic box of that extent. Sizes are checked against the adapter's limits first.
    pub fn new(
        ctx: &GpuContext,
        state: &GpuState,
        rc: f64,
        skin: f64,
        min_ext: [f64; 3],
        max_ext: [f64; 3],
        periodic: bool,
    ) -> Result<Self, GpuError> {
        if !(skin.is_finite() && skin >= 0.0) {
            return Err(grid_error(format!(
                "the Verlet skin must be finite and >= 0, not {skin}"
            )));
        }
        let range = rc + skin;
        let volume: f64 = (0..3).map(|c| max_ext[c] - min_ext[c]).product();
        let width = GridState::default_width(state.n_atoms as usize, volume, range);
        let (dims, cell) = cell_geometry(range, width, min_ext, max_ext)?;
        let n_cells = dims[0] * dims[1] * dims[2];
        let n = state.n_atoms.max(1) as u64;
        let mean = state.n_atoms as f64 / n_cells as f64;
        let cell_capacity = ((3.0 * mean + 16.0).ceil() as u32).next_multiple_of(8);
        ctx.check_storage_binding(
            &format!("Verlet cells: {n_cells} cells x {cell_capacity} atoms x 16 bytes"),
            n_cells as u64 * cell_capacity as u64 * CELL_SLOT_BYTES,
        )?;
        ctx.check_storage_binding(
            &format!("Verlet list: {n} atoms x {NBR_CAPACITY} neighbours"),
            n * NBR_CAPACITY as u64 * 4,
        )?;
        // Both comparisons run in f32: the list range is widened by a relative 1e-6 (and kept
        // above the cutoff the force kernel tests, so that skin = 0 loses no pair to rounding),
        // and the rebuild distance narrowed by as much, so that rounding can only rebuild early.
        let list_range2 = ((range * (1.0 + 1e-6)).powi(2) as f32)
            .max(f32::from_bits(state.params.lj_rc2.to_bits() + 1));
        let params = VerletParams {
            list_range2,
            half_skin2: (0.25 * skin * skin * (1.0 - 1e-6)) as f32,
            cell_capacity,
            stride: n as u32,
        };
        let grid = grid_params(dims, cell, min_ext, periodic, state.n_atoms);
        let uniform = |label: &str, bytes: &[u8]| {
            ctx.device
                .create_buffer_init(&wgpu::util::BufferInitDescriptor {
                    label: Some(label),
                    contents: bytes,
                    usage: wgpu::BufferUsages::UNIFORM,
                })
        };
        let storage = |label: &str, bytes: u64| {
            ctx.device.create_buffer(&wgpu::BufferDescriptor {
                label: Some(label),
                size: bytes,
                usage: wgpu::BufferUsages::STORAGE
                    | wgpu::BufferUsages::COPY_SRC
                    | wgpu::BufferUsages::COPY_DST,
                mapped_at_creation: false,
            })
        };
        Ok(Self {
            n_atoms: state.n_atoms,
            rc,
            n_cells,
            params,
            grid_buf: uniform("atoms:verlet:grid", bytemuck::bytes_of(&grid)),
            params_buf: uniform("atoms:verlet:params", bytemuck::bytes_of(&params)),
            // Zeroed at creation: CTL_VALID = 0 makes the first call build.
            ctl: storage("atoms:verlet:ctl", CTL_WORDS * 4),
            cell_count: storage("atoms:verlet:cell-count", n_cells as u64 * 4),
            cell_atoms: storage(
                "atoms:verlet:cell-atoms",
                n_cells as u64 * cell_capacity as u64 * CELL_SLOT_BYTES,
            ),
            nbr: storage("atoms:verlet:nbr", n * NBR_CAPACITY as u64 * 4),
            nbr_count: storage("atoms:verlet:nbr-count", n * 4),
            ref_pos: storage("atoms:verlet:ref-pos", n * 16),
            bind_groups: BindGroupCache::default(),
        })
    }

    /// Reads the GPU's counters (a readback: call it after a run, not inside one).
    pub fn stats(&self, ctx: &GpuContext) -> Result<VerletStats, GpuError> {
        let w = read_buffer::<u32>(ctx, &self.ctl, "Verlet list counters")?;
        Ok(VerletStats {
            builds: w[1],
            cell_overflow: w[2],
            list_overflow: w[3],
            max_neighbours: w[5],
            max_cell_atoms: w[6],
            cell_capacity: self.params.cell_capacity,
        })
    }

    /// The neighbour lists of the last build, in the list's order (for tests).
    pub fn read_lists(&self, ctx: &GpuContext) -> Result<Vec<Vec<u32>>, GpuError> {
        let nbr = read_buffer::<u32>(ctx, &self.nbr, "Verlet neighbours")?;
        let count = read_buffer::<u32>(ctx, &self.nbr_count, "Verlet neighbour counts")?;
        let stride = self.params.stride as usize;
        Ok((0..self.n_atoms as usize)
            .map(|i| {
                (0..count[i] as usize)
                    .map(|k| nbr[k * stride + i])
                    .collect()
            })
            .collect())
    }

    /// Bind groups made so far for its passes.
    pub fn bind_groups_made(&self) -> usize {
        self.bind_groups.len()
    }

    fn resolve<'b>(&'b self, state: &'b GpuState) -> impl Fn(u32) -> &'b wgpu::Buffer {
        move |slot| match slot {
            grid_slot::GRID => &self.grid_buf,
            grid_slot::VERLET => &self.params_buf,
            grid_slot::CTL => &self.ctl,
            grid_slot::VCELL_COUNT => &self.cell_count,
            grid_slot::VCELL_ATOMS => &self.cell_atoms,
            grid_slot::NBR => &self.nbr,
            grid_slot::NBR_COUNT => &self.nbr_count,
            grid_slot::REF_POS => &self.ref_pos,
            _ => state.buffer(slot),
        }
    }
}

/// Option bits lj-verlet understands (CUTOFF is implied and accepted).
const OPTIONS: u32 = options::CUTOFF
    | options::PERIODIC
    | options::ENERGY
    | options::ATTRACTION_ONLY
    | options::KICK_DRIFT;

/// The six passes of one call, in order.
const PASSES: [GridKernel; 6] = [
    GridKernel::VerletCheck,
    GridKernel::VerletClear,
    GridKernel::VerletBin,
    GridKernel::VerletSort,
    GridKernel::VerletBuild,
    GridKernel::VerletLj,
];

/// The Verlet kernels at one workgroup size and shader-checks mode, each compiled once per
/// value of the option bits it reads (its overrides), on first use: options that only the
/// force pass reads share the other five pipelines.
pub struct VerletPipelines {
    workgroup: u32,
    checks: ShaderChecks,
    pipelines: HashMap<(GridKernel, u32), wgpu::ComputePipeline>,
}

/// The bits of `options` that `kernel`'s overrides read.
fn bits_for(kernel: GridKernel, options: u32) -> u32 {
    options & kernel.overrides().iter().fold(0, |m, &(_, bit)| m | bit)
}

impl VerletPipelines {
    pub fn new(workgroup: u32, checks: ShaderChecks) -> Self {
        Self {
            workgroup,
            checks,
            pipelines: HashMap::new(),
        }
    }

    /// Compiles (once) the pipelines for `options`, checking the bits.
    pub fn prepare(&mut self, ctx: &GpuContext, options: u32) -> Result<(), GpuError> {
        if options & !OPTIONS != 0 {
            return Err(GpuError::Kernel {
                kernel: GridKernel::VerletLj.name().into(),
                message: format!(
                    "unknown option bits {:#x} (lj-verlet takes CUTOFF, PERIODIC, ENERGY, ATTRACTION_ONLY, KICK_DRIFT)",
                    options & !OPTIONS
                ),
            });
        }
        for kernel in PASSES {
            let key = (kernel, bits_for(kernel, options));
            if !self.pipelines.contains_key(&key) {
                let p = compile(ctx, kernel, self.workgroup, self.checks, key.1)?;
                self.pipelines.insert(key, p);
            }
        }
        Ok(())
    }

    /// Records one call: check, the gated rebuild, and the forces into `state.force` (and
    /// `state.epot` with ENERGY), in lj-cell's layout and units. `timestamps` go at the start
    /// and the end of the one compute pass. Uses the uploaded `state.params` (LJ constants,
    /// lj_rc2 equal to the list's cutoff, box_len when PERIODIC).
    pub fn encode(
        &mut self,
        ctx: &GpuContext,
        encoder: &mut wgpu::CommandEncoder,
        state: &GpuState,
        list: &VerletList,
        options: u32,
        timestamps: Option<PassTimestamps<'_>>,
    ) -> Result<(), GpuError> {
        if state.n_atoms != list.n_atoms || state.params.n_atoms != list.n_atoms {
            return Err(grid_error(format!(
                "the Verlet list was made for {} atoms, the state has {}",
                list.n_atoms, state.n_atoms
            )));
        }
        let rc = (state.params.lj_rc2 as f64).sqrt();
        if !(rc.is_finite() && (rc - list.rc).abs() <= 1e-6 * list.rc.max(1.0)) {
            return Err(grid_error(format!(
                "lj-verlet's list was made for the cutoff {}, and params.lj_rc2 gives rc = {rc}",
                list.rc
            )));
        }
        self.prepare(ctx, options)?;
        let wg = self.workgroup as u64;
        let atoms = (list.n_atoms as u64).div_ceil(wg);
        let cells = (list.n_cells as u64).div_ceil(wg);
        let resolve = list.resolve(state);
        encoder.clear_buffer(&list.ctl, 0, Some(4));
        let timestamp_writes = timestamps.map(|t| wgpu::ComputePassTimestampWrites {
            query_set: t.query_set,
            beginning_of_pass_write_index: t.begin,
            end_of_pass_write_index: t.end,
        });
        let mut pass = encoder.begin_compute_pass(&wgpu::ComputePassDescriptor {
            label: Some("atoms:pass:lj-verlet"),
            timestamp_writes,
        });
        for kernel in PASSES {
            let groups = match kernel {
                GridKernel::VerletClear | GridKernel::VerletSort => cells,
                _ => atoms,
            };
            let pipeline = &self.pipelines[&(kernel, bits_for(kernel, options))];
            dispatch(
                ctx,
                &mut pass,
                &list.bind_groups,
                kernel,
                pipeline,
                &resolve,
                groups,
            )?;
        }
        Ok(())
    }
}
