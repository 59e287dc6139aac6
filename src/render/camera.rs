//! The camera: an orbit around the centre of the box, and the view and projection matrices
//! that frame the box in the image. It replaces the assignment's mouse and `<`/`>` keys.
//!
//! World space is the simulation's: y is up, and the floor is the plane y = min_ext.y.
//! Matrices are column-major (`m[column][row]`), as WGSL's `mat4x4<f32>` expects, with
//! wgpu's clip-space depth range of 0 (near) to 1 (far).

use super::RenderError;

/// Vertical field of view at zoom 1, in degrees: narrow enough that the box does not look
/// distorted, wide enough that its depth still reads.
pub const BASE_FOV_Y_DEG: f64 = 30.0;

/// Share of the image (per axis) that the box may fill at zoom 1, leaving a margin.
pub const FRAME_FILL: f64 = 0.86;

/// The most an elevation may approach the poles, in degrees: at exactly ±90 the orbit's
/// "up" is undefined.
pub const MAX_ELEVATION_DEG: f32 = 89.0;

/// The largest zoom factor accepted.
pub const MAX_ZOOM: f32 = 1000.0;

/// Where the camera looks from: it orbits the centre of the box.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Camera {
    /// Angle around the vertical axis, in degrees, measured from the +z axis toward +x
    /// (0: looking down -z at the x/y face).
    pub azimuth_deg: f32,
    /// Angle above the horizontal, in degrees (positive: looking down on the floor); within
    /// ±[`MAX_ELEVATION_DEG`].
    pub elevation_deg: f32,
    /// Magnification about the centre of the image: 1 fits the box, 2 shows it twice as
    /// large. It narrows the lens rather than moving the camera, so zooming in never puts
    /// the camera inside the box.
    pub zoom: f32,
}

impl Default for Camera {
    /// A three-quarter view from slightly above, which shows the floor, three faces of the
    /// box and depth ordering at once.
    fn default() -> Self {
        Self {
            azimuth_deg: 35.0,
            elevation_deg: 24.0,
            zoom: 1.0,
        }
    }
}

/// A column-major 4x4 matrix, `m[column][row]`.
pub type Mat4 = [[f32; 4]; 4];

/// Everything the shaders need from the camera for one frame.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct CameraMatrices {
    pub view: Mat4,
    pub proj: Mat4,
    pub view_proj: Mat4,
    /// World-space eye position.
    pub eye: [f32; 3],
    /// Unit vector toward the light in world space; the light hangs above and to the left
    /// of the camera, so that shading looks the same from every orbit angle.
    pub light_world: [f32; 3],
    /// The same vector in view space.
    pub light_view: [f32; 3],
}

use crate::vec3::{add, cross, dot, normalize, scale, sub};

/// `a * b` for column-major matrices.
pub fn mul(a: &Mat4, b: &Mat4) -> Mat4 {
    let mut m = [[0.0f32; 4]; 4];
    for (c, col) in m.iter_mut().enumerate() {
        for (r, out) in col.iter_mut().enumerate() {
            *out = (0..4).map(|k| a[k][r] * b[c][k]).sum();
        }
    }
    m
}

/// `m * (p, 1)`, returning all four clip components.
pub fn transform(m: &Mat4, p: [f32; 3]) -> [f32; 4] {
    let mut out = [0.0f32; 4];
    for (r, o) in out.iter_mut().enumerate() {
        *o = m[0][r] * p[0] + m[1][r] * p[1] + m[2][r] * p[2] + m[3][r];
    }
    out
}

impl Camera {
    /// Checks that the camera describes a view: finite angles, an elevation short of the
    /// poles, and a positive zoom no larger than [`MAX_ZOOM`].
    pub fn validate(&self) -> Result<(), RenderError> {
        let bad = |message: String| {
            Err(RenderError::BadOption {
                option: "camera",
                message,
            })
        };
        if !self.azimuth_deg.is_finite() {
            return bad(format!(
                "azimuth {} degrees is not a finite number",
                self.azimuth_deg
            ));
        }
        if !self.elevation_deg.is_finite() || self.elevation_deg.abs() > MAX_ELEVATION_DEG {
            return bad(format!(
                "elevation {} degrees is outside -{MAX_ELEVATION_DEG}..={MAX_ELEVATION_DEG}",
                self.elevation_deg
            ));
        }
        if !self.zoom.is_finite() || self.zoom <= 0.0 || self.zoom > MAX_ZOOM {
            return bad(format!("zoom {} is outside (0, {MAX_ZOOM}]", self.zoom));
        }
        Ok(())
    }

    /// The view and projection that frame the box `min_ext`..`max_ext`, grown by `pad`
    /// (length units: the atom radius, so that atoms at the walls stay in the frame), in an
    /// image of `aspect` = width / height.
    pub fn matrices(
        &self,
        min_ext: [f64; 3],
        max_ext: [f64; 3],
        pad: f64,
        aspect: f64,
    ) -> Result<CameraMatrices, RenderError> {
        self.validate()?;
        let bad_box = |message: String| {
            Err(RenderError::BadOption {
                option: "box",
                message,
            })
        };
        for c in 0..3 {
            if !(min_ext[c].is_finite() && max_ext[c].is_finite()) || min_ext[c] > max_ext[c] {
                return bad_box(format!(
                    "min_ext {min_ext:?} .. max_ext {max_ext:?} is not a box"
                ));
            }
        }
        if !(aspect.is_finite() && aspect > 0.0) {
            return bad_box(format!("aspect ratio {aspect} is not positive"));
        }
        let pad = pad.max(0.0);
        let lo = sub(min_ext, [pad; 3]);
        let hi = add(max_ext, [pad; 3]);
        let center = scale(add(lo, hi), 0.5);
        let diag = dot(sub(hi, lo), sub(hi, lo)).sqrt().max(1e-6);

        let az = (self.azimuth_deg as f64).to_radians();
        let el = (self.elevation_deg as f64).to_radians();
        // `back` points from the centre toward the eye; the camera looks along -back.
        let back = [el.cos() * az.sin(), el.sin(), el.cos() * az.cos()];
        let right = normalize(cross([0.0, 1.0, 0.0], back));
        let up = cross(back, right);

        // The distance at which every corner of the box fits within FRAME_FILL of the image
        // at zoom 1: a corner at offset (x, y, z) in the camera basis is at depth
        // dist - z and must satisfy |x| <= tan_x * (dist - z) and |y| <= tan_y * (dist - z).
        let tan_y = (BASE_FOV_Y_DEG.to_radians() / 2.0).tan();
        let tan_x = tan_y * aspect;
        let mut dist: f64 = 0.0;
        let mut corners = Vec::with_capacity(8);
        for i in 0..8 {
            let p = [
                if i & 1 != 0 { hi[0] } else { lo[0] },
                if i & 2 != 0 { hi[1] } else { lo[1] },
                if i & 4 != 0 { hi[2] } else { lo[2] },
            ];
            let rel = sub(p, center);
            let (x, y, z) = (dot(rel, right), dot(rel, up), dot(rel, back));
            dist = dist
                .max(z + x.abs() / (tan_x * FRAME_FILL))
                .max(z + y.abs() / (tan_y * FRAME_FILL));
            corners.push(z);
        }
        dist = dist.max(diag * 0.5 + 1e-3);
        let eye = add(center, scale(back, dist));
        let depths = corners.iter().map(|z| dist - z);
        let nearest = depths.clone().fold(f64::INFINITY, f64::min);
        let farthest = depths.fold(0.0, f64::max);
        // Generous planes: atoms poking out of the box by their radius stay inside them.
        let near = (nearest - 0.25 * diag).max(farthest * 1e-3).max(1e-6);
        let far = farthest + 0.25 * diag;

        let view: Mat4 = [
            [right[0] as f32, up[0] as f32, back[0] as f32, 0.0],
            [right[1] as f32, up[1] as f32, back[1] as f32, 0.0],
            [right[2] as f32, up[2] as f32, back[2] as f32, 0.0],
            [
                -dot(right, eye) as f32,
                -dot(up, eye) as f32,
                -dot(back, eye) as f32,
                1.0,
            ],
        ];
        // Zoom narrows the lens: the focal length grows by the zoom factor.
        let f = self.zoom as f64 / tan_y;
        let proj: Mat4 = [
            [(f / aspect) as f32, 0.0, 0.0, 0.0],
            [0.0, f as f32, 0.0, 0.0],
            [0.0, 0.0, (far / (near - far)) as f32, -1.0],
            [0.0, 0.0, (near * far / (near - far)) as f32, 0.0],
        ];
        let light_in_view = normalize([-0.45, 0.75, 0.5]);
        let light_world = normalize(add(
            add(scale(right, light_in_view[0]), scale(up, light_in_view[1])),
            scale(back, light_in_view[2]),
        ));
        Ok(CameraMatrices {
            view,
            proj,
            view_proj: mul(&proj, &view),
            eye: eye.map(|x| x as f32),
            light_world: light_world.map(|x| x as f32),
            light_view: light_in_view.map(|x| x as f32),
        })
    }
}
