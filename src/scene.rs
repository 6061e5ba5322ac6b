//! The scene: shared models, their instances, and the top-level BVH over the
//! instances' world bounds.

use std::collections::HashMap;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::OnceLock;
use std::time::Duration;

use glam::{Affine3A, Mat3A};
use obvhs::{bvh2::builder::build_bvh2, bvh2::Bvh2, ploc::PlocSearchDistance, BvhBuildParams};
use thiserror::Error;

use crate::bounds::{Aabb, BoundingSphere};
use crate::bvh::{self, to_obvhs, Bvh8, LaneRef};
use crate::model::Model;

/// Index of a model in its [`Scene`].
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub struct ModelId(pub u32);

/// A stable instance id: never reused within a scene, even after removal.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub struct InstanceId(pub u32);

/// Where an instance came from, so that tools can name it in the file's
/// terms.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash)]
pub enum Source {
    /// Made in code.
    #[default]
    Code,
    /// Model `model` of a source in model order (OBJ: the order tobj returns
    /// models; the built-in scene: its model list).
    Model {
        /// Index in the source's model order.
        model: usize,
    },
    /// A glTF node's mesh primitive.
    Gltf {
        /// glTF node index.
        node: usize,
        /// Primitive index within the node's mesh.
        primitive: usize,
    },
}

/// Why an edit was refused. The scene is unchanged after any error.
#[derive(Debug, Error, Clone, PartialEq)]
pub enum SceneError {
    /// The model id does not name a model of this scene.
    #[error("unknown model {0:?}")]
    UnknownModel(ModelId),
    /// The instance id does not name a live instance.
    #[error("unknown instance {0:?}")]
    UnknownInstance(InstanceId),
    /// The transform has a NaN or infinite entry.
    #[error("transform is not finite")]
    NonFiniteTransform,
    /// The linear part cannot be inverted (determinant {0:e} is zero or its
    /// inverse is not finite).
    #[error("transform is singular (determinant {0:e})")]
    SingularTransform(f32),
}

/// One placement of a model. Tens of bytes: never a copy of geometry.
#[derive(Clone, Debug)]
pub struct Instance {
    /// The model placed.
    pub model: ModelId,
    /// Model-to-world, `T_w · R_w · S_w` in general form (shear and mirroring
    /// allowed).
    pub world_from_local: Affine3A,
    /// The cached inverse of `world_from_local`.
    pub local_from_world: Affine3A,
    /// The cached normal matrix `(L⁻¹)ᵀ` of the linear part `L`: takes a
    /// model-space normal to a (not unit) world normal of the same surface.
    /// Multiply by the sign of `det L` for the world winding's side
    /// ([`Instance::is_mirrored`]).
    pub normal_matrix: Mat3A,
    /// Only rays whose settings' mask shares a bit with this are tested.
    pub mask: u32,
    /// Where the instance came from.
    pub source: Source,
    /// World-space bounding sphere (the model's, transformed and padded).
    pub(crate) world_sphere: BoundingSphere,
    /// `det L < 0`, cached with the transform.
    mirrored: bool,
}

impl Instance {
    /// `true` when the transform mirrors (negative determinant): winding and
    /// tangent handedness flip in world space.
    pub fn is_mirrored(&self) -> bool {
        self.mirrored
    }

    /// An instance of `model` (whose id is `id`) with everything cached
    /// from its transform; a non-finite or singular transform is refused.
    fn new(
        id: ModelId,
        world_from_local: Affine3A,
        mask: u32,
        source: Source,
        model: &Model,
    ) -> Result<Self, SceneError> {
        if !world_from_local.is_finite() {
            return Err(SceneError::NonFiniteTransform);
        }
        let det = world_from_local.matrix3.determinant();
        let local_from_world = world_from_local.inverse();
        if det == 0.0 || !local_from_world.is_finite() {
            return Err(SceneError::SingularTransform(det));
        }
        Ok(Self {
            model: id,
            world_from_local,
            local_from_world,
            normal_matrix: local_from_world.matrix3.transpose(),
            mask,
            source,
            world_sphere: model.bounding_sphere().transformed(&world_from_local),
            mirrored: det < 0.0,
        })
    }
}

/// Models, instances and the top-level BVH.
///
/// Queries take `&self` and are safe from many threads at once. Every edit
/// takes `&mut self` and the next query sees it: moves refit the top level in
/// place (boxes only grow, so it stays conservative); additions drop it, and
/// the first query after rebuilds it once (`OnceLock`).
#[derive(Debug, Default)]
pub struct Scene {
    pub(crate) models: Vec<Model>,
    pub(crate) instances: Vec<Option<Instance>>,
    pub(crate) top: OnceLock<TopLevel>,
}

/// The top-level BVH. Its primitives are *groups* of instances whose world
/// boxes are bit-identical: obvhs's PLOC builder degenerates into a chain on
/// many identical boxes (FACTS.md trap 3: depth n, quadratic build, stack
/// overflow), so duplicates placed in the same spot share one leaf entry.
pub(crate) struct TopLevel {
    /// obvhs's tree, kept for refits and insertions (obvhs keeps its
    /// `parents` and `primitives_to_nodes` valid through both).
    bvh: Bvh2,
    /// Its 8-wide collapse, which queries walk (FACTS: one 4-wide node test
    /// does the work of about three BVH2 visits; eight-wide nodes shorten
    /// the chain of dependent node loads again: README).
    pub wide: Bvh8,
    /// The lane of `wide` holding each BVH2 node's box.
    lane_of: Vec<LaneRef>,
    /// The instances of every group, groups in leaf-slot order; the leaves
    /// of `wide` are ranges of this list (not of slots), so a query goes
    /// from a leaf straight to its instances: two dependent cache misses
    /// fewer per leaf than through `primitive_indices` and a group table
    /// (10^5 instances: 1,158 → 1,015 ns per pick, medians of 7 runs).
    members: Vec<u32>,
    /// The instances of group `g`: `group_list[group_start[g]..group_start[g + 1]]`.
    group_start: Vec<u32>,
    group_list: Vec<u32>,
    group_box: Vec<Aabb>,
    group_of: Vec<u32>,
    /// Moves refitted and additions inserted since the build (see
    /// [`TopLevel::worn`]).
    edits: usize,
    /// Set by every query, cleared by every insertion: an addition to a tree
    /// nobody has queried since the last one is a bulk load, which a rebuild
    /// serves better than one O(n) re-collapse per instance.
    queried: AtomicBool,
}

const NO_GROUP: u32 = u32::MAX;

/// The top level's build: obvhs's medium preset with one group per leaf,
/// a wider PLOC search and much more reinsertion. Every instance a ray's
/// leaf holds costs an f64 sphere test and a local ray, so small leaves
/// pay; measured by callgrind against `very_fast` (up to 8 per leaf): 1e5
/// instances 8,794 → 6,202 instructions per pick, 100 instances 5,203 →
/// 4,602. Additions to a built tree are inserted rather than rebuilt
/// ([`TopLevel::insert`]), so the build is paid at load and after many
/// edits, not per added object, and buys quality: per pick at 1e5 instances
/// (cachegrind, 2 MB L2), medium's 5 % reinsertion gave 3,923 instructions
/// and 14.4 L2 misses, half the nodes 3,722 and 12.3, twice the nodes with
/// the `High` search 3,485 and 8.7 (wall time −6 % warm, −3 % cold, 1e2
/// instances unchanged), four times 3,422 and 7.3; the build of 1e5
/// instances took 105, 225, 490 and 730 ms.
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
    fn build(instances: &[Option<Instance>], models: &[Model]) -> Self {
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
    fn mark_queried(&self) {
        if !self.queried.load(Ordering::Relaxed) {
            self.queried.store(true, Ordering::Relaxed);
        }
    }

    /// Adds `instance` with world box `b` as a group of its own: obvhs's
    /// insertion (a greedy search for the best sibling, with rotations),
    /// then [`TopLevel::collapse`]. Returns `false`, changing nothing, when
    /// a rebuild serves better: an empty tree, a bulk load (no query since
    /// the last insertion), or a worn tree ([`TopLevel::worn`]).
    fn insert(&mut self, instance: usize, b: Aabb) -> bool {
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
    fn grow(&mut self, instance: usize, b: Aabb) -> bool {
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
    fn worn(&self) -> bool {
        self.edits > 64 + self.group_box.len() / 4
    }
}

fn world_box(inst: &Instance, models: &[Model]) -> Aabb {
    models[inst.model.0 as usize]
        .aabb()
        .transformed(&inst.world_from_local)
}

impl Scene {
    /// An empty scene.
    pub fn new() -> Self {
        Self::default()
    }

    /// Adds a model; any number of instances may share it.
    pub fn add_model(&mut self, model: Model) -> ModelId {
        self.models.push(model);
        ModelId(self.models.len() as u32 - 1)
    }

    /// Places `model` with `world_from_local` (mask `u32::MAX`, source
    /// [`Source::Code`]).
    pub fn add_instance(
        &mut self,
        model: ModelId,
        world_from_local: Affine3A,
    ) -> Result<InstanceId, SceneError> {
        self.add_instance_with(model, world_from_local, u32::MAX, Source::Code)
    }

    /// Places `model` with a mask and a source.
    pub fn add_instance_with(
        &mut self,
        model: ModelId,
        world_from_local: Affine3A,
        mask: u32,
        source: Source,
    ) -> Result<InstanceId, SceneError> {
        let m = self
            .models
            .get(model.0 as usize)
            .ok_or(SceneError::UnknownModel(model))?;
        let instance = Instance::new(model, world_from_local, mask, source, m)?;
        let b = world_box(&instance, &self.models);
        self.instances.push(Some(instance));
        let index = self.instances.len() - 1;
        if let Some(top) = self.top.get_mut() {
            if !top.insert(index, b) {
                self.top.take();
            }
        }
        Ok(InstanceId(index as u32))
    }

    /// Moves an instance. The next query sees the new transform.
    pub fn set_transform(
        &mut self,
        id: InstanceId,
        world_from_local: Affine3A,
    ) -> Result<(), SceneError> {
        let inst = self
            .instances
            .get_mut(id.0 as usize)
            .and_then(Option::as_mut)
            .ok_or(SceneError::UnknownInstance(id))?;
        let model = &self.models[inst.model.0 as usize];
        // All or nothing: on an error the instance is left as it was.
        *inst = Instance::new(inst.model, world_from_local, inst.mask, inst.source, model)?;
        let b = world_box(inst, &self.models);
        if let Some(top) = self.top.get_mut() {
            // Refit in place while the tree's quality lasts; after many edits
            // (grown boxes overlap) rebuild on the next query.
            if !top.grow(id.0 as usize, b) {
                self.top.take();
            }
        }
        Ok(())
    }

    /// Sets an instance's mask.
    pub fn set_mask(&mut self, id: InstanceId, mask: u32) -> Result<(), SceneError> {
        self.instance_mut(id)?.mask = mask;
        Ok(())
    }

    /// Removes an instance; its id is never reused.
    pub fn remove_instance(&mut self, id: InstanceId) -> Result<Instance, SceneError> {
        let removed = self
            .instances
            .get_mut(id.0 as usize)
            .and_then(Option::take)
            .ok_or(SceneError::UnknownInstance(id))?;
        // The top level still lists it; queries skip removed slots.
        Ok(removed)
    }

    fn instance_mut(&mut self, id: InstanceId) -> Result<&mut Instance, SceneError> {
        self.instances
            .get_mut(id.0 as usize)
            .and_then(Option::as_mut)
            .ok_or(SceneError::UnknownInstance(id))
    }

    /// A live instance.
    pub fn instance(&self, id: InstanceId) -> Option<&Instance> {
        self.instances.get(id.0 as usize).and_then(Option::as_ref)
    }

    /// Live instances with their ids, in id order.
    pub fn instances(&self) -> impl Iterator<Item = (InstanceId, &Instance)> {
        self.instances
            .iter()
            .enumerate()
            .filter_map(|(i, inst)| inst.as_ref().map(|inst| (InstanceId(i as u32), inst)))
    }

    /// A model.
    pub fn model(&self, id: ModelId) -> Option<&Model> {
        self.models.get(id.0 as usize)
    }

    /// All models in id order.
    pub fn models(&self) -> &[Model] {
        &self.models
    }

    /// World-space bounds of every live instance (empty box for none).
    pub fn world_bounds(&self) -> Aabb {
        self.instances()
            .map(|(_, inst)| world_box(inst, &self.models))
            .fold(Aabb::EMPTY, Aabb::union)
    }

    /// The world-space box of an instance.
    pub fn instance_bounds(&self, id: InstanceId) -> Option<Aabb> {
        self.instance(id).map(|inst| world_box(inst, &self.models))
    }

    pub(crate) fn top_level(&self) -> &TopLevel {
        let top = self
            .top
            .get_or_init(|| TopLevel::build(&self.instances, &self.models));
        top.mark_queried();
        top
    }

    /// Builds the top-level BVH now if an edit dropped it (queries do it on
    /// first need; call this to keep that cost off an interactive query).
    pub fn commit(&self) {
        self.top_level();
    }

    /// Total triangles over live instances (instanced count).
    pub fn instanced_triangles(&self) -> usize {
        self.instances()
            .map(|(_, i)| self.models[i.model.0 as usize].mesh().triangles().len())
            .sum()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::mesh::Mesh;
    use glam::Vec3;

    /// A scene with one one-triangle model, and a seeded source of random
    /// translations within a cube of the given size.
    fn one_triangle_scene(seed: u64) -> (Scene, ModelId, impl FnMut(f32) -> Affine3A) {
        let mesh = Mesh::new(vec![Vec3::ZERO, Vec3::X, Vec3::Y], vec![[0, 1, 2]]).unwrap();
        let mut scene = Scene::new();
        let m = scene.add_model(Model::new(mesh));
        let mut rng = crate::rng::SplitMix64::new(seed);
        let random_place = move |scale: f32| {
            let p = Vec3::new(rng.next_f32(), rng.next_f32(), rng.next_f32());
            Affine3A::from_translation(p * scale)
        };
        (scene, m, random_place)
    }

    /// The property traversal needs of the built top level: every lane of
    /// the 8-wide tree holds the world boxes of the instances beneath it,
    /// recomputed from the instances (not from either tree).
    fn lanes_hold_their_instances(scene: &Scene) -> Result<(), String> {
        let top = scene.top.get().ok_or("no top level")?;
        let leaf_box = |first: u32, count: u32| {
            let b = top
                .members(first, count)
                .iter()
                .map(|&i| world_box(scene.instances[i as usize].as_ref().unwrap(), &scene.models))
                .fold(Aabb::EMPTY, Aabb::union);
            to_obvhs(b)
        };
        top.wide.check_holds_leaves(&leaf_box)
    }

    #[test]
    fn a_regular_row_of_instances_builds_a_shallow_top_level() {
        // Regression: equal boxes in a row tie PLOC's merge costs; one pair
        // merged per pass, ~n passes of O(n): 10^5 in a row took 38 s. Not a
        // timing assertion: obvhs records the pass count in `max_depth`
        // (= max(96, passes + 1)); a balanced build of 2·10^4 boxes needs a
        // few dozen passes, the tie chain about 10^4.
        let (mut scene, m, _) = one_triangle_scene(0);
        for i in 0..20_000 {
            let xf = Affine3A::from_translation(Vec3::X * (3 * i) as f32);
            scene.add_instance(m, xf).unwrap();
        }
        let top = scene.top_level();
        assert!(top.bvh.max_depth <= 96, "{} PLOC passes", top.bvh.max_depth);
        let depth = bvh::depth(&top.bvh);
        assert!(depth <= 96, "depth {depth}");
    }

    /// Additions to a queried tree are inserted, not rebuilt: after each,
    /// the tree is still there, every live instance is in exactly one leaf,
    /// and every lane holds the world boxes of the instances beneath it
    /// (recomputed from the instances). Two additions with no query between
    /// them (a bulk load) drop the tree for one rebuild instead.
    #[test]
    fn additions_to_a_queried_tree_are_inserted_and_bulk_loads_rebuild() {
        let (mut scene, m, mut random_place) = one_triangle_scene(5);
        for _ in 0..300 {
            scene.add_instance(m, random_place(100.0)).unwrap();
        }
        scene.commit();
        for k in 0..100 {
            scene.add_instance(m, random_place(130.0)).unwrap();
            let top = scene.top.get().expect("inserted, not dropped");
            let mut seen = top.members.clone();
            seen.sort_unstable();
            let live: Vec<u32> = (0..scene.instances.len() as u32).collect();
            assert_eq!(seen, live, "after addition {k}");
            if let Err(e) = lanes_hold_their_instances(&scene) {
                panic!("after addition {k}: {e}");
            }
            scene.commit(); // a query between additions
        }
        scene.add_instance(m, random_place(100.0)).unwrap();
        assert!(
            scene.top.get().is_some(),
            "the first of a burst is inserted"
        );
        scene.add_instance(m, random_place(100.0)).unwrap();
        assert!(scene.top.get().is_none(), "a burst rebuilds once");
    }

    /// Insertion into the smallest trees (a root that is itself a leaf, then
    /// two and three leaves), each followed by picks that must find every
    /// instance at its own place: the edge cases of obvhs's insertion.
    #[test]
    fn insertions_into_one_leaf_trees_keep_every_instance_pickable() {
        let (mut scene, m, _) = one_triangle_scene(0);
        let place = |k: usize| Affine3A::from_translation(Vec3::X * (3 * k) as f32);
        scene.add_instance(m, place(0)).unwrap();
        for k in 1..6 {
            scene.commit();
            let id = scene.add_instance(m, place(k)).unwrap();
            assert!(scene.top.get().is_some(), "addition {k} was inserted");
            lanes_hold_their_instances(&scene).unwrap();
            for j in 0..=k {
                let o = Vec3::new((3 * j) as f32 + 0.25, 0.25, 5.0);
                let ray = crate::query::Ray::new(o, -Vec3::Z);
                let hit = scene.cast_ray(&ray, &Default::default());
                assert_eq!(hit.map(|h| h.instance.0), Some(j as u32), "k {k} j {j}");
            }
            assert_eq!(id.0, k as u32);
        }
    }

    /// What an instance caches from its transform, after every move, judged
    /// by properties rather than formulas: the normal matrix keeps normals
    /// perpendicular to transformed tangent directions, and `is_mirrored`
    /// is the orientation of the transformed axes (triple product in f64).
    #[test]
    fn cached_normal_matrix_and_mirror_follow_every_move() {
        let (mut scene, m, _) = one_triangle_scene(0);
        let id = scene.add_instance(m, Affine3A::IDENTITY).unwrap();
        let mut rng = crate::rng::SplitMix64::new(3);
        let mut v = || Vec3::new(rng.next_f32(), rng.next_f32(), rng.next_f32()) * 2.0 - 1.0;
        let mut mirrored_seen = [false; 2];
        for k in 0..500 {
            let (a, b, c) = (v(), v(), v());
            if a.cross(b).dot(c).abs() < 0.05 {
                continue; // too close to singular to judge in f32
            }
            scene
                .set_transform(
                    id,
                    Affine3A::from_cols(a.into(), b.into(), c.into(), v().into()),
                )
                .unwrap();
            let inst = scene.instance(id).unwrap();
            let det = a.as_dvec3().cross(b.as_dvec3()).dot(c.as_dvec3());
            assert_eq!(inst.is_mirrored(), det < 0.0, "move {k}");
            mirrored_seen[inst.is_mirrored() as usize] = true;
            let n = v().normalize();
            let t = n.any_orthonormal_vector();
            let (wn, wt) = (
                inst.normal_matrix * n,
                inst.world_from_local.transform_vector3(t),
            );
            let cos = wn.dot(wt) / (wn.length() * wt.length());
            assert!(cos.abs() < 1e-4, "move {k}: cos {cos}");
        }
        assert_eq!(mirrored_seen, [true, true]);
    }

    /// Refits change the BVH2's boxes in place and copy each into the lane
    /// of the 8-wide tree queries walk; after every move each lane must
    /// still hold the world boxes of all instances beneath it (recomputed
    /// from the instances, not from either tree).
    #[test]
    fn refits_keep_every_lane_holding_its_instances() {
        let (mut scene, m, mut random_place) = one_triangle_scene(8);
        let ids: Vec<_> = (0..500)
            .map(|_| scene.add_instance(m, random_place(100.0)).unwrap())
            .collect();
        scene.commit();
        for (k, &id) in ids.iter().cycle().step_by(7).take(100).enumerate() {
            scene.set_transform(id, random_place(120.0)).unwrap();
            assert!(scene.top.get().is_some(), "refitted in place, not dropped");
            if let Err(e) = lanes_hold_their_instances(&scene) {
                panic!("after move {k}: {e}");
            }
        }
    }
}
