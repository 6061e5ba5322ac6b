//! raypick: ray-cast picking and scene queries.
//!
//! A [`Scene`] holds shared [`Model`]s (a [`Mesh`] with its BVH and bounding
//! sphere) and their instances (a transform, its inverse, a mask, an id).
//! [`Scene::cast_ray`] returns the closest [`Hit`]: instance, triangle,
//! barycentrics, the exact world point and the surface frame;
//! [`Scene::cast_ray_bare`] the same hit without the surface record;
//! [`Scene::intersects`] and [`Scene::cast_ray_all`] answer any-hit and
//! all-hits. [`Camera::ray_through_pixel`] gives the ray under the mouse,
//! and [`Trackball`] turns the picked object by a drag.
//!
//! ```
//! use raypick::glam::Vec3;
//! use raypick::{default_scene, Camera, Projection, RayCastSettings};
//!
//! let scene = default_scene(); // three Utah teapots
//! let camera = Camera::look_at(Vec3::new(0.0, 2.0, 12.0), Vec3::new(0.0, 0.7, 0.0), Vec3::Y,
//!     Projection::Perspective { fov_y: 0.8 })?;
//! let ray = camera.ray_through_pixel(400.0, 300.0, 800, 600);
//! let hit = scene.cast_ray(&ray, &RayCastSettings::default()).expect("the middle teapot");
//! assert_eq!(hit.instance.0, 1);
//! let frame = hit.frame.expect("the teapot has normals and tangents");
//! assert!((frame.normal.dot(frame.tangent)).abs() < 1e-5);
//! # Ok::<(), raypick::CameraError>(())
//! ```
//!
//! Conventions (spaces, `t`, barycentrics, handedness) are stated on each
//! type; README.md and ARCHITECTURE.md give the reasons. The pipeline, in
//! modules: [`query`] (rays, settings, the queries) over [`scene`]
//! (instances and the top level) and the model BVHs, whose leaves run the
//! [`kernel`]s; [`hit`] builds the record, [`tangent`] the tangents it
//! interpolates; [`load`] reads OBJ and glTF; [`shapes`] has the teapot;
//! [`field`] casts rays through grids, heightmaps and volumes.
//!
//! Features: `obj` and `gltf` (loaders, on by default), `parallel` (rayon
//! for batches and [`Scene::commit`], and obvhs's parallel BVH build),
//! `serde` (Serialize and Deserialize for hits, frames, ids and sources).
#![warn(missing_docs)]

/// The README's code blocks, compiled and run as doctests.
#[cfg(doctest)]
#[doc = include_str!("../../../README.md")]
struct ReadmeDoctests;

pub use glam;

mod bounds;
mod bvh;
mod camera;
mod default_scene;
pub mod field;
pub mod hit;
pub mod idbuffer;
mod isa;
pub mod kernel;
pub mod load;
mod mesh;
mod model;
pub mod normal_map;
pub mod query;
pub mod scene;
pub mod select;
pub mod shapes;
pub mod tangent;
pub mod trackball;

pub use bounds::{Aabb, BoundingSphere, COORDINATE_LIMIT};
pub use bvh::{BvhPreset, BvhStats};
pub use camera::{Camera, CameraError, ClipDepth, Projection, RIGID_TOLERANCE};
pub use default_scene::default_scene;
pub use hit::{Hit, RayHit, TangentFrame};
pub use load::{load_scene, load_scene_from_bytes, Format, LoadError, LoadOptions, LoadedScene};
pub use mesh::{Mesh, MeshError};
pub use model::Model;
pub use query::{Backfaces, InstanceScope, Kernel, Ray, RayCastSettings, Scoped};
pub use scene::{Instance, InstanceId, ModelId, Scene, SceneError, Source};
pub use select::{Region, SelectCycle, SelectMode, SelectSettings};
pub use tangent::TangentMethod;
pub use trackball::{Trackball, TrackballDrag};
