//! Snapping and tolerance picking: the vertex, edge or face nearest the
//! cursor within a radius in pixels, visible by default; line segments
//! snap as edges, their ends and points as vertices.

use std::ops::ControlFlow;

use glam::{DVec2, DVec3, Vec3, Vec3A};

use super::polygon;
use super::region::SelectSettings;
use super::view::{clip_project, clip_segment, View};
use crate::camera::Camera;
use crate::idbuffer::Corner;
use crate::model::Wire;
use crate::query::{Backfaces, InstanceScope, Ray, RayCastSettings};
use crate::scene::{InstanceId, Scene};

/// What to snap to.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash)]
pub enum Snap {
    /// A mesh vertex of a triangle, an end of a line segment or a point:
    /// its projection nearest the cursor.
    #[default]
    Vertex,
    /// A triangle edge or a line segment: the nearest point of its
    /// projection (clipped at the near plane).
    Edge,
    /// A triangle: 0 pixels under the cursor, else the nearest point of its
    /// projection.
    Face,
}

/// Whether a feature hidden behind other geometry may be returned.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash)]
pub enum Occlusion {
    /// Only features the camera sees: the ray from the camera to the
    /// feature's point meets nothing before it (what snapping in a
    /// modelling tool wants).
    #[default]
    Visible,
    /// Through everything.
    Through,
}

/// The feature a snap found, in the mesh's own indices.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub enum Feature {
    /// Vertex index.
    Vertex(u32),
    /// The two vertex indices of the edge, smaller first.
    Edge([u32; 2]),
    /// Triangle index.
    Face(u32),
}

/// What a snapped feature belongs to: the mesh's triangles, one of its
/// line segments, or one of its points. A vertex shared by a triangle and
/// a segment (or an edge that is also a segment) is reported as the
/// triangles'.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash, PartialOrd, Ord)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub enum SnapPrimitive {
    /// A vertex, edge or face of the mesh's triangles.
    #[default]
    Triangles,
    /// Segment index in the mesh's [`lines`](crate::Mesh::lines): the
    /// feature is one of its ends ([`Feature::Vertex`]) or the segment
    /// itself ([`Feature::Edge`], its two vertex indices).
    Line(u32),
    /// Index in the mesh's [`points`](crate::Mesh::points): the feature is
    /// its [`Feature::Vertex`].
    Point(u32),
}

/// A snap: the instance, the feature, the exact world point and its
/// distance from the cursor in pixels.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SnapHit {
    /// The instance.
    pub instance: InstanceId,
    /// The vertex, edge or face.
    pub feature: Feature,
    /// Whether the feature is of the triangles, a line segment or a point.
    pub primitive: SnapPrimitive,
    /// World-space point: the vertex; on an edge, its point closest to the
    /// cursor's ray; on a face, the point under the cursor, or under the
    /// nearest point of its projection. Computed in f64 from the model-space
    /// vertices.
    pub point: Vec3,
    /// Distance in pixels from the cursor to the feature's projection.
    pub pixel_distance: f32,
}

/// Settings of a snap. `Default`: vertices, 8 pixels, visible only, and
/// [`SelectSettings::default`]'s near plane, mask and filter.
#[derive(Clone, Copy, Debug)]
pub struct SnapSettings<'a> {
    /// What to snap to.
    pub to: Snap,
    /// Largest distance from the cursor, pixels (inclusive).
    pub radius: f32,
    /// Visible features only, or through everything.
    pub occlusion: Occlusion,
    /// Near plane, mask and filter (the mode is not used).
    pub select: SelectSettings<'a>,
}

impl Default for SnapSettings<'_> {
    fn default() -> Self {
        Self {
            to: Snap::Vertex,
            radius: 8.0,
            occlusion: Occlusion::Visible,
            select: SelectSettings::default(),
        }
    }
}

impl<'a> SnapSettings<'a> {
    /// With a feature kind.
    pub fn with_to(self, to: Snap) -> Self {
        Self { to, ..self }
    }
    /// With a radius in pixels.
    pub fn with_radius(self, radius: f32) -> Self {
        Self { radius, ..self }
    }
    /// With an occlusion policy.
    pub fn with_occlusion(self, occlusion: Occlusion) -> Self {
        Self { occlusion, ..self }
    }
    /// With the near plane, mask and filter of `select`.
    pub fn with_select(self, select: SelectSettings<'a>) -> Self {
        Self { select, ..self }
    }

    /// What a search around pixel `(x, y)` starts from: the view, the
    /// cursor and the radius in f64; `None` when the radius or the cursor
    /// is not finite (or the radius negative), or the camera gives no view.
    #[allow(clippy::too_many_arguments)]
    pub(crate) fn search<'s>(
        &self,
        scene: &'s Scene,
        camera: &Camera,
        x: f32,
        y: f32,
        width: u32,
        height: u32,
    ) -> Option<(View<'s>, DVec2, f64)>
    where
        'a: 's,
    {
        let radius = self.radius as f64;
        let cursor = DVec2::new(x as f64, y as f64);
        if !(radius >= 0.0 && radius.is_finite() && cursor.is_finite()) {
            return None;
        }
        let view = self.select.view(scene, camera, width, height)?;
        Some((view, cursor, radius))
    }

    /// Whether a candidate at world point `p` may be returned: through
    /// everything, or seen by the camera ([`Scene::sees`]).
    pub(crate) fn admits(&self, scene: &Scene, view: &View, p: DVec3) -> bool {
        self.occlusion == Occlusion::Through || scene.sees(view, p, &self.select)
    }
}

/// A feature within the radius, before the occlusion test.
#[derive(Clone, Copy, Debug)]
struct Candidate {
    distance: f64,
    instance: u32,
    feature: Feature,
    primitive: SnapPrimitive,
    /// Face: the nearest pixel of its projection; else unused.
    pixel: DVec2,
}

/// How much nearer than the feature's own `t` an occluder must be, as a
/// fraction of that `t`: the occlusion ray ends on the feature's own
/// surface (and the triangles sharing the vertex or edge), rounded to f32.
const OCCLUSION_SLACK: f64 = 1e-4;

impl Scene {
    /// The feature nearest pixel position `(x, y)` of the `width × height`
    /// image of `camera` (pixel centres at `+0.5`, `y` down) within
    /// `settings.radius` pixels: ties by instance id, then feature. The
    /// BVHs are searched with the frustum of the square of that radius
    /// around the cursor (the top level, instance spheres, model boxes);
    /// only the triangles left are projected. With [`Occlusion::Visible`]
    /// the candidates are tried nearest first until one is seen by the
    /// camera. `None` when nothing qualifies or the input is not finite.
    #[allow(clippy::too_many_arguments)]
    pub fn snap(
        &self,
        camera: &Camera,
        x: f32,
        y: f32,
        width: u32,
        height: u32,
        settings: &SnapSettings,
    ) -> Option<SnapHit> {
        let (view, cursor, radius) = settings.search(self, camera, x, y, width, height)?;
        let cursor_ray = view.screen.world_ray(cursor.x, cursor.y)?;
        // Nearest first by rings: every feature within `r` is gathered, so
        // the nearest seen one among them is the nearest seen one overall if
        // any is within `r`; on a dense mesh the first ring of a pixel holds
        // a few dozen triangles instead of the thousands within the radius.
        let mut r = radius.min(1.0);
        loop {
            let found = self.snap_candidates(&view, cursor, r, settings.to);
            let best = found.into_iter().find_map(|c| {
                let point = self.feature_point(&view, &c, &cursor_ray)?;
                settings.admits(self, &view, point).then(|| SnapHit {
                    instance: InstanceId(c.instance),
                    feature: c.feature,
                    primitive: c.primitive,
                    point: point.as_vec3(),
                    pixel_distance: c.distance as f32,
                })
            });
            if best.is_some() || r >= radius {
                return best;
            }
            r = (r * 4.0).min(radius);
        }
    }

    /// Every feature of kind `to` within `radius` pixels of `cursor`,
    /// nearest first (ties by instance, then feature, triangles' before a
    /// segment's or point's), each once.
    fn snap_candidates(&self, view: &View, cursor: DVec2, radius: f64, to: Snap) -> Vec<Candidate> {
        let (lo, hi) = (cursor - radius, cursor + radius);
        let mut found: Vec<Candidate> = Vec::new();
        let _ = view.for_each_instance(
            lo,
            hi,
            None,
            |_| false,
            |inst| {
                let planes = view.planes(&inst, lo, hi);
                let model = &self.models[inst.instance.model.0 as usize];
                let mesh = model.mesh();
                let mut offer = |distance: f64, feature: Feature, primitive, pixel: DVec2| {
                    if distance <= radius {
                        found.push(Candidate {
                            distance,
                            instance: inst.index,
                            feature,
                            primitive,
                            pixel,
                        });
                    }
                };
                let corner = |v: u32| inst.rows().local_corner(mesh.positions()[v as usize]);
                let in_front = |c: &Corner| c.in_front(view.near);
                // An edge's distance and nearest pixel, clipped from the
                // corner of its smaller vertex index to its larger's (`a`,
                // `b` in that order), so that the triangles sharing it and a
                // segment on the same two vertices round alike.
                let edge_distance = |a: &Corner, b: &Corner| {
                    let [(pa, _), (pb, _)] = clip_segment(a, b, view.near)?;
                    let q = polygon::closest_on_segment(cursor, pa, pb);
                    Some((q.distance(cursor), q))
                };
                let _ = view.for_each_triangle(
                    &inst,
                    |b| planes.may_meet_box(b),
                    |t| {
                        let tri = mesh.triangles()[t as usize];
                        let corners = tri.map(corner);
                        let on = SnapPrimitive::Triangles;
                        match to {
                            Snap::Vertex => {
                                for (c, &v) in corners.iter().zip(&tri) {
                                    if in_front(c) {
                                        offer(
                                            c.pixel.distance(cursor),
                                            Feature::Vertex(v),
                                            on,
                                            c.pixel,
                                        );
                                    }
                                }
                            }
                            Snap::Edge => {
                                for i in 0..3 {
                                    let j = (i + 1) % 3;
                                    let (i, j) = if tri[i] < tri[j] { (i, j) } else { (j, i) };
                                    let e = [tri[i], tri[j]];
                                    if let Some((d, q)) = edge_distance(&corners[i], &corners[j]) {
                                        offer(d, Feature::Edge(e), on, q);
                                    }
                                }
                            }
                            Snap::Face => {
                                let (poly, n) = clip_project(corners, view.near);
                                if n > 0 {
                                    let q = polygon::closest_in_convex(cursor, &poly[..n]);
                                    offer(q.distance(cursor), Feature::Face(t), on, q);
                                }
                            }
                        }
                        ControlFlow::Continue(())
                    },
                );
                if to == Snap::Face {
                    return ControlFlow::Continue(());
                }
                // Line segments and points, through the model's BVH over them.
                let _ = model.for_each_wire_where(
                    |b| planes.may_meet_box(b),
                    |wire| {
                        match (to, wire) {
                            (Snap::Vertex, Wire::Line(k)) => {
                                for v in mesh.lines()[k as usize] {
                                    let c = corner(v);
                                    if in_front(&c) {
                                        let d = c.pixel.distance(cursor);
                                        offer(
                                            d,
                                            Feature::Vertex(v),
                                            SnapPrimitive::Line(k),
                                            c.pixel,
                                        );
                                    }
                                }
                            }
                            (Snap::Vertex, Wire::Point(k)) => {
                                let v = mesh.points()[k as usize];
                                let c = corner(v);
                                if in_front(&c) {
                                    let d = c.pixel.distance(cursor);
                                    offer(d, Feature::Vertex(v), SnapPrimitive::Point(k), c.pixel);
                                }
                            }
                            (_, Wire::Line(k)) => {
                                let [a, b] = mesh.lines()[k as usize];
                                let e = [a.min(b), a.max(b)];
                                if let Some((d, q)) = edge_distance(&corner(e[0]), &corner(e[1])) {
                                    offer(d, Feature::Edge(e), SnapPrimitive::Line(k), q);
                                }
                            }
                            (_, Wire::Point(_)) => {}
                        }
                        ControlFlow::Continue(())
                    },
                );
                ControlFlow::Continue(())
            },
        );
        found.sort_by(|a, b| {
            a.distance
                .total_cmp(&b.distance)
                .then((a.instance, a.feature, a.primitive).cmp(&(
                    b.instance,
                    b.feature,
                    b.primitive,
                )))
        });
        found.dedup_by_key(|c| (c.instance, c.feature));
        found
    }

    /// The world point of a candidate (see [`SnapHit::point`]).
    fn feature_point(&self, view: &View, c: &Candidate, cursor: &Ray) -> Option<DVec3> {
        let inst = self.instance(InstanceId(c.instance))?;
        let mesh = self.models[inst.model.0 as usize].mesh();
        let world = |v: u32| View::world_point(inst, mesh.positions()[v as usize]);
        let (o, d) = (cursor.origin.as_dvec3(), cursor.direction.as_dvec3());
        match c.feature {
            Feature::Vertex(v) => Some(world(v)),
            Feature::Edge([a, b]) => Some(closest_on_segment_to_line(world(a), world(b), o, d)),
            Feature::Face(t) => {
                let [a, b, cc] = mesh.triangles()[t as usize].map(world);
                let ray = view.screen.world_ray(c.pixel.x, c.pixel.y)?;
                let (o, d) = (ray.origin.as_dvec3(), ray.direction.as_dvec3());
                let n = (b - a).cross(cc - a);
                let denom = n.dot(d);
                if denom == 0.0 {
                    // Seen edge-on: the nearest corner stands for it.
                    return [a, b, cc]
                        .into_iter()
                        .min_by(|p, q| p.distance(o).total_cmp(&q.distance(o)));
                }
                Some(o + d * (n.dot(a - o) / denom))
            }
        }
        .filter(|p| p.is_finite())
    }

    /// Whether the camera sees world point `p`: the ray from the camera
    /// through it meets nothing nearer than `p` beyond the near plane.
    pub(crate) fn sees(&self, view: &View, p: DVec3, settings: &SelectSettings) -> bool {
        let c = view.screen.world_rows().corner(p);
        let Some(ray) = view.screen.world_ray(c.pixel.x, c.pixel.y) else {
            return false;
        };
        let (o, d) = (Vec3A::from(ray.origin), Vec3A::from(ray.direction));
        let Some(t_min) = view.near_t(o, d) else {
            return false;
        };
        let t = (p - ray.origin.as_dvec3()).dot(ray.direction.as_dvec3());
        let t_max = t * (1.0 - OCCLUSION_SLACK);
        if t_max <= t_min as f64 {
            return true;
        }
        let rays = RayCastSettings {
            t_min,
            t_max: t_max as f32,
            scope: InstanceScope {
                backfaces: Backfaces::default(),
                ..settings.scope
            },
            ..RayCastSettings::default()
        };
        !self.intersects(&ray, &rays)
    }
}

/// The point of segment `ab` closest to the line `o + s·d` (f64).
fn closest_on_segment_to_line(a: DVec3, b: DVec3, o: DVec3, d: DVec3) -> DVec3 {
    a + (b - a) * segment_param_nearest_line(a, b, o, d, 0.0, 1.0)
}

/// The parameter `s` in `[lo, hi]` (a part of `[0, 1]`) of the point
/// `a + s·(b − a)` closest to the line `o + t·d` (f64): the unconstrained
/// minimiser of the distance between the two lines, clamped (the distance
/// is convex in `s`, so the clamp is the constrained minimum). `lo` for a
/// zero-length segment or one parallel to the line.
pub(crate) fn segment_param_nearest_line(
    a: DVec3,
    b: DVec3,
    o: DVec3,
    d: DVec3,
    lo: f64,
    hi: f64,
) -> f64 {
    let u = b - a;
    let w = a - o;
    let (uu, ud, dd) = (u.dot(u), u.dot(d), d.dot(d));
    let (uw, dw) = (u.dot(w), d.dot(w));
    let denom = uu * dd - ud * ud;
    if denom > 0.0 && uu > 0.0 {
        ((ud * dw - dd * uw) / denom).clamp(lo, hi)
    } else {
        lo
    }
}
