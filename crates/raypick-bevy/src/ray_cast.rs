//! Ray casts from systems: [`RaypickRayCast`], the counterpart of Bevy's
//! `MeshRayCast`, answering with raypick's full [`Hit`] beside the entity.

use std::cmp::Ordering;
use std::collections::HashSet;

use bevy_camera::visibility::{InheritedVisibility, ViewVisibility};
use bevy_ecs::prelude::*;
use bevy_ecs::system::SystemParam;
use bevy_picking::mesh_picking::ray_cast::RayCastVisibility;
use bevy_shape::Ray3d;
use raypick::{Backfaces, Hit, InstanceId, Ray, RayCastSettings, RayHit, Scoped};

use crate::sync::{RaypickScene, MASK_BOTH_FACES, MASK_DEFAULT_FACES};
use crate::RaypickSettings;

/// What a [`RaypickRayCast`] considers, as Bevy's `MeshRayCastSettings`
/// (the same defaults: visible in view, every entity, stop at the first
/// hit). The filter must be `Sync`: raypick may test instances from
/// several threads.
#[derive(Clone, Copy)]
pub struct RaypickRayCastSettings<'a> {
    /// Which entities count, by their visibility components. An entity
    /// without the component the mode reads counts as visible.
    pub visibility: RayCastVisibility,
    /// Only entities for which this returns `true` are hit.
    pub filter: &'a (dyn Fn(Entity) -> bool + Sync),
    /// Run on each hit, nearest first: the cast stops after the first hit
    /// for which this returns `true` (farther entities are not reported).
    pub early_exit_test: &'a dyn Fn(Entity) -> bool,
}

impl Default for RaypickRayCastSettings<'_> {
    fn default() -> Self {
        Self {
            visibility: RayCastVisibility::VisibleInView,
            filter: &|_| true,
            early_exit_test: &|_| true,
        }
    }
}

impl<'a> RaypickRayCastSettings<'a> {
    /// With a filter.
    pub fn with_filter(self, filter: &'a (impl Fn(Entity) -> bool + Sync)) -> Self {
        Self { filter, ..self }
    }
    /// With an early-exit test.
    pub fn with_early_exit_test(self, early_exit_test: &'a impl Fn(Entity) -> bool) -> Self {
        Self {
            early_exit_test,
            ..self
        }
    }
    /// With a visibility mode.
    pub fn with_visibility(self, visibility: RayCastVisibility) -> Self {
        Self { visibility, ..self }
    }
    /// Stop at the nearest hit.
    pub fn always_early_exit(self) -> Self {
        self.with_early_exit_test(&|_| true)
    }
    /// Report every entity the ray meets.
    pub fn never_early_exit(self) -> Self {
        self.with_early_exit_test(&|_| false)
    }
}

/// Casts rays into the [`RaypickScene`] from a system, like Bevy's
/// `MeshRayCast` but through raypick's BVHs, and answers with raypick's
/// full [`Hit`] (instance, triangle, `t`, barycentrics, exact world point,
/// geometric normal, face, UV, tangent frame) beside the entity.
///
/// The scene is as [`sync_scene`](crate::sync_scene) left it this frame
/// (in `PreUpdate`): a mesh asset edited later in the frame is seen from
/// the next frame on. Distances are world units: `Ray3d`'s direction is
/// unit, so a hit's `t` is its distance from the ray's origin.
///
/// ```
/// use bevy_ecs::prelude::*;
/// use bevy_math::{Dir3, Vec3};
/// use bevy_shape::Ray3d;
/// use raypick_bevy::{RaypickRayCast, RaypickRayCastSettings};
///
/// fn pick(mut ray_cast: RaypickRayCast) {
///     let ray = Ray3d::new(Vec3::ZERO, Dir3::NEG_Z);
///     if let Some((entity, hit)) = ray_cast.closest(ray, &RaypickRayCastSettings::default()) {
///         println!("{entity} triangle {} at {} (u {}, v {})", hit.triangle, hit.point, hit.u, hit.v);
///     }
/// }
/// # let _ = bevy_ecs::system::IntoSystem::into_system(pick);
/// ```
#[derive(SystemParam)]
pub struct RaypickRayCast<'w, 's> {
    scene: Res<'w, RaypickScene>,
    settings: Res<'w, RaypickSettings>,
    visibility: Query<
        'w,
        's,
        (
            Option<&'static InheritedVisibility>,
            Option<&'static ViewVisibility>,
        ),
    >,
    output: Local<'s, Vec<(Entity, Hit)>>,
}

impl RaypickRayCast<'_, '_> {
    /// The hits Bevy's `MeshRayCast::cast_ray` reports: each entity's
    /// nearest hit, nearest first, up to and including the first entity
    /// for which the early-exit test holds.
    ///
    /// One traversal when the nearest entity stops the cast; otherwise one
    /// more, for every hit beyond it, of which each entity's first is kept.
    pub fn cast_ray(&mut self, ray: Ray3d, settings: &RaypickRayCastSettings) -> &[(Entity, Hit)] {
        self.output.clear();
        let ray = Ray::new(ray.origin, *ray.direction);
        let Some(first) = self.nearest(&ray, settings, 0.0) else {
            return &self.output;
        };
        let scene = self.scene.scene();
        let (Some(entity), Some(hit)) = (
            self.scene.entity(first.instance),
            scene.complete_hit(&first),
        ) else {
            return &self.output;
        };
        let mut output = vec![(entity, hit)];
        if !(settings.early_exit_test)(entity) {
            let mut seen = HashSet::from([first.instance]);
            for hit in self.all_hits(&ray, settings, first.t) {
                if !seen.insert(hit.instance) {
                    continue;
                }
                let Some(entity) = self.scene.entity(hit.instance) else {
                    continue;
                };
                output.push((entity, hit));
                if (settings.early_exit_test)(entity) {
                    break;
                }
            }
        }
        *self.output = output;
        &self.output
    }

    /// The nearest hit, whatever the early-exit test says: one traversal.
    pub fn closest(
        &mut self,
        ray: Ray3d,
        settings: &RaypickRayCastSettings,
    ) -> Option<(Entity, Hit)> {
        let ray = Ray::new(ray.origin, *ray.direction);
        let hit = self.nearest(&ray, settings, 0.0)?;
        let entity = self.scene.entity(hit.instance)?;
        Some((entity, self.scene.scene().complete_hit(&hit)?))
    }

    /// Every surface the ray crosses, nearest first (several per entity
    /// where the ray enters and leaves it), up to and including the first
    /// hit whose entity passes the early-exit test: the layers under the
    /// cursor for select-cycling.
    pub fn cast_ray_all(
        &mut self,
        ray: Ray3d,
        settings: &RaypickRayCastSettings,
    ) -> &[(Entity, Hit)] {
        let ray = Ray::new(ray.origin, *ray.direction);
        let mut output = Vec::new();
        for hit in self.all_hits(&ray, settings, 0.0) {
            let Some(entity) = self.scene.entity(hit.instance) else {
                continue;
            };
            output.push((entity, hit));
            if (settings.early_exit_test)(entity) {
                break;
            }
        }
        *self.output = output;
        &self.output
    }

    /// The raypick scene cast against.
    pub fn scene(&self) -> &RaypickScene {
        &self.scene
    }

    /// Whether the instance's entity passes the settings' visibility mode
    /// and filter.
    fn accepts(
        &self,
        id: InstanceId,
        mode: RayCastVisibility,
        keep: &(dyn Fn(Entity) -> bool + Sync),
    ) -> bool {
        self.scene
            .entity(id)
            .is_some_and(|e| self.is_visible(e, mode) && keep(e))
    }

    /// The nearest bare hit at `t ≥ t_min` of an entity that passes the
    /// settings.
    fn nearest(&self, ray: &Ray, settings: &RaypickRayCastSettings, t_min: f32) -> Option<RayHit> {
        let (mode, keep) = (settings.visibility, settings.filter);
        let filter = |id: InstanceId| self.accepts(id, mode, keep);
        let scene = self.scene.scene();
        self.passes()
            .filter_map(|(mask, backfaces)| {
                let query = RayCastSettings::default()
                    .with_t_min(t_min)
                    .with_mask(mask)
                    .with_backfaces(backfaces)
                    .with_filter(&filter);
                scene.cast_ray_bare(ray, &query)
            })
            .min_by(order)
    }

    /// Every hit at `t ≥ t_min` of the entities that pass the settings,
    /// sorted by `(t, instance, triangle)`.
    fn all_hits(&self, ray: &Ray, settings: &RaypickRayCastSettings, t_min: f32) -> Vec<Hit> {
        let (mode, keep) = (settings.visibility, settings.filter);
        let filter = |id: InstanceId| self.accepts(id, mode, keep);
        let scene = self.scene.scene();
        let mut hits = Vec::new();
        for (mask, backfaces) in self.passes() {
            let query = RayCastSettings::default()
                .with_t_min(t_min)
                .with_mask(mask)
                .with_backfaces(backfaces)
                .with_filter(&filter);
            hits.extend(scene.cast_ray_all(ray, &query));
        }
        hits.sort_by(|a, b| order(a, b));
        hits
    }

    /// One query per face policy in use: the backend's policy for entities
    /// without `RayCastBackfaces`, both faces for those with it (a second
    /// query only while some entity has it).
    fn passes(&self) -> impl Iterator<Item = (u32, Backfaces)> {
        let default = self.settings.backfaces;
        let split = default == Backfaces::Cull && self.scene.has_both_faces();
        let first = if split {
            (MASK_DEFAULT_FACES, Backfaces::Cull)
        } else {
            (MASK_DEFAULT_FACES | MASK_BOTH_FACES, default)
        };
        std::iter::once(first).chain(split.then_some((MASK_BOTH_FACES, Backfaces::Include)))
    }

    fn is_visible(&self, entity: Entity, mode: RayCastVisibility) -> bool {
        let Ok((inherited, view)) = self.visibility.get(entity) else {
            return true;
        };
        match mode {
            RayCastVisibility::Any => true,
            RayCastVisibility::Visible => inherited.is_none_or(|v| v.get()),
            RayCastVisibility::VisibleInView => view.is_none_or(|v| v.get()),
        }
    }
}

/// raypick's order of hits: by `t`, ties by (instance, triangle).
fn order(a: &RayHit, b: &RayHit) -> Ordering {
    (a.t, a.instance, a.triangle)
        .partial_cmp(&(b.t, b.instance, b.triangle))
        .unwrap_or(Ordering::Equal)
}
