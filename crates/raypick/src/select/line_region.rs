//! Region selection of line segments and points: a segment clipped at the
//! near plane and projected (its part in front, two ends), a point
//! projected when in front of it, each tested exactly against the region
//! as a triangle is, after the model's BVH over its segments and points is
//! culled by the frustum of the region's bounding rectangle.

use std::cell::Cell;
use std::ops::ControlFlow;

use glam::DVec2;

use super::region::Region;
use super::view::{clip_segment, InstanceView, Planes, View};
use crate::model::Wire;

/// The part of `wire` of `inst` in front of the near plane, projected to
/// pixels (f64, from the model-space positions): a segment's two ends
/// (equal for one of zero length), a point once, nothing when behind.
pub(super) fn project_wire(view: &View, inst: &InstanceView, wire: Wire) -> ([DVec2; 2], usize) {
    let mesh = view.scene.models[inst.instance.model.0 as usize].mesh();
    match wire {
        Wire::Line(k) => {
            let [a, b] = mesh
                .line_positions(k as usize)
                .map(|p| inst.rows().local_corner(p));
            match clip_segment(&a, &b, view.near) {
                Some([(pa, _), (pb, _)]) => ([pa, pb], 2),
                None => ([DVec2::ZERO; 2], 0),
            }
        }
        Wire::Point(k) => {
            let p = mesh.positions()[mesh.points()[k as usize] as usize];
            let c = inst.rows().local_corner(p);
            if c.in_front(view.near) {
                ([c.pixel; 2], 1)
            } else {
                ([DVec2::ZERO; 2], 0)
            }
        }
    }
}

/// Whether some segment or point of `inst` meets `region` (the first found
/// ends the walk); `planes`, the frustum of the region's bounds in the
/// instance's model space, culls the BVH.
pub(super) fn wires_touch(
    view: &View,
    inst: &InstanceView,
    region: &Region,
    planes: &Planes,
) -> bool {
    let model = &view.scene.models[inst.instance.model.0 as usize];
    model
        .for_each_wire_where(
            |b| planes.may_meet_box(b),
            |wire| {
                let (p, n) = project_wire(view, inst, wire);
                if region.meets(&p[..n]) {
                    ControlFlow::Break(())
                } else {
                    ControlFlow::Continue(())
                }
            },
        )
        .is_break()
}

/// Of the segments and points of `inst`: whether some part of one is in
/// front of the near plane, and whether such a part leaves `region`
/// (`(seen, escaped)`; the walk ends at the first that leaves). A BVH box
/// whose projection `holds_rect` proves inside holds only parts inside, all
/// in front, and is not opened.
pub(super) fn wires_enclosed(
    view: &View,
    inst: &InstanceView,
    region: &Region,
    holds_rect: &dyn Fn(DVec2, DVec2) -> bool,
) -> (bool, bool) {
    let model = &view.scene.models[inst.instance.model.0 as usize];
    let seen = Cell::new(false);
    let escaped = model
        .for_each_wire_where(view.opens_unless_inside(inst, holds_rect, &seen), |wire| {
            let (p, n) = project_wire(view, inst, wire);
            if n == 0 {
                return ControlFlow::Continue(());
            }
            seen.set(true);
            if region.holds(&p[..n]) {
                ControlFlow::Continue(())
            } else {
                ControlFlow::Break(())
            }
        })
        .is_break();
    (seen.get(), escaped)
}
