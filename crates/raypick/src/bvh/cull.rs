//! The walk of a wide tree by a box predicate instead of a ray: region
//! selection and snapping keep the children whose boxes may meet a frustum.

use std::ops::ControlFlow;

use glam::Vec3;

use super::wide::Bvh;
use crate::bounds::Aabb;

impl<const C: usize> Bvh<C> {
    /// Calls `leaf` with the slot range `(first, count)` of every leaf
    /// whose box, and whose every ancestor's box, `keep` accepts; `leaf`
    /// may break. Depth first, children in lane order. The boxes are the
    /// tree's own (each holds everything beneath it), so a conservative
    /// `keep` gives a conservative walk.
    pub(crate) fn for_each_leaf_where(
        &self,
        mut keep: impl FnMut(&Aabb) -> bool,
        mut leaf: impl FnMut(u32, u32) -> ControlFlow<()>,
    ) -> ControlFlow<()> {
        if self.nodes.is_empty() {
            return ControlFlow::Continue(());
        }
        let mut stack = vec![0u32];
        while let Some(n) = stack.pop() {
            let node = &self.nodes[n as usize];
            for lane in 0..Self::WIDTH {
                if !node.is_used(lane) {
                    continue;
                }
                let (k, l) = (lane / 4, lane % 4);
                let side = |m: usize| {
                    Vec3::new(
                        node.bounds[0][m][k][l],
                        node.bounds[1][m][k][l],
                        node.bounds[2][m][k][l],
                    )
                };
                if !keep(&Aabb {
                    min: side(0),
                    max: side(1),
                }) {
                    continue;
                }
                match node.lane(lane) {
                    (child, 0) => stack.push(child),
                    (first, count) => leaf(first, count)?,
                }
            }
        }
        ControlFlow::Continue(())
    }
}
