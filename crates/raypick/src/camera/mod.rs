//! Cameras and the ray through a pixel.
//!
//! View space is right-handed, the camera at the origin looking down `−z`
//! with `+y` up (OpenGL / glam `*_rh` convention). Pixels: `(0, 0)` is the
//! top-left corner of the top-left pixel, pixel centres are at `+0.5`, and
//! `y` grows downward.

mod decompose;
pub(crate) mod lines;

use glam::{DAffine3, DMat4, DVec3, Mat4, Vec2, Vec3};
use thiserror::Error;

use crate::query::Ray;
use lines::PixelLines;

/// The clip-space depth range a projection matrix maps its near and far
/// planes into (in either order: reverse-Z maps the near plane to the
/// range's top).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
#[non_exhaustive]
pub enum ClipDepth {
    /// `z/w` in `[−1, 1]` (OpenGL).
    MinusOneToOne,
    /// `z/w` in `[0, 1]` (DirectX, Vulkan, Metal, wgpu, Bevy).
    ZeroToOne,
}

impl ClipDepth {
    /// The two ends of the range.
    fn ends(self) -> [f64; 2] {
        match self {
            Self::MinusOneToOne => [-1.0, 1.0],
            Self::ZeroToOne => [0.0, 1.0],
        }
    }
}

/// How far `RᵀR` of a view matrix's rotation part may be from the identity
/// (largest entry) for the view to count as rigid: a rotation composed from
/// a few f32 matrices is orthonormal to about `1e-6`, and a scale of
/// `1 + 1e-4` already moves a pick at 100 units by a hundredth of a unit.
pub const RIGID_TOLERANCE: f64 = 1e-4;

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
    /// Any invertible projection matrix (`clip_from_view`).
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
    /// The view matrix is not a rotation and a translation: it scales,
    /// shears, mirrors or projects. Put everything but the rigid pose in
    /// the projection, or pass `clip_from_world` whole to
    /// [`Camera::from_view_projection`].
    #[error(
        "view matrix is not rigid (rotation + translation): its rotation part is {deviation:.3e} \
         from orthonormal, tolerance {tolerance:.0e}{mirror}",
        tolerance = RIGID_TOLERANCE,
        mirror = if *.mirrored { ", and it mirrors" } else { "" }
    )]
    NotRigid {
        /// Largest entry of `|RᵀR − I|` (or of the last row's difference
        /// from `(0, 0, 0, 1)`).
        deviation: f64,
        /// The rotation part has a negative determinant.
        mirrored: bool,
    },
}

/// A camera: a rigid pose (`world_from_view`, kept in f64 so an eye far from
/// the origin stays exact) and a projection.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Camera {
    world_from_view: DAffine3,
    projection: Projection,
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

    /// A camera from a view matrix (`view_from_world`: rigid, within
    /// [`RIGID_TOLERANCE`]) and any invertible projection matrix
    /// (`clip_from_view`: perspective or orthographic, OpenGL or DirectX
    /// depth range, finite, infinite or reverse-Z). Perspective rays start
    /// at the eye, orthographic ones on the view plane `z = 0`.
    pub fn from_matrices(view_from_world: Mat4, clip_from_view: Mat4) -> Result<Self, CameraError> {
        let v = view_from_world.as_dmat4();
        if !v.is_finite() || v.determinant().abs() < 1e-12 {
            return Err(CameraError::InvalidView);
        }
        decompose::check_rigid(&v)?;
        let world_from_view = DAffine3::from_mat4(v.inverse());
        Self::from_pose(world_from_view, Projection::Matrix(clip_from_view))
    }

    /// A camera from one view-projection matrix (`clip_from_world`, what
    /// an engine hands its shaders), decomposed into a rigid pose and a
    /// `clip_from_view` projection that compose back to it. A perspective
    /// camera's eye is the point clip `x`, `y` and `w` all vanish at, its
    /// forward axis the direction `w` grows along. An orthographic
    /// camera looks along the direction clip `x` and `y` do not change
    /// along, the sense that makes the view right-handed with clip `+y` up
    /// (OpenGL, DirectX, wgpu; a Vulkan `+y`-down orthographic matrix
    /// needs [`Camera::from_matrices`]), and its rays start on the near
    /// plane: the end of `depth` that comes first along that direction.
    pub fn from_view_projection(
        clip_from_world: Mat4,
        depth: ClipDepth,
    ) -> Result<Self, CameraError> {
        let m = clip_from_world.as_dmat4();
        let inv = m.inverse();
        if !m.is_finite() || !inv.is_finite() || m.determinant() == 0.0 {
            return Err(CameraError::InvalidProjection);
        }
        let world_from_view =
            decompose::pose_of(&m, &inv, depth).ok_or(CameraError::InvalidProjection)?;
        let clip_from_view = (m * DMat4::from(world_from_view)).as_mat4();
        Self::from_pose(world_from_view, Projection::Matrix(clip_from_view))
    }

    fn from_pose(world_from_view: DAffine3, projection: Projection) -> Result<Self, CameraError> {
        let valid = match projection {
            Projection::Perspective { fov_y } => fov_y > 0.0 && fov_y < std::f32::consts::PI,
            Projection::Orthographic { height } => height > 0.0 && height.is_finite(),
            Projection::Matrix(m) => {
                let m = m.as_dmat4();
                m.is_finite() && m.inverse().is_finite() && m.determinant() != 0.0
            }
        };
        if !valid {
            return Err(CameraError::InvalidProjection);
        }
        // Rows that meet nowhere or overflow map to no image.
        PixelLines::new(projection, 1, 1).ok_or(CameraError::InvalidProjection)?;
        Ok(Self {
            world_from_view,
            projection,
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
    /// image: unit direction into the image (so `t` is world distance),
    /// origin at the eye for perspective and on the camera plane for
    /// orthographic. Every point in front of the camera that
    /// [`Camera::project`] puts on `(x, y)` lies on it at `t > 0`. A
    /// non-finite pixel gives a ray that queries answer with no hit.
    pub fn ray_through_pixel(&self, x: f32, y: f32, width: u32, height: u32) -> Ray {
        let Some(lines) = PixelLines::new(self.projection, width, height) else {
            return Ray::new(Vec3::NAN, Vec3::NAN);
        };
        let (origin, direction) = lines.view_ray(x as f64, y as f64);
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
