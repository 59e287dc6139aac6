//! The grid's compiled pipelines and the encoding of one call: binning, scan, counting sort, then the 27-cell search.

use super::*;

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
    scatter_scan: wgpu::ComputePipeline,
    /// grid-order, indexed by CLEAR_COUNTS + 2 FOLD_IMAGES: with CLEAR_COUNTS after
    /// grid-scatter-scan, with FOLD_IMAGES for periodic Lennard-Jones.
    order: [wgpu::ComputePipeline; 4],
    /// grid-collision by its option bits (CONTACTS, NO_PAIR_LIST), compiled on first use.
    collision: HashMap<u32, wgpu::ComputePipeline>,
    /// grid-lj by (option bits, threads per atom).
    lj: HashMap<(u32, u32), wgpu::ComputePipeline>,
    /// Threads per atom of grid-lj's search; None: [`search_split`]'s choice for the size.
    lj_split: Option<u32>,
}

/// The threads per atom grid-lj may use: divisors of its 18 ranges (grid_lj.wgsl).
pub const LJ_SPLITS: [u32; 3] = [1, 3, 9];

/// About the threads an H100 or H200 keeps resident (132 SMs of 2048): below it, grid-lj's
/// search shares each atom among 3 or 9 threads. With one thread an atom, lj-cell took 180 µs
/// a call on the 32k liquid and 188 µs on 4000 atoms, against 1.02 ms for 2^20 atoms, on an
/// H200 (report/archive/probes/h200-lj-cell-one-thread-an-atom.json and
/// report/data/h200-grid-liquid.json): each thread's 356 candidates are one long chain of
/// dependent loads. Split, the same calls took 89 and 61 µs.
pub const FILL_THREADS: u64 = 1 << 18;

/// grid-lj's threads per atom for `n_atoms` on this adapter: 1 on a CPU adapter (its threads
/// are few and the reduction only costs), else the fewest of [`LJ_SPLITS`] that give
/// [`FILL_THREADS`] threads, at most 9; never more than the workgroup holds.
pub fn search_split(ctx: &GpuContext, n_atoms: u32, workgroup: u32) -> u32 {
    split_rule(ctx.record.device_type == "Cpu", n_atoms, workgroup)
}

fn split_rule(cpu: bool, n_atoms: u32, workgroup: u32) -> u32 {
    if cpu {
        return 1;
    }
    let mut fits = LJ_SPLITS.iter().copied().filter(|&s| s <= workgroup);
    let most = fits.clone().next_back().unwrap_or(1);
    fits.find(|&s| n_atoms as u64 * s as u64 >= FILL_THREADS)
        .unwrap_or(most)
}

/// Option bits grid-collision understands.
const COLLISION_OPTIONS: u32 = options::CONTACTS | options::NO_PAIR_LIST;

/// Option bits grid-lj understands (CUTOFF is implied and accepted).
pub(super) const LJ_OPTIONS: u32 = options::CUTOFF
    | options::PERIODIC
    | options::ENERGY
    | options::ATTRACTION_ONLY
    | options::KICK_DRIFT;

impl GridPipelines {
    pub fn new(ctx: &GpuContext, workgroup: u32, checks: ShaderChecks) -> Result<Self, GpuError> {
        Ok(Self {
            workgroup,
            checks,
            scanner: Scanner::new(ctx, scan_workgroup(ctx), checks)?,
            clear: compile(ctx, GridKernel::Clear, workgroup, checks, 0)?,
            bin: compile(ctx, GridKernel::Bin, workgroup, checks, 0)?,
            scatter: compile(ctx, GridKernel::Scatter, workgroup, checks, 0)?,
            scatter_scan: compile(ctx, GridKernel::ScatterScan, workgroup, checks, 0)?,
            order: {
                let variant = |v: usize| {
                    let flags = [("CLEAR_COUNTS", v & 1), ("FOLD_IMAGES", v >> 1)];
                    let flags = flags.map(|(name, on)| (name, on as f64));
                    compile_with(ctx, GridKernel::Order, workgroup, checks, 0, &flags)
                };
                [variant(0)?, variant(1)?, variant(2)?, variant(3)?]
            },
            collision: HashMap::new(),
            lj: HashMap::new(),
            lj_split: None,
        })
    }

    /// Fixes grid-lj's threads per atom (one of [`LJ_SPLITS`], at most the workgroup size), or
    /// with None leaves it to [`search_split`]: the tests run every split on any adapter.
    pub fn set_lj_split(&mut self, split: Option<u32>) -> Result<(), GpuError> {
        if let Some(s) = split {
            self.check_split(s)?;
        }
        self.lj_split = split;
        Ok(())
    }

    fn check_split(&self, s: u32) -> Result<(), GpuError> {
        if LJ_SPLITS.contains(&s) && s <= self.workgroup {
            return Ok(());
        }
        Err(GpuError::Kernel {
            kernel: GridKernel::Lj.name().into(),
            message: format!(
                "{s} threads per atom: grid-lj takes one of {LJ_SPLITS:?}, at most the workgroup size {}",
                self.workgroup
            ),
        })
    }

    /// Compiles (once) the grid-lj pipeline a call on `n_atoms` atoms with `options` would
    /// use, so that its compile time and errors come before anything is timed.
    pub fn prepare_lj(
        &mut self,
        ctx: &GpuContext,
        options: u32,
        n_atoms: u32,
    ) -> Result<(), GpuError> {
        let split = self.lj_split_for(ctx, n_atoms);
        self.lj_pipeline(ctx, options, split).map(|_| ())
    }

    fn lj_split_for(&self, ctx: &GpuContext, n_atoms: u32) -> u32 {
        self.lj_split
            .unwrap_or_else(|| search_split(ctx, n_atoms, self.workgroup))
    }

    pub fn workgroup(&self) -> u32 {
        self.workgroup
    }

    pub fn checks(&self) -> ShaderChecks {
        self.checks
    }

    /// Compiles (once) the grid-lj variant for `options` and `split` threads per atom (one of
    /// [`LJ_SPLITS`]), and checks both.
    pub fn lj_pipeline(
        &mut self,
        ctx: &GpuContext,
        options: u32,
        split: u32,
    ) -> Result<&wgpu::ComputePipeline, GpuError> {
        if options & !LJ_OPTIONS != 0 {
            return Err(GpuError::Kernel {
                kernel: GridKernel::Lj.name().into(),
                message: format!("unknown option bits {:#x} (grid-lj takes CUTOFF, PERIODIC, ENERGY, ATTRACTION_ONLY, KICK_DRIFT)", options & !LJ_OPTIONS),
            });
        }
        self.check_split(split)?;
        let key = (options & !options::CUTOFF, split);
        if !self.lj.contains_key(&key) {
            let extra = [("SPLIT", split as f64)];
            let p = compile_with(
                ctx,
                GridKernel::Lj,
                self.workgroup,
                self.checks,
                key.0,
                &extra,
            )?;
            self.lj.insert(key, p);
        }
        Ok(&self.lj[&key])
    }

    /// Compiles (once) grid-collision for these option bits; other bits are ignored.
    pub fn prepare_collision(&mut self, ctx: &GpuContext, options: u32) -> Result<(), GpuError> {
        let key = options & COLLISION_OPTIONS;
        if !self.collision.contains_key(&key) {
            let p = compile(ctx, GridKernel::Collision, self.workgroup, self.checks, key)?;
            self.collision.insert(key, p);
        }
        Ok(())
    }

    /// Collision detection through the grid, writing exactly what collision-v1/v2/v3 write
    /// with contact lists on: `record_hit(i, j)` for every pair i < j closer than 2 radii
    /// (flags, contact lists, pair list, counters), so the freeze and elastic responses run
    /// unchanged after it; the state must have contact lists (`StateDesc::contact_lists`),
    /// or the call is refused. The caller clears counters and flags first
    /// (`GpuState::encode_clear_detection`) and has uploaded `state.params`. The grid's range
    /// must be at least 2 · params.radius.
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
            GridSearch::Collision(options::CONTACTS),
            writes.as_ref(),
        )
    }

    /// Lennard-Jones forces with the cutoff through the grid, writing `state.force` (SoA, lj-v1's
    /// layout and units, 24 eps folded in) and, with ENERGY, `state.epot`, for every atom at its
    /// original index. `options` are `kernels::options` bits (PERIODIC, ENERGY, ATTRACTION_ONLY,
    /// and KICK_DRIFT, which also kicks twice and drifts every atom's `speed` and `pos`; CUTOFF
    /// is implied). Uses the uploaded `state.params` (lj_sigma2, lj_eps24, lj_eps4,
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

    pub(super) fn encode_call(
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
            let split = self.lj_split_for(ctx, grid.n_atoms);
            self.lj_pipeline(ctx, options, split)?;
        }
        // Periodic forces search with a shift per range, for which grid-order folds every atom
        // into the image of the cell it was binned in (grid_lj.wgsl).
        let fold = matches!(search, GridSearch::Lj(o) if o & options::PERIODIC != 0);
        self.encode_binning_and_sort(ctx, encoder, state, grid, fold, writes)?;
        self.encode_search_pass(ctx, encoder, state, grid, search, writes)
    }

    fn encode_binning_and_sort(
        &mut self,
        ctx: &GpuContext,
        encoder: &mut wgpu::CommandEncoder,
        state: &GpuState,
        grid: &GridState,
        fold: bool,
        writes: Option<&Writes>,
    ) -> Result<(), GpuError> {
        let wg = self.workgroup as u64;
        let atoms = (grid.n_atoms as u64).div_ceil(wg);
        let resolve = grid.resolve(state);
        // A small grid's counts have their own buffer, zero here: grid-order of the last call
        // (or the allocation) cleared them, and one pass scans and scatters.
        let small = grid.scans_in_scatter();
        {
            let mut pass = begin_pass(encoder, Phase::Binning, writes);
            if !small {
                let cells = (grid.n_cells as u64 + 1).div_ceil(wg);
                dispatch(
                    ctx,
                    &mut pass,
                    &grid.bind_groups,
                    GridKernel::Clear,
                    &self.clear,
                    &resolve,
                    cells,
                )?;
            }
            dispatch(
                ctx,
                &mut pass,
                &grid.bind_groups,
                GridKernel::Bin,
                &self.bin,
                &resolve,
                atoms,
            )?;
        }
        let mut pass = begin_pass(encoder, Phase::Sort, writes);
        let (scatter, scatter_pipeline) = if small {
            (GridKernel::ScatterScan, &self.scatter_scan)
        } else {
            self.scanner
                .encode(ctx, &mut pass, &grid.scan, &grid.cell_start)?;
            (GridKernel::Scatter, &self.scatter)
        };
        dispatch(
            ctx,
            &mut pass,
            &grid.bind_groups,
            scatter,
            scatter_pipeline,
            &resolve,
            atoms,
        )?;
        let order = &self.order[usize::from(small) | usize::from(fold) << 1];
        dispatch(
            ctx,
            &mut pass,
            &grid.bind_groups,
            GridKernel::Order,
            order,
            &resolve,
            atoms,
        )?;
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
        let (kernel, pipeline, per_group) = match search {
            GridSearch::Collision(options) => {
                self.prepare_collision(ctx, options)?;
                let key = options & COLLISION_OPTIONS;
                (GridKernel::Collision, &self.collision[&key], self.workgroup)
            }
            GridSearch::Lj(options) => {
                let split = self.lj_split_for(ctx, grid.n_atoms);
                self.lj_pipeline(ctx, options, split)?;
                let key = (options & !options::CUTOFF, split);
                (GridKernel::Lj, &self.lj[&key], self.workgroup / split)
            }
        };
        let atoms = (grid.n_atoms as u64).div_ceil(per_group as u64);
        let resolve = grid.resolve(state);
        let mut pass = begin_pass(encoder, Phase::Search, writes);
        dispatch(
            ctx,
            &mut pass,
            &grid.bind_groups,
            kernel,
            pipeline,
            &resolve,
            atoms,
        )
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

pub(super) fn begin_pass<'e>(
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

pub(super) fn check_state(state: &GpuState, grid: &GridState) -> Result<(), GpuError> {
    if state.n_atoms != grid.n_atoms || state.params.n_atoms != grid.n_atoms {
        return Err(grid_error(format!(
            "the grid was built for {} atoms, the state has {} (params.n_atoms {})",
            grid.n_atoms, state.n_atoms, state.params.n_atoms
        )));
    }
    Ok(())
}

pub(super) fn check_search(
    state: &GpuState,
    grid: &GridState,
    search: GridSearch,
) -> Result<(), GpuError> {
    let p = &state.params;
    let slack = 1.0 + 1e-6;
    match search {
        GridSearch::Collision(options) => {
            if options & options::CONTACTS != 0 && !state.contact_lists {
                return Err(grid_error("recording contacts needs a state with contact lists (StateDesc::contact_lists)".into()));
            }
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

#[cfg(test)]
mod tests {
    use super::split_rule;

    #[test]
    fn small_systems_share_each_atom_among_threads_on_a_gpu_only() {
        // 32k liquid: 9 threads an atom give 288k threads; 2^17: 3 give 393k; 2^20: one.
        assert_eq!(split_rule(false, 32_000, 128), 9);
        assert_eq!(split_rule(false, 1 << 17, 128), 3);
        assert_eq!(split_rule(false, 1 << 20, 128), 1);
        assert_eq!(split_rule(false, 100, 128), 9, "never more than 9");
        assert_eq!(
            split_rule(false, 32_000, 4),
            3,
            "never more than the workgroup"
        );
        assert_eq!(split_rule(false, 32_000, 2), 1);
        assert_eq!(split_rule(true, 32_000, 128), 1, "a CPU adapter");
    }
}
