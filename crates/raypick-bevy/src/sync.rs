//! The raypick [`Scene`] kept in step with the world: one model per `Mesh`
//! asset that some entity uses, one instance per entity with [`Mesh3d`] and
//! [`GlobalTransform`].

use std::collections::{HashMap, HashSet};

use bevy_asset::{AssetEvent, AssetId, Assets};
use bevy_ecs::entity::{EntityHashMap, EntityHashSet};
use bevy_ecs::message::{MessageCursor, Messages};
use bevy_ecs::prelude::*;
use bevy_mesh::{Mesh, Mesh3d};
use bevy_picking::mesh_picking::ray_cast::RayCastBackfaces;
use bevy_transform::components::GlobalTransform;
use raypick::{InstanceId, Model, ModelId, Scene, Source};
use tracing::{debug, warn};

use crate::convert::to_raypick_mesh;

/// Mask bit of instances whose entity has no [`RayCastBackfaces`]: the
/// backend's settings decide their faces.
pub(crate) const MASK_DEFAULT_FACES: u32 = 1;
/// Mask bit of instances whose entity has [`RayCastBackfaces`]: both faces
/// are always hit, as in Bevy's backend.
pub(crate) const MASK_BOTH_FACES: u32 = 2;

/// The raypick scene the backend and [`RaypickRayCast`](crate::RaypickRayCast)
/// cast against, updated by [`sync_scene`] before the picking backends run.
///
/// Models are keyed by mesh asset and shared by every entity using the
/// asset; an edited asset replaces its model in place (the instances keep
/// their ids). Entities whose mesh is not loaded yet, cannot be read or
/// converted, or whose transform is singular have no instance until that
/// changes.
#[derive(Resource, Default)]
pub struct RaypickScene {
    scene: Scene,
    models: HashMap<AssetId<Mesh>, ModelSlot>,
    entities: EntityHashMap<Tracked>,
    /// `owners[i]` is the entity of instance `i` ([`Entity::PLACEHOLDER`]
    /// once removed; raypick never reuses instance ids).
    owners: Vec<Entity>,
    /// Models of assets that were removed or became unusable, reused by the
    /// next new asset (raypick does not remove models).
    free_models: Vec<ModelId>,
    /// Assets already warned about, so a bad mesh is noted once.
    noted: HashSet<AssetId<Mesh>>,
    /// Live instances with [`MASK_BOTH_FACES`].
    both_faces: usize,
    /// Shared by both runs of [`sync_scene`], so each asset event is
    /// handled once.
    mesh_events: MessageCursor<AssetEvent<Mesh>>,
}

#[derive(Default)]
struct ModelSlot {
    model: Option<ModelId>,
    users: EntityHashSet,
}

struct Tracked {
    mesh: AssetId<Mesh>,
    instance: Option<InstanceId>,
    both_faces: bool,
}

impl RaypickScene {
    /// The raypick scene.
    pub fn scene(&self) -> &Scene {
        &self.scene
    }

    /// The entity an instance stands for.
    pub fn entity(&self, instance: InstanceId) -> Option<Entity> {
        self.owners
            .get(instance.0 as usize)
            .copied()
            .filter(|&e| e != Entity::PLACEHOLDER)
    }

    /// The instance of an entity, if it has one.
    pub fn instance(&self, entity: Entity) -> Option<InstanceId> {
        self.entities.get(&entity).and_then(|t| t.instance)
    }

    /// The model of a mesh asset, if some entity uses it and it converted.
    pub fn model(&self, mesh: AssetId<Mesh>) -> Option<ModelId> {
        self.models.get(&mesh).and_then(|slot| slot.model)
    }

    /// Whether some live instance has [`RayCastBackfaces`].
    pub(crate) fn has_both_faces(&self) -> bool {
        self.both_faces > 0
    }

    fn add_instance(&mut self, entity: Entity, transform: &GlobalTransform) {
        let Some(tracked) = self.entities.get_mut(&entity) else {
            return;
        };
        let Some(model) = self.models.get(&tracked.mesh).and_then(|s| s.model) else {
            return;
        };
        let mask = if tracked.both_faces {
            MASK_BOTH_FACES
        } else {
            MASK_DEFAULT_FACES
        };
        match self
            .scene
            .add_instance_with(model, transform.affine(), mask, Source::Code)
        {
            Ok(id) => {
                tracked.instance = Some(id);
                self.both_faces += usize::from(tracked.both_faces);
                let i = id.0 as usize;
                if self.owners.len() <= i {
                    self.owners.resize(i + 1, Entity::PLACEHOLDER);
                }
                self.owners[i] = entity;
            }
            Err(e) => debug!("entity {entity} is not pickable: {e}"),
        }
    }

    fn remove_instance(&mut self, entity: Entity) {
        let Some(tracked) = self.entities.get_mut(&entity) else {
            return;
        };
        if let Some(id) = tracked.instance.take() {
            self.both_faces -= usize::from(tracked.both_faces);
            self.owners[id.0 as usize] = Entity::PLACEHOLDER;
            // Tracked instances are live: removal cannot fail.
            let _ = self.scene.remove_instance(id);
        }
    }

    fn untrack(&mut self, entity: Entity) {
        self.remove_instance(entity);
        if let Some(tracked) = self.entities.remove(&entity) {
            if let Some(slot) = self.models.get_mut(&tracked.mesh) {
                slot.users.remove(&entity);
            }
        }
    }

    /// Converts the asset `id` (again) and places or drops the instances of
    /// its users to match.
    fn rebuild_model(
        &mut self,
        id: AssetId<Mesh>,
        meshes: &Assets<Mesh>,
        transforms: &Query<&GlobalTransform, With<Mesh3d>>,
    ) {
        let Some(slot) = self.models.get(&id) else {
            return;
        };
        let built = match meshes.get(id).map(to_raypick_mesh) {
            Some(Ok(mesh)) => Some(Model::new(mesh)),
            Some(Err(e)) => {
                if self.noted.insert(id) {
                    warn!("mesh {id} is not pickable: {e}");
                }
                None
            }
            // Not loaded yet, or removed: its users wait for it.
            None => None,
        };
        let users: Vec<Entity> = slot.users.iter().copied().collect();
        match (slot.model, built) {
            (Some(m), Some(model)) => {
                // Same id, so the instances stay and see the new geometry.
                let _ = self.scene.replace_model(m, model);
            }
            (None, Some(model)) => {
                let m = match self.free_models.pop() {
                    Some(m) => {
                        let _ = self.scene.replace_model(m, model);
                        m
                    }
                    None => self.scene.add_model(model),
                };
                self.slot(id).model = Some(m);
                for e in users {
                    if let Ok(t) = transforms.get(e) {
                        self.add_instance(e, t);
                    }
                }
            }
            (Some(m), None) => {
                for e in users {
                    self.remove_instance(e);
                }
                self.slot(id).model = None;
                self.free_models.push(m);
            }
            (None, None) => {}
        }
    }

    fn slot(&mut self, id: AssetId<Mesh>) -> &mut ModelSlot {
        self.models.entry(id).or_default()
    }

    /// Tracks `entity` (new, or with a new mesh, transform or face flag).
    fn update_entity(
        &mut self,
        entity: Entity,
        mesh: AssetId<Mesh>,
        transform: &GlobalTransform,
        both_faces: bool,
        meshes: &Assets<Mesh>,
        transforms: &Query<&GlobalTransform, With<Mesh3d>>,
    ) {
        if let Some(tracked) = self.entities.get(&entity) {
            if tracked.mesh == mesh && tracked.both_faces == both_faces {
                if let Some(id) = tracked.instance {
                    let affine = transform.affine();
                    let moved = self
                        .scene
                        .instance(id)
                        .is_some_and(|i| i.world_from_local != affine);
                    if moved && self.scene.set_transform(id, affine).is_err() {
                        // Became singular or non-finite: unpickable until fixed.
                        self.remove_instance(entity);
                    }
                } else {
                    self.add_instance(entity, transform);
                }
                return;
            }
            self.untrack(entity);
        }
        self.entities.insert(
            entity,
            Tracked {
                mesh,
                instance: None,
                both_faces,
            },
        );
        let slot = self.slot(mesh);
        slot.users.insert(entity);
        if slot.model.is_none() && slot.users.len() == 1 {
            // First user of this asset: convert it now (later users share it).
            self.rebuild_model(mesh, meshes, transforms);
        }
        if self.entities[&entity].instance.is_none() {
            self.add_instance(entity, transform);
        }
    }
}

/// Entities whose instance may need an edit: a new or swapped mesh, a
/// move, `RayCastBackfaces` added.
type Edited = Or<(
    Changed<Mesh3d>,
    Changed<GlobalTransform>,
    Added<RayCastBackfaces>,
)>;

/// Brings [`RaypickScene`] up to date with the world: entities and
/// components removed, mesh assets added, edited or removed, entities
/// added or moved, [`RayCastBackfaces`] added or removed.
///
/// [`RaypickPlugin`](crate::RaypickPlugin) runs it twice a frame: in
/// `PostUpdate` after transform propagation and the asset events, so the
/// scene matches the frame's world at its end, and in `PreUpdate` before
/// the backend, for what changed between frames. The second run finds
/// little to do: the asset events are read once through a cursor shared by
/// both, and unmoved instances are left alone.
#[allow(clippy::too_many_arguments)]
pub fn sync_scene(
    mut state: ResMut<RaypickScene>,
    meshes: Res<Assets<Mesh>>,
    mesh_events: Res<Messages<AssetEvent<Mesh>>>,
    changed: Query<(Entity, &Mesh3d, &GlobalTransform, Has<RayCastBackfaces>), Edited>,
    current: Query<(&Mesh3d, &GlobalTransform, Has<RayCastBackfaces>)>,
    transforms: Query<&GlobalTransform, With<Mesh3d>>,
    mut removed_meshes: RemovedComponents<Mesh3d>,
    mut removed_transforms: RemovedComponents<GlobalTransform>,
    mut removed_backfaces: RemovedComponents<RayCastBackfaces>,
) {
    let state = &mut *state;
    for entity in removed_meshes.read().chain(removed_transforms.read()) {
        if current.get(entity).is_err() {
            state.untrack(entity);
        }
    }
    for entity in removed_backfaces.read() {
        if let Ok((mesh, transform, both_faces)) = current.get(entity) {
            state.update_entity(
                entity,
                mesh.id(),
                transform,
                both_faces,
                &meshes,
                &transforms,
            );
        }
    }
    let mut edited = HashSet::new();
    let mut cursor = std::mem::take(&mut state.mesh_events);
    for event in cursor.read(&mesh_events) {
        match *event {
            AssetEvent::Added { id }
            | AssetEvent::Modified { id }
            | AssetEvent::Removed { id }
            | AssetEvent::LoadedWithDependencies { id } => {
                if edited.insert(id) {
                    state.rebuild_model(id, &meshes, &transforms);
                }
            }
            AssetEvent::Unused { .. } => {}
        }
    }
    state.mesh_events = cursor;
    for (entity, mesh, transform, both_faces) in &changed {
        state.update_entity(
            entity,
            mesh.id(),
            transform,
            both_faces,
            &meshes,
            &transforms,
        );
    }
}
