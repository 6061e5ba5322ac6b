//! The full surface record of a pick, built once for the winning hit.

use glam::{DAffine3, DVec3, Mat3, Mat3A, Vec2, Vec3, Vec3A};

use crate::model::ModelHit;
use crate::normal_map::{perturb_normal_at, NormalMap};
use crate::scene::{Instance, InstanceId, ModelId, Scene};
use crate::tangent::{
    barycentric_mix, interpolated_tangent, orthonormal_frame, tangent_from_frame,
};
use crate::triangle::TriangleHit;

/// An orthonormal shading frame at a hit, in world space.
///
/// `normal` is the interpolated vertex normal (model space through the
/// inverse transpose, normalised once); `tangent` is the interpolated
/// tangent (through the linear part) made orthogonal to `normal`
/// (Gram–Schmidt); `bitangent = handedness · cross(normal, tangent)`.
/// `handedness` is the mesh's `w` times the sign of the instance's
/// determinant (a mirror flips it).
#[derive(Clone, Copy, Debug, PartialEq)]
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
    /// model-space frame reaches world space through what an [`Instance`]
    /// caches.
    fn through(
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
    /// [`Hit::frame`]) and the camera's `view_from_world`
    /// ([`crate::Camera::view_from_world`]). Only the linear part is used
    /// (directions do not translate). A camera's view matrix is rigid, so its
    /// normal matrix `(R⁻¹)ᵀ` is `R` itself and all three vectors are simply
    /// rotated (handedness kept); a general matrix goes through
    /// [`Self::transformed`].
    pub fn to_view(&self, view_from_world: &DAffine3) -> TangentFrame {
        self.transformed(view_from_world.matrix3.as_mat3())
    }

    /// Seed §1.1.4: `M_vt`, the matrix whose rows are `p_s = tangent`,
    /// `p_t = bitangent` and `n = normal` ([`tangent_from_frame`]). It takes a
    /// direction from the frame's space (world for [`Hit::frame`], view after
    /// [`Self::to_view`]) to tangent coordinates: `M_vt · L = (L·t, L·b, L·n)`.
    /// The frame is orthonormal, so the way back is `M_vt.transpose()`.
    pub fn m_vt(&self) -> Mat3 {
        tangent_from_frame(self.tangent, self.bitangent, self.normal)
    }
}

/// What a pick returns. Every field in world space unless named `local_`.
///
/// Barycentrics follow Möller–Trumbore and Embree:
/// `P = (1 − u − v)·v0 + u·v1 + v·v2` over the triangle's corners in mesh
/// order.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Hit {
    /// The instance hit.
    pub instance: InstanceId,
    /// Its model.
    pub model: ModelId,
    /// Index into the model mesh's own triangle list.
    pub triangle: u32,
    /// Ray parameter in units of the ray's direction (the same in world and
    /// model space: the ray is never re-normalised).
    pub t: f32,
    /// Barycentric weight of `v1`.
    pub u: f32,
    /// Barycentric weight of `v2`.
    pub v: f32,
    /// World point: the barycentric combination of the model-space corners,
    /// transformed once (not `o + t·d`, whose error grows with `t`).
    /// Rounded to f32, so its error is at least half an ulp of its
    /// coordinates; far from the origin, `local_point` is the exact one.
    pub point: Vec3,
    /// The same point in model space (computed in f64, rounded once).
    pub local_point: Vec3,
    /// Unit world normal of the triangle as wound in world space,
    /// `cross(w1 − w0, w2 − w0)` direction (through the inverse transpose,
    /// times the sign of the determinant).
    pub geometric_normal: Vec3,
    /// The ray met the front of the world-space winding:
    /// `dot(direction, geometric_normal) < 0`. A mirrored instance flips
    /// winding, so the outside of a mirrored closed mesh reads as a back face
    /// (glTF renderers flip their culling for such nodes instead).
    pub front_face: bool,
    /// Interpolated texture coordinates, when the mesh has them.
    pub uv: Option<Vec2>,
    /// Interpolated shading frame, when the mesh has tangents, supplied or
    /// generated from its UVs (on first need, cached in the model; see
    /// [`crate::Model::tangents`]).
    pub frame: Option<TangentFrame>,
}

impl Hit {
    /// The shading normal from a normal map at this hit: `map` sampled at the
    /// hit's [`Hit::uv`] (bilinear, wrapping), taken from tangent space
    /// through [`Hit::frame`] ([`perturb_normal_at`]). World space, unit.
    /// `None` when the hit has no UVs or no frame (a mesh without UVs).
    ///
    /// For a bump (height) map, convert it once with
    /// [`crate::normal_map::HeightMap::to_normal_map`].
    pub fn perturbed_normal(&self, map: &NormalMap) -> Option<Vec3> {
        let frame = self.frame?;
        let uv = self.uv?;
        Some(perturb_normal_at(
            (frame.normal, frame.tangent, frame.bitangent),
            map,
            uv,
        ))
    }
}

/// The closest hit as the traversal finds it, before the surface record:
/// which triangle of which instance, where along the ray and which way the
/// triangle faces, what Embree's `rtcIntersect1` answers. Enough to hover or
/// highlight; [`Scene::complete_hit`] builds the full [`Hit`] from it later,
/// the same record [`Scene::cast_ray`] returns.
///
/// Barycentrics and `t` as in [`Hit`].
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct RayHit {
    /// The instance hit.
    pub instance: InstanceId,
    /// Its model.
    pub model: ModelId,
    /// Index into the model mesh's own triangle list.
    pub triangle: u32,
    /// Ray parameter in units of the ray's direction.
    pub t: f32,
    /// Barycentric weight of `v1`.
    pub u: f32,
    /// Barycentric weight of `v2`.
    pub v: f32,
    /// Unit world normal of the triangle as wound in world space, as
    /// [`Hit::geometric_normal`].
    pub geometric_normal: Vec3,
    /// The ray met the front of the world-space winding, as
    /// [`Hit::front_face`].
    pub front_face: bool,
}

/// The unit world normal of a triangle with model-space `corners` on `inst`:
/// `cross(c1 − c0, c2 − c0)` through the inverse transpose, times the sign of
/// the determinant (a mirror flips the winding). Zero for a degenerate one.
///
/// The cross product is taken in f64 (tiny triangles, edges of 1e-10, would
/// underflow in f32) and scaled to a largest component of 1 before it is
/// rounded to f32, so the product with the cached f32 normal matrix and the
/// normalisation run in f32 SIMD with nothing to underflow or overflow. Their
/// rounding turns the normal by about ε·κ at most, κ = `||M|·|n|| / |M·n|`
/// (measured: 0.85 ε·κ against the same product in f64), the order of the
/// rounding already in the cached matrix. Against the f64 product: bare pick
/// on a 1e3-triangle model 2,446 → 2,409 instructions.
fn world_geometric_normal(inst: &Instance, corners: [Vec3; 3]) -> Vec3 {
    let local = winding_normal(corners);
    let largest = local.abs().max_element();
    // Zero for a degenerate triangle; not finite only for corners beyond
    // f32's range once subtracted.
    if largest == 0.0 || !largest.is_finite() {
        return Vec3::ZERO;
    }
    let sign = if inst.is_mirrored() { -1.0 } else { 1.0 };
    let world = inst.normal_matrix * Vec3A::from((local * (sign / largest)).as_vec3());
    let l2 = world.length_squared();
    if l2 > 0.0 && l2.is_finite() {
        (world / l2.sqrt()).into()
    } else {
        Vec3::ZERO
    }
}

impl Scene {
    /// The short record of a kernel hit on instance `index`.
    pub(crate) fn ray_hit(&self, index: u32, inst: &Instance, mh: &ModelHit) -> RayHit {
        RayHit {
            instance: InstanceId(index),
            model: inst.model,
            triangle: mh.triangle,
            t: mh.hit.t,
            u: mh.hit.u,
            v: mh.hit.v,
            geometric_normal: world_geometric_normal(inst, mh.corners),
            front_face: mh.hit.front_face != inst.is_mirrored(),
        }
    }

    /// The full record of `hit` (world point, UV, tangent frame): for a hit
    /// of [`Scene::cast_ray_bare`], the same [`Hit`] that [`Scene::cast_ray`]
    /// returns for the ray. `None` if the instance has since been removed or
    /// the triangle is not in its model's mesh; a moved instance gives the
    /// record on its current transform.
    pub fn complete_hit(&self, hit: &RayHit) -> Option<Hit> {
        let inst = self.instance(hit.instance)?;
        let mesh = self.models[inst.model.0 as usize].mesh();
        if hit.triangle as usize >= mesh.triangles().len() {
            return None;
        }
        let mh = ModelHit {
            triangle: hit.triangle,
            corners: mesh.triangle_positions(hit.triangle as usize),
            // The kernel's `front_face` is in the model's winding.
            hit: TriangleHit {
                t: hit.t,
                u: hit.u,
                v: hit.v,
                front_face: hit.front_face != inst.is_mirrored(),
            },
        };
        Some(self.make_hit(hit.instance.0, inst, mh))
    }

    /// Builds the full record for a kernel hit on instance `index`.
    pub(crate) fn make_hit(&self, index: u32, inst: &Instance, mh: ModelHit) -> Hit {
        let model = &self.models[inst.model.0 as usize];
        let mesh = model.mesh();
        let tri = mesh.triangles()[mh.triangle as usize].map(|i| i as usize);
        let (u, v) = (mh.hit.u, mh.hit.v);
        let w = [1.0 - u as f64 - v as f64, u as f64, v as f64];
        let corners = mh.corners;
        // The point in f64 (the world point must be exact to f32 rounding
        // far from the origin); attributes, which are normalised or only
        // looked up with, in f32.
        let local_point = (corners[0].as_dvec3() * w[0]
            + corners[1].as_dvec3() * w[1]
            + corners[2].as_dvec3() * w[2])
            .as_vec3();
        let wf = w.map(|x| x as f32);
        let brief = self.ray_hit(index, inst, &mh);
        let corner_uvs = mesh.uvs().map(|uvs| tri.map(|i| uvs[i]));
        let uv = corner_uvs.map(|c| barycentric_mix(c, wf));
        let frame = model.tangents().map(|tangents| {
            let local_n = mesh
                .normals()
                .map(|ns| barycentric_mix(tri.map(|i| ns[i]), wf))
                .filter(|n| n.length_squared() > 0.0)
                .unwrap_or_else(|| winding_normal(corners).normalize_or_zero().as_vec3());
            let t4 =
                interpolated_tangent(corners, corner_uvs, tri.map(|i| tangents[i]), local_n, wf);
            TangentFrame::through(
                &inst.world_from_local.matrix3,
                &inst.normal_matrix,
                inst.is_mirrored(),
                local_n,
                t4.truncate(),
                t4.w,
            )
        });
        Hit {
            instance: brief.instance,
            model: brief.model,
            triangle: brief.triangle,
            t: brief.t,
            u,
            v,
            point: inst.world_from_local.transform_point3(local_point),
            local_point,
            geometric_normal: brief.geometric_normal,
            front_face: brief.front_face,
            uv,
            frame,
        }
    }
}

/// `cross(c1 − c0, c2 − c0)` in f64: the (unnormalised) normal of a
/// triangle's winding, in the corners' space.
fn winding_normal(corners: [Vec3; 3]) -> DVec3 {
    (corners[1] - corners[0])
        .as_dvec3()
        .cross((corners[2] - corners[0]).as_dvec3())
}

#[cfg(test)]
mod tests {
    use super::*;
    use glam::{Affine3A, Quat, Vec3};

    #[test]
    fn the_f32_geometric_normal_stays_within_rounding_of_the_f64_product() {
        // Oracle: the same cached normal matrix applied in f64 to the f64
        // winding normal. Random rotated, scaled (condition up to 100),
        // sheared and mirrored instances; triangles from unit size down to
        // edges of 1e-10, whose `|n|²` underflows f32 unless scaled first.
        use crate::{Mesh, Model};
        let mut rng = crate::rng::SplitMix64::new(31);
        let mesh = Mesh::new(vec![Vec3::ZERO, Vec3::X, Vec3::Y], vec![[0, 1, 2]]).unwrap();
        let mut scene = Scene::new();
        let model = scene.add_model(Model::new(mesh));
        let id = scene.add_instance(model, Affine3A::IDENTITY).unwrap();
        let mut r = || rng.next_f32() * 2.0 - 1.0;
        let mut worst = 0.0f64;
        for case in 0..4000 {
            let scale = Vec3::new(r(), r(), r()).abs() * 9.9 + 0.1;
            let scale = if case % 3 == 0 { -scale } else { scale };
            let rotation = Quat::from_scaled_axis(Vec3::new(r(), r(), r()) * 3.0);
            let shear = Affine3A::from_mat3(glam::Mat3::from_cols(
                Vec3::X,
                Vec3::new(r() * 0.5, 1.0, 0.0),
                Vec3::new(r() * 0.5, r() * 0.5, 1.0),
            ));
            let xf = Affine3A::from_scale_rotation_translation(scale, rotation, Vec3::ZERO) * shear;
            scene.set_transform(id, xf).unwrap();
            let inst = scene.instance(id).unwrap();
            let edge = [1.0f32, 1e-4, 1e-10][case % 3];
            let c = Vec3::new(r(), r(), r()) * edge * 10.0;
            let corners = [
                c,
                c + Vec3::new(r(), r(), r()) * edge,
                c + Vec3::new(r(), r(), r()) * edge,
            ];
            let n = world_geometric_normal(inst, corners).as_dvec3();
            let sign = if inst.is_mirrored() { -1.0 } else { 1.0 };
            let m = inst.normal_matrix.as_dmat3();
            let local = winding_normal(corners);
            let oracle = m * local * sign;
            if oracle.length() == 0.0 {
                assert_eq!(n, DVec3::ZERO, "case {case}");
                continue;
            }
            assert!(
                (n.length() - 1.0).abs() < 1e-6,
                "case {case}: |n| = {}",
                n.length()
            );
            // How much the product amplifies rounding: |M|·|n̂| against |M·n̂|.
            let local = local.normalize();
            let abs_m = glam::DMat3::from_cols(m.x_axis.abs(), m.y_axis.abs(), m.z_axis.abs());
            let kappa = (abs_m * local.abs()).length() / (m * local).length();
            let angle = n.angle_between(oracle) / (f32::EPSILON as f64 * kappa);
            worst = worst.max(angle);
            // Measured: at most 0.85 ε·κ (the f32 product and the rounding of
            // the scaled normal to f32).
            assert!(angle < 4.0, "case {case}: {angle} ε·κ, κ {kappa}");
        }
        eprintln!("worst angle: {worst} ε·κ");
    }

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
        let camera = crate::Camera::look_at(
            eye,
            Vec3::new(0.5, 0.7, 0.0),
            Vec3::Y,
            crate::Projection::Perspective { fov_y: 0.8 },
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
