//! Offscreen rendering of the simulation state to images: the harness's stand-in for the
//! assignment's OpenGL window, so that a person can see at a glance that a kernel does what
//! its numbers claim.
//!
//! A [`Renderer`] owns its pipelines and render targets; [`Renderer::render`] draws a
//! [`GpuState`] as it is on the GPU (no copy of the atom buffers) into an RGBA8 [`Image`]:
//!
//! * **Sphere mode** draws the shared sphere-mesh vertex buffer (`state.vbo`, written by
//!   move-vertices and eating) as the vertex buffer, with an index buffer holding the
//!   triangles of [`ATOMS_PER_CHUNK`] atoms; each draw's base vertex moves that chunk along
//!   the mesh, so the index buffer stays at 1.3 MB whatever N is.
//! * **Point mode** draws one eye-facing quad per atom, instanced, reading positions and
//!   speeds from the SoA storage buffers, and ray-traces the sphere in the fragment shader
//!   with the hit point's depth: it scales to millions of atoms.
//!
//! Every frame shows the floor (the y = min_ext.y face, as a checker), the box outline,
//! depth-tested Lambert-shaded atoms coloured by speed or state, and a legend drawn on the
//! CPU with a built-in bitmap font after readback.

mod camera;
mod font;
mod image;
mod legend;
mod palette;
mod pipelines;
mod targets;

use wgpu::util::DeviceExt;

pub use camera::{
    mul, transform, Camera, CameraMatrices, Mat4, BASE_FOV_Y_DEG, MAX_ELEVATION_DEG, MAX_ZOOM,
};
pub use font::{draw_text, glyph, text_width};
pub use image::{write_apng, Image};
pub use legend::{draw_legend, format_speed, kernel_summary, legend_lines, wrap, ColorKey};
pub use palette::{ramp as ramp_color, BACKGROUND as BACKGROUND_SRGB, FROZEN, MOVING, RAMP};
pub use pipelines::{mesh_front_face, shader_sources, FrameUniforms, COLOR_FORMAT, DEPTH_FORMAT};
use targets::{check_size, Targets};

use crate::gpu::{read_buffer, GpuContext, GpuError, GpuState};
use crate::mesh;
use pipelines::RenderPipelines;

pub use crate::mesh::AUTO_SPHERES_MAX_ATOMS;

/// Atoms whose triangles the sphere-mode index buffer holds; one draw covers one chunk.
pub const ATOMS_PER_CHUNK: u32 = 256;

/// The largest image side accepted, in pixels, whatever the adapter allows: a frame is a
/// sanity picture, and 16384 x 16384 already needs 1 GiB of readback.
pub const MAX_IMAGE_SIDE: u32 = 16384;

/// Samples per pixel when the adapter supports them for both target formats (it falls back
/// to 1): edges and the 1-pixel box lines come out smooth.
pub const MSAA_SAMPLES: u32 = 4;

/// How atoms are drawn.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum RenderMode {
    /// The sphere mesh of `state.vbo` (what move-vertices and eating update).
    Spheres,
    /// Ray-traced impostors, one quad per atom, from the position buffer.
    Points,
}

impl RenderMode {
    /// Spheres for up to [`AUTO_SPHERES_MAX_ATOMS`] atoms, points above.
    pub fn auto(n_atoms: u32) -> Self {
        if n_atoms <= AUTO_SPHERES_MAX_ATOMS {
            RenderMode::Spheres
        } else {
            RenderMode::Points
        }
    }

    /// Like [`RenderMode::auto`], but points whenever the state has no sphere mesh (its
    /// physics runs neither move-vertices nor eating, so the mesh was never allocated).
    pub fn auto_for(state: &GpuState) -> Self {
        if has_mesh(state) {
            Self::auto(state.n_atoms)
        } else {
            RenderMode::Points
        }
    }

    pub fn name(self) -> &'static str {
        match self {
            RenderMode::Spheres => "spheres",
            RenderMode::Points => "points",
        }
    }
}

/// What the colour of an atom means.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum ColorBy {
    /// A perceptual ramp (viridis) from the slowest atom of the frame to the fastest.
    Speed,
    /// Frozen atoms (speed exactly zero, as the freeze response leaves them) grey-blue,
    /// moving ones orange.
    State,
}

/// Everything about a frame except the state it shows.
#[derive(Clone, Debug, PartialEq)]
pub struct FrameOptions {
    /// Image size in pixels. A renderer made for another size resizes its targets.
    pub width: u32,
    pub height: u32,
    pub camera: Camera,
    pub mode: RenderMode,
    pub color_by: ColorBy,
    /// Lines of text for the legend, top first (see [`legend_lines`] for the usual ones:
    /// scene, N and step, kernels). Lines too wide for the image wrap.
    pub legend: Vec<String>,
}

impl Default for FrameOptions {
    /// A 640x480 sphere-mode frame coloured by speed, from the default camera, with no
    /// legend text (the colour key is always drawn).
    fn default() -> Self {
        Self {
            width: 640,
            height: 480,
            camera: Camera::default(),
            mode: RenderMode::Spheres,
            color_by: ColorBy::Speed,
            legend: Vec::new(),
        }
    }
}

/// Why a frame could not be rendered.
#[derive(Debug, thiserror::Error)]
pub enum RenderError {
    #[error(transparent)]
    Gpu(#[from] GpuError),
    /// An option is out of range: bad input, exit code 2 in the CLI.
    #[error("render option {option}: {message}")]
    BadOption {
        option: &'static str,
        message: String,
    },
    /// Sphere mode on a state without the mesh: bad input too.
    #[error(
        "sphere mode draws the sphere mesh, but this state of {n_atoms} atoms has none (its physics runs neither \
         move-vertices nor eating, so the mesh was never allocated); render it in point mode"
    )]
    NoMesh { n_atoms: u32 },
    #[error("{mode} mode reads storage buffers in the vertex shader, which this adapter cannot do ({detail})")]
    NoVertexStorage { mode: &'static str, detail: String },
}

impl RenderError {
    /// True when the error comes from the caller's input rather than the GPU, so that the
    /// CLI can exit with code 2.
    pub fn is_input(&self) -> bool {
        matches!(
            self,
            RenderError::BadOption { .. } | RenderError::NoMesh { .. }
        )
    }
}

/// Whether `state` carries the sphere mesh that sphere mode draws.
pub fn has_mesh(state: &GpuState) -> bool {
    let needed = state.n_atoms as u64 * state.vertices_per_atom as u64 * 12;
    state.vertices_per_atom as usize == mesh::VERTICES_PER_ATOM && state.vbo.size() >= needed
}

/// Draws simulation states into images. Pipelines are compiled once; the render targets are
/// made for one image size and remade when a frame asks for another. A renderer belongs to
/// the context it was made with.
pub struct Renderer {
    samples: u32,
    pipelines: RenderPipelines,
    targets: Targets,
    uniforms: wgpu::Buffer,
    /// Unit-sphere normals, one vec4 per local mesh vertex.
    normals: wgpu::Buffer,
    /// Triangles of atoms 0..ATOMS_PER_CHUNK, in global vertex numbers.
    chunk_indices: wgpu::Buffer,
    indices_per_atom: u32,
}

/// A checker cell for the floor: 1, 2 or 5 times a power of ten, the smallest that gives at
/// most 10 cells across the larger side of the floor.
fn floor_cell(extent: f64) -> f64 {
    if !(extent.is_finite() && extent > 0.0) {
        return 1.0;
    }
    let target = extent / 10.0;
    let p = 10f64.powf(target.log10().floor());
    [1.0, 2.0, 5.0, 10.0]
        .iter()
        .map(|m| m * p)
        .find(|c| *c >= target)
        .unwrap_or(10.0 * p)
}

impl Renderer {
    /// Compiles the pipelines and allocates targets for `width` x `height` images. Fails with
    /// an error naming the limit when the size does not fit the adapter.
    pub fn new(ctx: &GpuContext, width: u32, height: u32) -> Result<Self, RenderError> {
        check_size(ctx, width, height)?;
        let supports = |f: wgpu::TextureFormat| {
            ctx.adapter
                .get_texture_format_features(f)
                .flags
                .sample_count_supported(MSAA_SAMPLES)
        };
        let samples = if supports(COLOR_FORMAT) && supports(DEPTH_FORMAT) {
            MSAA_SAMPLES
        } else {
            1
        };
        let pipelines = RenderPipelines::new(ctx, samples)?;
        let targets = Targets::new(ctx, width, height, samples)?;
        let uniforms = ctx.device.create_buffer(&wgpu::BufferDescriptor {
            label: Some("atoms:render:uniforms"),
            size: std::mem::size_of::<FrameUniforms>() as u64,
            usage: wgpu::BufferUsages::UNIFORM | wgpu::BufferUsages::COPY_DST,
            mapped_at_creation: false,
        });
        let normals: Vec<[f32; 4]> = mesh::unit_sphere()
            .iter()
            .map(|n| [n[0] as f32, n[1] as f32, n[2] as f32, 0.0])
            .collect();
        let normals = ctx
            .device
            .create_buffer_init(&wgpu::util::BufferInitDescriptor {
                label: Some("atoms:render:normals"),
                contents: bytemuck::cast_slice(&normals),
                usage: wgpu::BufferUsages::STORAGE,
            });
        let local = mesh::triangle_indices();
        let vpa = mesh::VERTICES_PER_ATOM as u32;
        let chunk: Vec<u32> = (0..ATOMS_PER_CHUNK)
            .flat_map(|a| local.iter().map(move |i| a * vpa + i))
            .collect();
        let chunk_indices = ctx
            .device
            .create_buffer_init(&wgpu::util::BufferInitDescriptor {
                label: Some("atoms:render:sphere-indices"),
                contents: bytemuck::cast_slice(&chunk),
                usage: wgpu::BufferUsages::INDEX,
            });
        Ok(Self {
            samples,
            pipelines,
            targets,
            uniforms,
            normals,
            chunk_indices,
            indices_per_atom: local.len() as u32,
        })
    }

    /// Samples per pixel of the render targets (1 or [`MSAA_SAMPLES`]).
    pub fn samples(&self) -> u32 {
        self.samples
    }

    /// The image size the targets are currently made for.
    pub fn size(&self) -> (u32, u32) {
        (self.targets.width, self.targets.height)
    }

    /// Renders `state` inside the box `min_ext`..`max_ext` into an RGBA8 image (row-major,
    /// top row first, sRGB). Colour by speed reads the speeds back once to find the frame's
    /// slowest and fastest atom. Bad options, sphere mode without a mesh, and sizes beyond
    /// the adapter's limits are errors; nothing here panics on them.
    pub fn render(
        &mut self,
        ctx: &GpuContext,
        state: &GpuState,
        min_ext: [f64; 3],
        max_ext: [f64; 3],
        opts: &FrameOptions,
    ) -> Result<Image, RenderError> {
        if (opts.width, opts.height) != (self.targets.width, self.targets.height) {
            self.targets = Targets::new(ctx, opts.width, opts.height, self.samples)?;
        }
        let n = state.n_atoms;
        let vpa = state.vertices_per_atom;
        self.check_mode(ctx, state, opts.mode)?;
        let radius = state.params.radius as f64;
        let aspect = opts.width as f64 / opts.height as f64;
        let cam = opts.camera.matrices(min_ext, max_ext, radius, aspect)?;

        let key = match opts.color_by {
            ColorBy::Speed => {
                let (min, max) = speed_range(ctx, state)?;
                ColorKey::Speed { min, max }
            }
            ColorBy::State => ColorKey::State,
        };
        let speed_map = match key {
            // A relative threshold: speeds that differ only by rounding count as equal.
            ColorKey::Speed { min, max } if max - min > 1e-6 * max.abs().max(1e-30) => {
                [min, 1.0 / (max - min), 1.0, 0.0]
            }
            // All atoms equally fast: the middle of the ramp, or its start when all are at rest.
            ColorKey::Speed { max, .. } => [max, 0.0, if max > 0.0 { 0.5 } else { 0.0 }, 0.0],
            ColorKey::State => [0.0, 0.0, 0.0, 1.0],
        };
        let f32x4 = |v: [f64; 3]| [v[0] as f32, v[1] as f32, v[2] as f32, 0.0];
        let extent = (max_ext[0] - min_ext[0]).max(max_ext[2] - min_ext[2]);
        let mut ramp = [[0.0f32; 4]; pipelines::RAMP_LEN];
        for (dst, src) in ramp.iter_mut().zip(palette::RAMP) {
            *dst = palette::unit(src);
        }
        let uniforms = FrameUniforms {
            view_proj: cam.view_proj,
            view: cam.view,
            proj: cam.proj,
            eye: [cam.eye[0], cam.eye[1], cam.eye[2], 1.0],
            light_world: [
                cam.light_world[0],
                cam.light_world[1],
                cam.light_world[2],
                0.0,
            ],
            light_view: [cam.light_view[0], cam.light_view[1], cam.light_view[2], 0.0],
            min_ext: f32x4(min_ext),
            max_ext: f32x4(max_ext),
            floor_rect: [
                min_ext[0] as f32,
                min_ext[2] as f32,
                max_ext[0] as f32,
                max_ext[2] as f32,
            ],
            floor_info: [min_ext[1] as f32, floor_cell(extent) as f32, 0.0, 0.0],
            speed_map,
            viewport: [opts.width as f32, opts.height as f32, radius as f32, 0.0],
            counts: [n, state.round_n, vpa, 0],
            frozen_color: palette::unit(palette::FROZEN),
            moving_color: palette::unit(palette::MOVING),
            line_color: palette::unit(palette::LINE),
            floor_a: palette::unit(palette::FLOOR_A),
            floor_b: palette::unit(palette::FLOOR_B),
            ramp,
        };
        ctx.queue
            .write_buffer(&self.uniforms, 0, bytemuck::bytes_of(&uniforms));

        let oom = ctx.device.push_error_scope(wgpu::ErrorFilter::OutOfMemory);
        let validation = ctx.device.push_error_scope(wgpu::ErrorFilter::Validation);
        self.encode(ctx, state, opts.mode)?;
        let errors = [
            pollster::block_on(validation.pop()),
            pollster::block_on(oom.pop()),
        ];
        if let Some(err) = errors.into_iter().flatten().next() {
            return Err(GpuError::Validation {
                context: format!("atoms:render:{} of {n} atoms", opts.mode.name()),
                message: err.to_string(),
            }
            .into());
        }
        let mut image = self.targets.read_image(ctx)?;
        draw_legend(&mut image, &opts.legend, key);
        Ok(image)
    }

    /// Refuses what the mode cannot draw: sphere mode without the mesh, or with more
    /// vertices than a draw's signed base vertex reaches; vertex-stage storage reads on an
    /// adapter without them.
    fn check_mode(
        &self,
        ctx: &GpuContext,
        state: &GpuState,
        mode: RenderMode,
    ) -> Result<(), RenderError> {
        let downlevel = ctx.adapter.get_downlevel_capabilities();
        if !downlevel
            .flags
            .contains(wgpu::DownlevelFlags::VERTEX_STORAGE)
        {
            return Err(RenderError::NoVertexStorage {
                mode: mode.name(),
                detail: "the downlevel flag VERTEX_STORAGE is missing".into(),
            });
        }
        let needed_storage = 2;
        let available = ctx.device.limits().max_storage_buffers_per_shader_stage;
        if available < needed_storage {
            return Err(GpuError::Limit {
                what: format!("{} mode's vertex shader", mode.name()),
                limit: "max_storage_buffers_per_shader_stage",
                needed: needed_storage as u64,
                available: available as u64,
            }
            .into());
        }
        if mode == RenderMode::Spheres {
            if !has_mesh(state) {
                return Err(RenderError::NoMesh {
                    n_atoms: state.n_atoms,
                });
            }
            let vertices = state.n_atoms as u64 * state.vertices_per_atom as u64;
            if vertices > i32::MAX as u64 {
                return Err(GpuError::Limit {
                    what: format!(
                        "sphere mode for {} atoms ({vertices} mesh vertices)",
                        state.n_atoms
                    ),
                    limit: "i32::MAX (a draw's base vertex); use point mode",
                    needed: vertices,
                    available: i32::MAX as u64,
                }
                .into());
            }
        }
        Ok(())
    }

    /// Records and submits the frame: floor, box outline, atoms, then the copy of the
    /// resolved colour target into the readback buffer.
    fn encode(
        &self,
        ctx: &GpuContext,
        state: &GpuState,
        mode: RenderMode,
    ) -> Result<(), RenderError> {
        let bind =
            |pipeline: &wgpu::RenderPipeline, label: &str, entries: &[(u32, &wgpu::Buffer)]| {
                let entries: Vec<wgpu::BindGroupEntry> = entries
                    .iter()
                    .map(|&(binding, buffer)| wgpu::BindGroupEntry {
                        binding,
                        resource: buffer.as_entire_binding(),
                    })
                    .collect();
                ctx.device.create_bind_group(&wgpu::BindGroupDescriptor {
                    label: Some(label),
                    layout: &pipeline.get_bind_group_layout(0),
                    entries: &entries,
                })
            };
        let p = &self.pipelines;
        let floor_bg = bind(&p.floor, "atoms:render:bind:floor", &[(0, &self.uniforms)]);
        let lines_bg = bind(&p.lines, "atoms:render:bind:lines", &[(0, &self.uniforms)]);
        let atoms_bg = match mode {
            RenderMode::Spheres => bind(
                &p.spheres,
                "atoms:render:bind:spheres",
                &[(0, &self.uniforms), (1, &state.speed), (2, &self.normals)],
            ),
            RenderMode::Points => bind(
                &p.points,
                "atoms:render:bind:points",
                &[(0, &self.uniforms), (1, &state.speed), (3, &state.pos)],
            ),
        };
        let t = &self.targets;
        let bg = palette::BACKGROUND.map(|c| palette::srgb_to_linear(c as f32 / 255.0));
        let (view, resolve_target) = match &t.msaa_view {
            Some(msaa) => (msaa, Some(&t.color_view)),
            None => (&t.color_view, None),
        };
        let mut encoder = ctx
            .device
            .create_command_encoder(&wgpu::CommandEncoderDescriptor {
                label: Some("atoms:render:frame"),
            });
        {
            let mut pass = encoder.begin_render_pass(&wgpu::RenderPassDescriptor {
                label: Some("atoms:render:pass"),
                color_attachments: &[Some(wgpu::RenderPassColorAttachment {
                    view,
                    depth_slice: None,
                    resolve_target,
                    ops: wgpu::Operations {
                        load: wgpu::LoadOp::Clear(wgpu::Color {
                            r: bg[0],
                            g: bg[1],
                            b: bg[2],
                            a: 1.0,
                        }),
                        store: wgpu::StoreOp::Store,
                    },
                })],
                depth_stencil_attachment: Some(wgpu::RenderPassDepthStencilAttachment {
                    view: &t.depth_view,
                    depth_ops: Some(wgpu::Operations {
                        load: wgpu::LoadOp::Clear(1.0),
                        store: wgpu::StoreOp::Discard,
                    }),
                    stencil_ops: None,
                }),
                timestamp_writes: None,
                occlusion_query_set: None,
                multiview_mask: None,
            });
            pass.set_pipeline(&p.floor);
            pass.set_bind_group(0, &floor_bg, &[]);
            pass.draw(0..6, 0..1);
            pass.set_pipeline(&p.lines);
            pass.set_bind_group(0, &lines_bg, &[]);
            pass.draw(0..24, 0..1);
            self.draw_atoms(&mut pass, state, mode, &atoms_bg);
        }
        t.copy_to_readback(&mut encoder);
        ctx.queue.submit([encoder.finish()]);
        Ok(())
    }

    /// The atoms of `state`: spheres in chunks of [`ATOMS_PER_CHUNK`] (the index buffer holds
    /// one chunk's triangles), or one point sprite per atom.
    fn draw_atoms(
        &self,
        pass: &mut wgpu::RenderPass<'_>,
        state: &GpuState,
        mode: RenderMode,
        atoms_bg: &wgpu::BindGroup,
    ) {
        let p = &self.pipelines;
        let n = state.n_atoms;
        if n > 0 {
            match mode {
                RenderMode::Spheres => {
                    pass.set_pipeline(&p.spheres);
                    pass.set_bind_group(0, atoms_bg, &[]);
                    let vertex_bytes = n as u64 * state.vertices_per_atom as u64 * 12;
                    pass.set_vertex_buffer(0, state.vbo.slice(..vertex_bytes));
                    pass.set_index_buffer(self.chunk_indices.slice(..), wgpu::IndexFormat::Uint32);
                    let vpa = state.vertices_per_atom;
                    let mut first = 0u32;
                    while first < n {
                        let atoms = ATOMS_PER_CHUNK.min(n - first);
                        // check_mode bounds n * vpa by i32::MAX, so the base vertex fits.
                        let base = (first as u64 * vpa as u64) as i32;
                        pass.draw_indexed(0..atoms * self.indices_per_atom, base, 0..1);
                        first += atoms;
                    }
                }
                RenderMode::Points => {
                    pass.set_pipeline(&p.points);
                    pass.set_bind_group(0, atoms_bg, &[]);
                    pass.draw(0..6, 0..n);
                }
            }
        }
    }
}

/// The slowest and fastest atom speeds (vector lengths, in length per step), read back from
/// the GPU; (0, 0) without atoms. Non-finite speeds are ignored so that one bad atom does
/// not wash out the ramp.
pub fn speed_range(ctx: &GpuContext, state: &GpuState) -> Result<(f32, f32), RenderError> {
    let n = state.n_atoms as usize;
    if n == 0 {
        return Ok((0.0, 0.0));
    }
    let speed: Vec<f32> = read_buffer(ctx, &state.speed, "speeds for the colour ramp")?;
    let r = state.round_n as usize;
    let mut min = f32::INFINITY;
    let mut max = f32::NEG_INFINITY;
    for i in 0..n.min(speed.len().saturating_sub(2 * r)) {
        let (x, y, z) = (speed[i], speed[i + r], speed[i + 2 * r]);
        let s = (x * x + y * y + z * z).sqrt();
        if s.is_finite() {
            min = min.min(s);
            max = max.max(s);
        }
    }
    if min > max {
        return Ok((0.0, 0.0));
    }
    Ok((min, max))
}
