//! Compiled pipelines, cached by (kernel, workgroup size, shader checks), and the encoding of
//! one dispatch into a compute pass.

use std::collections::hash_map::Entry;
use std::collections::HashMap;

use super::KernelId;
use crate::gpu::shader::{compile as compile_shader, PassTimestamps, ShaderChecks};
use crate::gpu::{GpuContext, GpuError, GpuState};

#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub struct PipelineKey {
    pub kernel: KernelId,
    pub workgroup: u32,
    pub checks: ShaderChecks,
    /// Bits of `kernels::options` for the kernel's compile-time overrides.
    pub options: u32,
}

impl PipelineKey {
    pub fn new(kernel: KernelId, workgroup: u32, checks: ShaderChecks) -> Self {
        Self {
            kernel,
            workgroup,
            checks,
            options: 0,
        }
    }

    /// Whether the call fills or reads the per-atom contact lists (`StateDesc::contact_lists`).
    pub fn needs_contact_lists(&self) -> bool {
        self.options & crate::gpu::shader::options::CONTACTS != 0
            || self.kernel.reads_contact_lists()
    }
}

/// The compiled pipelines, and nothing derived from a state: one cache serves every state.
pub struct Pipelines {
    pipelines: HashMap<PipelineKey, wgpu::ComputePipeline>,
    /// The grid kernels' pipelines, by (workgroup, checks).
    grid_pipelines: HashMap<(u32, ShaderChecks), crate::grid::GridPipelines>,
    /// The Verlet kernels' pipelines, by (workgroup, checks).
    verlet_pipelines: HashMap<(u32, ShaderChecks), crate::grid::verlet::VerletPipelines>,
}

/// A state on the GPU and everything derived from it: the atoms' buffers, the cell lists and
/// the Verlet list its kernels need (built on first use, for the range and box the kernel's key
/// and the state's parameters give, with the skin fixed when the state is made), and the bind
/// groups of its kernels (made once per kernel, not per dispatch). It reads as its atoms'
/// [`GpuState`].
pub struct DeviceState {
    pub atoms: GpuState,
    verlet_skin: f64,
    /// The most cells per atom of its cell lists (None: the adapter's default,
    /// `grid::default_cells_per_atom`).
    cells_per_atom: Option<f64>,
    grids: HashMap<GridKey, crate::grid::GridState>,
    verlets: HashMap<GridKey, crate::grid::verlet::VerletList>,
    bind_groups: crate::gpu::bind::BindGroupCache,
}

impl DeviceState {
    /// The atoms, with the default Verlet skin.
    pub fn new(atoms: GpuState) -> Self {
        Self::with_verlet_skin(atoms, crate::grid::verlet::DEFAULT_SKIN)
    }

    /// The atoms, with Verlet lists of this skin, in length units.
    pub fn with_verlet_skin(atoms: GpuState, verlet_skin: f64) -> Self {
        Self {
            atoms,
            verlet_skin,
            cells_per_atom: None,
            grids: HashMap::new(),
            verlets: HashMap::new(),
            bind_groups: Default::default(),
        }
    }

    /// At most `c` cells per atom in the cell lists of collision-grid and lj-cell (`sweep
    /// --cells-per-atom`; None: the adapter's default). Fewer, wider cells cost the binning and
    /// the scan less and the search more. lj-verlet's list keeps MAX_CELLS_PER_ATOM, which the
    /// liquid's cells of rc + skin never reach. The cell lists already made are dropped when the
    /// setting changes.
    pub fn set_cells_per_atom(&mut self, c: Option<f64>) {
        if c != self.cells_per_atom {
            self.grids.clear();
        }
        self.cells_per_atom = c;
    }

    /// Bind groups made so far over this state's buffers (its atoms, cell lists, their scans
    /// and Verlet lists): each is made on a pass's first call, so later calls add none.
    pub fn bind_groups_made(&self) -> usize {
        self.bind_groups.len()
            + self
                .grids
                .values()
                .map(|g| g.bind_groups_made())
                .sum::<usize>()
            + self
                .verlets
                .values()
                .map(|v| v.bind_groups_made())
                .sum::<usize>()
    }

    /// The counters of every Verlet list made so far (empty when lj-verlet never ran).
    pub fn verlet_stats(
        &self,
        ctx: &GpuContext,
    ) -> Result<Vec<crate::grid::verlet::VerletStats>, GpuError> {
        self.verlets.values().map(|l| l.stats(ctx)).collect()
    }
}

impl std::ops::Deref for DeviceState {
    type Target = GpuState;
    fn deref(&self) -> &GpuState {
        &self.atoms
    }
}

impl std::ops::DerefMut for DeviceState {
    fn deref_mut(&mut self) -> &mut GpuState {
        &mut self.atoms
    }
}

#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
struct GridKey {
    n_atoms: u32,
    range_bits: u32,
    min_ext: [u32; 3],
    max_ext: [u32; 3],
    periodic: bool,
}

impl Default for Pipelines {
    fn default() -> Self {
        Self::new()
    }
}

impl Pipelines {
    pub fn new() -> Self {
        Self {
            pipelines: HashMap::new(),
            grid_pipelines: HashMap::new(),
            verlet_pipelines: HashMap::new(),
        }
    }

    /// Compiles (once) the pipeline for `key`, checking the workgroup against the limits
    /// first. WGSL and validation errors come back as errors naming the kernel. Grid kernels
    /// compile through `grid_for` and have no single pipeline.
    pub fn get(
        &mut self,
        ctx: &GpuContext,
        key: PipelineKey,
    ) -> Result<&wgpu::ComputePipeline, GpuError> {
        if key.kernel.is_grid() {
            return Err(GpuError::Kernel {
                kernel: key.kernel.name().into(),
                message: "a grid kernel has several pipelines; use Pipelines::encode or grid_for"
                    .into(),
            });
        }
        if let Entry::Vacant(e) = self.pipelines.entry(key) {
            e.insert(compile(ctx, key)?);
        }
        Ok(&self.pipelines[&key])
    }

    /// Compiles what `key` needs on `state` ahead of the first call: its pipeline, or for a
    /// grid kernel its cell lists and pipelines.
    pub fn prepare(
        &mut self,
        ctx: &GpuContext,
        state: &mut DeviceState,
        key: PipelineKey,
    ) -> Result<(), GpuError> {
        if key.kernel.is_grid() {
            let (pipelines, atoms, _) = self.grid_for(ctx, state, key)?;
            if key.kernel == KernelId::CollisionGrid {
                return pipelines.prepare_collision(ctx, key.options);
            }
            let options = key.options & !crate::gpu::shader::options::CUTOFF;
            pipelines.prepare_lj(ctx, options, atoms.n_atoms)
        } else if key.kernel.is_verlet() {
            let (pipelines, _, _) = self.verlet_for(ctx, state, key)?;
            pipelines.prepare(ctx, key.options)
        } else {
            self.get(ctx, key).map(|_| ())
        }
    }

    /// The cell lists and pipelines for a grid kernel on `state` (built on first use).
    pub fn grid_for<'s>(
        &mut self,
        ctx: &GpuContext,
        state: &'s mut DeviceState,
        key: PipelineKey,
    ) -> Result<
        (
            &mut crate::grid::GridPipelines,
            &'s GpuState,
            &'s crate::grid::GridState,
        ),
        GpuError,
    > {
        let (range, min_ext, max_ext, periodic) = extent_of(state, key)?;
        let gk = GridKey::new(state, range, min_ext, max_ext, periodic);
        if let Entry::Vacant(e) = state.grids.entry(gk) {
            let cells = state
                .cells_per_atom
                .unwrap_or_else(|| crate::grid::default_cells_per_atom(&ctx.record.device_type));
            e.insert(crate::grid::GridState::with_cells_per_atom(
                ctx,
                &state.atoms,
                range as f64,
                cells,
                min_ext.map(|x| x as f64),
                max_ext.map(|x| x as f64),
                periodic,
            )?);
        }
        let pk = (key.workgroup, key.checks);
        if let Entry::Vacant(e) = self.grid_pipelines.entry(pk) {
            e.insert(crate::grid::GridPipelines::new(
                ctx,
                key.workgroup,
                key.checks,
            )?);
        }
        let state: &'s DeviceState = state;
        Ok((
            self.grid_pipelines.get_mut(&pk).expect("inserted"),
            &state.atoms,
            &state.grids[&gk],
        ))
    }

    /// The Verlet list and pipelines for lj-verlet on `state` (the list made on first use, with
    /// the state's skin).
    pub fn verlet_for<'s>(
        &mut self,
        ctx: &GpuContext,
        state: &'s mut DeviceState,
        key: PipelineKey,
    ) -> Result<
        (
            &mut crate::grid::verlet::VerletPipelines,
            &'s GpuState,
            &'s crate::grid::verlet::VerletList,
        ),
        GpuError,
    > {
        let (rc, min_ext, max_ext, periodic) = extent_of(state, key)?;
        let skin = state.verlet_skin;
        let gk = GridKey::new(state, rc, min_ext, max_ext, periodic);
        if let Entry::Vacant(e) = state.verlets.entry(gk) {
            e.insert(crate::grid::verlet::VerletList::new(
                ctx,
                &state.atoms,
                rc as f64,
                skin,
                min_ext.map(|x| x as f64),
                max_ext.map(|x| x as f64),
                periodic,
            )?);
        }
        let pk = (key.workgroup, key.checks);
        self.verlet_pipelines.entry(pk).or_insert_with(|| {
            crate::grid::verlet::VerletPipelines::new(key.workgroup, key.checks)
        });
        let state: &'s DeviceState = state;
        Ok((
            self.verlet_pipelines.get_mut(&pk).expect("inserted"),
            &state.atoms,
            &state.verlets[&gk],
        ))
    }

    /// Records `keys` in order as one span: before a detection kernel its flags, counters and
    /// pair list are cleared; the start stamp goes on the first pass and the end stamp on the
    /// last (wgpu refuses a pass with neither index, so the middle passes get none). The one
    /// path by which the step, the sweep and the studies encode a sequence of kernels.
    pub fn encode_plan(
        &mut self,
        ctx: &GpuContext,
        encoder: &mut wgpu::CommandEncoder,
        state: &mut DeviceState,
        keys: &[PipelineKey],
        timestamps: Option<PassTimestamps<'_>>,
    ) -> Result<(), GpuError> {
        let last = keys.len().saturating_sub(1);
        self.encode_plan_with(ctx, encoder, state, keys, |i| {
            timestamps
                .filter(|_| i == 0 || i == last)
                .map(|t| PassTimestamps {
                    begin: if i == 0 { t.begin } else { None },
                    end: if i == last { t.end } else { None },
                    ..t
                })
        })
    }

    /// Records `keys` as [`Self::encode_plan`] does, with a begin and an end stamp around every
    /// kernel (kernel i: queries 2i and 2i + 1 of `query_set`), to split the span by kernel.
    pub fn encode_plan_per_kernel(
        &mut self,
        ctx: &GpuContext,
        encoder: &mut wgpu::CommandEncoder,
        state: &mut DeviceState,
        keys: &[PipelineKey],
        query_set: &wgpu::QuerySet,
    ) -> Result<(), GpuError> {
        self.encode_plan_with(ctx, encoder, state, keys, |i| {
            Some(PassTimestamps {
                query_set,
                begin: Some(2 * i as u32),
                end: Some(2 * i as u32 + 1),
            })
        })
    }

    fn encode_plan_with<'q>(
        &mut self,
        ctx: &GpuContext,
        encoder: &mut wgpu::CommandEncoder,
        state: &mut DeviceState,
        keys: &[PipelineKey],
        stamps: impl Fn(usize) -> Option<PassTimestamps<'q>>,
    ) -> Result<(), GpuError> {
        for (i, &key) in keys.iter().enumerate() {
            if key.kernel.is_detection() {
                state.encode_clear_detection(encoder);
            }
            self.encode(ctx, encoder, state, key, stamps(i))?;
        }
        Ok(())
    }

    /// Records one call of `key` over `state`: one compute pass, or the grid's passes.
    pub fn encode(
        &mut self,
        ctx: &GpuContext,
        encoder: &mut wgpu::CommandEncoder,
        state: &mut DeviceState,
        key: PipelineKey,
        timestamps: Option<PassTimestamps<'_>>,
    ) -> Result<(), GpuError> {
        if key.kernel.is_grid() {
            let search = match key.kernel {
                KernelId::CollisionGrid => crate::grid::GridSearch::Collision(key.options),
                _ => {
                    crate::grid::GridSearch::Lj(key.options & !crate::gpu::shader::options::CUTOFF)
                }
            };
            let (pipelines, atoms, grid) = self.grid_for(ctx, state, key)?;
            return pipelines.encode_spanned(ctx, encoder, atoms, grid, search, timestamps);
        }
        if key.kernel.is_verlet() {
            let options = key.options & !crate::gpu::shader::options::CUTOFF;
            let (pipelines, atoms, list) = self.verlet_for(ctx, state, key)?;
            return pipelines.encode(ctx, encoder, atoms, list, options, timestamps);
        }
        // (The grid refuses contacts without lists in its own check_search.)
        if key.needs_contact_lists() && !state.atoms.contact_lists {
            return Err(GpuError::Kernel {
                kernel: key.kernel.name().to_string(),
                message: "needs the per-atom contact lists, but the state was made without them \
                    (StateDesc::contact_lists)"
                    .into(),
            });
        }
        let groups = key.kernel.workgroups(
            state.n_atoms,
            state.round_n,
            state.vertices_per_atom,
            key.workgroup,
        );
        let dims = ctx.fold_dispatch(key.kernel.name(), groups)?;
        let pipeline = self.get(ctx, key)?.clone();
        let bind_group = state.bind_groups.get(
            ctx,
            key.kernel.name(),
            &pipeline,
            key.kernel.bindings(),
            |b| state.atoms.buffer(b),
        );
        let state = &state.atoms;
        let timestamp_writes = timestamps.map(|t| wgpu::ComputePassTimestampWrites {
            query_set: t.query_set,
            beginning_of_pass_write_index: t.begin,
            end_of_pass_write_index: t.end,
        });
        if key.kernel.accumulates_forces() {
            encoder.clear_buffer(&state.force, 0, None);
            encoder.clear_buffer(&state.epot, 0, None);
        }
        if key.kernel.needs_speed_snapshot() {
            encoder.copy_buffer_to_buffer(&state.speed, 0, &state.speed_prev, 0, None);
        }
        let mut pass = encoder.begin_compute_pass(&wgpu::ComputePassDescriptor {
            label: Some(&format!("atoms:pass:{}", key.kernel.name())),
            timestamp_writes,
        });
        pass.set_pipeline(&pipeline);
        pass.set_bind_group(0, &bind_group, &[]);
        if dims[0] > 0 {
            pass.dispatch_workgroups(dims[0], dims[1], dims[2]);
        }
        Ok(())
    }
}

impl GridKey {
    fn new(
        state: &GpuState,
        range: f32,
        min_ext: [f32; 3],
        max_ext: [f32; 3],
        periodic: bool,
    ) -> Self {
        Self {
            n_atoms: state.n_atoms,
            range_bits: range.to_bits(),
            min_ext: min_ext.map(f32::to_bits),
            max_ext: max_ext.map(f32::to_bits),
            periodic,
        }
    }
}

/// The interaction range of a grid or Verlet kernel on `state` (2 radii for collisions, the
/// cutoff for Lennard-Jones) and the box its cells cover: (range, min, max, periodic).
fn extent_of(
    state: &GpuState,
    key: PipelineKey,
) -> Result<(f32, [f32; 3], [f32; 3], bool), GpuError> {
    use crate::gpu::shader::options;
    let p = &state.params;
    let periodic = key.options & options::PERIODIC != 0;
    let range = match key.kernel {
        KernelId::CollisionGrid => 2.0 * p.radius,
        _ => {
            if p.lj_rc2 >= f32::MAX || !p.lj_rc2.is_finite() {
                return Err(GpuError::Kernel {
                    kernel: key.kernel.name().into(),
                    message: "cell lists need a cutoff radius (set [lj] cutoff in the scene)"
                        .into(),
                });
            }
            p.lj_rc2.sqrt()
        }
    };
    let min_ext = [p.min_ext[0], p.min_ext[1], p.min_ext[2]];
    let max_ext = if periodic {
        [0, 1, 2].map(|c| p.min_ext[c] + p.box_len[c])
    } else {
        [p.max_ext[0], p.max_ext[1], p.max_ext[2]]
    };
    Ok((range, min_ext, max_ext, periodic))
}

fn compile(ctx: &GpuContext, key: PipelineKey) -> Result<wgpu::ComputePipeline, GpuError> {
    let kernel = key.kernel;
    if key.checks.is_trusted() && !kernel.allows_unchecked() {
        return Err(GpuError::Kernel {
            kernel: kernel.name().into(),
            message: format!("{} (trusted) shader modules are only allowed for kernels whose indexing the contract tests cover", key.checks),
        });
    }
    if kernel == KernelId::LjV2Native && !ctx.caps.f32_atomics {
        return Err(GpuError::Limit {
            what: format!("kernel {}", kernel.name()),
            limit: "feature SHADER_FLOAT32_ATOMIC (native f32 atomicAdd; use lj-v2-cas)",
            needed: 1,
            available: 0,
        });
    }
    if kernel == KernelId::EnergyReduce && !key.workgroup.is_power_of_two() {
        return Err(GpuError::Kernel {
            kernel: kernel.name().into(),
            message: format!(
                "the tree reduction needs a power-of-two workgroup, not {}",
                key.workgroup
            ),
        });
    }
    let mut constants = vec![("WG", key.workgroup as f64)];
    for &(name, bit) in kernel.overrides() {
        constants.push((name, if key.options & bit != 0 { 1.0 } else { 0.0 }));
    }
    compile_shader(
        ctx,
        kernel.name(),
        &kernel.shader(),
        kernel.bindings(),
        key.workgroup,
        kernel.workgroup_bytes(key.workgroup),
        key.checks,
        None,
        &constants,
    )
}

/// Runs one kernel once on `state` and waits for it: the building block of contract tests.
/// Detection kernels get their pair counter and flags cleared first.
pub fn dispatch_once(
    ctx: &GpuContext,
    pipelines: &mut Pipelines,
    state: &mut DeviceState,
    key: PipelineKey,
) -> Result<(), GpuError> {
    let step = state.params.step;
    state.set_params(ctx, key.workgroup, step);
    let mut encoder = ctx
        .device
        .create_command_encoder(&wgpu::CommandEncoderDescriptor {
            label: Some("atoms:once"),
        });
    pipelines.encode_plan(ctx, &mut encoder, state, &[key], None)?;
    ctx.queue.submit([encoder.finish()]);
    ctx.device
        .poll(wgpu::PollType::wait_indefinitely())
        .map_err(|e| GpuError::Readback {
            what: key.kernel.name().into(),
            message: e.to_string(),
        })?;
    Ok(())
}
