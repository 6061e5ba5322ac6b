//! Cameras and the ray through a pixel.
//!
//! View space is right-handed, the camera at the origin looking down `−z`
//! with `+y` up (OpenGL / glam `*_rh` convention). Pixels: `(0, 0)` is the
//! top-left corner of the top-left pixel, pixel centres are at `+0.5`, and
//! `y` grows downward.

use glam::{DAffine3, DMat4, DVec3, DVec4, Mat4, Vec2, Vec3};
use thiserror::Error;

use crate::query::Ray;

/// How view space maps to the image.
#[derive(Clone, Copy, Debug, PartialEq)]
#[non_exhaustive]
pub enum Projection {
    /// Perspective with a vertical field of view in radians.
    Perspective {
        /// Vertical field of view, radians, in `(0, π)`.
        fov_y: f32,
    },
    /// Orthographic, showing `height` world units vertically.
    Orthographic {
        /// Visible height in world units (> 0).
        height: f32,
    },
    /// Any projection matrix (`clip_from_view`), inverted in f64.
    Matrix(Mat4),
}

/// Why a camera could not be built.
#[derive(Debug, Error, Clone, PartialEq)]
#[non_exhaustive]
pub enum CameraError {
    /// Eye, target or up is not finite, eye equals target, or up is parallel
    /// to the view direction.
    #[error("degenerate camera: eye, target and up must be finite, distinct and not collinear")]
    Degenerate,
    /// A field of view outside `(0, π)`, a non-positive orthographic height,
    /// or a projection matrix that cannot be inverted.
    #[error("invalid projection")]
    InvalidProjection,
    /// The view matrix is not finite or not invertible.
    #[error("invalid view matrix")]
    InvalidView,
}

/// A camera: a rigid pose (`world_from_view`, kept in f64 so an eye far from
/// the origin stays exact) and a projection.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Camera {
    world_from_view: DAffine3,
    projection: Projection,
    /// `view_from_clip`, for [`Projection::Matrix`].
    view_from_clip: DMat4,
}

impl Camera {
    /// A camera at `eye` looking at `target`, `up` giving the image's up.
    pub fn look_at(
        eye: Vec3,
        target: Vec3,
        up: Vec3,
        projection: Projection,
    ) -> Result<Self, CameraError> {
        let (eye, target, up) = (eye.as_dvec3(), target.as_dvec3(), up.as_dvec3());
        if !(eye.is_finite() && target.is_finite() && up.is_finite()) {
            return Err(CameraError::Degenerate);
        }
        let forward = (target - eye)
            .try_normalize()
            .ok_or(CameraError::Degenerate)?;
        let right = forward
            .cross(up)
            .try_normalize()
            .ok_or(CameraError::Degenerate)?;
        let true_up = right.cross(forward);
        let world_from_view = DAffine3::from_cols(right, true_up, -forward, eye);
        Self::from_pose(world_from_view, projection)
    }

    /// A camera from a view matrix (`view_from_world`, rigid) and a
    /// projection matrix (`clip_from_view`, any convention whose clip `w` is
    /// `−z_view` for perspective).
    pub fn from_matrices(view_from_world: Mat4, clip_from_view: Mat4) -> Result<Self, CameraError> {
        let v = view_from_world.as_dmat4();
        if !v.is_finite() || v.determinant().abs() < 1e-12 {
            return Err(CameraError::InvalidView);
        }
        let world_from_view = DAffine3::from_mat4(v.inverse());
        Self::from_pose(world_from_view, Projection::Matrix(clip_from_view))
    }

    fn from_pose(world_from_view: DAffine3, projection: Projection) -> Result<Self, CameraError> {
        let view_from_clip = match projection {
            Projection::Perspective { fov_y } if fov_y > 0.0 && fov_y < std::f32::consts::PI => {
                DMat4::IDENTITY
            }
            Projection::Orthographic { height } if height > 0.0 && height.is_finite() => {
                DMat4::IDENTITY
            }
            Projection::Matrix(m) => {
                let m = m.as_dmat4();
                let inv = m.inverse();
                if !m.is_finite() || !inv.is_finite() || m.determinant() == 0.0 {
                    return Err(CameraError::InvalidProjection);
                }
                inv
            }
            _ => return Err(CameraError::InvalidProjection),
        };
        Ok(Self {
            world_from_view,
            projection,
            view_from_clip,
        })
    }

    /// World-from-view pose (rigid).
    pub fn world_from_view(&self) -> DAffine3 {
        self.world_from_view
    }

    /// View-from-world (the inverse pose), `R_v · T_v`.
    pub fn view_from_world(&self) -> DAffine3 {
        self.world_from_view.inverse()
    }

    /// The projection.
    pub fn projection(&self) -> Projection {
        self.projection
    }

    /// Eye position in world space.
    pub fn eye(&self) -> Vec3 {
        self.world_from_view.translation.as_vec3()
    }

    /// The world ray through pixel coordinates `(x, y)` of a `width × height`
    /// image: unit direction (so `t` is world distance), origin at the eye
    /// for perspective and on the camera plane for orthographic.
    pub fn ray_through_pixel(&self, x: f32, y: f32, width: u32, height: u32) -> Ray {
        let (w, h) = (width.max(1) as f64, height.max(1) as f64);
        let ndc = DVec3::new(2.0 * x as f64 / w - 1.0, 1.0 - 2.0 * y as f64 / h, 0.0);
        let aspect = w / h;
        let (origin, direction) = match self.projection {
            Projection::Perspective { fov_y } => {
                let k = (fov_y as f64 * 0.5).tan();
                (DVec3::ZERO, DVec3::new(ndc.x * k * aspect, ndc.y * k, -1.0))
            }
            Projection::Orthographic { height } => {
                let half = height as f64 * 0.5;
                (
                    DVec3::new(ndc.x * half * aspect, ndc.y * half, 0.0),
                    DVec3::NEG_Z,
                )
            }
            Projection::Matrix(m) => {
                let unproject = |z: f64| {
                    let p = self.view_from_clip * DVec4::new(ndc.x, ndc.y, z, 1.0);
                    p.truncate() / p.w
                };
                let (a, b) = (unproject(0.25), unproject(0.75));
                // A perspective matrix has clip w = −z_view (row 3 = 0, 0, −1, 0):
                // start at the eye, like the fov form; otherwise where the
                // line meets the eye plane z_view = 0, like the orthographic
                // form (not at z_ndc = 0.25, a quarter of the way from near to
                // far, which skipped everything nearer: tests/camera.rs).
                let perspective = m
                    .row(3)
                    .abs_diff_eq(glam::Vec4::new(0.0, 0.0, -1.0, 0.0), 1e-6);
                let d = b - a;
                let origin = if perspective {
                    DVec3::ZERO
                } else if d.z != 0.0 {
                    a - d * (a.z / d.z)
                } else {
                    a
                };
                (origin, d)
            }
        };
        let world_dir = self
            .world_from_view
            .transform_vector3(direction)
            .normalize();
        let world_origin = self.world_from_view.transform_point3(origin);
        Ray::new(world_origin.as_vec3(), world_dir.as_vec3())
    }

    /// Pixel coordinates of a world point (inverse of
    /// [`Camera::ray_through_pixel`]); `None` behind a perspective camera.
    pub fn project(&self, point: Vec3, width: u32, height: u32) -> Option<Vec2> {
        let (w, h) = (width.max(1) as f64, height.max(1) as f64);
        let p = self
            .world_from_view
            .inverse()
            .transform_point3(point.as_dvec3());
        let ndc = match self.projection {
            Projection::Perspective { fov_y } => {
                if p.z >= 0.0 {
                    return None;
                }
                let k = (fov_y as f64 * 0.5).tan();
                DVec3::new(p.x / (-p.z * k * w / h), p.y / (-p.z * k), 0.0)
            }
            Projection::Orthographic { height } => {
                let half = height as f64 * 0.5;
                DVec3::new(p.x / (half * w / h), p.y / half, 0.0)
            }
            Projection::Matrix(m) => {
                let c = m.as_dmat4() * p.extend(1.0);
                if c.w <= 0.0 {
                    return None;
                }
                c.truncate() / c.w
            }
        };
        Some(Vec2::new(
            ((ndc.x + 1.0) * 0.5 * w) as f32,
            ((1.0 - ndc.y) * 0.5 * h) as f32,
        ))
    }
}
