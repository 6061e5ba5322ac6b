//! The walk of a wide tree by a box predicate instead of a ray: region
//! selection and snapping keep the children whose boxes may meet a frustum.

use std::ops::ControlFlow;

use glam::Vec3;

use super::wide::Bvh;
use crate::bounds::Aabb;

/// Where a box lies with respect to what a walk looks for.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) enum Cull {
    /// Wholly outside: its subtree is skipped.
    Out,
    /// Possibly both: its children are classified in turn.
    Partial,
    /// Wholly inside: its subtree's leaves are visited without more tests.
    In,
}

impl<const C: usize> Bvh<C> {
    /// Calls `leaf` with the slot range `(first, count)` of every leaf
    /// whose box, and whose every ancestor's box, `classify` does not put
    /// [`Cull::Out`], and whether one of them (or the leaf's) is
    /// [`Cull::In`] (below such a box nothing more is classified); `leaf`
    /// may break. Depth first, children in lane order. The boxes are the
    /// tree's own (each holds everything beneath it), so a conservative
    /// `classify` gives a conservative walk.
    pub(crate) fn for_each_leaf_where(
        &self,
        mut classify: impl FnMut(&Aabb) -> Cull,
        mut leaf: impl FnMut(u32, u32, bool) -> ControlFlow<()>,
    ) -> ControlFlow<()> {
        if self.nodes.is_empty() {
            return ControlFlow::Continue(());
        }
        let mut stack = vec![(0u32, false)];
        while let Some((n, inside)) = stack.pop() {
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
                let inside = inside
                    || match classify(&Aabb {
                        min: side(0),
                        max: side(1),
                    }) {
                        Cull::Out => continue,
                        Cull::Partial => false,
                        Cull::In => true,
                    };
                match node.lane(lane) {
                    (child, 0) => stack.push((child, inside)),
                    (first, count) => leaf(first, count, inside)?,
                }
            }
        }
        ControlFlow::Continue(())
    }
}
