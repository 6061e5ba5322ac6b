//! The scene: shared models, their instances, and the top-level BVH over the
//! instances' world bounds.

mod instance;
mod top_level;

#[cfg(test)]
mod tests;

use std::sync::OnceLock;

use glam::Affine3A;
use thiserror::Error;

pub use instance::Instance;
use top_level::world_box;
pub(crate) use top_level::TopLevel;

use crate::bounds::Aabb;
use crate::bvh::BvhStats;
use crate::model::Model;

/// Index of a model in its [`Scene`].
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct ModelId(pub u32);

/// A stable instance id: never reused within a scene, even after removal.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct InstanceId(pub u32);

/// Where an instance came from, so that tools can name it in the file's
/// terms. With `serde` it is `null`, `{"model": k}` or
/// `{"node": n, "primitive": p}`, as in the command's JSON.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(feature = "serde", serde(untagged))]
#[non_exhaustive]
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

impl std::fmt::Display for Source {
    /// `code`, `model 3` or `glTF node 5 primitive 0`.
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            Source::Code => write!(f, "code"),
            Source::Model { model } => write!(f, "model {model}"),
            Source::Gltf { node, primitive } => write!(f, "glTF node {node} primitive {primitive}"),
        }
    }
}

/// Why an edit was refused. The scene is unchanged after any error.
#[derive(Debug, Error, Clone, PartialEq)]
#[non_exhaustive]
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
    /// The transform puts the model's world bounds beyond
    /// [`COORDINATE_LIMIT`](crate::COORDINATE_LIMIT), where the top level's
    /// boxes and the instance's sphere would overflow f32.
    #[error(
        "transform puts the instance's world bounds at {extent:e}, beyond the limit ±{limit:e} (2^40)"
    )]
    WorldBoundsOutOfRange {
        /// The largest world-bound coordinate magnitude (may be infinite).
        extent: f32,
        /// [`COORDINATE_LIMIT`](crate::COORDINATE_LIMIT).
        limit: f32,
    },
}

/// Models, instances and the top-level BVH.
///
/// Queries take `&self` and are safe from many threads at once. Every edit
/// takes `&mut self` and the next query sees it: moves refit the top level in
/// place (boxes only grow, so it stays conservative); an addition to a
/// queried tree is inserted; a burst of additions with no query between
/// drops the tree, and the first query after rebuilds it once (`OnceLock`;
/// [`Scene::commit`] does it ahead of time).
#[derive(Debug, Default)]
pub struct Scene {
    pub(crate) models: Vec<Model>,
    pub(crate) instances: Vec<Option<Instance>>,
    pub(crate) top: OnceLock<TopLevel>,
    /// Edits so far ([`Scene::generation`]).
    generation: u64,
}

impl Scene {
    /// An empty scene.
    pub fn new() -> Self {
        Self::default()
    }

    /// Adds a model; any number of instances may share it.
    pub fn add_model(&mut self, model: Model) -> ModelId {
        self.generation += 1;
        self.models.push(model);
        ModelId(self.models.len() as u32 - 1)
    }

    /// Replaces model `id` (its mesh was edited) and returns the old one.
    /// Every instance of it keeps its id, transform, mask and source; the
    /// next query sees the new geometry. The top level is refitted like a
    /// move (boxes only grow, so it stays conservative) or, once worn,
    /// rebuilt on the next query.
    pub fn replace_model(&mut self, id: ModelId, model: Model) -> Result<Model, SceneError> {
        let slot = self
            .models
            .get_mut(id.0 as usize)
            .ok_or(SceneError::UnknownModel(id))?;
        let old = std::mem::replace(slot, model);
        let model = &self.models[id.0 as usize];
        let mut refitted = true;
        for (index, slot) in self.instances.iter_mut().enumerate() {
            let Some(inst) = slot.as_mut().filter(|inst| inst.model == id) else {
                continue;
            };
            inst.world_sphere = model.bounding_sphere().transformed(&inst.world_from_local);
            let b = model.aabb().transformed(&inst.world_from_local);
            if let Some(top) = self.top.get_mut() {
                refitted = refitted && top.grow(index, b);
            }
        }
        if !refitted {
            self.top.take();
        }
        Ok(old)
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
        self.generation += 1;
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
        self.generation += 1;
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
        self.generation += 1;
        Ok(())
    }

    /// Removes an instance; its id is never reused.
    pub fn remove_instance(&mut self, id: InstanceId) -> Result<Instance, SceneError> {
        let removed = self
            .instances
            .get_mut(id.0 as usize)
            .and_then(Option::take)
            .ok_or(SceneError::UnknownInstance(id))?;
        self.generation += 1;
        // The top level still lists it; queries skip removed slots.
        Ok(removed)
    }

    fn instance_mut(&mut self, id: InstanceId) -> Result<&mut Instance, SceneError> {
        self.instances
            .get_mut(id.0 as usize)
            .and_then(Option::as_mut)
            .ok_or(SceneError::UnknownInstance(id))
    }

    /// A count of the edits made so far (models and instances added,
    /// moved, re-masked or removed; a refused edit does not count): equal
    /// values mean nothing changed between two queries, so cached answers
    /// (a click-cycling list) are still right.
    pub fn generation(&self) -> u64 {
        self.generation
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

    /// Builds now everything queries would build on first need: the
    /// top-level BVH if an edit dropped it, and the BVH of every model not
    /// yet built (in parallel with the `parallel` feature). Call it after
    /// loading or editing to keep that cost off an interactive query;
    /// without it, a query builds the top level and the models its ray
    /// reaches.
    pub fn commit(&self) {
        self.top_level();
        #[cfg(feature = "parallel")]
        {
            use rayon::prelude::*;
            self.models.par_iter().for_each(Model::build);
        }
        #[cfg(not(feature = "parallel"))]
        self.models.iter().for_each(Model::build);
    }

    /// The shape of the top-level BVH over the instances (depth, nodes,
    /// leaves), building it first if an edit dropped it.
    pub fn top_level_stats(&self) -> BvhStats {
        self.top_level().wide.stats()
    }

    /// Total triangles over live instances (instanced count).
    pub fn instanced_triangles(&self) -> usize {
        self.instances()
            .map(|(_, i)| self.models[i.model.0 as usize].mesh().triangles().len())
            .sum()
    }
}
