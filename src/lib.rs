//! raypick: ray-cast picking and scene queries.
//!
//! A [`Scene`] holds shared [`Model`]s (a [`Mesh`] with its BVH and bounding
//! sphere) and their instances (a transform, its inverse, a mask, an id).
//! [`Scene::cast_ray`] returns the closest [`Hit`]: instance, triangle,
//! barycentrics, the exact world point and the surface frame;
//! [`Scene::intersects`] and [`Scene::cast_ray_all`] answer any-hit and
//! all-hits. [`Camera::ray_through_pixel`] gives the ray under the mouse.
//!
//! ```
//! use raypick::{default_scene, Camera, Projection, RayCastSettings};
//! use glam::Vec3;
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
//! type; README.md and ARCHITECTURE.md give the reasons.
#![warn(missing_docs)]

/// The README's code blocks, compiled and run as doctests.
#[cfg(doctest)]
#[doc = include_str!("../README.md")]
struct ReadmeDoctests;

pub mod accuracy;
mod bounds;
mod bvh;
mod camera;
#[cfg(feature = "embree")]
pub mod crosscheck;
mod default_scene;
#[cfg(feature = "embree")]
pub mod embree;
mod hit;
mod lanes;
mod load;
mod mesh;
mod model;
pub mod normal_map;
mod query;
mod rng;
mod scene;
pub mod surfaces;
mod tangent;
pub mod tangent_accuracy;
mod teapot;
mod trackball;
mod triangle;
mod view_space;
pub mod workload;

pub use bounds::{Aabb, BoundingSphere};
pub use bvh::BvhPreset;
pub use camera::{Camera, CameraError, Projection};
pub use default_scene::{default_scene, teapot_mesh, DEFAULT_TEAPOT_SUBDIVISIONS};
#[cfg(feature = "embree")]
pub use embree::EmbreeScene;
pub use hit::{Hit, RayHit, TangentFrame};
pub use load::{
    load_scene, load_scene_from_bytes, Format, LoadError, LoadOptions, LoadTimings, LoadedScene,
};
pub use mesh::{Mesh, MeshError};
pub use model::Model;
pub use query::{Backfaces, Kernel, Ray, RayCastSettings};
pub use scene::{Instance, InstanceId, ModelId, Scene, SceneError, Source};
pub use tangent::{
    generate_tangents, interpolated_tangent, orthonormal_frame, tangent_from_frame, TangentMethod,
};
pub use teapot::{eval_patch, tessellate_teapot, TeapotMesh};
pub use trackball::{rotate_about_origin, Trackball, TrackballDrag};
pub use triangle::{moller_trumbore, watertight, ShearedRay, TriangleHit};
pub use view_space::{pick_view_space, ViewSpaceFlavour};
