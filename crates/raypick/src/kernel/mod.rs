//! Ray/triangle kernels as pure functions.
//!
//! Both take the ray in the triangle's own (model) space, with a direction
//! that need not be unit: `t` is in units of that direction. Both return the
//! same cheap [`TriangleHit`] with barycentrics in the Möller–Trumbore /
//! Embree convention `P = (1 − u − v)·v0 + u·v1 + v·v2`, edges inclusive,
//! `t ∈ [t_min, t_max]` inclusive, and no absolute epsilon anywhere (a fixed
//! determinant epsilon of 1e-6 rejects every triangle of a mesh of radius
//! 2e-3).
//!
//! The scalar kernels are public ([`moller_trumbore`], [`watertight`] with
//! its [`ShearedRay`]); the packet kernels the model BVH's leaves run are the
//! same operations four or eight triangles at a time.

mod lanes;
mod moller_trumbore;
mod packet;
mod watertight;

#[cfg(test)]
mod tests;

pub use moller_trumbore::moller_trumbore;
pub(crate) use packet::{
    moller_trumbore_packet, watertight_packet, Packed, PacketHits, RayLanes, ShearedLanes,
    TrianglePacket,
};
pub use watertight::{watertight, ShearedRay};

/// The small record traversal carries; the full surface record is built once
/// for the winner only.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct TriangleHit {
    /// Ray parameter, in units of the ray's direction.
    pub t: f32,
    /// Barycentric weight of `v1`.
    pub u: f32,
    /// Barycentric weight of `v2`.
    pub v: f32,
    /// The ray meets the triangle's front: `dot(direction, cross(v1 − v0,
    /// v2 − v0)) < 0`, in the space of the test.
    pub front_face: bool,
}
