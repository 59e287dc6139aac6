//! RGBA8 images on the CPU: PNG and APNG writing, PNG reading (for golden images), and a
//! tolerant comparison that also draws where two images differ.

use std::fs::File;
use std::io::{self, BufReader, BufWriter};
use std::path::Path;

/// An 8-bit RGBA image, row-major with the top row first, sRGB-encoded (the bytes are what
/// a PNG viewer shows).
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Image {
    pub width: u32,
    pub height: u32,
    /// `4 * width * height` bytes.
    pub rgba: Vec<u8>,
}

fn invalid_input(message: String) -> io::Error {
    io::Error::new(io::ErrorKind::InvalidInput, message)
}

fn png_error(path: &Path, e: impl std::fmt::Display) -> io::Error {
    io::Error::other(format!("{}: {e}", path.display()))
}

impl Image {
    /// An image of one colour.
    pub fn filled(width: u32, height: u32, rgba: [u8; 4]) -> Self {
        let n = width as usize * height as usize;
        Self {
            width,
            height,
            rgba: rgba.iter().copied().cycle().take(4 * n).collect(),
        }
    }

    /// Checks that the pixel buffer matches the dimensions, so that a hand-built image
    /// gives an error rather than a panic or a corrupt file.
    fn check(&self) -> io::Result<()> {
        let expected = 4 * self.width as u64 * self.height as u64;
        if self.width == 0 || self.height == 0 {
            return Err(invalid_input(format!(
                "image is {}x{}: both sides must be at least 1",
                self.width, self.height
            )));
        }
        if self.rgba.len() as u64 != expected {
            return Err(invalid_input(format!(
                "image of {}x{} needs {expected} RGBA bytes but holds {}",
                self.width,
                self.height,
                self.rgba.len()
            )));
        }
        Ok(())
    }

    /// The pixel at (x, y), or None outside the image.
    pub fn pixel(&self, x: u32, y: u32) -> Option<[u8; 4]> {
        if x >= self.width || y >= self.height {
            return None;
        }
        let i = 4 * (y as usize * self.width as usize + x as usize);
        self.rgba.get(i..i + 4).map(|p| [p[0], p[1], p[2], p[3]])
    }

    /// Blends `rgba` (straight alpha) over the pixel at (x, y); points outside the image are
    /// ignored, so that callers may draw partly off the edge.
    pub fn blend_pixel(&mut self, x: i64, y: i64, rgba: [u8; 4]) {
        if x < 0 || y < 0 || x >= self.width as i64 || y >= self.height as i64 {
            return;
        }
        let i = 4 * (y as usize * self.width as usize + x as usize);
        let Some(dst) = self.rgba.get_mut(i..i + 4) else {
            return;
        };
        let a = rgba[3] as u32;
        for c in 0..3 {
            dst[c] = ((rgba[c] as u32 * a + dst[c] as u32 * (255 - a) + 127) / 255) as u8;
        }
        dst[3] = (a + dst[3] as u32 * (255 - a) / 255).min(255) as u8;
    }

    /// Blends a filled rectangle; the parts outside the image are clipped.
    pub fn blend_rect(&mut self, x: i64, y: i64, w: i64, h: i64, rgba: [u8; 4]) {
        let x0 = x.max(0);
        let y0 = y.max(0);
        let x1 = (x + w).min(self.width as i64);
        let y1 = (y + h).min(self.height as i64);
        for yy in y0..y1 {
            for xx in x0..x1 {
                self.blend_pixel(xx, yy, rgba);
            }
        }
    }

    /// Writes the image as an 8-bit RGBA PNG, tagged sRGB.
    pub fn write_png(&self, path: &Path) -> io::Result<()> {
        self.check()?;
        let file = BufWriter::new(File::create(path)?);
        let mut encoder = png::Encoder::new(file, self.width, self.height);
        encoder.set_color(png::ColorType::Rgba);
        encoder.set_depth(png::BitDepth::Eight);
        encoder.set_source_srgb(png::SrgbRenderingIntent::Perceptual);
        let mut writer = encoder.write_header().map_err(|e| png_error(path, e))?;
        writer
            .write_image_data(&self.rgba)
            .map_err(|e| png_error(path, e))?;
        writer.finish().map_err(|e| png_error(path, e))
    }

    /// Reads a PNG written by [`Image::write_png`] (or any 8-bit RGB or RGBA PNG; RGB gets
    /// an opaque alpha). Other formats are refused with an error naming the format.
    pub fn read_png(path: &Path) -> io::Result<Image> {
        let decoder = png::Decoder::new(BufReader::new(File::open(path)?));
        let mut reader = decoder.read_info().map_err(|e| png_error(path, e))?;
        let size = reader
            .output_buffer_size()
            .ok_or_else(|| png_error(path, "image too large to decode"))?;
        let mut buf = vec![0u8; size];
        let info = reader
            .next_frame(&mut buf)
            .map_err(|e| png_error(path, e))?;
        buf.truncate(info.buffer_size());
        let rgba = match (info.color_type, info.bit_depth) {
            (png::ColorType::Rgba, png::BitDepth::Eight) => buf,
            (png::ColorType::Rgb, png::BitDepth::Eight) => buf
                .chunks_exact(3)
                .flat_map(|p| [p[0], p[1], p[2], 255])
                .collect(),
            (c, d) => {
                return Err(io::Error::new(
                    io::ErrorKind::InvalidData,
                    format!(
                        "{}: {c:?} at {d:?} bits is not 8-bit RGB or RGBA",
                        path.display()
                    ),
                ))
            }
        };
        let image = Image {
            width: info.width,
            height: info.height,
            rgba,
        };
        image.check()?;
        Ok(image)
    }

    /// Compares with `other`, channel by channel: a pixel differs when any of its four
    /// channels differs by more than `per_channel_tol`. Returns how many pixels differ and a
    /// picture of where: differing pixels in red, the others as a faded grey copy of `self`.
    /// Images of different sizes differ everywhere; the picture then covers both.
    pub fn diff(&self, other: &Image, per_channel_tol: u8) -> (usize, Image) {
        let same_size = self.width == other.width
            && self.height == other.height
            && self.check().is_ok()
            && other.check().is_ok();
        if !same_size {
            let w = self.width.max(other.width).max(1);
            let h = self.height.max(other.height).max(1);
            return (
                w as usize * h as usize,
                Image::filled(w, h, [255, 0, 0, 255]),
            );
        }
        let mut out = Vec::with_capacity(self.rgba.len());
        let mut count = 0;
        for (a, b) in self.rgba.chunks_exact(4).zip(other.rgba.chunks_exact(4)) {
            let differs = a
                .iter()
                .zip(b)
                .any(|(x, y)| x.abs_diff(*y) > per_channel_tol);
            if differs {
                count += 1;
                out.extend_from_slice(&[255, 0, 0, 255]);
            } else {
                let grey = ((a[0] as u32 * 3 + a[1] as u32 * 6 + a[2] as u32) / 10) as u8;
                let faded = 160 + grey / 4;
                out.extend_from_slice(&[faded, faded, faded, 255]);
            }
        }
        (
            count,
            Image {
                width: self.width,
                height: self.height,
                rgba: out,
            },
        )
    }
}

/// Writes `frames` as an animated PNG that loops forever, showing each frame for `delay_ms`
/// milliseconds. Viewers without APNG support show the first frame. All frames must have
/// the same size; an empty list is refused.
pub fn write_apng(frames: &[Image], delay_ms: u16, path: &Path) -> io::Result<()> {
    let Some(first) = frames.first() else {
        return Err(invalid_input(
            "an animated PNG needs at least one frame".into(),
        ));
    };
    for (i, f) in frames.iter().enumerate() {
        f.check()
            .map_err(|e| invalid_input(format!("frame {i}: {e}")))?;
        if (f.width, f.height) != (first.width, first.height) {
            return Err(invalid_input(format!(
                "frame {i} is {}x{} but frame 0 is {}x{}; all frames of an animation must have one size",
                f.width, f.height, first.width, first.height
            )));
        }
    }
    let count = u32::try_from(frames.len())
        .map_err(|_| invalid_input(format!("{} frames is too many", frames.len())))?;
    let file = BufWriter::new(File::create(path)?);
    let mut encoder = png::Encoder::new(file, first.width, first.height);
    encoder.set_color(png::ColorType::Rgba);
    encoder.set_depth(png::BitDepth::Eight);
    encoder.set_source_srgb(png::SrgbRenderingIntent::Perceptual);
    encoder
        .set_animated(count, 0)
        .map_err(|e| png_error(path, e))?;
    encoder
        .set_frame_delay(delay_ms, 1000)
        .map_err(|e| png_error(path, e))?;
    let mut writer = encoder.write_header().map_err(|e| png_error(path, e))?;
    for f in frames {
        writer
            .write_image_data(&f.rgba)
            .map_err(|e| png_error(path, e))?;
    }
    writer.finish().map_err(|e| png_error(path, e))
}
