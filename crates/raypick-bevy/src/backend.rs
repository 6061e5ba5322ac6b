//! The picking backend: every pointer ray of Bevy's [`RayMap`] cast
//! through raypick, sent as [`PointerHits`].

use bevy_camera::visibility::RenderLayers;
use bevy_camera::Camera;
use bevy_ecs::prelude::*;
use bevy_picking::backend::ray::RayMap;
use bevy_picking::backend::{HitData, PointerHits};
use bevy_picking::mesh_picking::{MeshPickingCamera, MeshPickingSettings};
use bevy_picking::Pickable;

use crate::normal::surface_normal;
use crate::ray_cast::{RaypickRayCast, RaypickRayCastSettings};

/// Casts each ray of the [`RayMap`] and sends the [`PointerHits`] Bevy's
/// mesh backend would: the same cameras (active, with
/// [`MeshPickingCamera`] when [`MeshPickingSettings::require_markers`]),
/// the same targets (the camera's [`RenderLayers`], [`Pickable`]'s
/// `is_hoverable`, the marker requirement, the visibility mode), each
/// entity's nearest hit through the first whose `Pickable` blocks lower
/// ones, ordered by the camera's `order`.
///
/// Each [`HitData`] has the world distance as `depth`, the world point,
/// the unit normal of [`surface_normal`], and raypick's full
/// [`Hit`](raypick::Hit) as its extra (`hit_data.extra_as::<raypick::Hit>()`).
#[allow(clippy::too_many_arguments)]
pub fn update_hits(
    backend_settings: Res<MeshPickingSettings>,
    ray_map: Res<RayMap>,
    picking_cameras: Query<(&Camera, Has<MeshPickingCamera>, Option<&RenderLayers>)>,
    pickables: Query<&Pickable>,
    layers: Query<&RenderLayers>,
    mut ray_cast: RaypickRayCast,
    mut pointer_hits: MessageWriter<PointerHits>,
) {
    for (&ray_id, &ray) in ray_map.iter() {
        let Ok((camera, cam_can_pick, cam_layers)) = picking_cameras.get(ray_id.camera) else {
            continue;
        };
        if backend_settings.require_markers && !cam_can_pick {
            continue;
        }
        let cam_layers = cam_layers.cloned().unwrap_or_default();
        let filter = |entity| {
            let marked = !backend_settings.require_markers || pickables.contains(entity);
            // Entities without render layers are on layer 0.
            let entity_layers = layers.get(entity).cloned().unwrap_or_default();
            let hoverable = pickables.get(entity).ok().is_none_or(|p| p.is_hoverable);
            marked && cam_layers.intersects(&entity_layers) && hoverable
        };
        let blocks = |entity| pickables.get(entity).is_ok_and(|p| p.should_block_lower);
        let settings = RaypickRayCastSettings {
            visibility: backend_settings.ray_cast_visibility,
            filter: &filter,
            early_exit_test: &blocks,
        };
        let hits = ray_cast.cast_ray(ray, &settings).to_vec();
        if hits.is_empty() {
            continue;
        }
        let scene = ray_cast.scene().scene();
        let picks = hits
            .iter()
            .map(|(entity, hit)| {
                let normal = surface_normal(scene, hit);
                let data = HitData::new_with_extra(
                    ray_id.camera,
                    hit.t,
                    Some(hit.point),
                    Some(normal),
                    *hit,
                );
                (*entity, data)
            })
            .collect();
        pointer_hits.write(PointerHits::new(ray_id.pointer, picks, camera.order as f32));
    }
}
