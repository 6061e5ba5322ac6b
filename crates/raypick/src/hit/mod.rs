//! What a query returns: the short [`RayHit`] the traversal finds, and the
//! full [`Hit`] built from it once, for the winner (world point, UV, tangent
//! frame).

mod frame;
mod record;

use std::ops::Deref;

use glam::{Vec2, Vec3};

pub use frame::TangentFrame;

use crate::normal_map::{perturb_normal_at, NormalMap};
use crate::scene::{InstanceId, ModelId};

/// The closest hit as the traversal finds it, before the surface record:
/// which triangle of which instance, where along the ray and which way the
/// triangle faces, what Embree's `rtcIntersect1` answers. Enough to hover or
/// highlight; [`Scene::complete_hit`](crate::Scene::complete_hit) builds the
/// full [`Hit`] from it later, the same record
/// [`Scene::cast_ray`](crate::Scene::cast_ray) returns.
///
/// Barycentrics follow Möller–Trumbore and Embree:
/// `P = (1 − u − v)·v0 + u·v1 + v·v2` over the triangle's corners in mesh
/// order.
#[derive(Clone, Copy, Debug, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct RayHit {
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
    /// Unit world normal of the triangle as wound in world space,
    /// `cross(w1 − w0, w2 − w0)` direction (through the inverse transpose,
    /// times the sign of the determinant). Zero for a degenerate triangle.
    pub geometric_normal: Vec3,
    /// The ray met the front of the world-space winding:
    /// `dot(direction, geometric_normal) < 0`. A mirrored instance flips
    /// winding, so the outside of a mirrored closed mesh reads as a back face
    /// (glTF renderers flip their culling for such nodes instead).
    pub front_face: bool,
}

/// What a pick returns: the [`RayHit`] it completes and the surface record
/// built from it once. Every field in world space unless named `local_`.
///
/// A `Hit` dereferences to its [`RayHit`], so `hit.t`, `hit.instance` and the
/// other fields of the short record read through.
#[derive(Clone, Copy, Debug, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct Hit {
    /// Which triangle of which instance, `t`, `u`, `v`, the geometric normal
    /// and the face: what the traversal found.
    #[cfg_attr(feature = "serde", serde(flatten))]
    pub ray_hit: RayHit,
    /// World point: the barycentric combination of the model-space corners,
    /// transformed once (not `o + t·d`, whose error grows with `t`).
    /// Rounded to f32, so its error is at least half an ulp of its
    /// coordinates; far from the origin, `local_point` is the exact one.
    pub point: Vec3,
    /// The same point in model space (computed in f64, rounded once).
    pub local_point: Vec3,
    /// Interpolated texture coordinates, when the mesh has them.
    pub uv: Option<Vec2>,
    /// Interpolated shading frame, when the mesh has tangents, supplied or
    /// generated from its UVs (on first need, cached in the model; see
    /// [`crate::Model::tangents`]).
    pub frame: Option<TangentFrame>,
}

impl Deref for Hit {
    type Target = RayHit;

    fn deref(&self) -> &RayHit {
        &self.ray_hit
    }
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
