//! The render targets of one image size: colour (multisampled and resolved), depth, and the
//! buffer the image is read back through.

use super::{Image, RenderError, COLOR_FORMAT, DEPTH_FORMAT, MAX_IMAGE_SIDE};
use crate::gpu::{GpuContext, GpuError};

/// The size-dependent targets: the multisampled colour (when MSAA is on), the single-sample
/// colour that is read back, the depth buffer and the readback buffer.
pub(super) struct Targets {
    pub(super) width: u32,
    pub(super) height: u32,
    pub(super) msaa_view: Option<wgpu::TextureView>,
    pub(super) color: wgpu::Texture,
    pub(super) color_view: wgpu::TextureView,
    pub(super) depth_view: wgpu::TextureView,
    pub(super) readback: wgpu::Buffer,
    /// Bytes per row in the readback buffer: 4 * width rounded up to
    /// `COPY_BYTES_PER_ROW_ALIGNMENT` (256), as texture-to-buffer copies require.
    pub(super) padded_row: u32,
}

/// Checks an image size against [`MAX_IMAGE_SIDE`] and the adapter's limits.
pub(super) fn check_size(ctx: &GpuContext, width: u32, height: u32) -> Result<u32, RenderError> {
    if width == 0 || height == 0 {
        return Err(RenderError::BadOption {
            option: "size",
            message: format!("image size {width}x{height}: both sides must be at least 1 pixel"),
        });
    }
    let side = width.max(height);
    if side > MAX_IMAGE_SIDE {
        return Err(RenderError::BadOption {
            option: "size",
            message: format!(
                "image size {width}x{height}: sides are limited to {MAX_IMAGE_SIDE} pixels"
            ),
        });
    }
    let limits = ctx.device.limits();
    if side > limits.max_texture_dimension_2d {
        return Err(GpuError::Limit {
            what: format!("a {width}x{height} render target"),
            limit: "max_texture_dimension_2d",
            needed: side as u64,
            available: limits.max_texture_dimension_2d as u64,
        }
        .into());
    }
    let padded_row = (4 * width).next_multiple_of(wgpu::COPY_BYTES_PER_ROW_ALIGNMENT);
    let bytes = padded_row as u64 * height as u64;
    if bytes > limits.max_buffer_size {
        return Err(GpuError::Limit {
            what: format!("readback of a {width}x{height} image"),
            limit: "max_buffer_size",
            needed: bytes,
            available: limits.max_buffer_size,
        }
        .into());
    }
    Ok(padded_row)
}

impl Targets {
    pub(super) fn new(
        ctx: &GpuContext,
        width: u32,
        height: u32,
        samples: u32,
    ) -> Result<Self, RenderError> {
        let padded_row = check_size(ctx, width, height)?;
        let size = wgpu::Extent3d {
            width,
            height,
            depth_or_array_layers: 1,
        };
        let texture = |label: &str, format, samples, usage| {
            ctx.device.create_texture(&wgpu::TextureDescriptor {
                label: Some(label),
                size,
                mip_level_count: 1,
                sample_count: samples,
                dimension: wgpu::TextureDimension::D2,
                format,
                usage,
                view_formats: &[],
            })
        };
        let color = texture(
            "atoms:render:color",
            COLOR_FORMAT,
            1,
            wgpu::TextureUsages::RENDER_ATTACHMENT | wgpu::TextureUsages::COPY_SRC,
        );
        let msaa_view = (samples > 1).then(|| {
            texture(
                "atoms:render:color-msaa",
                COLOR_FORMAT,
                samples,
                wgpu::TextureUsages::RENDER_ATTACHMENT,
            )
            .create_view(&Default::default())
        });
        let depth = texture(
            "atoms:render:depth",
            DEPTH_FORMAT,
            samples,
            wgpu::TextureUsages::RENDER_ATTACHMENT,
        );
        let readback = ctx.device.create_buffer(&wgpu::BufferDescriptor {
            label: Some("atoms:render:readback"),
            size: padded_row as u64 * height as u64,
            usage: wgpu::BufferUsages::MAP_READ | wgpu::BufferUsages::COPY_DST,
            mapped_at_creation: false,
        });
        Ok(Self {
            width,
            height,
            msaa_view,
            color_view: color.create_view(&Default::default()),
            color,
            depth_view: depth.create_view(&Default::default()),
            readback,
            padded_row,
        })
    }
    /// Maps the readback buffer and drops the row padding.
    pub(super) fn read_image(&self, ctx: &GpuContext) -> Result<Image, RenderError> {
        let t = self;
        let padded: Vec<u8> = crate::gpu::map_and_read(ctx, &t.readback, "rendered frame")?;
        let row = 4 * t.width as usize;
        let mut rgba = Vec::with_capacity(row * t.height as usize);
        for y in 0..t.height as usize {
            let start = y * t.padded_row as usize;
            let Some(src) = padded.get(start..start + row) else {
                return Err(GpuError::Readback {
                    what: "rendered frame".into(),
                    message: format!("readback holds {} bytes, too few for row {y}", padded.len()),
                }
                .into());
            };
            rgba.extend_from_slice(src);
        }
        Ok(Image {
            width: t.width,
            height: t.height,
            rgba,
        })
    }

    /// Copies the resolved colour target into the readback buffer.
    pub(super) fn copy_to_readback(&self, encoder: &mut wgpu::CommandEncoder) {
        let t = self;
        encoder.copy_texture_to_buffer(
            t.color.as_image_copy(),
            wgpu::TexelCopyBufferInfo {
                buffer: &t.readback,
                layout: wgpu::TexelCopyBufferLayout {
                    offset: 0,
                    bytes_per_row: Some(t.padded_row),
                    rows_per_image: Some(t.height),
                },
            },
            wgpu::Extent3d {
                width: t.width,
                height: t.height,
                depth_or_array_layers: 1,
            },
        );
    }
}
