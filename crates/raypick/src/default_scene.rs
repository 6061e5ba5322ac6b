//! The built-in default scene: three Utah teapots, the scene every
//! subcommand of the `raypick` command uses when given no file.

use glam::{Affine3A, Quat, Vec3};

use crate::model::Model;
use crate::scene::{Scene, Source};
use crate::shapes::{teapot_mesh, DEFAULT_TEAPOT_SUBDIVISIONS};

/// Three instances of one shared teapot model side by side along x, each
/// turned differently about y (the right one also scaled by 0.8), resting on
/// `y = 0`. Instances 0, 1, 2 from left to right, with sources
/// `Source::Model { model: 0 }`.
pub fn default_scene() -> Scene {
    let mut scene = Scene::new();
    let model = scene.add_model(Model::new(teapot_mesh(DEFAULT_TEAPOT_SUBDIVISIONS)));
    let placements = [
        (Vec3::new(-4.0, 0.0, 0.0), 30f32, 1.0),
        (Vec3::new(0.0, 0.0, 0.0), -20.0, 1.0),
        (Vec3::new(4.0, 0.0, 0.0), 150.0, 0.8),
    ];
    for (translation, degrees, scale) in placements {
        let world_from_local = Affine3A::from_scale_rotation_translation(
            Vec3::splat(scale),
            Quat::from_rotation_y(degrees.to_radians()),
            translation,
        );
        scene
            .add_instance_with(
                model,
                world_from_local,
                u32::MAX,
                Source::Model { model: 0 },
            )
            .expect("the default transforms are invertible");
    }
    scene
}
