//! What the editor can point at: the entities of the [`RaypickScene`] that
//! are hoverable and visible, and the queries it runs on them.

use bevy_camera::visibility::{InheritedVisibility, ViewVisibility};
use bevy_ecs::prelude::*;
use bevy_ecs::system::SystemParam;
use bevy_math::Vec2;
use bevy_picking::mesh_picking::ray_cast::RayCastVisibility;
use bevy_picking::mesh_picking::MeshPickingSettings;
use bevy_picking::Pickable;
use raypick::select::{Region, SelectCycle, SelectSettings};
use raypick::{Hit, InstanceId, RayCastSettings, Scoped};

use super::ViewInfo;
use crate::sync::RaypickScene;
use crate::RaypickSettings;

/// The scene the editor queries, with the rule for which entities count:
/// those whose [`Pickable`] is hoverable (or that have none) and that pass
/// the visibility mode of [`MeshPickingSettings`], as for the backend.
/// Rays take the faces of [`RaypickSettings`] for every entity.
#[derive(SystemParam)]
pub struct EditorTargets<'w, 's> {
    scene: Res<'w, RaypickScene>,
    settings: Res<'w, RaypickSettings>,
    picking: Res<'w, MeshPickingSettings>,
    entities: Query<
        'w,
        's,
        (
            Option<&'static Pickable>,
            Option<&'static InheritedVisibility>,
            Option<&'static ViewVisibility>,
        ),
    >,
}

impl EditorTargets<'_, '_> {
    /// The raypick scene.
    pub fn scene(&self) -> &RaypickScene {
        &self.scene
    }

    /// Whether an instance's entity counts.
    pub fn accepts(&self, id: InstanceId) -> bool {
        let Some(entity) = self.scene.entity(id) else {
            return false;
        };
        let Ok((pickable, inherited, view)) = self.entities.get(entity) else {
            return true;
        };
        let visible = match self.picking.ray_cast_visibility {
            RayCastVisibility::Any => true,
            RayCastVisibility::Visible => inherited.is_none_or(|v| v.get()),
            RayCastVisibility::VisibleInView => view.is_none_or(|v| v.get()),
        };
        visible && pickable.is_none_or(|p| p.is_hoverable)
    }

    /// The nearest hit through a viewport pixel, with its entity.
    pub fn hit_at(&self, view: &ViewInfo, pixel: Vec2) -> Option<(Entity, Hit)> {
        let filter = |id| self.accepts(id);
        let settings = RayCastSettings::default()
            .with_backfaces(self.settings.backfaces)
            .with_filter(&filter);
        let hit = self.scene.scene().cast_ray(&view.ray(pixel), &settings)?;
        Some((self.scene.entity(hit.instance)?, hit))
    }

    /// One click of `cycle` at a viewport pixel: the next entity under it,
    /// nearest first (see [`SelectCycle::click`]).
    pub fn click(
        &self,
        cycle: &mut SelectCycle,
        view: &ViewInfo,
        pixel: Vec2,
    ) -> Option<(Entity, Hit)> {
        let filter = |id| self.accepts(id);
        let settings = RayCastSettings::default()
            .with_backfaces(self.settings.backfaces)
            .with_filter(&filter);
        let scene = self.scene.scene();
        let hit = cycle.click(
            scene,
            &view.camera,
            pixel.x,
            pixel.y,
            view.width,
            view.height,
            &settings,
        )?;
        Some((self.scene.entity(hit.instance)?, hit))
    }

    /// The entities a marquee between two viewport pixels touches
    /// ([`Scene::select`](raypick::Scene::select) with
    /// [`Region::rect`], `Touching`), by instance id ascending; empty for a
    /// non-finite corner.
    pub fn marquee(&self, view: &ViewInfo, a: Vec2, b: Vec2) -> Vec<Entity> {
        let Ok(region) = Region::rect(a, b) else {
            return Vec::new();
        };
        let filter = |id| self.accepts(id);
        let settings = SelectSettings::default().with_filter(&filter);
        self.scene
            .scene()
            .select(&view.camera, view.width, view.height, &region, &settings)
            .into_iter()
            .filter_map(|id| self.scene.entity(id))
            .collect()
    }
}
