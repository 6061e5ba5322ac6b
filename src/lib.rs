//! raypick: ray-cast picking and scene queries.
#![warn(missing_docs)]

mod bounds;
mod bvh;
mod camera;
#[cfg(feature = "embree")]
mod crosscheck;
#[cfg(feature = "embree")]
pub mod embree;
mod hit;
mod mesh;
mod model;
mod query;
mod scene;
mod triangle;

pub use bounds::{Aabb, BoundingSphere};
pub use bvh::BvhPreset;
pub use camera::{Camera, CameraError, Projection};
#[cfg(feature = "embree")]
pub use crosscheck::{
    crosscheck, crosscheck_with, ClassReport, CrosscheckReport, Disagreement, HitSummary, RayClass,
    GRAZING_COS, LEAK_SAME_T, TIE_BARYCENTRIC, TIE_SAME_T, TIE_ULPS, T_TOLERANCE, UV_TOLERANCE,
};
#[cfg(feature = "embree")]
pub use embree::EmbreeScene;
pub use hit::{Hit, TangentFrame};
pub use mesh::{Mesh, MeshError};
pub use model::Model;
pub use query::{Backfaces, Kernel, Ray, RayCastSettings};
pub use scene::{Instance, InstanceId, ModelId, Scene, SceneError, Source};
pub use triangle::{moller_trumbore, watertight, ShearedRay, TriangleHit};
