//! raypick as Bevy's mesh-picking backend.
//!
//! [`RaypickPlugin`] takes the place of `bevy_picking`'s `MeshPickingPlugin`:
//! it keeps a raypick [`Scene`](raypick::Scene) in step with the world's
//! `Mesh3d` entities ([`RaypickScene`], [`sync_scene`]) and, in
//! [`PickingSystems::Backend`], casts every pointer ray of Bevy's `RayMap`
//! through raypick's BVHs and sends the `PointerHits` Bevy's backend would
//! ([`update_hits`]), so hover, click, drag and the picking events work
//! unchanged. It reads the same settings and markers as Bevy's backend
//! (`MeshPickingSettings`, `MeshPickingCamera`, `Pickable`, `RenderLayers`,
//! `RayCastBackfaces`). Systems cast their own rays with [`RaypickRayCast`],
//! which answers with raypick's full [`Hit`](raypick::Hit).
//!
//! [`editor`] is an editor's interaction on top (hover, click-cycling
//! selection, trackball drag, tangent frames, marquee), without a renderer:
//! the example `editor` (feature `editor`) draws it in a window.
//!
//! It needs `bevy_picking`'s `PickingPlugin` and an asset plugin for
//! `Assets<Mesh>`, as Bevy's backend does.
//!
//! ```no_run
//! use bevy_app::App;
//! use bevy_picking::PickingPlugin;
//! use raypick_bevy::RaypickPlugin;
//!
//! # let mut app = App::new();
//! // With Bevy's `DefaultPlugins` (which bring picking), in place of
//! // `MeshPickingPlugin`:
//! app.add_plugins(RaypickPlugin::default());
//! # let _ = PickingPlugin;
//! ```

#![warn(missing_docs)]

mod backend;
mod convert;
pub mod editor;
mod normal;
mod ray_cast;
mod sync;

use bevy_app::{App, Plugin, PostUpdate, PreUpdate};
use bevy_asset::AssetEventSystems;
use bevy_ecs::prelude::*;
use bevy_picking::mesh_picking::MeshPickingSettings;
use bevy_picking::PickingSystems;
use bevy_transform::TransformSystems;

pub use backend::update_hits;
pub use convert::{to_raypick_mesh, ConvertError};
pub use normal::surface_normal;
pub use ray_cast::{RaypickRayCast, RaypickRayCastSettings};
pub use raypick;
pub use sync::{sync_scene, RaypickScene};

/// The faces the backend and [`RaypickRayCast`] hit, for entities without
/// `RayCastBackfaces` (those always hit both faces).
#[derive(Resource, Clone, Copy, Debug)]
pub struct RaypickSettings {
    /// `Cull` by default, as Bevy's backend treats 3D meshes. Faces follow
    /// the world-space winding, so a mirrored instance (negative
    /// determinant) shows the other side of its triangles as its front,
    /// as the rasteriser sees them.
    pub backfaces: raypick::Backfaces,
}

impl Default for RaypickSettings {
    fn default() -> Self {
        Self {
            backfaces: raypick::Backfaces::Cull,
        }
    }
}

/// Adds the raypick picking backend: [`RaypickScene`], [`sync_scene`] at
/// the end of `PostUpdate` and again before [`update_hits`] in
/// [`PickingSystems::Backend`] of `PreUpdate`.
#[derive(Clone, Copy, Debug, Default)]
pub struct RaypickPlugin {
    /// The initial [`RaypickSettings`].
    pub settings: RaypickSettings,
}

impl Plugin for RaypickPlugin {
    fn build(&self, app: &mut App) {
        app.init_resource::<MeshPickingSettings>()
            .init_resource::<RaypickScene>()
            .insert_resource(self.settings)
            .add_systems(
                PreUpdate,
                (sync_scene, update_hits)
                    .chain()
                    .in_set(PickingSystems::Backend),
            )
            .add_systems(
                PostUpdate,
                sync_scene
                    .after(TransformSystems::Propagate)
                    .after(AssetEventSystems),
            );
    }
}
