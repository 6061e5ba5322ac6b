//! Marquee and lasso selection: the [`Region`] type, its modes and
//! settings, and the `Touching` and `Enclosed` queries (exact triangle
//! tests against the region, culled by the top-level and model BVHs).

use std::cell::Cell;
use std::collections::BTreeSet;
use std::ops::ControlFlow;

use glam::{DVec2, Vec2};
use thiserror::Error;

use super::ids::IdSet;
use super::line_region;
use super::polygon;
use super::view::{clip_project, InstanceView, Met, Planes, View};
use crate::camera::Camera;
use crate::model::Model;
use crate::query::{InstanceScope, Scoped};
use crate::scene::{Instance, InstanceId, Scene};

/// A closed region of an image, in pixel coordinates as
/// [`Camera::ray_through_pixel`] takes them (`(0, 0)` the top-left corner
/// of the top-left pixel, `y` down, pixel centres at `+0.5`): a marquee
/// rectangle or a lasso polygon. Its boundary belongs to it. It is not
/// clipped to the image: `Touching` and `Enclosed` test the region's
/// frustum wherever it lies, `Visible` samples the image's pixels in it.
#[derive(Clone, Debug, PartialEq)]
pub struct Region {
    /// The polygon (a rectangle's four corners), pixels.
    points: Vec<DVec2>,
    /// Its bounding rectangle.
    lo: DVec2,
    hi: DVec2,
    /// Whether it is an axis-aligned rectangle.
    rect: bool,
}

/// Why a region could not be made.
#[derive(Debug, Error, Clone, PartialEq)]
#[non_exhaustive]
pub enum RegionError {
    /// A coordinate is NaN or infinite.
    #[error("region coordinates must be finite")]
    NonFinite,
    /// A lasso with no points.
    #[error("a lasso needs at least one point")]
    Empty,
}

impl Region {
    /// The rectangle with opposite corners `a` and `b` (any two; a zero
    /// width or height gives a segment or a point, which still selects
    /// what it touches).
    pub fn rect(a: Vec2, b: Vec2) -> Result<Self, RegionError> {
        if !(a.is_finite() && b.is_finite()) {
            return Err(RegionError::NonFinite);
        }
        let (lo, hi) = (a.min(b).as_dvec2(), a.max(b).as_dvec2());
        Ok(Self {
            points: vec![lo, DVec2::new(hi.x, lo.y), hi, DVec2::new(lo.x, hi.y)],
            lo,
            hi,
            rect: true,
        })
    }

    /// The closed polygon through `points` in order, back to the first:
    /// concave and self-intersecting lassos are allowed (even-odd rule: a
    /// part the outline winds around twice is outside).
    pub fn lasso(points: &[Vec2]) -> Result<Self, RegionError> {
        if points.is_empty() {
            return Err(RegionError::Empty);
        }
        if !points.iter().all(|p| p.is_finite()) {
            return Err(RegionError::NonFinite);
        }
        let points: Vec<DVec2> = points.iter().map(|p| p.as_dvec2()).collect();
        let lo = points.iter().fold(DVec2::INFINITY, |a, &p| a.min(p));
        let hi = points.iter().fold(DVec2::NEG_INFINITY, |a, &p| a.max(p));
        Ok(Self {
            points,
            lo,
            hi,
            rect: false,
        })
    }

    /// The bounding rectangle `(min, max)`, pixels.
    pub fn bounds(&self) -> (Vec2, Vec2) {
        (self.lo.as_vec2(), self.hi.as_vec2())
    }

    /// Whether pixel position `p` is in the region (boundary included).
    pub fn contains(&self, p: Vec2) -> bool {
        self.contains_f64(p.as_dvec2())
    }

    pub(crate) fn contains_f64(&self, p: DVec2) -> bool {
        if self.rect {
            p.cmpge(self.lo).all() && p.cmple(self.hi).all()
        } else {
            polygon::in_polygon(p, &self.points)
        }
    }

    pub(crate) fn lo_hi(&self) -> (DVec2, DVec2) {
        (self.lo, self.hi)
    }

    /// Whether the rectangle `lo..hi` lies inside the region.
    pub(crate) fn holds_rect(&self, lo: DVec2, hi: DVec2) -> bool {
        if self.rect {
            return lo.cmpge(self.lo).all() && hi.cmple(self.hi).all();
        }
        if lo.x == hi.x || lo.y == hi.y {
            // A rectangle of no area is a segment (or a point), which the
            // polygon test would take inside when it spans a notch's
            // opening along the boundary.
            return polygon::segment_inside(&self.points, lo, hi);
        }
        let corners = [lo, DVec2::new(hi.x, lo.y), hi, DVec2::new(lo.x, hi.y)];
        polygon::contains(&self.points, &corners)
    }

    /// Whether the clipped, projected triangle `poly` (or segment `[a, b]`,
    /// or point `[p]`) meets the region.
    pub(crate) fn meets(&self, poly: &[DVec2]) -> bool {
        if poly.is_empty() {
            return false;
        }
        if self.rect {
            // Quick rejection on the bounding boxes before the exact test.
            let lo = poly.iter().fold(DVec2::INFINITY, |a, &p| a.min(p));
            let hi = poly.iter().fold(DVec2::NEG_INFINITY, |a, &p| a.max(p));
            if lo.cmpgt(self.hi).any() || hi.cmplt(self.lo).any() {
                return false;
            }
            if lo.cmpge(self.lo).all() && hi.cmple(self.hi).all() {
                return true;
            }
        }
        polygon::overlaps(poly, &self.points)
    }

    /// Whether the clipped, projected triangle `poly` (or segment `[a, b]`,
    /// or point `[p]`) lies inside the region.
    pub(crate) fn holds(&self, poly: &[DVec2]) -> bool {
        if self.rect {
            return poly
                .iter()
                .all(|p| p.cmpge(self.lo).all() && p.cmple(self.hi).all());
        }
        match *poly {
            [a, b] => polygon::segment_inside(&self.points, a, b),
            _ => polygon::contains(&self.points, poly),
        }
    }
}

/// Which instances a region selects.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash)]
pub enum SelectMode {
    /// Some part of the instance's surface, line segments or points in
    /// front of the near plane projects into the region (exact, per
    /// triangle and segment: not its vertices alone, not its box). Hidden
    /// parts count.
    #[default]
    Touching,
    /// Every triangle's, segment's and point's part in front of the near
    /// plane projects inside the region, and some has such a part (parts
    /// behind the near plane are not seen, so they neither count nor
    /// disqualify). Hidden parts count.
    Enclosed,
    /// A ray through some image pixel's centre inside the region hits the
    /// instance first (beyond the near plane): what an ID buffer of the same
    /// image shows there, at pixel resolution. Triangles only: segments
    /// and points have no area, so such a ray never hits them (an instance
    /// of lines alone is never `Visible`); they neither select nor hide.
    Visible,
}

impl SelectMode {
    /// The mode's name as the command line spells it.
    pub fn name(self) -> &'static str {
        match self {
            SelectMode::Touching => "touching",
            SelectMode::Enclosed => "enclosed",
            SelectMode::Visible => "visible",
        }
    }
}

/// The view depth of the near plane unless set: a millimetre in metres.
pub const DEFAULT_NEAR: f32 = 1e-3;

/// Settings of a region selection (and of snapping's occlusion rays).
/// `Default`: [`SelectMode::Touching`], near plane at [`DEFAULT_NEAR`],
/// and [`InstanceScope::default`] (both faces, every mask bit, no filter);
/// faces, mask and filter are set with the builders of [`Scoped`].
#[derive(Clone, Copy, Debug)]
pub struct SelectSettings<'a> {
    /// How a region selects.
    pub mode: SelectMode,
    /// View depth of the near plane, world units in front of the eye
    /// (perspective) or of the camera plane (orthographic): nearer geometry
    /// is not seen. Not positive, or not finite: [`DEFAULT_NEAR`] (a
    /// perspective image needs a near plane in front of the eye to be
    /// bounded).
    pub near: f32,
    /// Faces, mask and instance filter. Its backface policy applies to the
    /// rays of [`SelectMode::Visible`] only (the other modes are geometric
    /// and take both faces).
    pub scope: InstanceScope<'a>,
}

impl Default for SelectSettings<'_> {
    fn default() -> Self {
        Self {
            mode: SelectMode::default(),
            near: DEFAULT_NEAR,
            scope: InstanceScope::default(),
        }
    }
}

impl<'a> Scoped<'a> for SelectSettings<'a> {
    fn scope_mut(&mut self) -> &mut InstanceScope<'a> {
        &mut self.scope
    }
}

impl<'a> SelectSettings<'a> {
    /// With a mode.
    pub fn with_mode(self, mode: SelectMode) -> Self {
        Self { mode, ..self }
    }
    /// With a near plane.
    pub fn with_near(self, near: f32) -> Self {
        Self { near, ..self }
    }

    /// The near plane as the queries use it.
    pub(crate) fn near_plane(&self) -> f64 {
        if self.near > 0.0 && self.near.is_finite() {
            self.near as f64
        } else {
            DEFAULT_NEAR as f64
        }
    }

    pub(crate) fn view<'s>(
        &self,
        scene: &'s Scene,
        camera: &Camera,
        width: u32,
        height: u32,
    ) -> Option<View<'s>>
    where
        'a: 's,
    {
        View::new(scene, camera, width, height, self.near_plane(), self.scope)
    }
}

impl Scene {
    /// The instances the region of the `width × height` image of `camera`
    /// selects in `settings.mode`, ids ascending. The top-level BVH and
    /// each instance's sphere and model BVHs (over triangles, and over
    /// segments and points) are culled by the frustum of the region's
    /// bounding rectangle; the triangles and segments left are clipped at
    /// the near plane, projected in f64 and tested exactly against the
    /// region (a point when in front of it). [`SelectMode::Visible`] casts the pixel rays of each
    /// candidate instance's projected bounds until one hits it first (see
    /// [`crate::select`]).
    pub fn select(
        &self,
        camera: &Camera,
        width: u32,
        height: u32,
        region: &Region,
        settings: &SelectSettings,
    ) -> Vec<InstanceId> {
        let Some(view) = settings.view(self, camera, width, height) else {
            return Vec::new();
        };
        match settings.mode {
            SelectMode::Touching => touching_instances(&view, region).ids(),
            SelectMode::Enclosed => enclosed_instances(&view, region).ids(),
            SelectMode::Visible => {
                super::visible::visible(&view, camera, width, height, region, settings, None)
                    .into_iter()
                    .map(InstanceId)
                    .collect()
            }
        }
    }

    /// The mesh triangles of `instance` the region selects in
    /// `settings.mode`, ascending: those touching it, those inside it, or
    /// those a pixel ray inside it hits first. Empty for an instance that
    /// is not live or not accepted by the settings.
    pub fn select_triangles(
        &self,
        camera: &Camera,
        width: u32,
        height: u32,
        region: &Region,
        instance: InstanceId,
        settings: &SelectSettings,
    ) -> Vec<u32> {
        let Some(view) = settings.view(self, camera, width, height) else {
            return Vec::new();
        };
        let mut out = BTreeSet::new();
        if settings.mode == SelectMode::Visible {
            let tris = super::visible::visible(
                &view,
                camera,
                width,
                height,
                region,
                settings,
                Some(instance),
            );
            return tris.into_iter().collect();
        }
        let (lo, hi) = region.lo_hi();
        let _ = view.for_each_instance(
            lo,
            hi,
            None,
            |i| i != instance.0,
            |inst| {
                let planes = view.planes(&inst, lo, hi);
                let keep = |b: &crate::bounds::Aabb| match settings.mode {
                    SelectMode::Touching => planes.may_meet_box(b),
                    _ => true,
                };
                let _ = view.for_each_triangle(&inst, keep, |t| {
                    let (poly, n) = clip_project(
                        view.triangle(&inst, t).map(|p| inst.rows().local_corner(p)),
                        view.near,
                    );
                    let selected = match settings.mode {
                        SelectMode::Touching => region.meets(&poly[..n]),
                        _ => n > 0 && region.holds(&poly[..n]),
                    };
                    if selected {
                        out.insert(t);
                    }
                    ControlFlow::Continue(())
                });
                ControlFlow::Break(())
            },
        );
        out.into_iter().collect()
    }
}

/// Whether some triangle of `inst` touches `region` (the first found
/// ends the walk); `planes`, the frustum of the region's bounds in the
/// instance's model space, culls the BVH.
fn instance_touches(view: &View, inst: &InstanceView, region: &Region, planes: &Planes) -> bool {
    view.for_each_triangle(
        inst,
        |b| planes.may_meet_box(b),
        |t| {
            let corners = view.triangle(inst, t).map(|p| inst.rows().local_corner(p));
            let (poly, n) = clip_project(corners, view.near);
            if region.meets(&poly[..n]) {
                ControlFlow::Break(())
            } else {
                ControlFlow::Continue(())
            }
        },
    )
    .is_break()
}

/// The instances in view whose model is not empty (it has triangles,
/// segments or points) and that lie under a
/// top-level box proven inside the region (taken whole, with no test of
/// their own) or that `selects` takes. The region's rectangle and the near
/// plane cull the top-level boxes; `selects` gets the instance, its model
/// and the region's rectangle test.
fn instances_where(
    view: &View,
    region: &Region,
    mut selects: impl FnMut(&InstanceView<'_>, &Model, &dyn Fn(DVec2, DVec2) -> bool) -> bool,
) -> IdSet {
    let (lo, hi) = region.lo_hi();
    let mut found = IdSet::new(view.scene.instances.len());
    let mut held = IdSet::new(view.scene.instances.len());
    let holds_rect = |a, b| region.holds_rect(a, b);
    let nonempty: Vec<bool> = view
        .scene
        .models
        .iter()
        .map(|m| {
            let mesh = m.mesh();
            !(mesh.triangles().is_empty() && mesh.lines().is_empty() && mesh.points().is_empty())
        })
        .collect();
    let has_content = |inst: &Instance| nonempty[inst.model.0 as usize];
    let _ = view.walk_instances(
        lo,
        hi,
        Some(&holds_rect),
        |_| false,
        |met| {
            match met {
                Met::Held(indices) => indices.iter().for_each(|&i| held.insert(i)),
                Met::Seen(inst) => {
                    let model = &view.scene.models[inst.instance.model.0 as usize];
                    if has_content(inst.instance) && selects(&inst, model, &holds_rect) {
                        found.insert(inst.index);
                    }
                }
            }
            ControlFlow::Continue(())
        },
    );
    // The instances taken whole, read in index order.
    for index in held.iter() {
        if view.accepted(index).is_some_and(has_content) {
            found.insert(index);
        }
    }
    found
}

fn touching_instances(view: &View, region: &Region) -> IdSet {
    let (lo, hi) = region.lo_hi();
    instances_where(view, region, |inst, model, holds_rect| {
        if view.box_inside(inst, &model.aabb(), holds_rect) {
            return true;
        }
        let planes = view.planes(inst, lo, hi);
        instance_touches(view, inst, region, &planes)
            || line_region::wires_touch(view, inst, region, &planes)
    })
}

fn enclosed_instances(view: &View, region: &Region) -> IdSet {
    instances_where(view, region, |inst, model, holds_rect| {
        if view.box_inside(inst, &model.aabb(), holds_rect) {
            return true;
        }
        let (seen, escaped) = triangles_enclosed(view, inst, region, holds_rect);
        if escaped {
            return false;
        }
        let (wires_seen, wires_escaped) =
            line_region::wires_enclosed(view, inst, region, holds_rect);
        (seen || wires_seen) && !wires_escaped
    })
}

/// Of the triangles of `inst`: whether some part of one is in front of
/// the near plane, and whether such a part leaves `region` (`(seen,
/// escaped)`; the walk ends at the first that leaves).
fn triangles_enclosed(
    view: &View,
    inst: &InstanceView,
    region: &Region,
    holds_rect: &dyn Fn(DVec2, DVec2) -> bool,
) -> (bool, bool) {
    let seen = Cell::new(false);
    let escaped = view.for_each_triangle(
        inst,
        view.opens_unless_inside(inst, holds_rect, &seen),
        |t| {
            let corners = view.triangle(inst, t).map(|p| inst.rows().local_corner(p));
            let (poly, n) = clip_project(corners, view.near);
            if n == 0 {
                return ControlFlow::Continue(());
            }
            seen.set(true);
            if region.holds(&poly[..n]) {
                ControlFlow::Continue(())
            } else {
                ControlFlow::Break(())
            }
        },
    );
    (seen.get(), escaped.is_break())
}
