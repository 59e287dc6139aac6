//! The simulation state on the GPU, in the assignment's layout, and the uniform parameters.

use bytemuck::{Pod, Zeroable};
use wgpu::util::DeviceExt;

use super::{GpuContext, GpuError, SoaState};
use crate::gpu::shader::slot;

/// ROUND(N) of the assignment: the SoA block length, N rounded up to a multiple of 16.
pub fn round_n(n: usize) -> usize {
    (n + 15) & !15
}

/// Contacts kept per atom for the elastic response; must not exceed MAX_CONTACTS in
/// `shaders/elastic_common.wgsl`. An FCC crystal has 12 nearest neighbours.
pub const CONTACT_CAPACITY: u32 = 16;

/// Workgroup size of energy-reduce (a power of two for its tree).
pub const ENERGY_WG: u32 = 256;

/// Mirror of `struct Params` in `shaders/common.wgsl`; a test checks the layout with naga.
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, Pod, Zeroable, PartialEq)]
pub struct GpuParams {
    pub n_atoms: u32,
    pub round_n: u32,
    pub vertices_per_atom: u32,
    pub step: u32,
    pub min_ext: [f32; 4],
    pub max_ext: [f32; 4],
    pub radius: f32,
    pub gravity: f32,
    pub pair_capacity: u32,
    pub half_rows: u32,
    pub n_tiles: u32,
    pub eating_amplitude: f32,
    pub eating_period: u32,
    pub contact_capacity: u32,
    pub approach_test: u32,
    pub contact_scheme: u32,
    pub pad1: u32,
    pub pad2: u32,
    pub lj_sigma2: f32,
    pub lj_eps24: f32,
    pub lj_eps4: f32,
    pub lj_rc2: f32,
    pub box_len: [f32; 4],
    pub dt: f32,
    pub kick: f32,
    /// E(rc) / (4 eps) of a truncated and shifted LJ potential, subtracted from each pair's
    /// energy inside the cutoff; 0 for the plain truncated one.
    pub lj_eshift: f32,
    pub pad4: u32,
}

impl GpuParams {
    /// The parameters of a new state of `n` atoms; the LJ, integrator and detection fields are
    /// neutral until the step's setup writes them.
    fn initial(n: usize, desc: &StateDesc) -> Self {
        let r = round_n(n);
        let vpa = crate::mesh::VERTICES_PER_ATOM;
        GpuParams {
            n_atoms: n as u32,
            round_n: r as u32,
            vertices_per_atom: vpa as u32,
            step: 0,
            min_ext: [
                desc.min_ext[0] as f32,
                desc.min_ext[1] as f32,
                desc.min_ext[2] as f32,
                0.0,
            ],
            max_ext: [
                desc.max_ext[0] as f32,
                desc.max_ext[1] as f32,
                desc.max_ext[2] as f32,
                0.0,
            ],
            radius: desc.radius as f32,
            gravity: desc.gravity as f32,
            pair_capacity: desc.pair_capacity,
            half_rows: n.div_ceil(2) as u32,
            n_tiles: 0,
            eating_amplitude: desc.eating_amplitude as f32,
            eating_period: desc.eating_period.max(1),
            contact_capacity: CONTACT_CAPACITY,
            approach_test: 1,
            contact_scheme: 0,
            pad1: 0,
            pad2: 0,
            lj_sigma2: 1.0,
            lj_eps24: 24.0,
            lj_eps4: 4.0,
            lj_rc2: f32::MAX,
            box_len: [
                (desc.max_ext[0] - desc.min_ext[0]) as f32,
                (desc.max_ext[1] - desc.min_ext[1]) as f32,
                (desc.max_ext[2] - desc.min_ext[2]) as f32,
                0.0,
            ],
            dt: 1.0,
            kick: 1.0,
            lj_eshift: 0.0,
            pad4: 0,
        }
    }

    /// The periodic box length on axis `c` as the kernels see it (f32).
    pub fn box_len_for(&self, scene: &crate::scene::Scene, c: usize) -> f64 {
        ((scene.max_ext[c] - scene.min_ext[c]) as f32) as f64
    }
}

pub struct StateDesc {
    pub min_ext: [f64; 3],
    pub max_ext: [f64; 3],
    pub radius: f64,
    pub gravity: f64,
    /// Whether to allocate the sphere-mesh vertex buffer (212 vertices per atom).
    pub with_mesh: bool,
    /// Whether to allocate the per-atom contact lists (CONTACT_CAPACITY u32 per atom) that
    /// detection fills for the elastic responses; without them the buffer is a stub, and a
    /// kernel that would fill or read the lists is refused when it is recorded.
    pub contact_lists: bool,
    pub pair_capacity: u32,
    pub eating_amplitude: f64,
    pub eating_period: u32,
    /// Bytes of each calibration scratch buffer (16 when unused).
    pub scratch_bytes: u64,
}

impl StateDesc {
    /// A box of atoms of `radius` with room for `pair_capacity` detected pairs, and nothing
    /// else: no gravity, no sphere mesh, no contact lists, no eating demo, no calibration
    /// scratch.
    pub fn plain(min_ext: [f64; 3], max_ext: [f64; 3], radius: f64, pair_capacity: u32) -> Self {
        StateDesc {
            min_ext,
            max_ext,
            radius,
            gravity: 0.0,
            with_mesh: false,
            contact_lists: false,
            pair_capacity,
            eating_amplitude: 0.0,
            eating_period: 1,
            scratch_bytes: 0,
        }
    }
}

/// Checks the per-atom storage bindings that a state of `n` atoms needs (positions, and the
/// contact lists and sphere mesh if asked) against the adapter's limits, without allocating: a
/// sweep calls it for every point before it runs any, and `GpuState::new` before its first
/// buffer.
pub fn check_atoms_fit(
    ctx: &GpuContext,
    n: u64,
    with_mesh: bool,
    contact_lists: bool,
) -> Result<(), GpuError> {
    let r = round_n(n as usize) as u64;
    ctx.check_storage_binding(&format!("positions of {n} atoms (3 x {r} f32)"), 3 * r * 4)?;
    if contact_lists {
        ctx.check_storage_binding(
            &format!("contact lists of {n} atoms x {CONTACT_CAPACITY}"),
            contact_list_bytes(n),
        )?;
    }
    if with_mesh {
        let vpa = crate::mesh::VERTICES_PER_ATOM as u64;
        ctx.check_storage_binding(
            &format!("sphere mesh of {n} atoms x {vpa} vertices"),
            n * vpa * 12,
        )?;
    }
    Ok(())
}

fn contact_list_bytes(n: u64) -> u64 {
    n.max(1) * CONTACT_CAPACITY as u64 * 4
}

pub struct GpuState {
    pub n_atoms: u32,
    pub round_n: u32,
    pub vertices_per_atom: u32,
    pub params: GpuParams,
    pub params_buf: wgpu::Buffer,
    pub pos: wgpu::Buffer,
    pub speed: wgpu::Buffer,
    /// Interleaved xyz vertex positions; usable as a storage buffer by compute kernels and
    /// as a vertex buffer by the renderer (the wgpu counterpart of the shared CL/GL buffer).
    pub vbo: wgpu::Buffer,
    pub flags: wgpu::Buffer,
    pub pairs: wgpu::Buffer,
    pub counters: wgpu::Buffer,
    pub scratch_a: wgpu::Buffer,
    pub scratch_b: wgpu::Buffer,
    pub speed_prev: wgpu::Buffer,
    /// The per-atom contact lists; 16 bytes, unused, when the state was made without them.
    pub contacts: wgpu::Buffer,
    /// Whether `contacts` holds the lists (StateDesc::contact_lists).
    pub contact_lists: bool,
    pub choice: wgpu::Buffer,
    /// Forces in the SoA layout (f32), written by the LJ kernels.
    pub force: wgpu::Buffer,
    /// Per-atom potential energy.
    pub epot: wgpu::Buffer,
    /// Per-workgroup (kinetic, potential) energy sums of energy-reduce.
    pub partials: wgpu::Buffer,
}

fn storage(ctx: &GpuContext, label: &str, bytes: &[u8], extra: wgpu::BufferUsages) -> wgpu::Buffer {
    ctx.device
        .create_buffer_init(&wgpu::util::BufferInitDescriptor {
            label: Some(label),
            contents: bytes,
            usage: wgpu::BufferUsages::STORAGE
                | wgpu::BufferUsages::COPY_SRC
                | wgpu::BufferUsages::COPY_DST
                | extra,
        })
}

impl GpuState {
    /// Uploads `soa` (and, if asked, a sphere mesh around each atom). Every size is checked
    /// against the adapter's limits before anything is allocated.
    pub fn new(ctx: &GpuContext, soa: &SoaState, desc: &StateDesc) -> Result<Self, GpuError> {
        let n = soa.n_atoms;
        let r = round_n(n);
        let vpa = crate::mesh::VERTICES_PER_ATOM;
        let soa_bytes = (3 * r * 4) as u64;
        check_atoms_fit(ctx, n as u64, desc.with_mesh, desc.contact_lists)?;
        let pair_bytes = desc.pair_capacity.max(1) as u64 * 8;
        ctx.check_storage_binding(
            &format!("pair list of {} pairs", desc.pair_capacity),
            pair_bytes,
        )?;
        let params = GpuParams::initial(n, desc);
        let params_buf = ctx
            .device
            .create_buffer_init(&wgpu::util::BufferInitDescriptor {
                label: Some("atoms:params"),
                contents: bytemuck::bytes_of(&params),
                usage: wgpu::BufferUsages::UNIFORM | wgpu::BufferUsages::COPY_DST,
            });
        let pos = storage(
            ctx,
            "atoms:pos",
            bytemuck::cast_slice(&soa.pos),
            wgpu::BufferUsages::empty(),
        );
        let speed = storage(
            ctx,
            "atoms:speed",
            bytemuck::cast_slice(&soa.speed),
            wgpu::BufferUsages::empty(),
        );
        let vbo_data = mesh_vertices(soa, desc);
        let vbo = storage(
            ctx,
            "atoms:vbo",
            bytemuck::cast_slice(&vbo_data),
            wgpu::BufferUsages::VERTEX,
        );
        let flags = storage(
            ctx,
            "atoms:flags",
            &vec![0u8; r.max(1) * 4],
            wgpu::BufferUsages::empty(),
        );
        let pairs = buffer(
            ctx,
            "atoms:pairs",
            pair_bytes,
            wgpu::BufferUsages::STORAGE | wgpu::BufferUsages::COPY_SRC,
        );
        let counters = storage(
            ctx,
            "atoms:counters",
            &[0u8; 16],
            wgpu::BufferUsages::empty(),
        );
        let scratch_bytes = desc.scratch_bytes.max(16).next_multiple_of(16);
        ctx.check_storage_binding("calibration scratch buffer", scratch_bytes)?;
        let scratch = |label| buffer(ctx, label, scratch_bytes, wgpu::BufferUsages::STORAGE);
        let contact_bytes = if desc.contact_lists {
            contact_list_bytes(n as u64)
        } else {
            16
        };
        let contacts = buffer(
            ctx,
            "atoms:contacts",
            contact_bytes,
            wgpu::BufferUsages::STORAGE,
        );
        let speed_prev = buffer(
            ctx,
            "atoms:speed-prev",
            soa_bytes,
            wgpu::BufferUsages::STORAGE | wgpu::BufferUsages::COPY_DST,
        );
        let choice = buffer(
            ctx,
            "atoms:choice",
            (n.max(1) as u64) * 4,
            wgpu::BufferUsages::STORAGE,
        );
        let plain = |label, size: u64| {
            let usage = wgpu::BufferUsages::COPY_SRC | wgpu::BufferUsages::COPY_DST;
            buffer(ctx, label, size, wgpu::BufferUsages::STORAGE | usage)
        };
        let force = plain("atoms:force", soa_bytes);
        let epot = plain("atoms:epot", (r.max(1) * 4) as u64);
        let partials = plain(
            "atoms:energy-partials",
            (n.div_ceil(ENERGY_WG as usize).max(1) * 8) as u64,
        );
        let scratch_a = scratch("atoms:scratch-a");
        let scratch_b = scratch("atoms:scratch-b");
        Ok(Self {
            n_atoms: n as u32,
            round_n: r as u32,
            vertices_per_atom: vpa as u32,
            params,
            params_buf,
            pos,
            speed,
            vbo,
            flags,
            pairs,
            counters,
            scratch_a,
            scratch_b,
            speed_prev,
            contacts,
            contact_lists: desc.contact_lists,
            choice,
            force,
            epot,
            partials,
        })
    }

    /// A state for the calibration kernels: `threads` vec4 slots in each scratch buffer and
    /// no atoms (the atom buffers are minimal; `n_atoms` carries the thread count).
    pub fn calibration(ctx: &GpuContext, threads: u32) -> Result<Self, GpuError> {
        let soa = SoaState {
            n_atoms: 1,
            pos: vec![0.0; 48],
            speed: vec![0.0; 48],
        };
        let desc = StateDesc {
            scratch_bytes: threads as u64 * 16,
            ..StateDesc::plain([0.0; 3], [1.0; 3], 0.2, 1)
        };
        let mut s = Self::new(ctx, &soa, &desc)?;
        s.n_atoms = threads;
        s.params.n_atoms = threads;
        Ok(s)
    }

    pub fn buffer(&self, slot_index: u32) -> &wgpu::Buffer {
        match slot_index {
            slot::PARAMS => &self.params_buf,
            slot::POS => &self.pos,
            slot::SPEED => &self.speed,
            slot::VBO => &self.vbo,
            slot::FLAGS => &self.flags,
            slot::PAIRS => &self.pairs,
            slot::COUNTERS => &self.counters,
            slot::SCRATCH_A => &self.scratch_a,
            slot::SCRATCH_B => &self.scratch_b,
            slot::SPEED_PREV => &self.speed_prev,
            slot::CONTACTS => &self.contacts,
            slot::CHOICE => &self.choice,
            slot::FORCE => &self.force,
            slot::EPOT | slot::EPOT_ATOMIC => &self.epot,
            slot::PARTIALS => &self.partials,
            _ => unreachable!("binding slot {slot_index} is not declared in common.wgsl"),
        }
    }

    /// Sets the tile count used by tiled kernels for workgroup size `wg` and the step number,
    /// then uploads the parameters (takes effect at the next submission).
    pub fn set_params(&mut self, ctx: &GpuContext, wg: u32, step: u32) {
        self.params.n_tiles = self.n_atoms.div_ceil(wg.max(1));
        self.params.step = step;
        ctx.queue
            .write_buffer(&self.params_buf, 0, bytemuck::bytes_of(&self.params));
    }

    /// Reads the forces back (SoA, like positions).
    pub fn read_force(&self, ctx: &GpuContext) -> Result<Vec<f32>, GpuError> {
        read_buffer::<f32>(ctx, &self.force, "forces")
    }

    /// Reads the energy-reduce partial sums and adds them in f64: (kinetic sum of |v|^2/2, potential).
    pub fn read_energy(&self, ctx: &GpuContext) -> Result<(f64, f64), GpuError> {
        let p = read_buffer::<f32>(ctx, &self.partials, "energy partial sums")?;
        let groups = (self.n_atoms as usize).div_ceil(ENERGY_WG as usize);
        let (mut ke, mut pe) = (0.0f64, 0.0f64);
        for g in 0..groups.min(p.len() / 2) {
            ke += p[2 * g] as f64;
            pe += p[2 * g + 1] as f64;
        }
        Ok((ke, pe))
    }

    /// Reads positions and speeds back.
    pub fn read_soa(&self, ctx: &GpuContext) -> Result<SoaState, GpuError> {
        let pos = read_buffer::<f32>(ctx, &self.pos, "positions")?;
        let speed = read_buffer::<f32>(ctx, &self.speed, "speeds")?;
        Ok(SoaState {
            n_atoms: self.n_atoms as usize,
            pos,
            speed,
        })
    }

    pub fn read_vbo(&self, ctx: &GpuContext) -> Result<Vec<f32>, GpuError> {
        read_buffer::<f32>(ctx, &self.vbo, "sphere vertices")
    }

    pub fn read_flags(&self, ctx: &GpuContext) -> Result<Vec<u32>, GpuError> {
        let mut f = read_buffer::<u32>(ctx, &self.flags, "collision flags")?;
        f.truncate(self.n_atoms as usize);
        Ok(f)
    }

    /// Reads the pair list, sorted; Err(count) when the pair list overflowed its capacity.
    pub fn read_pairs(&self, ctx: &GpuContext) -> Result<Result<Vec<(u32, u32)>, u32>, GpuError> {
        let counters = read_buffer::<u32>(ctx, &self.counters, "pair counter")?;
        let count = counters[0];
        if count > self.params.pair_capacity {
            return Ok(Err(count));
        }
        let raw = read_buffer::<u32>(ctx, &self.pairs, "pair list")?;
        let mut pairs: Vec<(u32, u32)> = raw[..2 * count as usize]
            .chunks(2)
            .map(|c| (c[0], c[1]))
            .collect();
        pairs.sort_unstable();
        Ok(Ok(pairs))
    }

    /// Contacts dropped since the last clear because an atom had more than CONTACT_CAPACITY.
    pub fn read_contact_overflow(&self, ctx: &GpuContext) -> Result<u32, GpuError> {
        Ok(read_buffer::<u32>(ctx, &self.counters, "contact overflow counter")?[1])
    }

    /// Clears the pair counter and flags (recorded into `encoder`, outside any timed pass).
    pub fn encode_clear_detection(&self, encoder: &mut wgpu::CommandEncoder) {
        encoder.clear_buffer(&self.counters, 0, None);
        encoder.clear_buffer(&self.flags, 0, None);
    }

    pub fn write_soa(&self, ctx: &GpuContext, soa: &SoaState) {
        ctx.queue
            .write_buffer(&self.pos, 0, bytemuck::cast_slice(&soa.pos));
        ctx.queue
            .write_buffer(&self.speed, 0, bytemuck::cast_slice(&soa.speed));
    }
}

/// Copies a GPU buffer into a mappable one in a new submission, waits, and reads it.
pub fn read_buffer<T: Pod>(
    ctx: &GpuContext,
    buffer: &wgpu::Buffer,
    what: &str,
) -> Result<Vec<T>, GpuError> {
    let size = buffer.size();
    let staging = ctx.device.create_buffer(&wgpu::BufferDescriptor {
        label: Some("atoms:readback"),
        size,
        usage: wgpu::BufferUsages::MAP_READ | wgpu::BufferUsages::COPY_DST,
        mapped_at_creation: false,
    });
    let mut encoder = ctx
        .device
        .create_command_encoder(&wgpu::CommandEncoderDescriptor {
            label: Some("atoms:readback"),
        });
    encoder.copy_buffer_to_buffer(buffer, 0, &staging, 0, size);
    ctx.queue.submit([encoder.finish()]);
    map_and_read(ctx, &staging, what)
}

/// Maps a MAP_READ buffer, waits for the GPU, and copies its contents out.
pub fn map_and_read<T: Pod>(
    ctx: &GpuContext,
    staging: &wgpu::Buffer,
    what: &str,
) -> Result<Vec<T>, GpuError> {
    map_and_read_after(ctx, staging, what, None)
}

/// [`map_and_read`], waiting only for submission `after` (the one that last wrote `staging`)
/// where given, so that later submissions may still run while the host reads.
pub fn map_and_read_after<T: Pod>(
    ctx: &GpuContext,
    staging: &wgpu::Buffer,
    what: &str,
    after: Option<wgpu::SubmissionIndex>,
) -> Result<Vec<T>, GpuError> {
    let (tx, rx) = std::sync::mpsc::channel();
    staging.map_async(wgpu::MapMode::Read, .., move |r| {
        let _ = tx.send(r);
    });
    ctx.device
        .poll(wgpu::PollType::Wait {
            submission_index: after,
            timeout: None,
        })
        .map_err(|e| GpuError::Readback {
            what: what.into(),
            message: e.to_string(),
        })?;
    match rx.recv() {
        Ok(Ok(())) => {}
        Ok(Err(e)) => {
            return Err(GpuError::Readback {
                what: what.into(),
                message: e.to_string(),
            })
        }
        Err(e) => {
            return Err(GpuError::Readback {
                what: what.into(),
                message: e.to_string(),
            })
        }
    }
    let data = {
        let view = staging
            .get_mapped_range(..)
            .map_err(|e| GpuError::Readback {
                what: what.into(),
                message: e.to_string(),
            })?;
        bytemuck::cast_slice::<u8, T>(&view).to_vec()
    };
    staging.unmap();
    Ok(data)
}

/// An unmapped buffer of `size` bytes.
fn buffer(ctx: &GpuContext, label: &str, size: u64, usage: wgpu::BufferUsages) -> wgpu::Buffer {
    ctx.device.create_buffer(&wgpu::BufferDescriptor {
        label: Some(label),
        size,
        usage,
        mapped_at_creation: false,
    })
}

/// The sphere mesh of every atom around its centre (a 4-float placeholder without a mesh).
fn mesh_vertices(soa: &SoaState, desc: &StateDesc) -> Vec<f32> {
    let (n, vpa) = (soa.n_atoms, crate::mesh::VERTICES_PER_ATOM);
    if desc.with_mesh {
        let sphere = crate::mesh::unit_sphere();
        let mut v = Vec::with_capacity(n * vpa * 3);
        for i in 0..n {
            let c = soa.pos_of(i);
            for s in &sphere {
                for k in 0..3 {
                    v.push(c[k] + (s[k] * desc.radius) as f32);
                }
            }
        }
        v
    } else {
        vec![0.0; 4]
    }
}
