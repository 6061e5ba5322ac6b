//! raypick: ray-cast picking and scene queries.
#![warn(missing_docs)]

mod bounds;
mod bvh;
mod camera;
mod default_scene;
mod hit;
mod mesh;
mod model;
mod query;
mod scene;
mod teapot;
mod triangle;

pub use bounds::{Aabb, BoundingSphere};
pub use bvh::BvhPreset;
pub use camera::{Camera, CameraError, Projection};
pub use default_scene::{default_scene, teapot_mesh, DEFAULT_TEAPOT_SUBDIVISIONS};
pub use hit::{Hit, TangentFrame};
pub use mesh::{Mesh, MeshError};
pub use model::Model;
pub use query::{Backfaces, Kernel, Ray, RayCastSettings};
pub use scene::{Instance, InstanceId, ModelId, Scene, SceneError, Source};
pub use teapot::{eval_patch, tessellate_teapot, TeapotMesh};
pub use triangle::{moller_trumbore, watertight, ShearedRay, TriangleHit};
