//! Trackball rotation of a picked object: a mouse drag becomes a rotation
//! inserted between `T_w` and `R_w` in `world_from_local = T_w · R_w · S_w`,
//! so the object turns in place about its own origin.
//!
//! The drag `v = (v_x, v_y, 0)` (view coordinates, `y` up: screen `y` points
//! down and is flipped) gives the view-space axis `u = (−v_y, v_x, 0) = ẑ × v`
//! and the angle `|v| · radians_per_pixel`. Because the new rotation `R'` sits
//! left of `R_w` (`M' = T_w · R' · R_w · S_w`), it acts in world-aligned axes,
//! so the axis is brought to world space by the camera's rotation,
//! `R_v⁻¹ · u = R_vᵀ · u`, not by the seed's `R_w⁻¹` (the derivation and the
//! measured failure rates are in `docs/trackball.md`).
//!
//! One drag is [`Trackball::drag`]; a whole gesture (mouse down, many moves)
//! is [`TrackballDrag`], which keeps the gesture's start transform and the
//! composed rotation as a unit quaternion, normalised after every move, and
//! derives the transform from the start each time, so rounding never
//! accumulates in the matrix.

use glam::{Affine3A, DMat3, DQuat, DVec3, Mat3A, Quat, Vec2};

use crate::camera::Camera;
use crate::scene::{InstanceId, Scene, SceneError};

/// Turns mouse drags into world-space rotations about an object's origin, as
/// seen by one camera.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Trackball {
    camera: Camera,
    radians_per_pixel: f32,
}

impl Trackball {
    /// A trackball for `camera` whose sensitivity makes a drag across the
    /// whole viewport height (`viewport_height` pixels, 0 read as 1) turn
    /// half a turn: `π / viewport_height` radians per pixel.
    pub fn new(camera: Camera, viewport_height: u32) -> Self {
        Self {
            camera,
            radians_per_pixel: std::f32::consts::PI / viewport_height.max(1) as f32,
        }
    }

    /// The same trackball with another sensitivity, in radians per pixel of
    /// drag. A negative value turns the other way; a non-finite value makes
    /// every drag a no-op (see [`Trackball::rotation`]).
    pub fn with_sensitivity(self, radians_per_pixel: f32) -> Self {
        Self {
            radians_per_pixel,
            ..self
        }
    }

    /// The camera the drags are seen through.
    pub fn camera(&self) -> &Camera {
        &self.camera
    }

    /// Radians of rotation per pixel of drag.
    pub fn radians_per_pixel(&self) -> f32 {
        self.radians_per_pixel
    }

    /// The world-space rotation `R'` for a drag from pixel `from_px` to pixel
    /// `to_px` (pixel coordinates, `y` down, as in
    /// [`Camera::ray_through_pixel`]): about the world axis `R_vᵀ · u`,
    /// `u = (−v_y, v_x, 0)`, by `|v| · radians_per_pixel`.
    ///
    /// The axis is the world direction of the view vector `u`: the linear
    /// part of [`Camera::world_from_view`] applied to `u`, normalised (for a
    /// rigid pose that is `R_vᵀ · u` exactly).
    ///
    /// `None` when there is nothing to turn: a zero-length drag, a drag or
    /// sensitivity that is not finite, or a zero or non-finite angle. Never
    /// a NaN quaternion.
    pub fn rotation(&self, from_px: Vec2, to_px: Vec2) -> Option<Quat> {
        // f64 from here: the pixel delta is exact in f64 for any f32 input,
        // so a far-apart pair cannot overflow to infinity.
        let dx = to_px.x as f64 - from_px.x as f64;
        let dy = to_px.y as f64 - from_px.y as f64;
        // Screen y points down, view y up: v = (dx, −dy, 0).
        let v = DVec3::new(dx, -dy, 0.0);
        let length = v.length();
        let angle = length * self.radians_per_pixel as f64;
        // Exact zero test, no ε: any non-zero drag of f32 pixels has a
        // representable direction, and a tiny angle gives a valid
        // (near-identity) quaternion.
        if !(length.is_finite() && angle.is_finite()) || length == 0.0 || angle == 0.0 {
            return None;
        }
        let u_view = DVec3::new(-v.y, v.x, 0.0) / length;
        // world_from_view's linear part is R_v⁻¹ (= R_vᵀ: the pose is rigid).
        let u_world = self.camera.world_from_view().matrix3 * u_view;
        let axis = u_world.try_normalize()?;
        unit(DQuat::from_axis_angle(axis, angle)).map(|q| q.as_quat())
    }

    /// One drag applied to `world_from_local`: `T_w · R' · (R_w · S_w)`. The
    /// translation is returned bit for bit, and the linear part is only
    /// left-multiplied by `R'` (scale, shear and mirroring are preserved).
    /// A drag with no rotation ([`Trackball::rotation`] is `None`) returns
    /// the input unchanged.
    ///
    /// Each call rounds the product to f32 once: for a long gesture use
    /// [`TrackballDrag`], which does not accumulate that rounding.
    pub fn drag(&self, world_from_local: Affine3A, from_px: Vec2, to_px: Vec2) -> Affine3A {
        match self.rotation(from_px, to_px) {
            Some(r) => rotate_about_origin(world_from_local, r),
            None => world_from_local,
        }
    }
}

/// `T_w · R' · (R_w · S_w)`: `rotation` (world axes) inserted between the
/// translation and the linear part of `world_from_local`, so the object turns
/// about its own origin. The translation is untouched; the product
/// `R' · L` is formed in f64 from the quaternion normalised in f64 and
/// rounded to f32 once. A quaternion that cannot be normalised (zero or not
/// finite) leaves the transform unchanged.
pub fn rotate_about_origin(world_from_local: Affine3A, rotation: Quat) -> Affine3A {
    let Some(q) = unit(rotation.as_dquat()) else {
        return world_from_local;
    };
    let linear = DMat3::from_quat(q) * world_from_local.matrix3.as_dmat3();
    Affine3A {
        matrix3: Mat3A::from(linear.as_mat3()),
        translation: world_from_local.translation,
    }
}

/// `q / |q|`, or `None` for a zero or non-finite quaternion (glam's
/// `normalize` would return NaN there).
fn unit(q: DQuat) -> Option<DQuat> {
    let length = q.length();
    (length.is_finite() && length > 0.0).then(|| q / length)
}

/// One trackball gesture (mouse down, any number of moves): the transform at
/// the start and the rotation composed so far, a unit quaternion normalised
/// after every drag.
///
/// [`TrackballDrag::world_from_local`] is always `start.translation` with
/// `R_total · start.linear`, computed afresh, so after 10^6 drags the
/// rotation part is as orthonormal as after one (calling
/// [`Trackball::drag`] 10^6 times on its own output would round the matrix
/// 10^6 times).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct TrackballDrag {
    start: Affine3A,
    rotation: Quat,
}

impl TrackballDrag {
    /// A gesture starting at `start` (the instance's `world_from_local` at
    /// mouse down), with no rotation yet.
    pub fn new(start: Affine3A) -> Self {
        Self {
            start,
            rotation: Quat::IDENTITY,
        }
    }

    /// Applies one drag (`R_total ← normalise(R' · R_total)`, composed in
    /// f64) and returns the new transform. A drag with no rotation changes
    /// nothing.
    pub fn update(&mut self, trackball: &Trackball, from_px: Vec2, to_px: Vec2) -> Affine3A {
        if let Some(r) = trackball.rotation(from_px, to_px) {
            self.compose(r);
        }
        self.world_from_local()
    }

    /// Composes a world-space rotation after the ones so far. A quaternion
    /// that cannot be normalised is ignored.
    pub fn compose(&mut self, rotation: Quat) {
        if let Some(r) = unit(rotation.as_dquat()) {
            // Both factors are unit, so the product is too, up to rounding;
            // normalising after every step keeps it there.
            if let Some(q) = unit(r * self.rotation.as_dquat()) {
                self.rotation = q.as_quat();
            }
        }
    }

    /// The transform at the start of the gesture.
    pub fn start(&self) -> Affine3A {
        self.start
    }

    /// The total world-space rotation so far (unit quaternion).
    pub fn rotation(&self) -> Quat {
        self.rotation
    }

    /// The current transform: `T_start · R_total · L_start`.
    pub fn world_from_local(&self) -> Affine3A {
        rotate_about_origin(self.start, self.rotation)
    }
}

impl Scene {
    /// Turns instance `id` by one trackball drag (see [`Trackball::drag`])
    /// through [`Scene::set_transform`], and returns its new
    /// `world_from_local`. A drag with no rotation leaves the instance as it
    /// is. Unknown ids (and a transform the scene refuses) are errors, and
    /// the scene is then unchanged.
    pub fn drag_instance(
        &mut self,
        id: InstanceId,
        trackball: &Trackball,
        from_px: Vec2,
        to_px: Vec2,
    ) -> Result<Affine3A, SceneError> {
        let before = self
            .instance(id)
            .ok_or(SceneError::UnknownInstance(id))?
            .world_from_local;
        let after = trackball.drag(before, from_px, to_px);
        if after != before {
            self.set_transform(id, after)?;
        }
        Ok(after)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::camera::Projection;
    use glam::Vec3;

    fn camera() -> Camera {
        Camera::look_at(
            Vec3::new(0.0, 0.0, 5.0),
            Vec3::ZERO,
            Vec3::Y,
            Projection::Perspective { fov_y: 1.0 },
        )
        .expect("valid camera")
    }

    #[test]
    fn default_sensitivity_is_half_a_turn_per_viewport_height() {
        let tb = Trackball::new(camera(), 600);
        let q = tb
            .rotation(Vec2::new(10.0, 0.0), Vec2::new(10.0, 600.0))
            .expect("rotation");
        // Analytic: angle π about world x (camera at +z, drag down → +x axis
        // since u = (−v_y, v_x, 0) with v = (0, −600)).
        let (axis, angle) = q.to_axis_angle();
        assert!((angle - std::f32::consts::PI).abs() < 1e-5, "{angle}");
        assert!(axis.abs_diff_eq(Vec3::X, 1e-5), "{axis}");
    }

    #[test]
    fn zero_viewport_height_does_not_divide_by_zero() {
        let tb = Trackball::new(camera(), 0);
        assert_eq!(tb.radians_per_pixel(), std::f32::consts::PI);
    }

    #[test]
    fn non_finite_sensitivity_is_a_no_op() {
        let m = Affine3A::from_translation(Vec3::ONE);
        for s in [f32::NAN, f32::INFINITY, 0.0] {
            let tb = Trackball::new(camera(), 100).with_sensitivity(s);
            assert_eq!(tb.rotation(Vec2::ZERO, Vec2::ONE), None);
            assert_eq!(tb.drag(m, Vec2::ZERO, Vec2::ONE), m);
        }
    }

    #[test]
    fn far_apart_pixels_do_not_overflow() {
        let tb = Trackball::new(camera(), 100);
        let q = tb.rotation(Vec2::splat(-f32::MAX), Vec2::splat(f32::MAX));
        // The delta is finite in f64; the angle (≈ 1.4e37 rad) overflows
        // nothing in f64 either, so this is a (meaningless but) unit rotation.
        let q = q.expect("finite");
        assert!((q.length() - 1.0).abs() < 1e-6);
    }
}
