//! The render pipelines (floor, box outline, sphere mesh, impostor points), their WGSL and
//! the per-frame uniform block they share.
//!
//! Each pipeline's WGSL is `render_common.wgsl` (the `Frame` uniforms and shading), then, for
//! the atom pipelines, `render_atoms.wgsl` (atom colours), then its own file: no text
//! substitution, as for the compute kernels.

use bytemuck::{Pod, Zeroable};

use super::RenderError;
use crate::gpu::{GpuContext, GpuError};

/// The shared modules and the pipeline files, by name, for the naga test and for labels.
pub const COMMON_WGSL: &str = include_str!("../../shaders/render_common.wgsl");
pub const ATOMS_WGSL: &str = include_str!("../../shaders/render_atoms.wgsl");
pub const SPHERES_WGSL: &str = include_str!("../../shaders/render_spheres.wgsl");
pub const POINTS_WGSL: &str = include_str!("../../shaders/render_points.wgsl");
pub const LINES_WGSL: &str = include_str!("../../shaders/render_lines.wgsl");

/// Number of stops of the speed ramp in the uniforms (`RAMP_LEN` in render_common.wgsl).
pub const RAMP_LEN: usize = super::palette::RAMP.len();

/// The full WGSL source of each render shader module, as compiled: (name, source).
pub fn shader_sources() -> Vec<(&'static str, String)> {
    vec![
        (
            "render_spheres",
            format!("{COMMON_WGSL}\n{ATOMS_WGSL}\n{SPHERES_WGSL}"),
        ),
        (
            "render_points",
            format!("{COMMON_WGSL}\n{ATOMS_WGSL}\n{POINTS_WGSL}"),
        ),
        ("render_lines", format!("{COMMON_WGSL}\n{LINES_WGSL}")),
    ]
}

/// Mirror of `struct Frame` in `shaders/render_common.wgsl` (a naga test checks every
/// offset). Lengths are in the simulation's units; colours are sRGB-encoded 0..1.
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, Pod, Zeroable, PartialEq)]
pub struct FrameUniforms {
    pub view_proj: [[f32; 4]; 4],
    pub view: [[f32; 4]; 4],
    pub proj: [[f32; 4]; 4],
    pub eye: [f32; 4],
    pub light_world: [f32; 4],
    pub light_view: [f32; 4],
    pub min_ext: [f32; 4],
    pub max_ext: [f32; 4],
    pub floor_rect: [f32; 4],
    pub floor_info: [f32; 4],
    pub speed_map: [f32; 4],
    pub viewport: [f32; 4],
    pub counts: [u32; 4],
    pub frozen_color: [f32; 4],
    pub moving_color: [f32; 4],
    pub line_color: [f32; 4],
    pub floor_a: [f32; 4],
    pub floor_b: [f32; 4],
    pub ramp: [[f32; 4]; RAMP_LEN],
}

/// Formats of the render targets: an sRGB colour target, so that shading happens in linear
/// light and the bytes read back are what a PNG viewer expects, and a 32-bit float depth.
pub const COLOR_FORMAT: wgpu::TextureFormat = wgpu::TextureFormat::Rgba8UnormSrgb;
pub const DEPTH_FORMAT: wgpu::TextureFormat = wgpu::TextureFormat::Depth32Float;

/// Every pipeline of the renderer, compiled once per renderer.
pub struct RenderPipelines {
    pub floor: wgpu::RenderPipeline,
    pub lines: wgpu::RenderPipeline,
    pub spheres: wgpu::RenderPipeline,
    pub points: wgpu::RenderPipeline,
}

/// The winding of the mesh's triangles as seen from outside the sphere, or None when they
/// disagree (then nothing is culled). `mesh::triangle_indices` lists them clockwise seen from
/// outside, so this is computed rather than assumed.
pub fn mesh_front_face() -> Option<wgpu::FrontFace> {
    let sphere = crate::mesh::unit_sphere();
    let idx = crate::mesh::triangle_indices();
    let mut ccw = 0usize;
    let mut cw = 0usize;
    for t in idx.chunks_exact(3) {
        let [a, b, c] = [
            sphere[t[0] as usize],
            sphere[t[1] as usize],
            sphere[t[2] as usize],
        ];
        let e1 = [b[0] - a[0], b[1] - a[1], b[2] - a[2]];
        let e2 = [c[0] - a[0], c[1] - a[1], c[2] - a[2]];
        let n = [
            e1[1] * e2[2] - e1[2] * e2[1],
            e1[2] * e2[0] - e1[0] * e2[2],
            e1[0] * e2[1] - e1[1] * e2[0],
        ];
        let centroid = [a[0] + b[0] + c[0], a[1] + b[1] + c[1], a[2] + b[2] + c[2]];
        let outward = n[0] * centroid[0] + n[1] * centroid[1] + n[2] * centroid[2];
        if outward > 0.0 {
            ccw += 1;
        } else {
            cw += 1;
        }
    }
    match (ccw, cw) {
        (_, 0) => Some(wgpu::FrontFace::Ccw),
        (0, _) => Some(wgpu::FrontFace::Cw),
        _ => None,
    }
}

struct Stage<'a> {
    label: &'a str,
    module: &'a wgpu::ShaderModule,
    vs: &'a str,
    fs: &'a str,
}

fn pipeline(
    ctx: &GpuContext,
    stage: Stage<'_>,
    buffers: &[Option<wgpu::VertexBufferLayout<'_>>],
    primitive: wgpu::PrimitiveState,
    samples: u32,
) -> wgpu::RenderPipeline {
    ctx.device
        .create_render_pipeline(&wgpu::RenderPipelineDescriptor {
            label: Some(stage.label),
            layout: None,
            vertex: wgpu::VertexState {
                module: stage.module,
                entry_point: Some(stage.vs),
                compilation_options: Default::default(),
                buffers,
            },
            primitive,
            depth_stencil: Some(wgpu::DepthStencilState {
                format: DEPTH_FORMAT,
                depth_write_enabled: Some(true),
                depth_compare: Some(wgpu::CompareFunction::LessEqual),
                stencil: Default::default(),
                bias: Default::default(),
            }),
            multisample: wgpu::MultisampleState {
                count: samples,
                mask: !0,
                alpha_to_coverage_enabled: false,
            },
            fragment: Some(wgpu::FragmentState {
                module: stage.module,
                entry_point: Some(stage.fs),
                compilation_options: Default::default(),
                targets: &[Some(wgpu::ColorTargetState {
                    format: COLOR_FORMAT,
                    blend: None,
                    write_mask: wgpu::ColorWrites::ALL,
                })],
            }),
            multiview_mask: None,
            cache: None,
        })
}

impl RenderPipelines {
    /// Compiles every pipeline for `samples` samples per pixel. WGSL and validation errors
    /// come back as errors naming the pipeline instead of reaching wgpu's panicking handler.
    pub fn new(ctx: &GpuContext, samples: u32) -> Result<Self, RenderError> {
        let scope = ctx.device.push_error_scope(wgpu::ErrorFilter::Validation);
        let sources = shader_sources();
        let modules: Vec<wgpu::ShaderModule> = sources
            .iter()
            .map(|(name, src)| {
                ctx.device
                    .create_shader_module(wgpu::ShaderModuleDescriptor {
                        label: Some(&format!("atoms:render:{name}")),
                        source: wgpu::ShaderSource::Wgsl(src.as_str().into()),
                    })
            })
            .collect();
        let (spheres_m, points_m, lines_m) = (&modules[0], &modules[1], &modules[2]);
        let tri = |cull: Option<wgpu::Face>, front_face: wgpu::FrontFace| wgpu::PrimitiveState {
            topology: wgpu::PrimitiveTopology::TriangleList,
            front_face,
            cull_mode: cull,
            ..Default::default()
        };
        let floor = pipeline(
            ctx,
            Stage {
                label: "atoms:render:floor",
                module: lines_m,
                vs: "vs_floor",
                fs: "fs_floor",
            },
            &[],
            tri(None, wgpu::FrontFace::Ccw),
            samples,
        );
        let lines = pipeline(
            ctx,
            Stage {
                label: "atoms:render:lines",
                module: lines_m,
                vs: "vs_box",
                fs: "fs_line",
            },
            &[],
            wgpu::PrimitiveState {
                topology: wgpu::PrimitiveTopology::LineList,
                ..Default::default()
            },
            samples,
        );
        let (front, cull) = match mesh_front_face() {
            Some(f) => (f, Some(wgpu::Face::Back)),
            None => (wgpu::FrontFace::Ccw, None),
        };
        let vbo_layout = wgpu::VertexBufferLayout {
            array_stride: 12,
            step_mode: wgpu::VertexStepMode::Vertex,
            attributes: &[wgpu::VertexAttribute {
                format: wgpu::VertexFormat::Float32x3,
                offset: 0,
                shader_location: 0,
            }],
        };
        let spheres = pipeline(
            ctx,
            Stage {
                label: "atoms:render:spheres",
                module: spheres_m,
                vs: "vs_main",
                fs: "fs_main",
            },
            &[Some(vbo_layout)],
            tri(cull, front),
            samples,
        );
        let points = pipeline(
            ctx,
            Stage {
                label: "atoms:render:points",
                module: points_m,
                vs: "vs_main",
                fs: "fs_main",
            },
            &[],
            tri(None, wgpu::FrontFace::Ccw),
            samples,
        );
        if let Some(err) = pollster::block_on(scope.pop()) {
            return Err(RenderError::Gpu(GpuError::Validation {
                context: "atoms:render pipelines".into(),
                message: err.to_string(),
            }));
        }
        Ok(Self {
            floor,
            lines,
            spheres,
            points,
        })
    }
}
