//! The top-level BVH over groups of instances with identical world boxes:
//! build, insertion, refit.

use std::collections::HashMap;
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::Duration;

use obvhs::{bvh2::builder::build_bvh2, bvh2::Bvh2, ploc::PlocSearchDistance, BvhBuildParams};

use super::Instance;
use crate::bounds::Aabb;
use crate::bvh::{self, to_obvhs, Bvh8, LaneRef};
use crate::model::Model;

/// The top-level BVH. Its primitives are *groups* of instances whose world
/// boxes are bit-identical: obvhs's PLOC builder degenerates into a chain on
/// many identical boxes (depth n, a quadratic build, and a stack overflow in
/// obvhs's CWBVH build at 10^5), so duplicates placed in the same spot share
/// one leaf entry.
pub(crate) struct TopLevel {
    /// obvhs's tree, kept for refits and insertions (obvhs keeps its
    /// `parents` and `primitives_to_nodes` valid through both).
    pub(super) bvh: Bvh2,
    /// Its 8-wide collapse, which queries walk (one wide node test does the
    /// work of several BVH2 visits, and the chain of dependent node loads is
    /// shorter).
    pub wide: Bvh8,
    /// The lane of `wide` holding each BVH2 node's box.
    pub(super) lane_of: Vec<LaneRef>,
    /// The instances of every group, groups in leaf-slot order; the leaves
    /// of `wide` are ranges of this list (not of slots), so a query goes
    /// from a leaf straight to its instances: two dependent cache misses
    /// fewer per leaf than through `primitive_indices` and a group table.
    pub(super) members: Vec<u32>,
    /// The instances of group `g`: `group_list[group_start[g]..group_start[g + 1]]`.
    pub(super) group_start: Vec<u32>,
    pub(super) group_list: Vec<u32>,
    pub(super) group_box: Vec<Aabb>,
    pub(super) group_of: Vec<u32>,
    /// Moves refitted and additions inserted since the build (see
    /// [`TopLevel::worn`]).
    pub(super) edits: usize,
    /// Set by every query, cleared by every insertion: an addition to a tree
    /// nobody has queried since the last one is a bulk load, which a rebuild
    /// serves better than one O(n) re-collapse per instance.
    pub(super) queried: AtomicBool,
}

const NO_GROUP: u32 = u32::MAX;

/// The top level's build: obvhs's medium preset with one group per leaf, a
/// wider PLOC search and much more reinsertion. Every instance in a ray's
/// leaf costs an f64 sphere test and a local ray, so small leaves pay; and
/// since additions to a built tree are inserted ([`TopLevel::insert`]), the
/// build is paid at load and after many edits, not per added object, so it
/// can buy quality (ARCHITECTURE.md, "Edits", has the figures).
const TOP_LEVEL_BUILD: BvhBuildParams = BvhBuildParams {
    max_prims_per_leaf: 1,
    reinsertion_batch_ratio: 2.0,
    ploc_search_distance: PlocSearchDistance::High,
    post_collapse_reinsertion_batch_ratio_multiplier: 0.0,
    ..BvhBuildParams::medium_build()
};

impl std::fmt::Debug for TopLevel {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("TopLevel")
            .field("groups", &self.group_box.len())
            .field("bvh8_nodes", &self.wide.len())
            .finish()
    }
}

impl TopLevel {
    pub(super) fn build(instances: &[Option<Instance>], models: &[Model]) -> Self {
        // One hash look-up per instance; everything after indexes by group.
        let mut group_index: HashMap<[u32; 6], u32> = HashMap::new();
        let mut group_box = Vec::new();
        let mut group_of = vec![NO_GROUP; instances.len()];
        let mut group_size: Vec<u32> = Vec::new();
        for (i, inst) in instances.iter().enumerate() {
            let Some(inst) = inst else { continue };
            let b = world_box(inst, models);
            let key = [b.min.x, b.min.y, b.min.z, b.max.x, b.max.y, b.max.z].map(f32::to_bits);
            let g = *group_index.entry(key).or_insert_with(|| {
                group_box.push(b);
                group_size.push(0);
                group_box.len() as u32 - 1
            });
            group_size[g as usize] += 1;
            group_of[i] = g;
        }
        // Instances sorted by group (a counting sort), in id order within one.
        let mut group_start = vec![0];
        for size in &group_size {
            group_start.push(group_start.last().unwrap() + size);
        }
        let mut next = group_start.clone();
        let mut group_list = vec![0; *group_start.last().unwrap() as usize];
        for (i, &g) in group_of.iter().enumerate() {
            if g != NO_GROUP {
                group_list[next[g as usize] as usize] = i as u32;
                next[g as usize] += 1;
            }
        }
        // Grown by distinct amounts so that PLOC's merge costs cannot tie
        // (a regular row of equal objects, near-duplicates): see `tie_broken`.
        let boxes: Vec<_> = group_box
            .iter()
            .enumerate()
            .map(|(g, b)| bvh::tie_broken(to_obvhs(*b), g))
            .collect();
        let bvh = if boxes.is_empty() {
            Bvh2::default()
        } else {
            build_bvh2(&boxes, TOP_LEVEL_BUILD, &mut Duration::default())
        };
        let mut top = Self {
            bvh,
            wide: Bvh8::default(),
            lane_of: Vec::new(),
            members: Vec::new(),
            group_start,
            group_list,
            group_box,
            group_of,
            edits: 0,
            queried: AtomicBool::new(false),
        };
        top.collapse();
        top
    }

    /// Everything queries read, from the BVH2 and the groups: the 8-wide
    /// tree, the lanes of the BVH2's nodes, and the members in leaf order.
    /// O(n), a few per cent of a build.
    fn collapse(&mut self) {
        self.bvh.init_parents_if_uninit();
        self.bvh.init_primitives_to_nodes_if_uninit();
        let mut slot_start = vec![0];
        self.members.clear();
        for &g in &self.bvh.primitive_indices {
            let g = g as usize;
            let range = self.group_start[g] as usize..self.group_start[g + 1] as usize;
            self.members.extend(&self.group_list[range]);
            slot_start.push(self.members.len() as u32);
        }
        // No small subtrees merged into leaves: each instance of a leaf
        // costs a bounding-sphere test, and at 1e5 instances merging was no
        // faster.
        let (mut wide, lane_of) = Bvh8::collapse_with_lanes(&self.bvh, 0);
        wide.remap_leaves(|first, count| {
            let start = slot_start[first as usize];
            (start, slot_start[(first + count) as usize] - start)
        });
        // What a walk of the tree leads to: its nodes, the member list and
        // the instance records.
        let reached = self.members.len() * (4 + std::mem::size_of::<Instance>());
        self.wide = wide.prefetch_when(reached);
        self.lane_of = lane_of;
    }

    /// The instances of a leaf of `wide`, from its range `(first, count)`.
    pub fn members(&self, first: u32, count: u32) -> &[u32] {
        &self.members[first as usize..(first + count) as usize]
    }

    /// Notes that a query is using this tree (see `queried`).
    pub(super) fn mark_queried(&self) {
        if !self.queried.load(Ordering::Relaxed) {
            self.queried.store(true, Ordering::Relaxed);
        }
    }

    /// Adds `instance` with world box `b` as a group of its own: obvhs's
    /// insertion (a greedy search for the best sibling, with rotations),
    /// then [`TopLevel::collapse`]. Returns `false`, changing nothing, when
    /// a rebuild serves better: an empty tree, a bulk load (no query since
    /// the last insertion), or a worn tree ([`TopLevel::worn`]).
    pub(super) fn insert(&mut self, instance: usize, b: Aabb) -> bool {
        let groups = self.group_box.len();
        if groups == 0 || !*self.queried.get_mut() || self.worn() {
            return false;
        }
        let g = groups as u32;
        self.group_box.push(b);
        self.group_list.push(instance as u32);
        self.group_start.push(self.group_list.len() as u32);
        if self.group_of.len() <= instance {
            self.group_of.resize(instance + 1, NO_GROUP);
        }
        self.group_of[instance] = g;
        self.bvh
            .insert_primitive(bvh::tie_broken(to_obvhs(b), groups), g);
        self.collapse();
        self.edits += 1;
        *self.queried.get_mut() = false;
        true
    }

    /// Grows the group box of `instance` to hold `b` and refits the path to
    /// the root. Returns `false` when the instance is not in this tree or
    /// the tree is worn ([`TopLevel::worn`]).
    pub(super) fn grow(&mut self, instance: usize, b: Aabb) -> bool {
        let Some(&g) = self.group_of.get(instance) else {
            return false;
        };
        if g == NO_GROUP || self.worn() {
            return false;
        }
        let g = g as usize;
        self.group_box[g] = self.group_box[g].union(b);
        let mut node = self.bvh.primitives_to_nodes[g] as usize;
        let n = &self.bvh.nodes[node];
        let leaf_box = (n.first_index..n.first_index + n.prim_count)
            .map(|s| self.group_box[self.bvh.primitive_indices[s as usize] as usize])
            .fold(Aabb::EMPTY, Aabb::union);
        self.bvh.nodes[node].set_aabb(to_obvhs(leaf_box));
        self.wide
            .refit_lane(self.lane_of[node], self.bvh.nodes[node].aabb());
        while node != 0 {
            node = self.bvh.parents[node] as usize;
            let first = self.bvh.nodes[node].first_index as usize;
            let u = self.bvh.nodes[first]
                .aabb()
                .union(self.bvh.nodes[first + 1].aabb());
            self.bvh.nodes[node].set_aabb(u);
            self.wide.refit_lane(self.lane_of[node], &u);
        }
        self.edits += 1;
        true
    }

    /// More refits and insertions than the tree's quality lasts (grown
    /// boxes overlap, inserted leaves sit where a build would not put
    /// them): the next edit drops it for a rebuild.
    pub(super) fn worn(&self) -> bool {
        self.edits > 64 + self.group_box.len() / 4
    }
}

pub(super) fn world_box(inst: &Instance, models: &[Model]) -> Aabb {
    models[inst.model.0 as usize]
        .aabb()
        .transformed(&inst.world_from_local)
}
