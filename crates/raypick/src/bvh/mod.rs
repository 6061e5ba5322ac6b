//! Our traversal over obvhs's BVH2: obvhs builds the tree, we collapse it
//! into an 8-wide BVH ([`Bvh8`], eight child boxes per node, tested as two
//! `Vec4` slabs) and walk that, for models and for the top level alike (the
//! top level keeps its BVH2 for refits and copies refitted boxes into the
//! collapse).
//!
//! We walk our own collapse of obvhs's `Bvh2` nodes (they are plain data)
//! instead of calling its `ray_traverse`, for three measured reasons: its
//! slab test clamps `1/0` to `2^23`, which culls nodes wrongly for the
//! axis-aligned rays of orthographic editor views; its box test is not
//! conservative, which loses watertightness at node boundaries; and its
//! closest-hit bookkeeping (`hit.t < ray.tmax`) cannot be nested. Ours is
//! nearest-first, keeps ties (a node whose entry equals the current best `t`
//! is still opened, so equal-`t` hits can be ordered by id), and its slab
//! test is pbrt's conservative one.

mod build;
mod cull;
mod slab;
mod traverse;
mod wide;

#[cfg(test)]
mod tests;

#[cfg(test)]
pub(crate) use build::depth;
pub use build::BvhPreset;
pub(crate) use build::{build_triangles, tie_broken, to_obvhs};
pub(crate) use cull::Cull;
pub(crate) use slab::BoxRay;
pub(crate) use traverse::{prefetch, PREFETCH_BYTES};
pub use wide::BvhStats;
pub(crate) use wide::{Bvh8, LaneRef};
