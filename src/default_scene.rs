//! The built-in default scene: three Utah teapots, as in the seed's Figure 8.

use glam::{Affine3A, Quat, Vec3, Vec4};

use crate::mesh::Mesh;
use crate::model::Model;
use crate::scene::{Scene, Source};
use crate::teapot::tessellate_teapot;

/// Quads per Bezier patch side in the default scene's teapot (32 patches,
/// `64 n² − 8 n` triangles: 6,320 for n = 10).
pub const DEFAULT_TEAPOT_SUBDIVISIONS: usize = 10;

/// The teapot as a [`Mesh`] with positions, normals, the patch `(s, t)` as
/// UVs, and exact tangents: `normalize(∂P/∂s)` with `w = +1` (the patch
/// frame is right-handed everywhere; at the collapsed knob apex and bottom
/// centre the limit direction of `∂P/∂s`).
pub fn teapot_mesh(subdivisions: usize) -> Mesh {
    let t = tessellate_teapot(subdivisions);
    let tangents = t
        .tangents_exact
        .iter()
        .zip(&t.normals)
        .map(|(dpds, n)| {
            let dir = dpds
                .try_normalize()
                .unwrap_or_else(|| n.any_orthonormal_vector());
            Vec4::from((dir, 1.0))
        })
        .collect();
    Mesh::new(t.positions, t.triangles)
        .and_then(|m| m.with_normals(t.normals))
        .and_then(|m| m.with_uvs(t.uvs))
        .and_then(|m| m.with_tangents(tangents))
        .expect("the tessellated teapot is a valid mesh")
}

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
