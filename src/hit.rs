//! The full surface record of a pick, built once for the winning hit.

use glam::{Vec2, Vec3};

use crate::model::ModelHit;
use crate::scene::{Instance, InstanceId, ModelId, Scene};
use crate::tangent::orthonormal_frame;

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

impl Scene {
    /// Builds the full record for a kernel hit on instance `index`.
    pub(crate) fn make_hit(&self, index: u32, inst: &Instance, mh: ModelHit) -> Hit {
        let model = &self.models[inst.model.0 as usize];
        let mesh = model.mesh();
        let tri = mesh.triangles()[mh.triangle as usize].map(|i| i as usize);
        let (u, v) = (mh.hit.u, mh.hit.v);
        let w = [1.0 - u as f64 - v as f64, u as f64, v as f64];
        let mix3 = |a: [Vec3; 3]| -> Vec3 {
            (a[0].as_dvec3() * w[0] + a[1].as_dvec3() * w[1] + a[2].as_dvec3() * w[2]).as_vec3()
        };
        let corners = tri.map(|i| mesh.positions()[i]);
        let local_point = mix3(corners);
        let m = inst.world_from_local.matrix3;
        let normal_matrix = inst.local_from_world.matrix3.transpose();
        let det_sign = m.determinant().signum();
        let local_ng = (corners[1] - corners[0])
            .as_dvec3()
            .cross((corners[2] - corners[0]).as_dvec3());
        // In f64: tiny triangles (edges of 1e-4) would underflow |n|² in f32.
        let world_ng = normal_matrix.as_dmat3() * local_ng * det_sign as f64;
        let geometric_normal = world_ng.normalize_or_zero().as_vec3();
        let uv = mesh.uvs().map(|uvs| {
            let [a, b, c] = tri.map(|i| uvs[i]);
            a * w[0] as f32 + b * w[1] as f32 + c * w[2] as f32
        });
        let frame = model.tangents().map(|tangents| {
            let local_n = mesh
                .normals()
                .map(|ns| mix3(tri.map(|i| ns[i])))
                .filter(|n| n.length_squared() > 0.0)
                .unwrap_or(local_ng.normalize_or_zero().as_vec3());
            let [a, b, c] = tri.map(|i| tangents[i]);
            let t4 = a * w[0] as f32 + b * w[1] as f32 + c * w[2] as f32;
            let handedness = det_sign * if t4.w < 0.0 { -1.0 } else { 1.0 };
            let n = normal_matrix * local_n;
            let t = m * t4.truncate();
            let (normal, tangent, bitangent) = orthonormal_frame(n, t, handedness);
            TangentFrame {
                normal,
                tangent,
                bitangent,
                handedness,
            }
        });
        let world_point = inst.world_from_local.transform_point3(local_point);
        Hit {
            instance: InstanceId(index),
            model: inst.model,
            triangle: mh.triangle,
            t: mh.hit.t,
            u,
            v,
            point: world_point,
            local_point,
            geometric_normal,
            front_face: mh.hit.front_face == (det_sign > 0.0),
            uv,
            frame,
        }
    }
}
