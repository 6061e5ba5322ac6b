//! The line of view-space points a projection maps onto one pixel, the same
//! construction for every projection (the fov and height forms, and any
//! `clip_from_view` matrix: OpenGL or DirectX depth ranges, finite,
//! infinite or reverse-Z far planes). It uses only the clip rows `x`, `y`
//! and `w`, never clip `z`, so the depth convention cannot turn a ray
//! around: the sense comes from `w`, which grows into the image of every
//! perspective projection.

use glam::{DMat3, DVec3, DVec4};

use super::Projection;

/// How a camera's rays run, in view space.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) enum Centre {
    /// Every ray starts at this eye point (perspective).
    Eye(DVec3),
    /// Every ray runs along this unit direction (orthographic), the one of
    /// its two senses that goes towards view `−z`.
    Parallel(DVec3),
}

/// The homogeneous pixel rows of a `width × height` image, as linear
/// functions of `(p_view, 1)`: `x_px·w`, `y_px·w` and `w` (pixel origin at
/// the image's top-left corner, `y` down, `w > 0` in front of the camera),
/// and where the lines they define meet.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) struct PixelLines {
    /// `x_px · w`.
    pub px: DVec4,
    /// `y_px · w`.
    pub py: DVec4,
    /// Clip `w`.
    pub pw: DVec4,
    /// The eye or the common direction of every pixel's line.
    pub centre: Centre,
}

/// The null vector of the 3×4 matrix with rows `a`, `b`, `c`: the
/// generalised cross product, `C_i = (−1)^i · det(minor without column i)`,
/// so that `r · C = det[r; a; b; c]` is zero for each row.
pub(crate) fn null_vector(a: DVec4, b: DVec4, c: DVec4) -> DVec4 {
    let minor = |skip: usize| {
        let pick = |r: DVec4| {
            let v = r.to_array();
            let mut out = [0.0; 3];
            let mut k = 0;
            for (i, x) in v.iter().enumerate() {
                if i != skip {
                    out[k] = *x;
                    k += 1;
                }
            }
            DVec3::from_array(out)
        };
        DMat3::from_cols(pick(a), pick(b), pick(c)).determinant()
    };
    DVec4::new(minor(0), -minor(1), minor(2), -minor(3))
}

/// Where the lines of clip rows `x`, `y`, `w` meet: the eye when the null
/// vector of the three rows is a finite point, else the direction at
/// infinity they share, turned towards `−z`. `None` for rows that map to
/// no image (linearly dependent or not finite).
pub(crate) fn centre_of(rx: DVec4, ry: DVec4, rw: DVec4) -> Option<Centre> {
    let c = null_vector(rx, ry, rw);
    let scale = c.truncate().length().max(c.w.abs());
    if !(scale > 0.0 && scale.is_finite()) {
        return None;
    }
    let c = c / scale;
    // Relative to the null vector's length: an eye more than 10^12 times
    // farther than the unit of the rows is a parallel projection.
    Some(if c.w.abs() > 1e-12 {
        Centre::Eye(c.truncate() / c.w)
    } else {
        let mut dir = c.truncate().normalize();
        if dir.z > 0.0 {
            dir = -dir;
        }
        Centre::Parallel(dir)
    })
}

/// A cross product written out, so that `cross(b, a)` is exactly
/// `−cross(a, b)` (each product commutes, and negating a difference is
/// exact).
#[inline]
pub(crate) fn cross(a: DVec3, b: DVec3) -> DVec3 {
    DVec3::new(
        a.y * b.z - a.z * b.y,
        a.z * b.x - a.x * b.z,
        a.x * b.y - a.y * b.x,
    )
}

impl PixelLines {
    /// The rows of `projection` for a `width × height` image: the clip rows
    /// `x`, `y`, `w` (the fov and height forms written as the matrices
    /// `Camera::project` inverts; a matrix's rows 0, 1 and 3), then the
    /// viewport, `x_px = (x/w + 1)·W/2`, `y_px = (1 − y/w)·H/2`. `None` for
    /// a projection that maps to no image.
    pub fn new(projection: Projection, width: u32, height: u32) -> Option<Self> {
        let (w, h) = (width.max(1) as f64, height.max(1) as f64);
        let aspect = w / h;
        let (rx, ry, rw) = match projection {
            Projection::Perspective { fov_y } => {
                let k = (fov_y as f64 * 0.5).tan();
                (
                    DVec4::new(1.0 / (k * aspect), 0.0, 0.0, 0.0),
                    DVec4::new(0.0, 1.0 / k, 0.0, 0.0),
                    DVec4::new(0.0, 0.0, -1.0, 0.0),
                )
            }
            Projection::Orthographic { height } => {
                let half = height as f64 * 0.5;
                (
                    DVec4::new(1.0 / (half * aspect), 0.0, 0.0, 0.0),
                    DVec4::new(0.0, 1.0 / half, 0.0, 0.0),
                    DVec4::W,
                )
            }
            Projection::Matrix(m) => {
                let m = m.as_dmat4();
                (m.row(0), m.row(1), m.row(3))
            }
        };
        let px = (rx + rw) * (0.5 * w);
        let py = (rw - ry) * (0.5 * h);
        let centre = centre_of(px, py, rw)?;
        Some(Self {
            px,
            py,
            pw: rw,
            centre,
        })
    }

    /// The view-space ray through pixel position `(x, y)`: origin at the
    /// eye, or for a parallel projection on the plane `z = 0`, and a
    /// direction (not normalised) into the image, along the line these rows
    /// map onto `(x, y)`. Non-finite for a non-finite position.
    pub fn view_ray(&self, x: f64, y: f64) -> (DVec3, DVec3) {
        // The two planes x·w − X·w = 0 and y·w − Y·w = 0 meet in the line.
        let a = self.px - self.pw * x;
        let b = self.py - self.pw * y;
        let mut dir = cross(a.truncate(), b.truncate());
        let origin = match self.centre {
            Centre::Eye(eye) => {
                // Into the image: where w grows.
                if self.pw.truncate().dot(dir) < 0.0 {
                    dir = -dir;
                }
                eye
            }
            Centre::Parallel(along) => {
                if along.dot(dir) < 0.0 {
                    dir = -dir;
                }
                // The line's point on the plane z = 0.
                let m = DMat3::from_cols(a.truncate(), b.truncate(), DVec3::Z).transpose();
                m.inverse() * DVec3::new(-a.w, -b.w, 0.0)
            }
        };
        (origin, dir)
    }
}
