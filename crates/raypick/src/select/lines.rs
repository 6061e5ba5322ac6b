//! Picking line segments and points within a pixel tolerance, occluded by
//! the triangles in front of them, and the pick that weighs them against
//! the triangle under the cursor.

use std::ops::ControlFlow;

use glam::{DVec2, DVec3, Vec3};

use super::polygon;
use super::snap::{segment_param_nearest_line, SnapSettings};
use super::view::{clip_segment, View};
use crate::camera::Camera;
use crate::hit::Hit;
use crate::model::Wire;
use crate::query::RayCastSettings;
use crate::scene::{InstanceId, Scene};

/// A line segment found by [`Scene::pick_lines`].
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct LineHit {
    /// The instance.
    pub instance: InstanceId,
    /// Index in the mesh's [`lines`](crate::Mesh::lines).
    pub segment: u32,
    /// Parameter of [`LineHit::point`] along the segment `[a, b]`: 0 at
    /// `a`, 1 at `b`.
    pub param: f32,
    /// World-space point of the segment closest to the cursor's ray (within
    /// the part of the segment in front of the near plane), in f64 from the
    /// model-space ends.
    pub point: Vec3,
    /// Distance in pixels from the cursor to the segment's projection
    /// (clipped at the near plane).
    pub pixel_distance: f32,
}

/// A point found by [`Scene::pick_lines`].
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PointHit {
    /// The instance.
    pub instance: InstanceId,
    /// Index in the mesh's [`points`](crate::Mesh::points).
    pub point_index: u32,
    /// World-space point, in f64 from the model-space position.
    pub point: Vec3,
    /// Distance in pixels from the cursor to the point's projection.
    pub pixel_distance: f32,
}

/// What [`Scene::pick_lines`] found.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum LinePick {
    /// A line segment.
    Line(LineHit),
    /// A point.
    Point(PointHit),
}

impl LinePick {
    /// The instance.
    pub fn instance(&self) -> InstanceId {
        match self {
            Self::Line(h) => h.instance,
            Self::Point(h) => h.instance,
        }
    }
    /// The world point.
    pub fn point(&self) -> Vec3 {
        match self {
            Self::Line(h) => h.point,
            Self::Point(h) => h.point,
        }
    }
    /// Distance in pixels from the cursor.
    pub fn pixel_distance(&self) -> f32 {
        match self {
            Self::Line(h) => h.pixel_distance,
            Self::Point(h) => h.pixel_distance,
        }
    }
}

/// What [`Scene::pick_primitive`] found: a triangle under the cursor, or a
/// line segment or point within the tolerance.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum PrimitiveHit {
    /// The triangle the ray through the cursor hits first.
    Triangle(Hit),
    /// A line segment.
    Line(LineHit),
    /// A point.
    Point(PointHit),
}

/// A segment or point within the radius, before the occlusion test.
#[derive(Clone, Copy, Debug)]
struct Candidate {
    distance: f64,
    /// View depth of `point` (the tie-break after the distance).
    depth: f64,
    instance: u32,
    wire: Wire,
    /// World point; for a segment with its parameter.
    point: DVec3,
    param: f64,
}

impl Scene {
    /// The line segment or point nearest pixel position `(x, y)` of the
    /// `width × height` image of `camera` (pixel centres at `+0.5`, `y`
    /// down) within `settings.radius` pixels: nearest in pixels, ties by
    /// view depth, then instance id, then segments before points, then
    /// index. A segment's distance is to its projection clipped at the near
    /// plane; a point counts when in front of it.
    ///
    /// The top level, instance spheres and each model's BVH over its
    /// segments and points are culled by the frustum of the square of that
    /// radius around the cursor; what is left is projected exactly (f64).
    /// With [`Occlusion::Visible`](super::Occlusion::Visible) (the default) the candidates are tried
    /// nearest first until one is seen: the ray from the camera through the
    /// candidate's world point meets no triangle before it (as
    /// [`Scene::snap`] decides). Triangles are not picked here (see
    /// [`Scene::pick_primitive`]). `None` when nothing qualifies or the
    /// input is not finite.
    #[allow(clippy::too_many_arguments)]
    pub fn pick_lines(
        &self,
        camera: &Camera,
        x: f32,
        y: f32,
        width: u32,
        height: u32,
        settings: &SnapSettings,
    ) -> Option<LinePick> {
        let (view, cursor, radius) = settings.search(self, camera, x, y, width, height)?;
        let found = self.line_candidates(&view, cursor, radius)?;
        found.into_iter().find_map(|c| {
            settings.admits(self, &view, c.point).then(|| {
                let (instance, point) = (InstanceId(c.instance), c.point.as_vec3());
                let pixel_distance = c.distance as f32;
                match c.wire {
                    Wire::Line(segment) => LinePick::Line(LineHit {
                        instance,
                        segment,
                        param: c.param as f32,
                        point,
                        pixel_distance,
                    }),
                    Wire::Point(point_index) => LinePick::Point(PointHit {
                        instance,
                        point_index,
                        point,
                        pixel_distance,
                    }),
                }
            })
        })
    }

    /// What is under the cursor when lines and points count: the
    /// [`Scene::pick_lines`] answer if there is one (a segment or point
    /// within the radius and, by default, visible: nothing is in front of
    /// it, so it is drawn over the surface under the cursor, and a line has
    /// no area for a ray to hit), else the triangle the ray through the
    /// pixel hits first with `rays` ([`Scene::cast_ray`]).
    #[allow(clippy::too_many_arguments)]
    pub fn pick_primitive(
        &self,
        camera: &Camera,
        x: f32,
        y: f32,
        width: u32,
        height: u32,
        lines: &SnapSettings,
        rays: &RayCastSettings,
    ) -> Option<PrimitiveHit> {
        match self.pick_lines(camera, x, y, width, height, lines) {
            Some(LinePick::Line(h)) => Some(PrimitiveHit::Line(h)),
            Some(LinePick::Point(h)) => Some(PrimitiveHit::Point(h)),
            None => {
                let ray = camera.ray_through_pixel(x, y, width, height);
                self.cast_ray(&ray, rays).map(PrimitiveHit::Triangle)
            }
        }
    }

    /// Every segment and point within `radius` pixels of `cursor`, in the
    /// order [`Scene::pick_lines`] tries them.
    fn line_candidates(&self, view: &View, cursor: DVec2, radius: f64) -> Option<Vec<Candidate>> {
        let cursor_ray = view.screen.world_ray(cursor.x, cursor.y)?;
        let (o, d) = (
            cursor_ray.origin.as_dvec3(),
            cursor_ray.direction.as_dvec3(),
        );
        let world_rows = view.screen.world_rows();
        let (lo, hi) = (cursor - radius, cursor + radius);
        let mut found: Vec<Candidate> = Vec::new();
        let _ = view.for_each_instance(
            lo,
            hi,
            None,
            |_| false,
            |inst| {
                let model = &self.models[inst.instance.model.0 as usize];
                let mesh = model.mesh();
                if mesh.lines().is_empty() && mesh.points().is_empty() {
                    return ControlFlow::Continue(());
                }
                let planes = view.planes(&inst, lo, hi);
                let world = |p: Vec3| View::world_point(inst.instance, p);
                let _ = model.for_each_wire_where(
                    |b| planes.may_meet_box(b),
                    |wire| {
                        let (distance, point, param) = match wire {
                            Wire::Line(k) => {
                                let ends = mesh.line_positions(k as usize);
                                let [a, b] = ends.map(|p| inst.rows().local_corner(p));
                                let Some([(pa, s0), (pb, s1)]) = clip_segment(&a, &b, view.near)
                                else {
                                    return ControlFlow::Continue(());
                                };
                                let q = polygon::closest_on_segment(cursor, pa, pb);
                                let [a, b] = ends.map(world);
                                let s = segment_param_nearest_line(a, b, o, d, s0, s1);
                                (q.distance(cursor), a + (b - a) * s, s)
                            }
                            Wire::Point(k) => {
                                let p = mesh.positions()[mesh.points()[k as usize] as usize];
                                let c = inst.rows().local_corner(p);
                                if !c.in_front(view.near) {
                                    return ControlFlow::Continue(());
                                }
                                (c.pixel.distance(cursor), world(p), 0.0)
                            }
                        };
                        if distance <= radius && point.is_finite() {
                            found.push(Candidate {
                                distance,
                                depth: world_rows.corner(point).forward,
                                instance: inst.index,
                                wire,
                                point,
                                param,
                            });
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
                .then(a.depth.total_cmp(&b.depth))
                .then((a.instance, a.wire).cmp(&(b.instance, b.wire)))
        });
        Some(found)
    }
}
