//! A pixel-space region seen through a camera: the half-spaces of its
//! bounding rectangle and of the near plane, in world space for the
//! top-level boxes and instance spheres and in each instance's model space
//! for its BVH boxes, and the exact clip-and-project of one triangle.

use std::cell::{Cell, OnceCell};
use std::ops::ControlFlow;

use glam::{DVec2, DVec3, DVec4, Vec3, Vec3A};

use crate::bounds::Aabb;
use crate::bvh::Cull;
use crate::camera::Camera;
use crate::idbuffer::{Corner, Rows, Screen};
use crate::query::InstanceScope;
use crate::scene::{Instance, InstanceId, Scene};

/// The bounding rectangle `lo..hi` (pixels, closed) of a region as five
/// half-spaces `n·p + d ≥ 0` in one space: `x ≥ lo.x`, `x ≤ hi.x`,
/// `y ≥ lo.y`, `y ≤ hi.y` and view depth `≥ near`. Their intersection is
/// the rectangle's frustum (a box for orthographic cameras) in front of the
/// near plane.
#[derive(Clone, Copy, Debug)]
pub(crate) struct Planes([DVec4; 5]);

impl Planes {
    fn new(rows: &Rows, lo: DVec2, hi: DVec2, near: f64) -> Self {
        Self([
            rows.pixel_plane(1.0, 0.0, -lo.x),
            rows.pixel_plane(-1.0, 0.0, hi.x),
            rows.pixel_plane(0.0, 1.0, -lo.y),
            rows.pixel_plane(0.0, -1.0, hi.y),
            rows.forward_plane() - DVec4::W * near,
        ])
    }

    /// Whether the box may meet the frustum: it is not wholly outside any
    /// one half-space (the usual conservative box–frustum test). The box's
    /// largest value of each plane, `n·c + |n|·h`, is rounded a few times;
    /// a relative margin of 2⁻³⁰ keeps a box touching a plane.
    pub fn may_meet_box(&self, b: &Aabb) -> bool {
        if !b.is_valid() {
            return false;
        }
        let c = ((b.min + b.max) * 0.5).as_dvec3();
        let h = ((b.max - b.min) * 0.5).as_dvec3();
        self.0.iter().all(|p| {
            let n = p.truncate();
            let top = n.dot(c) + n.abs().dot(h) + p.w;
            let scale = n.abs().dot(c.abs() + h) + p.w.abs();
            top >= -scale * MARGIN
        })
    }

    /// Whether the sphere may meet the frustum (the same test for a sphere:
    /// its centre's plane value against its radius times `|n|`).
    pub fn may_meet_sphere(&self, centre: Vec3, radius: f32) -> bool {
        let c = centre.as_dvec3();
        self.0.iter().all(|p| {
            let n = p.truncate();
            let top = n.dot(c) + n.length() * radius as f64 + p.w;
            let scale = n.abs().dot(c.abs()) + p.w.abs() + n.length() * radius as f64;
            top >= -scale * MARGIN
        })
    }
}

/// Relative margin of the conservative plane tests (see
/// [`Planes::may_meet_box`]).
const MARGIN: f64 = 1.0 / (1u64 << 30) as f64;

/// A camera's image of a scene, for region queries.
pub(crate) struct View<'a> {
    pub scene: &'a Scene,
    pub screen: Screen,
    /// View depth of the near plane (> 0).
    pub near: f64,
    /// Which instances it shows (the mask and filter; faces are the
    /// query's own business).
    pub accept: InstanceScope<'a>,
}

/// One instance as a region query walks it.
pub(crate) struct InstanceView<'a> {
    pub index: u32,
    pub instance: &'a Instance,
    screen: &'a Screen,
    /// The rows of its model-space points, composed on first use (an
    /// instance under a box proven inside needs none).
    rows: OnceCell<Rows>,
}

/// An instance as [`View::walk_instances`] meets it.
pub(crate) enum Met<'a> {
    /// Under a top-level box proven inside the region, so all of them
    /// are, in front of the near plane: the indices of one leaf's
    /// instances, before anything about them is read (not yet checked
    /// live, accepted or not skipped: see [`View::accepted`]).
    Held(&'a [u32]),
    /// Anywhere else: to be tested.
    Seen(InstanceView<'a>),
}

impl InstanceView<'_> {
    /// The rows of its model-space points.
    pub fn rows(&self) -> &Rows {
        self.rows
            .get_or_init(|| self.screen.rows_for(self.instance))
    }
}

impl<'a> View<'a> {
    /// `None` for a camera that maps to no image.
    pub fn new(
        scene: &'a Scene,
        camera: &Camera,
        width: u32,
        height: u32,
        near: f64,
        accept: InstanceScope<'a>,
    ) -> Option<Self> {
        Some(Self {
            scene,
            screen: Screen::new(camera, width, height)?,
            near,
            accept,
        })
    }

    /// Visits every accepted live instance whose top-level boxes and world
    /// sphere may meet the frustum of the pixel rectangle `lo..hi`, except
    /// those `skip` names (before any work on them); `visit` may break.
    /// With `inside`, a top-level box whose projection [`View::box_inside`]
    /// proves inside the region is not tested further (the instances under
    /// it come like the others; [`View::walk_instances`] tells them apart).
    pub fn for_each_instance(
        &self,
        lo: DVec2,
        hi: DVec2,
        inside: Option<&dyn Fn(DVec2, DVec2) -> bool>,
        skip: impl Fn(u32) -> bool,
        mut visit: impl FnMut(InstanceView<'_>) -> ControlFlow<()>,
    ) -> ControlFlow<()> {
        self.walk_instances(lo, hi, inside, &skip, |met| match met {
            Met::Held(indices) => {
                for &index in indices {
                    if let Some(instance) = self.accepted(index).filter(|_| !skip(index)) {
                        visit(self.instance_view(index, instance))?;
                    }
                }
                ControlFlow::Continue(())
            }
            Met::Seen(inst) => visit(inst),
        })
    }

    /// [`View::for_each_instance`], with the instances under a top-level
    /// box proven inside the region as [`Met::Held`]: nothing of them is
    /// read, so that a query taking them whole can read their instances in
    /// index order (one pass through memory, not one cache miss each in
    /// the tree's order).
    pub fn walk_instances(
        &self,
        lo: DVec2,
        hi: DVec2,
        inside: Option<&dyn Fn(DVec2, DVec2) -> bool>,
        skip: impl Fn(u32) -> bool,
        mut visit: impl FnMut(Met<'_>) -> ControlFlow<()>,
    ) -> ControlFlow<()> {
        let scene = self.scene;
        let rows = self.screen.world_rows();
        let planes = Planes::new(&rows, lo, hi, self.near);
        let top = scene.top_level();
        top.wide.for_each_leaf_where(
            |b| {
                if !planes.may_meet_box(b) {
                    Cull::Out
                } else if inside.is_some_and(|f| self.rows_box_inside(&rows, b, f)) {
                    Cull::In
                } else {
                    Cull::Partial
                }
            },
            |first, count, held| {
                if held {
                    return visit(Met::Held(top.members(first, count)));
                }
                for &index in top.members(first, count) {
                    let Some(inst) = self.accepted(index) else {
                        continue;
                    };
                    if skip(index) {
                        continue;
                    }
                    if planes.may_meet_sphere(inst.world_sphere.center, inst.world_sphere.radius) {
                        visit(Met::Seen(self.instance_view(index, inst)))?;
                    }
                }
                ControlFlow::Continue(())
            },
        )
    }

    /// Instance `index` if it is live and the query accepts it.
    pub fn accepted(&self, index: u32) -> Option<&'a Instance> {
        let inst = self.scene.instances.get(index as usize)?.as_ref()?;
        self.accept
            .accepts(InstanceId(index), inst.mask)
            .then_some(inst)
    }

    fn instance_view<'s>(&'s self, index: u32, instance: &'s Instance) -> InstanceView<'s> {
        InstanceView {
            index,
            instance,
            screen: &self.screen,
            rows: OnceCell::new(),
        }
    }

    /// The half-spaces of the rectangle `lo..hi` for an instance's
    /// model-space points.
    pub fn planes(&self, inst: &InstanceView, lo: DVec2, hi: DVec2) -> Planes {
        Planes::new(inst.rows(), lo, hi, self.near)
    }

    /// Whether everything in the model-space box `b` of `inst` is in front
    /// of the near plane and projects inside the rectangle `lo..hi`, and so
    /// inside any region `inside` accepts the rectangle of its projected
    /// corners for.
    pub fn box_inside(
        &self,
        inst: &InstanceView,
        b: &Aabb,
        inside: impl Fn(DVec2, DVec2) -> bool,
    ) -> bool {
        self.rows_box_inside(inst.rows(), b, inside)
    }

    /// The box test of an `Enclosed` walk over `inst`: a box that
    /// [`View::box_inside`] proves inside holds only parts inside, all in
    /// front of the near plane, so it sets `seen` and is not opened.
    pub fn opens_unless_inside<'w>(
        &'w self,
        inst: &'w InstanceView,
        inside: &'w dyn Fn(DVec2, DVec2) -> bool,
        seen: &'w Cell<bool>,
    ) -> impl FnMut(&Aabb) -> bool + 'w {
        move |b| {
            let proven = self.box_inside(inst, b, inside);
            seen.set(seen.get() || proven);
            !proven
        }
    }

    /// [`View::box_inside`] for a box in the space of `rows`.
    fn rows_box_inside(
        &self,
        rows: &Rows,
        b: &Aabb,
        inside: impl Fn(DVec2, DVec2) -> bool,
    ) -> bool {
        if !b.is_valid() {
            return false;
        }
        let (mut lo, mut hi) = (DVec2::INFINITY, DVec2::NEG_INFINITY);
        for k in 0..8 {
            let pick = |bit: usize, l: f32, h: f32| if k & bit == 0 { l } else { h };
            let c = rows.local_corner(Vec3::new(
                pick(1, b.min.x, b.max.x),
                pick(2, b.min.y, b.max.y),
                pick(4, b.min.z, b.max.z),
            ));
            if !c.in_front(self.near) {
                return false;
            }
            lo = lo.min(c.pixel);
            hi = hi.max(c.pixel);
        }
        inside(lo, hi)
    }

    /// The model-space corners of mesh triangle `t` of `inst`.
    pub fn triangle(&self, inst: &InstanceView, t: u32) -> [Vec3; 3] {
        let model = &self.scene.models[inst.instance.model.0 as usize];
        model.mesh().triangle_positions(t as usize)
    }

    /// Visits the mesh triangles of `inst` in the BVH leaves whose boxes
    /// `keep` accepts (a triangle split across leaves may come twice).
    pub fn for_each_triangle(
        &self,
        inst: &InstanceView,
        keep: impl FnMut(&Aabb) -> bool,
        visit: impl FnMut(u32) -> ControlFlow<()>,
    ) -> ControlFlow<()> {
        let model = &self.scene.models[inst.instance.model.0 as usize];
        model.for_each_triangle_where(keep, visit)
    }

    /// The world-space point of a model-space point of `inst`, in f64.
    pub fn world_point(inst: &Instance, p: Vec3) -> DVec3 {
        let a = inst.world_from_local;
        a.matrix3.as_dmat3() * p.as_dvec3() + DVec3::from(Vec3::from(a.translation))
    }

    /// The ray parameter of the near plane along a world ray of this
    /// camera: `t_min` of a pixel ray, so that rays and region tests clip
    /// at the same view depth. `None` for a ray that never reaches it.
    pub fn near_t(&self, origin: Vec3A, direction: Vec3A) -> Option<f32> {
        let f = self.screen.world_rows().forward_plane();
        let rate = f.truncate().dot(direction.as_dvec3());
        if rate.is_nan() || rate <= 0.0 {
            return None;
        }
        let t = (self.near - f.truncate().dot(origin.as_dvec3()) - f.w) / rate;
        Some(t.max(0.0) as f32)
    }
}

/// The part of a triangle (its three [`Corner`]s) in front of the near
/// plane, projected to pixels: up to four vertices of a convex polygon
/// (none when it lies wholly behind). Clipped in homogeneous pixel
/// coordinates (Sutherland–Hodgman against view depth `≥ near`), where
/// the clip is linear, then divided.
pub(crate) fn clip_project(c: [Corner; 3], near: f64) -> ([DVec2; 4], usize) {
    let mut out = [DVec2::ZERO; 4];
    let mut n = 0;
    for i in 0..3 {
        let (a, b) = (&c[i], &c[(i + 1) % 3]);
        let (ain, bin) = (a.forward >= near, b.forward >= near);
        if ain && a.h.z > 0.0 {
            out[n] = a.pixel;
            n += 1;
        }
        if ain != bin {
            let s = (near - a.forward) / (b.forward - a.forward);
            let h = a.h + (b.h - a.h) * s;
            if h.z > 0.0 {
                out[n] = DVec2::new(h.x / h.z, h.y / h.z);
                n += 1;
            }
        }
    }
    (out, n)
}

/// The part of the segment between two [`Corner`]s in front of the near
/// plane, projected to pixels, with the segment parameters of its ends.
pub(crate) fn clip_segment(a: &Corner, b: &Corner, near: f64) -> Option<[(DVec2, f64); 2]> {
    let at = |s: f64| {
        let h = a.h + (b.h - a.h) * s;
        (h.z > 0.0).then(|| (DVec2::new(h.x / h.z, h.y / h.z), s))
    };
    let cross = |s: f64| (near - a.forward) / (b.forward - a.forward) * s;
    match (a.forward >= near, b.forward >= near) {
        (true, true) => Some([at(0.0)?, at(1.0)?]),
        (true, false) => Some([at(0.0)?, at(cross(1.0))?]),
        (false, true) => Some([at(cross(1.0))?, at(1.0)?]),
        (false, false) => None,
    }
}
