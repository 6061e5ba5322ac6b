//! The selection tests' random cameras (the oracles are
//! `raypick_eval::select_oracle`): perspective, orthographic and a
//! hand-written OpenGL matrix (tests/support/projections.rs).
#![allow(dead_code)]

use glam::Vec3;
use raypick::{Camera, Projection};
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
