//! The selection tests' cameras and scenes (the oracles are
//! `raypick_eval::select_oracle` and `line_oracle`): random perspective,
//! orthographic and hand-written OpenGL cameras
//! (tests/support/projections.rs), a camera looking at the origin, a scene
//! of one mesh of segments and points.
#![allow(dead_code)]

use glam::{Affine3A, Vec3};
use raypick::{Camera, Mesh, Model, Projection, Scene};
use raypick_eval::rng::Rng;

/// A camera looking at the origin from a random direction at `distance`,
/// perspective, orthographic or a hand-written OpenGL matrix.
pub fn random_camera(rng: &mut Rng, distance: f32, kind: usize) -> Camera {
    let eye = rng.unit_vec3() * distance;
    let target = rng.vec3(-0.5, 0.5);
    match kind % 3 {
        0 => Camera::look_at(
            eye,
            target,
            Vec3::Y,
            Projection::Perspective {
                fov_y: rng.range(0.5, 1.4),
            },
        ),
        1 => Camera::look_at(
            eye,
            target,
            Vec3::Y,
            Projection::Orthographic {
                height: rng.range(3.0, 9.0),
            },
        ),
        _ => {
            let view = crate::projections::look_at(eye, target, Vec3::Y);
            let proj = crate::projections::gl::perspective(0.9, 4.0 / 3.0, 0.1, 100.0);
            Camera::from_matrices(view, proj)
        }
    }
    .unwrap()
}

/// A camera at `eye` looking at the origin, `+y` up.
pub fn look(eye: Vec3, projection: Projection) -> Camera {
    Camera::look_at(eye, Vec3::ZERO, Vec3::Y, projection).unwrap()
}

/// A scene of one instance (identity transform) of a mesh of segments and
/// points.
pub fn wires(positions: Vec<Vec3>, lines: Vec<[u32; 2]>, points: Vec<u32>) -> Scene {
    let mut scene = Scene::new();
    let mesh = Mesh::from_primitives(positions, Vec::new(), lines, points).unwrap();
    let m = scene.add_model(Model::new(mesh));
    scene.add_instance(m, Affine3A::IDENTITY).unwrap();
    scene
}
