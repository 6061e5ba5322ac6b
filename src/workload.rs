//! Reproducible benchmark workloads: the scene ladder and its camera rays,
//! shared by `raypick bench` and the criterion benches so both measure the
//! same thing.

use glam::{Affine3A, Quat, Vec3};

use crate::camera::{Camera, Projection};
use crate::default_scene::teapot_mesh;
use crate::model::Model;
use crate::query::Ray;
use crate::scene::Scene;

/// The teapot subdivision whose triangle count (`64 n² − 8 n`) is nearest to
/// `triangles`.
pub fn teapot_subdivisions_for(triangles: usize) -> usize {
    let count = |n: usize| 64 * n * n - 8 * n;
    (1..=2000)
        .min_by_key(|&n| count(n).abs_diff(triangles))
        .unwrap_or(1)
}

/// `instances` copies of one teapot model of about `triangles` triangles,
/// on a square grid in the xz-plane (spacing 4, so neighbours do not
/// overlap), each turned by a seeded pseudo-random rotation, with a camera
/// framing the grid from above at an angle.
pub fn grid_scene(instances: usize, triangles: usize, seed: u64) -> (Scene, Camera) {
    let mut scene = Scene::new();
    let model = scene.add_model(Model::new(teapot_mesh(teapot_subdivisions_for(triangles))));
    let side = (instances as f64).sqrt().ceil().max(1.0) as usize;
    let mut state = seed;
    for i in 0..instances {
        let (x, z) = ((i % side) as f32, (i / side) as f32);
        let angle = unit(&mut state) * std::f32::consts::TAU;
        let axis = Vec3::new(unit(&mut state) - 0.5, 1.0, unit(&mut state) - 0.5).normalize();
        let world_from_local = Affine3A::from_rotation_translation(
            Quat::from_axis_angle(axis, angle),
            Vec3::new(x * 4.0, 0.0, z * 4.0),
        );
        scene
            .add_instance(model, world_from_local)
            .expect("rotations are invertible");
    }
    let extent = side as f32 * 4.0;
    let center = Vec3::new(extent * 0.5 - 2.0, 0.0, extent * 0.5 - 2.0);
    let eye = center + Vec3::new(0.0, extent * 0.8 + 3.0, extent * 0.9 + 6.0);
    let camera = Camera::look_at(eye, center, Vec3::Y, Projection::Perspective { fov_y: 0.8 })
        .expect("the framing camera is valid");
    scene.commit();
    (scene, camera)
}

/// `n` rays through seeded pseudo-random pixels of a 1920×1080 image.
pub fn camera_rays(camera: &Camera, n: usize, seed: u64) -> Vec<Ray> {
    let mut state = seed ^ 0x5eed;
    (0..n)
        .map(|_| camera.ray_through_pixel(unit(&mut state) * 1920.0, unit(&mut state) * 1080.0, 1920, 1080))
        .collect()
}

/// splitmix64 → uniform in `[0, 1)`.
fn unit(state: &mut u64) -> f32 {
    *state = state.wrapping_add(0x9E3779B97F4A7C15);
    let mut z = *state;
    z = (z ^ (z >> 30)).wrapping_mul(0xBF58476D1CE4E5B9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94D049BB133111EB);
    ((z ^ (z >> 31)) >> 40) as f32 / (1u64 << 24) as f32
}
