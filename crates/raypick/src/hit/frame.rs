//! The orthonormal shading frame at a hit, and how it moves between spaces.

use glam::{DAffine3, Mat3, Mat3A, Vec3, Vec3A};

use crate::tangent::{orthonormal_frame, tangent_from_frame};

/// An orthonormal shading frame at a hit, in world space.
///
/// `normal` is the interpolated vertex normal (model space through the
/// inverse transpose, normalised once); `tangent` is the interpolated
/// tangent (through the linear part) made orthogonal to `normal`
/// (Gram–Schmidt); `bitangent = handedness · cross(normal, tangent)`.
/// `handedness` is the mesh's `w` times the sign of the instance's
/// determinant (a mirror flips it).
#[derive(Clone, Copy, Debug, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct TangentFrame {
    /// Unit shading normal.
    pub normal: Vec3,
    /// Unit tangent `∂P/∂s` direction, orthogonal to `normal`.
    pub tangent: Vec3,
    /// Unit bitangent, `handedness · cross(normal, tangent)`.
    pub bitangent: Vec3,
    /// ±1.
    pub handedness: f32,
}

impl TangentFrame {
    /// The frame moved by the linear map `linear` (the same rules as a hit's
    /// frame from model to world): the tangent by `linear`, the normal by the
    /// normal matrix (the inverse transpose, here `sign(det)·cof(linear)`, which
    /// needs no division), Gram–Schmidt again ([`orthonormal_frame`]), and the
    /// handedness times `sign(det linear)`. Unit and never NaN for any input; a
    /// singular `linear` gives the fallbacks of [`orthonormal_frame`].
    pub fn transformed(&self, linear: Mat3) -> TangentFrame {
        let det_sign = if linear.determinant() < 0.0 {
            -1.0
        } else {
            1.0
        };
        // Cofactor matrix: columns c1 × c2, c2 × c0, c0 × c1 = det · M⁻ᵀ.
        let (c0, c1, c2) = (linear.x_axis, linear.y_axis, linear.z_axis);
        let cofactor = Mat3::from_cols(c1.cross(c2), c2.cross(c0), c0.cross(c1));
        Self::through(
            &Mat3A::from(linear),
            &Mat3A::from(cofactor * det_sign),
            det_sign < 0.0,
            self.normal,
            self.tangent,
            self.handedness,
        )
    }

    /// The frame of a (not necessarily orthonormal) normal, tangent and
    /// handedness sign moved by `linear` as [`Self::transformed`] describes,
    /// with the normal matrix (any positive multiple of `linear`'s inverse
    /// transpose) and whether `linear` mirrors already known: how a hit's
    /// model-space frame reaches world space through what an [`Instance`](crate::Instance)
    /// caches.
    #[inline(always)]
    pub(crate) fn through(
        linear: &Mat3A,
        normal_matrix: &Mat3A,
        mirrored: bool,
        normal: Vec3,
        tangent: Vec3,
        handedness: f32,
    ) -> Self {
        let handedness = if mirrored { -handedness } else { handedness };
        let (normal, tangent, bitangent) = orthonormal_frame(
            (*normal_matrix * Vec3A::from(normal)).into(),
            (*linear * Vec3A::from(tangent)).into(),
            handedness,
        );
        TangentFrame {
            normal,
            tangent,
            bitangent,
            handedness: if handedness < 0.0 { -1.0 } else { 1.0 },
        }
    }

    /// The frame in view (eye) coordinates, from a world-space frame (as in
    /// [`Hit::frame`](crate::Hit::frame)) and the camera's `view_from_world`
    /// ([`crate::Camera::view_from_world`]). Only the linear part is used
    /// (directions do not translate). A camera's view matrix is rigid, so its
    /// normal matrix `(R⁻¹)ᵀ` is `R` itself and all three vectors are simply
    /// rotated (handedness kept); a general matrix goes through
    /// [`Self::transformed`].
    pub fn to_view(&self, view_from_world: &DAffine3) -> TangentFrame {
        self.transformed(view_from_world.matrix3.as_mat3())
    }

    /// `M_vt`, the view-to-tangent matrix of normal mapping, whose rows are
    /// `p_s = tangent`, `p_t = bitangent` and `n = normal`
    /// ([`tangent_from_frame`]). It takes a
    /// direction from the frame's space (world for [`Hit::frame`](crate::Hit::frame), view after
    /// [`Self::to_view`]) to tangent coordinates: `M_vt · L = (L·t, L·b, L·n)`.
    /// The frame is orthonormal, so the way back is `M_vt.transpose()`.
    pub fn m_vt(&self) -> Mat3 {
        tangent_from_frame(self.tangent, self.bitangent, self.normal)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use glam::{Quat, Vec3};

    /// An orthonormal frame of handedness `w` from a rotation, built without
    /// the code under test.
    fn frame(k: u32, w: f32) -> TangentFrame {
        let a = k as f32;
        let q = Quat::from_euler(glam::EulerRot::YXZ, 0.9 * a, 1.1 * a + 0.3, 0.5 * a - 1.0);
        TangentFrame {
            normal: q * Vec3::Z,
            tangent: q * Vec3::X,
            bitangent: w * (q * Vec3::Y),
            handedness: w,
        }
    }

    fn close(a: Vec3, b: Vec3) -> bool {
        // f32 rotations of unit vectors: a few ulps per component.
        (a - b).abs().max_element() < 1e-5
    }

    #[test]
    fn m_vt_takes_the_frame_to_the_axes_and_back() {
        for k in 0..200 {
            let f = frame(k, if k % 2 == 0 { 1.0 } else { -1.0 });
            let m = f.m_vt();
            assert!(close(m * f.normal, Vec3::Z), "{k}");
            assert!(close(m * f.tangent, Vec3::X), "{k}");
            assert!(close(m * f.bitangent, Vec3::Y), "{k}");
            // Orthonormal: the transpose is the inverse.
            let id = m * m.transpose();
            for (c, e) in [id.x_axis, id.y_axis, id.z_axis]
                .iter()
                .zip([Vec3::X, Vec3::Y, Vec3::Z])
            {
                assert!(close(*c, e), "{k}: {id}");
            }
            // A light direction to tangent space: its components are the
            // dot products with t, b, n; and back.
            let light = Vec3::new(0.3, -0.8, 0.52).normalize();
            let l_ts = m * light;
            let dots = Vec3::new(
                light.dot(f.tangent),
                light.dot(f.bitangent),
                light.dot(f.normal),
            );
            assert!(close(l_ts, dots), "{k}");
            assert!(close(m.transpose() * l_ts, light), "{k}");
        }
    }

    #[test]
    fn to_view_rotates_all_three_and_keeps_handedness() {
        let eye = Vec3::new(3.0, 4.0, 12.0);
        let camera = crate::camera::Camera::look_at(
            eye,
            Vec3::new(0.5, 0.7, 0.0),
            Vec3::Y,
            crate::camera::Projection::Perspective { fov_y: 0.8 },
        )
        .expect("valid camera");
        let view = camera.view_from_world();
        let r = view.matrix3.as_mat3();
        for k in 0..100 {
            let f = frame(k, if k % 3 == 0 { -1.0 } else { 1.0 });
            let v = f.to_view(&view);
            assert!(close(v.normal, r * f.normal));
            assert!(close(v.tangent, r * f.tangent));
            assert!(close(v.bitangent, r * f.bitangent));
            assert_eq!(v.handedness, f.handedness);
            // A world light in tangent space is the same through either
            // space: M_vt(view) · (R·L) = M_vt(world) · L.
            let light = Vec3::new(-0.2, 0.9, 0.4).normalize();
            assert!(close(v.m_vt() * (r * light), f.m_vt() * light));
        }
    }

    #[test]
    fn transformed_uses_the_normal_matrix_and_flips_handedness_on_mirrors() {
        // Non-uniform scale with a mirror in x: the normal goes through the
        // inverse transpose, not through the matrix.
        let m = Mat3::from_diagonal(Vec3::new(-2.0, 0.5, 1.0));
        let f = TangentFrame {
            normal: Vec3::new(1.0, 1.0, 0.0).normalize(),
            tangent: Vec3::new(1.0, -1.0, 0.0).normalize(),
            bitangent: -Vec3::Z, // cross(n, t)
            handedness: 1.0,
        };
        let g = f.transformed(m);
        let expected_n = (m.inverse().transpose() * f.normal).normalize();
        assert!(close(g.normal, expected_n), "{} {}", g.normal, expected_n);
        assert!(g.normal.dot(g.tangent).abs() < 1e-6);
        assert_eq!(g.handedness, -1.0);
        // The bitangent still points along the image of the old one.
        assert!(g.bitangent.dot(m * f.bitangent) > 0.99);
        // Singular input: finite fallbacks.
        let s = f.transformed(Mat3::ZERO);
        assert!(s.normal.is_finite() && s.tangent.is_finite() && s.bitangent.is_finite());
    }
}
