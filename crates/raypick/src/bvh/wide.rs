//! Wide nodes: the collapse of obvhs's BVH2 into nodes of `4·C` children,
//! leaf remapping and refits.

#[cfg(test)]
use glam::Vec3A;
use glam::Vec4;

use obvhs::{aabb::Aabb as ObvhsAabb, bvh2::Bvh2};

use super::PREFETCH_BYTES;

/// A wide BVH collapsed from obvhs's BVH2 after the build: inner nodes of
/// up to `4·C` children whose boxes are tested `C` `Vec4` slabs at a time
/// (one 4-wide test does the work of about three BVH2 node visits; wider
/// nodes shorten the chain of dependent node loads further). Leaves are
/// ranges `(first, count)`: of the BVH2's leaf slots after the collapse (the
/// caller keeps `primitive_indices`), or of whatever the caller maps them to
/// with [`Bvh::remap_leaves`].
#[derive(Clone, Debug)]
pub(crate) struct Bvh<const C: usize> {
    /// Inner nodes; the root is `nodes[0]` (empty for an empty BVH2).
    pub(super) nodes: Vec<Node<C>>,
    /// The most entries the traversal stack can hold (see `collapse`).
    pub(super) stack_bound: usize,
    /// Whether the traversal prefetches the children it will visit: worth
    /// it only when the tree and its leaves outgrow the caches (see
    /// [`Bvh::prefetch_when`]).
    pub(super) prefetch: bool,
}

/// Eight children to a node: what models and the top level use (faster
/// than four, ARCHITECTURE.md; `Bvh<1>` is tested against the same oracles
/// so that the comparison can be re-run by changing this alias).
pub(crate) type Bvh8 = Bvh<2>;

impl<const C: usize> Default for Bvh<C> {
    fn default() -> Self {
        Self {
            nodes: Vec::new(),
            stack_bound: 0,
            prefetch: false,
        }
    }
}

/// A lane of a node (`node · width + lane`), or none.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) struct LaneRef(u32);

/// What a BVH2 node folded into a wide node (no lane of its own) maps to.
const NO_LANE: LaneRef = LaneRef(u32::MAX);

/// One inner node: the boxes of its (up to) `4·C` children, structure of
/// arrays so that one `Vec4` operation handles four, and what each child
/// is. 128 bytes for four children, 256 for eight.
#[derive(Clone, Copy, Debug)]
#[repr(align(64))]
pub(super) struct Node<const C: usize> {
    /// `bounds[axis][0][k]` holds the minima along `axis` of children
    /// `4k..4k + 4`, `bounds[axis][1][k]` their maxima. A missing child has
    /// the empty box `min = +∞, max = −∞`, which no ray enters (see
    /// `BoxRays::entries`).
    pub(super) bounds: [[[Vec4; C]; 2]; 3],
    /// Inner child: its index in `nodes`; leaf: its first slot (lane `l` is
    /// `child[l / 4][l % 4]`).
    pub(super) child: [[u32; 4]; C],
    /// Leaf child: its slot count (≥ 1); inner or missing child: 0.
    pub(super) count: [[u32; 4]; C],
}

impl<const C: usize> Node<C> {
    /// Children per node.
    pub(super) const WIDTH: usize = 4 * C;

    /// A node with no children (the collapse fills lanes in).
    pub(super) const EMPTY: Self = Self {
        bounds: [[[Vec4::INFINITY; C], [Vec4::NEG_INFINITY; C]]; 3],
        child: [[0; 4]; C],
        count: [[0; 4]; C],
    };

    /// Stores child `lane`: its box (copied exactly, no rounding) and what
    /// it is.
    pub(super) fn set_lane(&mut self, lane: usize, b: &ObvhsAabb, child: u32, count: u32) {
        let (k, l) = (lane / 4, lane % 4);
        for axis in 0..3 {
            self.bounds[axis][0][k][l] = b.min[axis];
            self.bounds[axis][1][k][l] = b.max[axis];
        }
        self.child[k][l] = child;
        self.count[k][l] = count;
    }

    /// Child `lane`: what it is, `(child, count)` as the fields say.
    #[inline(always)]
    pub(super) fn lane(&self, lane: usize) -> (u32, u32) {
        (
            self.child.as_flattened()[lane],
            self.count.as_flattened()[lane],
        )
    }

    /// Whether lane `lane` holds a child (its box is not the empty one).
    pub(super) fn is_used(&self, lane: usize) -> bool {
        self.bounds[0][0][lane / 4][lane % 4] != f32::INFINITY
    }

    /// The box of child `lane`.
    #[cfg(test)]
    pub(super) fn lane_box(&self, lane: usize) -> ObvhsAabb {
        let (k, l) = (lane / 4, lane % 4);
        let side = |m: usize| Vec3A::from_array([0, 1, 2].map(|a| self.bounds[a][m][k][l]));
        ObvhsAabb::new(side(0), side(1))
    }
}

/// Per BVH2 node, the slot range `(first, count)` its subtree's leaves
/// cover, when they cover one contiguous range (obvhs usually lays sibling
/// leaves out side by side, not always: `None` where they are not).
fn subtree_ranges(bvh: &Bvh2) -> Vec<Option<(u32, u32)>> {
    let src = &bvh.nodes;
    let mut ranges = vec![None; src.len()];
    if src.is_empty() {
        return ranges;
    }
    // Post-order with an explicit stack (no recursion, whatever the depth).
    let mut stack = vec![(0usize, false)];
    while let Some((n, children_done)) = stack.pop() {
        let first = src[n].first_index;
        if src[n].is_leaf() {
            ranges[n] = Some((first, src[n].prim_count));
        } else if !children_done {
            stack.extend([
                (n, true),
                (first as usize, false),
                (first as usize + 1, false),
            ]);
        } else {
            ranges[n] = match (ranges[first as usize], ranges[first as usize + 1]) {
                (Some(a), Some(b)) if a.0 + a.1 == b.0 => Some((a.0, a.1 + b.1)),
                (Some(a), Some(b)) if b.0 + b.1 == a.0 => Some((b.0, a.1 + b.1)),
                _ => None,
            };
        }
    }
    ranges
}

impl<const C: usize> Bvh<C> {
    /// Children per node.
    pub(super) const WIDTH: usize = Node::<C>::WIDTH;

    /// Collapses `bvh` into a wide tree: each node takes its BVH2 node's
    /// two children, then repeatedly replaces the inner child of largest
    /// surface area by its two children while fewer than `4·C` (the usual
    /// SAH-friendly collapse: big boxes are the ones rays enter most).
    /// Children boxes are the BVH2's, copied exactly, so every box still
    /// holds its primitives and the traversal stays conservative.
    ///
    /// An inner child whose subtree covers at most `merge_up_to` slots, one
    /// contiguous range of them, becomes a single leaf over that range
    /// instead of a node of its own. Under a full parent the greedy collapse
    /// leaves such small subtrees behind as nodes of two or three leaves; a
    /// few more packet tests cost less than visiting them.
    pub(crate) fn collapse(bvh: &Bvh2, merge_up_to: u32) -> Self {
        Self::collapse_with_lanes(bvh, merge_up_to).0
    }

    /// [`Bvh::collapse`], also returning for each BVH2 node the lane that
    /// holds its box (for [`Bvh::refit_lane`]; none for the nodes inside a
    /// merged leaf, whose root's lane holds their boxes).
    pub(crate) fn collapse_with_lanes(bvh: &Bvh2, merge_up_to: u32) -> (Self, Vec<LaneRef>) {
        const { assert!(C == 1 || C == 2, "4 or 8 children") };
        let src = &bvh.nodes;
        if src.is_empty() {
            return (Self::default(), Vec::new());
        }
        let mut lane_of = vec![NO_LANE; src.len()];
        // Only a merging collapse needs them (the top level's, redone per
        // insertion, does not).
        let ranges = if merge_up_to > 0 {
            subtree_ranges(bvh)
        } else {
            Vec::new()
        };
        let mut nodes = vec![Node::EMPTY];
        // (BVH2 node, wide node it becomes, its depth): explicit work list,
        // no recursion, whatever the tree's depth.
        let mut work = vec![(0usize, 0usize, 1usize)];
        let mut deepest = 1;
        while let Some((n2, n4, d)) = work.pop() {
            deepest = deepest.max(d);
            // The BVH2 nodes that become this node's lanes (no allocation:
            // collapses run once per build and once per top-level insertion).
            let mut lanes = [0usize; 8];
            let mut used = if src[n2].is_leaf() {
                lanes[0] = n2; // a one-leaf tree: the root holds the leaf
                1
            } else {
                let first = src[n2].first_index as usize;
                lanes[..2].copy_from_slice(&[first, first + 1]);
                2
            };
            while used < Self::WIDTH {
                let widest = lanes[..used]
                    .iter()
                    .enumerate()
                    .filter(|(_, &c)| !src[c].is_leaf())
                    .max_by(|(_, &a), (_, &b)| {
                        src[a]
                            .aabb()
                            .half_area()
                            .total_cmp(&src[b].aabb().half_area())
                    })
                    .map(|(i, _)| i);
                let Some(i) = widest else { break };
                let first = src[lanes[i]].first_index as usize;
                lanes[i] = first;
                lanes[used] = first + 1;
                used += 1;
            }
            for (lane, &c) in lanes[..used].iter().enumerate() {
                let node = &src[c];
                lane_of[c] = LaneRef((n4 * Self::WIDTH + lane) as u32);
                let merged = ranges
                    .get(c)
                    .copied()
                    .flatten()
                    .filter(|&(_, count)| !node.is_leaf() && count <= merge_up_to);
                if let Some((first, count)) = merged {
                    nodes[n4].set_lane(lane, node.aabb(), first, count);
                } else if node.is_leaf() {
                    nodes[n4].set_lane(lane, node.aabb(), node.first_index, node.prim_count);
                } else {
                    let index = nodes.len();
                    nodes.push(Node::EMPTY);
                    nodes[n4].set_lane(lane, node.aabb(), index as u32, 0);
                    work.push((c, index, d + 1));
                }
            }
        }
        // Each inner node visited leaves at most `width − 1` children on the
        // stack while its nearest child is visited, so along a root-to-leaf
        // path of `deepest` inner nodes the stack never exceeds
        // (width − 1)·deepest + 1.
        let bvh = Self {
            nodes,
            stack_bound: (Self::WIDTH - 1) * deepest + 1,
            prefetch: true,
        };
        (bvh, lane_of)
    }

    /// Prefetches children only when the nodes and `leaf_bytes` (what the
    /// leaves lead to) come to at least [`PREFETCH_BYTES`]: trees that fit
    /// in cache are faster without the hints, larger ones with them.
    pub(crate) fn prefetch_when(mut self, leaf_bytes: usize) -> Self {
        self.prefetch = self.bytes() + leaf_bytes >= PREFETCH_BYTES;
        self
    }

    /// Every leaf's slot range `(first, count)`, in node order.
    pub(crate) fn leaf_ranges(&self) -> impl Iterator<Item = (u32, u32)> + '_ {
        self.nodes.iter().flat_map(|n| {
            (0..Self::WIDTH)
                .map(|lane| n.lane(lane))
                .filter(|&(_, count)| count > 0)
        })
    }

    /// Replaces every leaf's slot range `(first, count)` by `f(first,
    /// count)` (a range of whatever the caller's leaves index; `count ≥ 1`).
    pub(crate) fn remap_leaves(&mut self, f: impl Fn(u32, u32) -> (u32, u32)) {
        for node in &mut self.nodes {
            let lanes = node.child.as_flattened_mut().iter_mut();
            for (child, count) in lanes.zip(node.count.as_flattened_mut()) {
                if *count > 0 {
                    (*child, *count) = f(*child, *count);
                    debug_assert!(*count > 0);
                }
            }
        }
    }

    /// Sets the box of `lane` (a BVH2 node's lane from
    /// [`Bvh::collapse_with_lanes`]; nothing for a node without one): after
    /// a refit of the BVH2, doing this for every node refitted keeps the two
    /// trees' boxes equal.
    pub(crate) fn refit_lane(&mut self, lane: LaneRef, b: &ObvhsAabb) {
        if lane != NO_LANE {
            let (node, lane) = (lane.0 as usize / Self::WIDTH, lane.0 as usize % Self::WIDTH);
            let (child, count) = self.nodes[node].lane(lane);
            self.nodes[node].set_lane(lane, b, child, count);
        }
    }

    /// Checks that every lane's box holds the boxes `leaf_box` gives for
    /// the leaves beneath it (the property traversal needs: a box that
    /// misses one of its leaves culls it); the first lane that does not, as
    /// `Err`.
    #[cfg(test)]
    pub(crate) fn check_holds_leaves(
        &self,
        leaf_box: &impl Fn(u32, u32) -> ObvhsAabb,
    ) -> Result<(), String> {
        fn held<const C: usize>(
            bvh: &Bvh<C>,
            n: usize,
            leaf_box: &impl Fn(u32, u32) -> ObvhsAabb,
        ) -> Result<ObvhsAabb, String> {
            let node = &bvh.nodes[n];
            let mut all = ObvhsAabb::empty();
            for lane in 0..Bvh::<C>::WIDTH {
                let (child, count) = node.lane(lane);
                let b = match count {
                    0 if !node.is_used(lane) => continue,
                    0 => held(bvh, child as usize, leaf_box)?,
                    count => leaf_box(child, count),
                };
                let lane_box = node.lane_box(lane);
                if !(lane_box.min.cmple(b.min).all() && lane_box.max.cmpge(b.max).all()) {
                    return Err(format!("node {n} lane {lane} does not hold {b:?}"));
                }
                all = all.union(&b);
            }
            Ok(all)
        }
        if self.nodes.is_empty() {
            return Ok(());
        }
        held(self, 0, leaf_box).map(|_| ())
    }

    /// The number of inner nodes.
    pub(crate) fn len(&self) -> usize {
        self.nodes.len()
    }

    /// Bytes held by the nodes.
    pub(crate) fn bytes(&self) -> usize {
        std::mem::size_of_val(self.nodes.as_slice())
    }

    /// The tree's shape: levels of inner nodes, inner nodes, leaves.
    pub(crate) fn stats(&self) -> BvhStats {
        let mut stats = BvhStats {
            depth: 0,
            nodes: self.nodes.len(),
            leaves: 0,
        };
        if self.nodes.is_empty() {
            return stats;
        }
        // Explicit stack of (node, its level): no recursion, whatever the
        // depth.
        let mut stack = vec![(0usize, 1usize)];
        while let Some((n, level)) = stack.pop() {
            stats.depth = stats.depth.max(level);
            for lane in 0..Self::WIDTH {
                if !self.nodes[n].is_used(lane) {
                    continue;
                }
                match self.nodes[n].lane(lane) {
                    (child, 0) => stack.push((child as usize, level + 1)),
                    _ => stats.leaves += 1,
                }
            }
        }
        stats
    }
}

/// The shape of a BVH as queries walk it: how deep a walk can go and how
/// much there is to walk. A well-built tree over `n` primitives has a depth
/// of `O(log n)`; a depth near `n / leaf size` means the build degenerated
/// into a chain.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct BvhStats {
    /// Levels of inner nodes from the root to the deepest leaf (0 for an
    /// empty tree).
    pub depth: usize,
    /// Inner nodes, each of up to eight children.
    pub nodes: usize,
    /// Leaves (each a run of triangles, or of instances at the top level).
    pub leaves: usize,
}
