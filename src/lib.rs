//! raypick: ray-cast picking and scene queries.
#![warn(missing_docs)]

mod bounds;
mod bvh;
mod camera;
mod hit;
mod load;
mod mesh;
mod model;
mod query;
mod scene;
mod triangle;

pub use bounds::{Aabb, BoundingSphere};
pub use bvh::BvhPreset;
pub use camera::{Camera, CameraError, Projection};
pub use hit::{Hit, TangentFrame};
pub use load::{
    load_scene, load_scene_from_bytes, Format, LoadError, LoadOptions, LoadTimings, LoadedScene,
};
pub use mesh::{Mesh, MeshError};
pub use model::Model;
pub use query::{Backfaces, Kernel, Ray, RayCastSettings};
pub use scene::{Instance, InstanceId, ModelId, Scene, SceneError, Source};
pub use triangle::{moller_trumbore, watertight, ShearedRay, TriangleHit};
