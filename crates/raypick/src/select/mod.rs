//! Editor selection on the same scene and the same BVHs as picking:
//! click-cycling through overlapping instances ([`SelectCycle`]), marquee
//! and lasso selection ([`Scene::select`](crate::Scene::select) with a
//! [`Region`] and a [`SelectMode`]), and snapping to the vertex, edge or
//! face nearest the cursor ([`Scene::snap`](crate::Scene::snap)), and
//! picking line segments and points within a pixel tolerance
//! ([`Scene::pick_lines`](crate::Scene::pick_lines),
//! [`Scene::pick_primitive`](crate::Scene::pick_primitive)). Region
//! selection (`Touching`, `Enclosed`) and snapping take line segments and
//! points as they take triangles; `Visible` is triangles only, by the ID
//! buffer's definition: a ray through a pixel centre never hits a line or
//! a point first, for they have no area.
//!
//! Pixels as [`Camera::ray_through_pixel`](crate::Camera::ray_through_pixel)
//! takes them: `(0, 0)` is the top-left corner of the top-left pixel, `y`
//! grows downward, pixel centres are at `+0.5`. Projections are computed
//! in f64 from the model-space vertices (`view_from_world ·
//! world_from_local` composed first), for every projection a [`Camera`]
//! holds, perspective or orthographic, and clipped at a near plane
//! ([`SelectSettings::near`]) so that geometry crossing it selects by the
//! part in front.
//!
//! How the BVHs are used: a region's bounding rectangle is five half-spaces
//! (four through the rectangle's edges, the near plane) in world space for
//! the top-level boxes and instance spheres, and in each instance's model
//! space for its BVH boxes; a box outside one of them is skipped. What is
//! left is tested exactly, triangle by triangle, against the region (a
//! rectangle, or a lasso polygon under the even-odd rule); instances under
//! a top-level box that projects inside the region are taken whole.
//! `Visible` casts, for each instance in the region's frustum not yet
//! found, the pixel rays inside the projection of its world sphere's cube,
//! until one hits it first (every ray's first hit counts, and no pixel is
//! cast twice): about one ray per instance seen, not one per pixel.
//!
//! ```
//! use raypick::glam::{Vec2, Vec3};
//! use raypick::select::{Region, SelectCycle, SelectMode, SelectSettings, Snap, SnapSettings};
//! use raypick::{default_scene, Camera, Projection, RayCastSettings};
//!
//! let scene = default_scene();
//! let camera = Camera::look_at(Vec3::new(0.0, 2.0, 12.0), Vec3::new(0.0, 0.7, 0.0), Vec3::Y,
//!     Projection::Perspective { fov_y: 0.8 })?;
//! // Cycling: the same click twice steps to the next instance under it.
//! let mut cycle = SelectCycle::default();
//! let first = cycle.click(&scene, &camera, 400.5, 300.5, 800, 600, &RayCastSettings::default());
//! assert_eq!(first.map(|h| h.instance.0), Some(1));
//! // A marquee over the whole image touches every teapot.
//! let all = Region::rect(Vec2::ZERO, Vec2::new(800.0, 600.0))?;
//! assert_eq!(scene.select(&camera, 800, 600, &all, &SelectSettings::default()).len(), 3);
//! let visible = SelectSettings::default().with_mode(SelectMode::Visible);
//! assert_eq!(scene.select(&camera, 800, 600, &all, &visible).len(), 3);
//! // Snap to the visible vertex nearest the cursor within 8 pixels.
//! let snap = scene.snap(&camera, 400.5, 300.5, 800, 600, &SnapSettings::default().with_to(Snap::Vertex));
//! assert!(snap.is_some_and(|s| s.pixel_distance <= 8.0));
//! # Ok::<(), Box<dyn std::error::Error>>(())
//! ```

mod cycle;
mod ids;
mod line_region;
mod lines;
mod polygon;
mod region;
mod snap;
mod view;
mod visible;

#[cfg(doc)]
use crate::Camera;

pub use cycle::{distinct_hits, SelectCycle};
pub use lines::{LineHit, LinePick, PointHit, PrimitiveHit};
pub use region::{Region, RegionError, SelectMode, SelectSettings, DEFAULT_NEAR};
pub use snap::{Feature, Occlusion, Snap, SnapHit, SnapPrimitive, SnapSettings};
