//! Cameras: perspective and orthographic, from `look_at` and from
//! projection matrices (the OpenGL and DirectX right-handed matrices of
//! `support/projections.rs`, NDC z in [−1, 1] and [0, 1]).
//!
//! Oracles: the round trip (a point on the ray through pixel (x, y), and the
//! hit point of a real pick, project back onto (x, y) within 1e-3 px); the
//! analytic view-space ray of a pixel (`(ndc.x·tan(fov/2)·aspect,
//! ndc.y·tan(fov/2), −1)` with `ndc = (2x/w − 1, 1 − 2y/h)`: centres at +0.5,
//! y down); and the two constructions of one camera against each other.

#[path = "support/projections.rs"]
mod projections;
use glam::{Affine3A, Mat4, Vec2, Vec3};
use projections::{dx, gl, look_at};
use raypick::{Camera, CameraError, Model, Projection, Ray, RayCastSettings, Scene};
use raypick_eval::meshes::icosphere;
use raypick_eval::rng::Rng;

/// A random camera pose: eye, target, up (not parallel to the view).
fn pose(rng: &mut Rng) -> (Vec3, Vec3, Vec3) {
    let target = rng.vec3(-3.0, 3.0);
    let eye = target + rng.unit_vec3() * rng.range(2.0, 30.0);
    let mut up = rng.unit_vec3();
    while (target - eye).normalize().cross(up).length() < 0.2 {
        up = rng.unit_vec3();
    }
    (eye, target, up)
}

/// The same camera built both ways: (look_at, from_matrices, width, height).
fn camera_pair(rng: &mut Rng, perspective: bool) -> (Camera, Camera, u32, u32) {
    let (eye, target, up) = pose(rng);
    let (w, h) = (200 + rng.below(1800) as u32, 200 + rng.below(1000) as u32);
    let aspect = w as f32 / h as f32;
    let view = look_at(eye, target, up);
    let directx = rng.f32() < 0.5;
    let (projection, matrix) = if perspective {
        let fov_y = rng.range(0.2, 2.5);
        (
            Projection::Perspective { fov_y },
            if directx {
                dx::perspective(fov_y, aspect, 0.05, 500.0)
            } else {
                gl::perspective(fov_y, aspect, 0.05, 500.0)
            },
        )
    } else {
        let height = rng.range(0.5, 20.0);
        let (hw, hh) = (0.5 * height * aspect, 0.5 * height);
        (
            Projection::Orthographic { height },
            if directx {
                dx::orthographic(-hw, hw, -hh, hh, 0.1, 1000.0)
            } else {
                gl::orthographic(-hw, hw, -hh, hh, 0.1, 1000.0)
            },
        )
    };
    let a = Camera::look_at(eye, target, up, projection).expect("camera");
    let b = Camera::from_matrices(view, matrix).expect("camera");
    (a, b, w, h)
}

/// How many pixels the f32 rounding of the inputs alone may move `point`'s
/// image: the ray's origin and direction and the point on it are f32, each
/// off by up to ε of its magnitude, i.e. `4ε · (|p|∞ + |o|∞ + |p − o|)`
/// world units in all; times the pixels per world unit at the point's depth
/// (`h / (2 · depth · tan(fov/2))` for perspective, times 3 for the
/// lateral term of an off-axis point; `h / height` for orthographic).
/// `reference` is the look_at projection of the camera (the fov or height
/// a matrix camera was made with).
fn rounding_px(reference: Projection, camera: &Camera, ray: &Ray, point: Vec3, h: u32) -> f32 {
    let (p, o) = (point.as_dvec3(), ray.origin.as_dvec3());
    let world =
        4.0 * f32::EPSILON as f64 * (p.abs().max_element() + o.abs().max_element() + p.distance(o));
    let per_unit = match reference {
        Projection::Perspective { fov_y } => {
            let depth = -camera.view_from_world().transform_point3(p).z;
            3.0 * h as f64 / (2.0 * depth * (fov_y as f64 / 2.0).tan())
        }
        Projection::Orthographic { height } => h as f64 / height as f64,
        _ => unreachable!("references are look_at projections"),
    };
    (world * per_unit) as f32
}

/// `point` projects back onto `pixel` within 1e-3 px plus [`rounding_px`].
#[allow(clippy::too_many_arguments)]
fn assert_round_trip(
    reference: Projection,
    camera: &Camera,
    ray: &Ray,
    point: Vec3,
    pixel: Vec2,
    w: u32,
    h: u32,
    what: &str,
) {
    let back = camera
        .project(point, w, h)
        .unwrap_or_else(|| panic!("{what}: {point} not in front"));
    let tolerance = 1e-3 + rounding_px(reference, camera, ray, point, h);
    assert!(
        (back - pixel).abs().max_element() <= tolerance,
        "{what}: pixel {pixel} → {ray:?} → {point} → {back} (tolerance {tolerance})"
    );
}

#[test]
fn a_point_on_the_ray_through_a_pixel_projects_back_onto_it() {
    let mut rng = Rng(1);
    for perspective in [true, false] {
        for _ in 0..300 {
            let (a, b, w, h) = camera_pair(&mut rng, perspective);
            for (name, camera) in [("look_at", &a), ("from_matrices", &b)] {
                for _ in 0..10 {
                    let pixel = Vec2::new(rng.range(0.0, w as f32), rng.range(0.0, h as f32));
                    let ray = camera.ray_through_pixel(pixel.x, pixel.y, w, h);
                    assert!(
                        (ray.direction.length() - 1.0).abs() < 1e-6,
                        "unit direction"
                    );
                    let point = ray.at(rng.range(1.0, 40.0));
                    let what = format!("{name} perspective={perspective}");
                    assert_round_trip(a.projection(), camera, &ray, point, pixel, w, h, &what);
                }
            }
        }
    }
}

#[test]
fn the_hit_point_of_a_pick_projects_back_onto_its_pixel() {
    let mut rng = Rng(2);
    let mut scene = Scene::new();
    let m = scene.add_model(Model::new(icosphere(4, 1.0, Vec3::ZERO)));
    let mut hits = 0;
    for perspective in [true, false] {
        for _ in 0..60 {
            let (a, b, w, h) = camera_pair(&mut rng, perspective);
            // A sphere on the view axis, in front of the camera, big enough
            // to fill part of the image.
            let center = a.eye()
                + (a.ray_through_pixel(w as f32 / 2.0, h as f32 / 2.0, w, h)
                    .direction
                    * 6.0);
            let mut s = Scene::new();
            let sm = s.add_model(Model::new(scene.model(m).unwrap().mesh().clone()));
            s.add_instance(
                sm,
                Affine3A::from_scale_rotation_translation(Vec3::splat(3.0), rng.quat(), center),
            )
            .expect("invertible");
            for camera in [&a, &b] {
                for _ in 0..20 {
                    let pixel = Vec2::new(rng.range(0.0, w as f32), rng.range(0.0, h as f32));
                    let ray = camera.ray_through_pixel(pixel.x, pixel.y, w, h);
                    if let Some(hit) = s.cast_ray(&ray, &RayCastSettings::default()) {
                        assert_round_trip(
                            a.projection(),
                            camera,
                            &ray,
                            hit.point,
                            pixel,
                            w,
                            h,
                            "pick",
                        );
                        hits += 1;
                    }
                }
            }
        }
    }
    assert!(hits > 1000, "{hits}");
}

#[test]
fn pixel_centres_are_at_half_integers_and_y_grows_downward() {
    // World = view: eye at the origin looking down −z, up +y.
    let up = Vec3::Y;
    let persp = Camera::look_at(
        Vec3::ZERO,
        -Vec3::Z,
        up,
        Projection::Perspective {
            fov_y: std::f32::consts::FRAC_PI_2,
        },
    )
    .expect("camera");
    let ortho = Camera::look_at(
        Vec3::ZERO,
        -Vec3::Z,
        up,
        Projection::Orthographic { height: 2.0 },
    )
    .expect("camera");
    // 2×2 image, fov 90° (tan = 1), aspect 1: the centre of the top-left
    // pixel (0.5, 0.5) has ndc (−0.5, +0.5).
    let r = persp.ray_through_pixel(0.5, 0.5, 2, 2);
    assert!(r.origin.abs().max_element() < 1e-7);
    assert!(
        (r.direction - Vec3::new(-0.5, 0.5, -1.0).normalize()).length() < 1e-6,
        "{r:?}"
    );
    let r = ortho.ray_through_pixel(0.5, 0.5, 2, 2);
    assert!(
        (r.origin - Vec3::new(-0.5, 0.5, 0.0)).length() < 1e-6,
        "{r:?}"
    );
    assert!((r.direction + Vec3::Z).length() < 1e-7);
    // The centre pixel of a 3×3 image, (1.5, 1.5), looks straight ahead.
    for camera in [&persp, &ortho] {
        let r = camera.ray_through_pixel(1.5, 1.5, 3, 3);
        assert!((r.direction + Vec3::Z).length() < 1e-7, "{r:?}");
        assert!(r.origin.abs().max_element() < 1e-7, "{r:?}");
        // The corner (0, 0) is the top-left: up and to the left.
        let r = camera.ray_through_pixel(0.0, 0.0, 3, 3);
        assert!(r.at(1.0).x < 0.0 && r.at(1.0).y > 0.0, "{r:?}");
    }
    // y down, x right, for random cameras built both ways: a point above
    // the target has a smaller y, a point to the right a larger x.
    let mut rng = Rng(3);
    for perspective in [true, false] {
        for _ in 0..200 {
            let (eye, target, up) = pose(&mut rng);
            let projection = if perspective {
                Projection::Perspective { fov_y: 1.0 }
            } else {
                Projection::Orthographic { height: 10.0 }
            };
            let c = Camera::look_at(eye, target, up, projection).expect("camera");
            let forward = (target - eye).normalize();
            let true_up = forward.cross(up).cross(forward).normalize();
            let right = forward.cross(true_up);
            let d = 0.05 * (target - eye).length();
            let centre = c.project(target, 640, 480).expect("in front");
            assert!(
                (centre - Vec2::new(320.0, 240.0)).length() < 1e-3,
                "{centre}"
            );
            let above = c.project(target + true_up * d, 640, 480).expect("in front");
            let beside = c.project(target + right * d, 640, 480).expect("in front");
            assert!(
                above.y < centre.y - 1.0 && (above.x - centre.x).abs() < 1e-2,
                "{above} {centre}"
            );
            assert!(
                beside.x > centre.x + 1.0 && (beside.y - centre.y).abs() < 1e-2,
                "{beside} {centre}"
            );
        }
    }
    // Behind a perspective camera: no pixel.
    assert_eq!(persp.project(Vec3::Z, 2, 2), None);
}

#[test]
fn from_matrices_agrees_with_look_at_for_the_same_camera() {
    let mut rng = Rng(4);
    for perspective in [true, false] {
        for _ in 0..300 {
            let (a, b, w, h) = camera_pair(&mut rng, perspective);
            assert!((a.eye() - b.eye()).length() <= 1e-5 * (1.0 + a.eye().length()));
            for _ in 0..10 {
                let (x, y) = (rng.range(0.0, w as f32), rng.range(0.0, h as f32));
                let (ra, rb) = (
                    a.ray_through_pixel(x, y, w, h),
                    b.ray_through_pixel(x, y, w, h),
                );
                // Same line, same direction, same start (the eye, or the
                // camera plane for orthographic): rays from the eye plane,
                // not from somewhere between near and far.
                assert!(
                    (ra.direction - rb.direction).length() < 1e-5,
                    "{ra:?} {rb:?}"
                );
                let scale = 1.0 + ra.origin.length();
                assert!(
                    (ra.origin - rb.origin).length() < 1e-4 * scale,
                    "perspective={perspective}: {ra:?} {rb:?}"
                );
                let p = ra.at(rng.range(1.0, 30.0));
                let (pa, pb) = (
                    a.project(p, w, h).expect("front"),
                    b.project(p, w, h).expect("front"),
                );
                // The matrices are f32 (glam builds them so): their rounding
                // moves the image like an f32 rounding of the point.
                let tolerance = 1e-3 + rounding_px(a.projection(), &a, &ra, p, h);
                assert!(
                    (pa - pb).abs().max_element() <= tolerance,
                    "{pa} {pb} ({tolerance})"
                );
            }
        }
    }
}

#[test]
fn regression_an_orthographic_camera_from_matrices_picks_what_is_near_it() {
    // Bug: rays of a non-perspective `Projection::Matrix` started on the
    // plane z_ndc = 0.25, i.e. a quarter of the way from near to far (250
    // units in front here), so an object 5 units in front was never picked.
    // Oracle: the look_at camera of the same view picks it.
    let eye = Vec3::new(0.0, 0.0, 5.0);
    let view = look_at(eye, Vec3::ZERO, Vec3::Y);
    let matrix = dx::orthographic(-2.0, 2.0, -2.0, 2.0, 0.1, 1000.0);
    let from_matrices = Camera::from_matrices(view, matrix).expect("camera");
    let look_at = Camera::look_at(
        eye,
        Vec3::ZERO,
        Vec3::Y,
        Projection::Orthographic { height: 4.0 },
    )
    .expect("camera");
    let mut scene = Scene::new();
    let m = scene.add_model(Model::new(icosphere(3, 1.0, Vec3::ZERO)));
    scene.add_instance(m, Affine3A::IDENTITY).expect("identity");
    for camera in [&look_at, &from_matrices] {
        let ray = camera.ray_through_pixel(50.0, 50.0, 100, 100);
        let hit = scene
            .cast_ray(&ray, &RayCastSettings::default())
            .expect("the sphere fills the view centre");
        assert!((hit.point.z - 1.0).abs() < 1e-2, "{hit:?}");
    }
}

#[test]
fn degenerate_cameras_are_refused() {
    let p = Projection::Perspective { fov_y: 1.0 };
    assert_eq!(
        Camera::look_at(Vec3::ONE, Vec3::ONE, Vec3::Y, p),
        Err(CameraError::Degenerate)
    );
    assert_eq!(
        Camera::look_at(Vec3::ZERO, Vec3::Y, Vec3::Y, p),
        Err(CameraError::Degenerate)
    );
    assert_eq!(
        Camera::look_at(Vec3::NAN, Vec3::Y, Vec3::Z, p),
        Err(CameraError::Degenerate)
    );
    for bad in [
        Projection::Perspective { fov_y: 0.0 },
        Projection::Perspective {
            fov_y: std::f32::consts::PI,
        },
        Projection::Perspective { fov_y: f32::NAN },
        Projection::Orthographic { height: 0.0 },
        Projection::Orthographic { height: -1.0 },
        Projection::Orthographic {
            height: f32::INFINITY,
        },
        Projection::Matrix(Mat4::ZERO),
    ] {
        assert_eq!(
            Camera::look_at(Vec3::ZERO, -Vec3::Z, Vec3::Y, bad),
            Err(CameraError::InvalidProjection),
            "{bad:?}"
        );
    }
    assert_eq!(
        Camera::from_matrices(Mat4::ZERO, Mat4::IDENTITY),
        Err(CameraError::InvalidView)
    );
    assert_eq!(
        Camera::from_matrices(Mat4::IDENTITY, Mat4::ZERO),
        Err(CameraError::InvalidProjection)
    );
    // A degenerate image size never panics.
    let c = Camera::look_at(Vec3::ZERO, -Vec3::Z, Vec3::Y, p).expect("camera");
    assert!(c.ray_through_pixel(0.0, 0.0, 0, 0).is_valid());
}
