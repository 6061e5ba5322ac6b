//! The selection tests' cameras and scenes (the oracles are
//! `raypick_eval::select_oracle` and `line_oracle`): random perspective,
//! orthographic and hand-written OpenGL cameras
//! (tests/support/projections.rs), a camera looking at the origin, a scene
//! of one mesh of segments and points, and the random snapping case checked
//! against the oracle.
#![allow(dead_code)]

use glam::{Affine3A, DVec2, Vec3};
use proptest::prelude::*;
use raypick::select::{Occlusion, SelectSettings, Snap, SnapSettings};
use raypick::{Camera, Mesh, Model, Projection, Scene};
use raypick_eval::rng::Rng;
use raypick_eval::select_oracle::{self, Image, SnapWant};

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

/// One segment from (0, −1, 10) to (0, 1, −5) and a perspective camera at
/// (0, 0, 5) looking at the origin: the segment passes behind the eye, so
/// only its part beyond the near plane projects.
pub fn segment_through_the_eye() -> (Scene, Camera) {
    let scene = wires(
        vec![Vec3::new(0.0, -1.0, 10.0), Vec3::new(0.0, 1.0, -5.0)],
        vec![[0, 1]],
        vec![],
    );
    let camera = look(
        Vec3::new(0.0, 0.0, 5.0),
        Projection::Perspective { fov_y: 0.8 },
    );
    (scene, camera)
}

/// One random snapping case on `scene` (`seed` names it in messages):
/// a random camera (`camera_kind` as [`random_camera`]), cursor and radius
/// on a `width × height` image with near plane `near`, to vertices or
/// edges, visible or through; the library's snap against
/// `select_oracle::snap`. The same feature of the same primitive of the
/// same instance, within 10^-4 in pixels and in the point, or a tie that
/// rounding decides (equal distances within 10^-6). What the oracle found.
#[allow(clippy::too_many_arguments)]
pub fn check_snap(
    rng: &mut Rng,
    scene: &Scene,
    seed: u64,
    camera_kind: usize,
    edge: bool,
    through: bool,
    (width, height, near): (u32, u32, f64),
) -> Result<Option<SnapWant>, TestCaseError> {
    let distance = if rng.f32() < 0.3 {
        rng.range(0.3, 1.5)
    } else {
        rng.range(4.0, 10.0)
    };
    let camera = random_camera(rng, distance, camera_kind);
    let cursor = DVec2::new(
        rng.range(0.0, width as f32) as f64,
        rng.range(0.0, height as f32) as f64,
    );
    let radius = rng.range(0.5, 12.0) as f64;
    let to = if edge { Snap::Edge } else { Snap::Vertex };
    let image = Image {
        camera: &camera,
        width,
        height,
        near,
    };
    let want = select_oracle::snap(scene, &image, cursor, radius, to, through);
    let settings = SnapSettings::default()
        .with_to(to)
        .with_radius(radius as f32)
        .with_occlusion(if through {
            Occlusion::Through
        } else {
            Occlusion::Visible
        })
        .with_select(SelectSettings::default().with_near(near as f32));
    let got = scene.snap(
        &camera,
        cursor.x as f32,
        cursor.y as f32,
        width,
        height,
        &settings,
    );
    match (&got, &want) {
        (None, None) => {}
        (Some(g), Some(w)) if (g.instance, g.feature) != (w.instance, w.feature) => {
            // A tie that rounding decides: two features equally near the
            // cursor in exact arithmetic (two edges through the vertex
            // nearest it, say).
            prop_assert!(
                (g.pixel_distance as f64 - w.distance).abs() < 1e-6 * (1.0 + w.distance),
                "seed {}: {:?} vs {:?}",
                seed,
                g,
                (w.instance, w.feature, w.primitive, w.distance)
            );
        }
        (Some(g), Some(w)) => {
            // The same feature: what it belongs to (triangles before a
            // segment or point that shares it) is no tie.
            prop_assert_eq!(g.primitive, w.primitive, "seed {}", seed);
            prop_assert!(
                (g.pixel_distance as f64 - w.distance).abs() < 1e-4,
                "seed {}: {:?} vs {}",
                seed,
                g,
                w.distance
            );
            prop_assert!(
                g.point.as_dvec3().distance(w.point) < 1e-4 * (1.0 + w.point.length()),
                "seed {}: {:?} vs {}",
                seed,
                g,
                w.point
            );
        }
        _ => prop_assert!(
            false,
            "seed {}: {:?} vs {:?}",
            seed,
            got,
            want.map(|w| (w.instance, w.feature, w.primitive))
        ),
    }
    Ok(want)
}
