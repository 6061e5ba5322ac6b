//! `Visible` selection at pixel resolution: the instances (or the
//! triangles of one instance) that the ray through some pixel centre
//! inside the region hits first, found by recursive tile subdivision.
//!
//! A tile is skipped once the BVHs prove it adds nothing: every triangle
//! that touches the frustum of its pixel centres (culled by the top-level
//! and model BVHs, tested exactly) belongs to something already found.
//! Every pixel ray's first hit is one of those triangles, so the tile's
//! pixels can only repeat what is known: empty tiles and tiles covered by
//! one found instance cost one culled walk, not one ray per pixel. Tiles
//! that cannot be proven are split, down to a few pixels, whose rays are
//! cast.

use std::collections::{BTreeSet, HashSet};
use std::ops::ControlFlow;

use glam::{DVec2, Vec3A};

use super::region::{instance_touches, Region, SelectSettings};
use super::view::View;
use crate::camera::Camera;
use crate::query::RayCastSettings;
use crate::scene::InstanceId;

/// Tiles of at most this many pixels are cast pixel by pixel.
const LEAF_PIXELS: u32 = 16;

/// The spacing (pixels) of the rays cast before the tiles are tried: one
/// pixel in 16, a sixteenth of the per-pixel cost, finds every instance
/// that covers a 4×4 block.
const SEED_STRIDE: u32 = 4;

/// How far (pixels) a tile's frustum is grown beyond its outermost pixel
/// centres: the rays are rounded to f32 and tested in f32, the proof runs
/// in f64, and a triangle within rounding of the tile's edge must count.
const TILE_SLACK: f64 = 1.0 / 64.0;

/// The near plane of the proofs, relative to the rays' near plane: a little
/// nearer, for the same reason.
const NEAR_SLACK: f64 = 1.0 - 1.0 / (1u64 << 20) as f64;

/// What a first hit is recorded as: an instance (its triangle replaced by
/// `u32::MAX`), or for the one instance whose triangles are asked for, the
/// instance and triangle.
fn key(instance: u32, triangle: u32, only: Option<InstanceId>) -> u64 {
    let triangle = if only == Some(InstanceId(instance)) {
        triangle
    } else {
        u32::MAX
    };
    ((instance as u64) << 32) | triangle as u64
}

struct Search<'a, 'v> {
    view: &'a View<'v>,
    /// The same view with the proofs' near plane.
    proof: View<'v>,
    camera: &'a Camera,
    size: (u32, u32),
    region: &'a Region,
    rays: RayCastSettings<'a>,
    only: Option<InstanceId>,
    found: HashSet<u64>,
}

impl Search<'_, '_> {
    /// Casts the ray through the centre of pixel `(x, y)` when it is in the
    /// region, and records its first hit.
    fn cast(&mut self, x: u32, y: u32) {
        let centre = DVec2::new(x as f64 + 0.5, y as f64 + 0.5);
        if !self.region.contains_f64(centre) {
            return;
        }
        let (w, h) = self.size;
        let ray = self
            .camera
            .ray_through_pixel(x as f32 + 0.5, y as f32 + 0.5, w, h);
        let origin = Vec3A::from(ray.origin);
        let Some(t_min) = self.view.near_t(origin, Vec3A::from(ray.direction)) else {
            return;
        };
        if let Some(hit) = self
            .view
            .scene
            .cast_ray_bare(&ray, &self.rays.with_t_min(t_min))
        {
            self.found
                .insert(key(hit.instance.0, hit.triangle, self.only));
        }
    }

    /// Whether some triangle touching the frustum of the pixel centres of
    /// tile `x0..x1 × y0..y1` is not yet recorded.
    fn unproven(&self, x0: u32, y0: u32, x1: u32, y1: u32) -> bool {
        let lo = DVec2::new(x0 as f64 + 0.5, y0 as f64 + 0.5) - TILE_SLACK;
        let hi = DVec2::new(x1 as f64 - 0.5, y1 as f64 - 0.5) + TILE_SLACK;
        let Ok(tile) = Region::rect(lo.as_vec2(), hi.as_vec2()) else {
            return false;
        };
        let (lo, hi) = tile.lo_hi();
        let found = &self.found;
        let only = self.only;
        let view = &self.proof;
        let instance_found = |i: u32| found.contains(&key(i, u32::MAX, only));
        view.for_each_instance(lo, hi, None, instance_found, |inst| {
            let skip = |t: u32| found.contains(&key(inst.index, t, only));
            match instance_touches(view, &inst, &tile, lo, hi, skip) {
                Some(_) => ControlFlow::Break(()),
                None => ControlFlow::Continue(()),
            }
        })
        .is_break()
    }

    fn tile(&mut self, x0: u32, y0: u32, x1: u32, y1: u32) {
        if x0 >= x1 || y0 >= y1 {
            return;
        }
        let corners = [
            DVec2::new(x0 as f64 + 0.5, y0 as f64 + 0.5),
            DVec2::new(x1 as f64 - 0.5, y0 as f64 + 0.5),
            DVec2::new(x1 as f64 - 0.5, y1 as f64 - 0.5),
            DVec2::new(x0 as f64 + 0.5, y1 as f64 - 0.5),
        ];
        // No pixel centre of the tile in the region.
        if !self.region.meets(&corners) {
            return;
        }
        let (w, h) = (x1 - x0, y1 - y0);
        if w * h <= LEAF_PIXELS {
            if self.unproven(x0, y0, x1, y1) {
                for y in y0..y1 {
                    for x in x0..x1 {
                        self.cast(x, y);
                    }
                }
            }
            return;
        }
        // A ray at the middle first: what it finds may prove the tile.
        let (xm, ym) = (x0 + w / 2, y0 + h / 2);
        self.cast(xm, ym);
        if !self.unproven(x0, y0, x1, y1) {
            return;
        }
        self.tile(x0, y0, xm, ym);
        self.tile(xm, y0, x1, ym);
        self.tile(x0, ym, xm, y1);
        self.tile(xm, ym, x1, y1);
    }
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
    let rays = RayCastSettings {
        backfaces: settings.backfaces,
        mask: settings.mask,
        filter: settings.filter,
        ..RayCastSettings::default()
    };
    let proof = View {
        scene: view.scene,
        screen: view.screen,
        near: view.near * NEAR_SLACK,
        accept: view.accept,
    };
    let mut search = Search {
        view,
        proof,
        camera,
        size: (width, height),
        region,
        rays,
        only,
        found: HashSet::new(),
    };
    // A sparse lattice of rays first, so that most instances in view are
    // known before the first proof is tried (a proof fails on any
    // instance not yet found, hidden ones included).
    for y in (y0 + SEED_STRIDE / 2..y1).step_by(SEED_STRIDE as usize) {
        for x in (x0 + SEED_STRIDE / 2..x1).step_by(SEED_STRIDE as usize) {
            search.cast(x, y);
        }
    }
    search.tile(x0, y0, x1, y1);
    search
        .found
        .into_iter()
        .filter_map(|k| {
            let (instance, triangle) = ((k >> 32) as u32, k as u32);
            match only {
                None => Some(instance),
                Some(id) => (id.0 == instance && triangle != u32::MAX).then_some(triangle),
            }
        })
        .collect()
}
