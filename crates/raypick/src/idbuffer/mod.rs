//! Picking by ID buffer: the scene drawn on the CPU into a buffer of ids,
//! the third way to pick beside rays in view space and in model space. It
//! is what editors do on the GPU (an off-screen pass of flat object ids,
//! read back under the mouse), and what Hanrahan and Haeberli's WYSIWYG
//! painting picked with ("Direct WYSIWYG Painting and Texturing on 3D
//! Shapes", SIGGRAPH 1990).
//!
//! - [`Scene::render_ids`](crate::Scene::render_ids) draws a whole `W × H` frame ([`IdBuffer`]: per
//!   pixel the instance and triangle, and optionally the barycentrics), for
//!   hover maps and for "what is visible in this rectangle";
//!   [`Scene::render_ids_in`](crate::Scene::render_ids_in) draws only a scissor [`Rect`] of it.
//! - [`Scene::pick_id`](crate::Scene::pick_id) is the 1×1 pass of one pick: only the triangles
//!   whose screen bounds can cover the sample are drawn, found through the
//!   top-level and model BVHs along the sample's ray.
//! - [`PixelHit::ray_hit`] turns a pixel with barycentrics into the
//!   [`RayHit`](crate::RayHit) a ray pick gives, and
//!   [`Scene::complete_hit`](crate::Scene::complete_hit) into the full [`Hit`](crate::Hit).
//! - [`color`] is the colour-index method with 8-bit colours: each
//!   object a spaced 8-bit RGB(A) colour, read back with a tolerance, with
//!   the interpolation at edges of a multisampled read.
//!
//! Triangles only: a mesh's line segments and points are not drawn. They
//! have no area, so the triangle a ray through a pixel centre hits first
//! is the whole of the definition (the one `SelectMode::Visible` shares);
//! lines drawn a pixel wide would be a second, tolerance-based answer that
//! [`Scene::pick_lines`](crate::Scene::pick_lines) gives exactly.
//!
//! ```
//! use raypick::glam::Vec3;
//! use raypick::idbuffer::{IdBufferSettings, Rect};
//! use raypick::{default_scene, Camera, Projection};
//!
//! let scene = default_scene();
//! let camera = Camera::look_at(Vec3::new(0.0, 2.0, 12.0), Vec3::new(0.0, 0.7, 0.0), Vec3::Y,
//!     Projection::Perspective { fov_y: 0.8 })?;
//! let settings = IdBufferSettings::default();
//! // One pick: the 1×1 pass at the mouse, completed to the ray pick's hit.
//! let pixel = scene.pick_id(&camera, 400.5, 300.5, 800, 600, &settings).expect("a teapot");
//! let ray = camera.ray_through_pixel(400.5, 300.5, 800, 600);
//! let hit = pixel.ray_hit(&scene, &ray).and_then(|r| scene.complete_hit(&r)).expect("live");
//! assert_eq!((hit.instance, hit.triangle), (pixel.instance, pixel.triangle));
//! // A hover map, and the instances visible in a rectangle of it.
//! let frame = scene.render_ids(&camera, 800, 600, &settings);
//! assert_eq!(frame.get(400, 300), Some(pixel));
//! assert!(frame.instances_in(Rect::new(300, 200, 500, 400)).contains(&pixel.instance));
//! # Ok::<(), raypick::CameraError>(())
//! ```
//!
//! # Conventions
//!
//! Pixels as [`Camera::ray_through_pixel`](crate::Camera::ray_through_pixel)
//! takes them: `(0, 0)` is the top-left corner of the top-left pixel, `y`
//! grows downward, and pixel `(i, j)` is sampled at its centre
//! `(i + 0.5, j + 0.5)`. A pixel shows the triangle that the line through
//! its centre meets first in front of the near plane, the answer a ray
//! pick gives up to rounding:
//! - the depth test compares the covered points' depth along that line in
//!   f64; equal depths go to the smaller (instance, triangle), as equal `t`
//!   do for rays;
//! - edge functions are evaluated in f64 from vertices projected in f64
//!   (`view_from_world · world_from_local` composed first, so large
//!   translations cancel before anything is rounded), perspective-correct,
//!   and a sample exactly on an edge or vertex shared by several triangles
//!   is drawn by exactly one of them (the top-left rule);
//! - the near plane is a view depth ([`IdBufferSettings::near`]), tested
//!   per sample: triangles crossing it, or the eye plane, are drawn where
//!   their part in front covers a sample;
//! - the camera's projection is used through its `x`, `y` and `w` rows
//!   only, never clip `z`, so every depth convention (OpenGL, DirectX,
//!   reverse-Z, infinite far) draws the same image;
//! - [`Backfaces::Cull`](crate::Backfaces::Cull) drops triangles whose world winding faces away,
//!   as for rays.
//!
//! Where an ID buffer and a ray pick differ, the pixel's centre lies within
//! rounding distance of an edge (or of a line where two surfaces cross):
//! the ray is rounded to f32 and tested in f32 in model space, the
//! rasteriser works in f64 in screen space.

mod buffer;
pub mod color;
mod pass;
mod pick;
mod raster;
mod screen;

#[cfg(test)]
mod tests;

pub use buffer::{IdBuffer, PixelHit};
pub(crate) use screen::{Corner, Rows, Screen};

use crate::query::{InstanceScope, Scoped};

/// A rectangle of pixels `x0..x1 × y0..y1` (half-open): pixel `(x, y)`
/// with centre `(x + 0.5, y + 0.5)` is in it when `x0 ≤ x < x1` and
/// `y0 ≤ y < y1`.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash)]
pub struct Rect {
    /// First column.
    pub x0: u32,
    /// First row.
    pub y0: u32,
    /// One past the last column.
    pub x1: u32,
    /// One past the last row.
    pub y1: u32,
}

impl Rect {
    /// `x0..x1 × y0..y1`.
    pub fn new(x0: u32, y0: u32, x1: u32, y1: u32) -> Self {
        Self { x0, y0, x1, y1 }
    }

    /// A whole `width × height` image.
    pub fn full(width: u32, height: u32) -> Self {
        Self::new(0, 0, width, height)
    }

    /// The one pixel `(x, y)`.
    pub fn pixel(x: u32, y: u32) -> Self {
        Self::new(x, y, x.saturating_add(1), y.saturating_add(1))
    }

    /// Columns.
    pub fn width(&self) -> u32 {
        self.x1.saturating_sub(self.x0)
    }

    /// Rows.
    pub fn height(&self) -> u32 {
        self.y1.saturating_sub(self.y0)
    }

    /// No pixel.
    pub fn is_empty(&self) -> bool {
        self.width() == 0 || self.height() == 0
    }

    /// Whether pixel `(x, y)` is in it.
    pub fn contains(&self, x: u32, y: u32) -> bool {
        (self.x0..self.x1).contains(&x) && (self.y0..self.y1).contains(&y)
    }

    /// The pixels in both (empty when they do not meet).
    pub fn intersect(&self, other: &Rect) -> Rect {
        let r = Rect::new(
            self.x0.max(other.x0),
            self.y0.max(other.y0),
            self.x1.min(other.x1),
            self.y1.min(other.y1),
        );
        if r.is_empty() {
            Rect::default()
        } else {
            r
        }
    }
}

/// Settings of an ID-buffer pass. `Default`: near plane at the eye,
/// [`InstanceScope::default`] (both faces, every mask bit, no filter),
/// barycentrics kept; faces, mask and filter are set with the builders of
/// [`Scoped`].
#[derive(Clone, Copy, Debug)]
pub struct IdBufferSettings<'a> {
    /// View depth of the near plane, world units in front of the eye
    /// (perspective) or of the camera plane (orthographic, where rays
    /// start): nearer points are not drawn. 0 draws everything in front;
    /// negative or NaN counts as 0.
    pub near: f32,
    /// Faces, mask and instance filter, as for rays: the pass draws what a
    /// ray cast of the same scope would hit.
    pub scope: InstanceScope<'a>,
    /// Keep each pixel's barycentrics (8 bytes a pixel), so that a pixel
    /// can be completed to a [`Hit`](crate::Hit) with its exact point.
    pub barycentrics: bool,
}

impl Default for IdBufferSettings<'_> {
    fn default() -> Self {
        Self {
            near: 0.0,
            scope: InstanceScope::default(),
            barycentrics: true,
        }
    }
}

impl<'a> Scoped<'a> for IdBufferSettings<'a> {
    fn scope_mut(&mut self) -> &mut InstanceScope<'a> {
        &mut self.scope
    }
}

impl<'a> IdBufferSettings<'a> {
    /// With a near plane.
    pub fn with_near(self, near: f32) -> Self {
        Self { near, ..self }
    }
    /// With or without the barycentric buffer.
    pub fn with_barycentrics(self, barycentrics: bool) -> Self {
        Self {
            barycentrics,
            ..self
        }
    }

    /// The near plane as the rasteriser tests it (never negative or NaN).
    fn near_plane(&self) -> f64 {
        if self.near > 0.0 {
            self.near as f64
        } else {
            0.0
        }
    }
}
