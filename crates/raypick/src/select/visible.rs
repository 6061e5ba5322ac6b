//! `Visible` selection at pixel resolution: the instances (or the
//! triangles of one instance) that the ray through some pixel centre
//! inside the region hits first, found instance by instance.
//!
//! A ray through a pixel centre can hit an instance only inside the
//! instance's world sphere (rays are culled by it), so the pixel centre
//! lies in the projection of the cube around the sphere: with every corner
//! in front of the eye, in the rectangle around the projected corners (the
//! cube is convex, and a perspective map keeps a convex set in front of
//! the eye inside the hull of its corners' images).
//! Each candidate instance in the region's frustum (culled by the top-level
//! BVH and the instance spheres) casts the pixel rays of that footprint,
//! nearest its centre first, until one hits it first; every ray's first hit
//! is recorded, whoever it is, and no pixel is cast twice. An instance none
//! of whose footprint's rays hit it first is hidden there (or falls
//! between pixel centres): its footprint was cast in full, so the answer is
//! what one ray per pixel centre gives, at a cost of about one ray per
//! instance seen instead of one per pixel.

use std::collections::BTreeSet;

use glam::{DVec2, DVec3, Vec3A};

use super::ids::IdSet;
use super::region::{Region, SelectSettings};
use super::view::View;
use crate::camera::Camera;
use crate::idbuffer::Rows;
use crate::query::RayCastSettings;
use crate::scene::{Instance, InstanceId};

/// How far (pixels) a footprint is grown beyond its projected corners: the
/// rays are rounded to f32 and tested in f32, the footprint is computed in
/// f64, and a hit within rounding of the box's edge must be inside it.
const SLACK: f64 = 1.0 / 64.0;

/// The near plane of the candidate cull, relative to the rays' near plane:
/// a little nearer, for the same reason.
const NEAR_SLACK: f64 = 1.0 - 1.0 / (1u64 << 20) as f64;

/// A pixel not cast yet, in [`Pixels::first`].
const UNCAST: u32 = u32::MAX;
/// A pixel whose ray hits nothing, in [`Pixels::first`].
const MISS: u32 = u32::MAX - 1;

/// The pixel rays of the region's bounding rectangle, cast on demand and
/// remembered.
struct Pixels<'a, 'v> {
    view: &'a View<'v>,
    camera: &'a Camera,
    size: (u32, u32),
    region: &'a Region,
    rays: RayCastSettings<'a>,
    /// The pixel columns and rows `x0..x1 × y0..y1` whose centres lie in
    /// the region's bounding rectangle and the image.
    x0: u32,
    x1: u32,
    y0: u32,
    y1: u32,
    /// Per pixel, row-major: the instance its ray hits first, [`MISS`], or
    /// [`UNCAST`].
    first: Vec<u32>,
    /// Per pixel, for the triangles of one instance: the triangle hit.
    triangle: Vec<u32>,
    /// The rows of world-space points.
    world: Rows,
}

impl Pixels<'_, '_> {
    /// The first hit (instance, triangle) of the ray through the centre of
    /// pixel `(x, y)` (in the rectangle), cast on first use; `None` when
    /// the centre is outside the region or the ray hits nothing.
    fn first_hit(&mut self, x: u32, y: u32) -> Option<(u32, u32)> {
        let k = ((y - self.y0) * (self.x1 - self.x0) + (x - self.x0)) as usize;
        if self.first[k] == UNCAST {
            (self.first[k], self.triangle[k]) = self.cast(x, y).unwrap_or((MISS, 0));
        }
        (self.first[k] != MISS).then_some((self.first[k], self.triangle[k]))
    }

    fn cast(&self, x: u32, y: u32) -> Option<(u32, u32)> {
        let centre = DVec2::new(x as f64 + 0.5, y as f64 + 0.5);
        if !self.region.contains_f64(centre) {
            return None;
        }
        let (w, h) = self.size;
        let ray = self
            .camera
            .ray_through_pixel(x as f32 + 0.5, y as f32 + 0.5, w, h);
        let t_min = self
            .view
            .near_t(Vec3A::from(ray.origin), Vec3A::from(ray.direction))?;
        let hit = self
            .view
            .scene
            .cast_ray_bare(&ray, &self.rays.with_t_min(t_min))?;
        Some((hit.instance.0, hit.triangle))
    }

    /// The pixels `(x0..x1, y0..y1)` of the rectangle whose centres lie in
    /// the footprint of the cube around `inst`'s world sphere (which holds
    /// every point a ray can hit it at: rays are culled by it), and the one
    /// nearest the sphere's centre.
    fn footprint(&self, inst: &Instance) -> Option<([u32; 4], (u32, u32))> {
        let (c, r) = (
            inst.world_sphere.center.as_dvec3(),
            inst.world_sphere.radius as f64,
        );
        let (mut lo, mut hi) = (DVec2::INFINITY, DVec2::NEG_INFINITY);
        let mut behind = false;
        for k in 0..8 {
            let pick = |bit: usize| if k & bit == 0 { -r } else { r };
            let corner = self.world.corner(c + DVec3::new(pick(1), pick(2), pick(4)));
            if !in_front(corner.h.z) {
                behind = true;
                break;
            }
            lo = lo.min(corner.pixel);
            hi = hi.max(corner.pixel);
        }
        let (fx, fy) = if behind {
            // A cube reaching behind the eye projects anywhere.
            ((self.x0, self.x1), (self.y0, self.y1))
        } else {
            let (lo, hi) = (lo - SLACK, hi + SLACK);
            let clamp = |(a, b): (u32, u32), (lo, hi): (u32, u32)| (a.max(lo), b.min(hi));
            (
                clamp(centres_in(lo.x, hi.x, u32::MAX), (self.x0, self.x1)),
                clamp(centres_in(lo.y, hi.y, u32::MAX), (self.y0, self.y1)),
            )
        };
        if fx.0 >= fx.1 || fy.0 >= fy.1 {
            return None;
        }
        let centre = self.world.corner(c);
        let mid = if behind || !in_front(centre.h.z) {
            ((fx.0 + fx.1) / 2, (fy.0 + fy.1) / 2)
        } else {
            let at =
                |p: f64, (a, b): (u32, u32)| ((p - 0.5).round().max(a as f64) as u32).min(b - 1);
            (at(centre.pixel.x, fx), at(centre.pixel.y, fy))
        };
        Some(([fx.0, fx.1, fy.0, fy.1], mid))
    }
}

/// Whether a homogeneous `w` is in front of the eye (not NaN).
fn in_front(w: f64) -> bool {
    w > 0.0
}

/// The pixel rows or columns `first..last` whose centres `i + 0.5` lie in
/// `[lo, hi]`, clamped to `0..size`.
fn centres_in(lo: f64, hi: f64, size: u32) -> (u32, u32) {
    let first = (lo - 0.5).ceil().max(0.0);
    let last = ((hi - 0.5).floor() + 1.0).min(size as f64);
    if first.is_nan() || last.is_nan() || first >= last {
        return (0, 0);
    }
    (first as u32, last as u32)
}

/// The instance ids (`only` = `None`) or the triangles of instance `only`
/// that [`crate::select::SelectMode::Visible`] selects.
pub(super) fn visible(
    view: &View,
    camera: &Camera,
    width: u32,
    height: u32,
    region: &Region,
    settings: &SelectSettings,
    only: Option<InstanceId>,
) -> BTreeSet<u32> {
    let (lo, hi) = region.lo_hi();
    let (x0, x1) = centres_in(lo.x, hi.x, width);
    let (y0, y1) = centres_in(lo.y, hi.y, height);
    let mut out = BTreeSet::new();
    if x0 >= x1 || y0 >= y1 {
        return out;
    }
    let rays = RayCastSettings {
        scope: settings.scope,
        ..RayCastSettings::default()
    };
    let n = ((x1 - x0) * (y1 - y0)) as usize;
    let mut pixels = Pixels {
        view,
        camera,
        size: (width, height),
        region,
        rays,
        x0,
        x1,
        y0,
        y1,
        first: vec![UNCAST; n],
        triangle: vec![0; n],
        world: view.screen.world_rows(),
    };
    let proof = View {
        scene: view.scene,
        screen: view.screen,
        near: view.near * NEAR_SLACK,
        accept: view.accept,
    };
    let mut found = IdSet::new(view.scene.instances.len());
    // The pixel rectangle's frustum: what a ray of it can reach.
    let (flo, fhi) = (
        DVec2::new(x0 as f64 + 0.5, y0 as f64 + 0.5) - SLACK,
        DVec2::new(x1 as f64 - 0.5, y1 as f64 - 0.5) + SLACK,
    );
    let skip = |i: u32| only.is_some_and(|id| id.0 != i);
    let _ = proof.for_each_instance(flo, fhi, None, skip, |inst| {
        if found.contains(inst.index) {
            return std::ops::ControlFlow::Continue(());
        }
        let Some(([fx0, fx1, fy0, fy1], (mx, my))) = pixels.footprint(inst.instance) else {
            return std::ops::ControlFlow::Continue(());
        };
        let centre = std::iter::once((mx, my));
        let rest = (fy0..fy1).flat_map(|y| (fx0..fx1).map(move |x| (x, y)));
        for (x, y) in centre.chain(rest) {
            let Some((i, t)) = pixels.first_hit(x, y) else {
                continue;
            };
            found.insert(i);
            if only.is_some() {
                // The triangles of one instance: its whole footprint.
                if i == inst.index {
                    out.insert(t);
                }
            } else if i == inst.index {
                break;
            }
        }
        std::ops::ControlFlow::Continue(())
    });
    if only.is_none() {
        out.extend(found.iter());
    }
    out
}
