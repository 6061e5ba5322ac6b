//! The ray through a pixel for every projection a matrix can express:
//! perspective and orthographic, OpenGL `[−1, 1]` and DirectX `[0, 1]`
//! depth, finite, infinite and reverse-Z, Vulkan's `+y`-down clip space;
//! built from a view and a projection matrix, and from one
//! `clip_from_world`.
//!
//! Oracle: `Camera::project` (clip `x`, `y` over `w`, `None` where
//! `w ≤ 0`). A point sampled inside the view frustum (from the parameters
//! the matrix was made with) projects to some pixel; the ray through that
//! pixel must pass through the point, reach it at `t > 0` (into the
//! frustum, not away from it), and points along the ray at other depths
//! must project back onto the pixel.

#[path = "support/projections.rs"]
mod projections;
use glam::{Affine3A, Mat4, Vec3};
use projections::{dx, gl, look_at, vulkan};
use raypick::{Camera, CameraError, ClipDepth, Model, Projection, RayCastSettings, Scene};
use raypick_eval::meshes::icosphere;
use raypick_eval::rng::Rng;

const FOV: f32 = 0.8;
const NEAR: f32 = 0.1;
const FAR: f32 = 100.0;
/// Half the orthographic box: x in ±4, y in ±3.
const HALF: (f32, f32) = (4.0, 3.0);

#[derive(Clone, Copy)]
struct Kind {
    name: &'static str,
    matrix: fn(f32) -> Mat4,
    perspective: bool,
    depth: ClipDepth,
    /// Clip +y up (every one but Vulkan's).
    y_up: bool,
}

fn kinds() -> Vec<Kind> {
    let k = |name, matrix, perspective, depth, y_up| Kind {
        name,
        matrix,
        perspective,
        depth,
        y_up,
    };
    use ClipDepth::{MinusOneToOne as Gl, ZeroToOne as Dx};
    vec![
        k("gl", |a| gl::perspective(FOV, a, NEAR, FAR), true, Gl, true),
        k(
            "gl infinite",
            |a| gl::perspective_infinite(FOV, a, NEAR),
            true,
            Gl,
            true,
        ),
        k("dx", |a| dx::perspective(FOV, a, NEAR, FAR), true, Dx, true),
        k(
            "dx infinite",
            |a| dx::perspective_infinite(FOV, a, NEAR),
            true,
            Dx,
            true,
        ),
        k(
            "dx reverse-z",
            |a| dx::perspective_reverse(FOV, a, NEAR, FAR),
            true,
            Dx,
            true,
        ),
        k(
            "dx infinite reverse-z",
            |a| dx::perspective_infinite_reverse(FOV, a, NEAR),
            true,
            Dx,
            true,
        ),
        k(
            "vulkan infinite",
            |a| vulkan::perspective_infinite(FOV, a, NEAR),
            true,
            Dx,
            false,
        ),
        k(
            "gl ortho",
            |_| gl::orthographic(-HALF.0, HALF.0, -HALF.1, HALF.1, NEAR, FAR),
            false,
            Gl,
            true,
        ),
        k(
            "dx ortho",
            |_| dx::orthographic(-HALF.0, HALF.0, -HALF.1, HALF.1, NEAR, FAR),
            false,
            Dx,
            true,
        ),
        k(
            "dx ortho reverse-z",
            |_| dx::orthographic(-HALF.0, HALF.0, -HALF.1, HALF.1, FAR, NEAR),
            false,
            Dx,
            true,
        ),
    ]
}

/// A view-space point inside the frustum of `kind`, away from its near and
/// far planes.
fn inside(kind: &Kind, aspect: f32, rng: &mut Rng) -> Vec3 {
    let depth = rng.range(0.5, 0.9 * FAR);
    let (hx, hy) = if kind.perspective {
        let t = (FOV / 2.0).tan() * depth;
        (t * aspect, t)
    } else {
        HALF
    };
    Vec3::new(
        rng.range(-0.95, 0.95) * hx,
        rng.range(-0.95, 0.95) * hy,
        -depth,
    )
}

/// A random pose: (eye, target, up), not degenerate.
fn pose(rng: &mut Rng) -> (Vec3, Vec3, Vec3) {
    let target = rng.vec3(-5.0, 5.0);
    let eye = target + rng.unit_vec3() * rng.range(1.0, 20.0);
    let mut up = rng.unit_vec3();
    while (target - eye).normalize().cross(up).length() < 0.2 {
        up = rng.unit_vec3();
    }
    (eye, target, up)
}

/// Asserts the oracle for one camera and a world point in its frustum.
fn assert_ray_through(name: &str, camera: &Camera, p: Vec3, w: u32, h: u32) {
    let pixel = camera
        .project(p, w, h)
        .unwrap_or_else(|| panic!("{name}: {p} in the frustum projects nowhere"));
    let ray = camera.ray_through_pixel(pixel.x, pixel.y, w, h);
    let (o, d, q) = (
        ray.origin.as_dvec3(),
        ray.direction.as_dvec3(),
        p.as_dvec3(),
    );
    let t = (q - o).dot(d);
    assert!(t > 0.0, "{name}: {p} is behind the ray's start (t = {t})");
    let off = (q - (o + d * t)).length();
    let scale = (q - o).length() + o.abs().max_element() + q.abs().max_element();
    assert!(
        off <= 1e-5 * scale,
        "{name}: {p} is {off} off the ray through {pixel}"
    );
    for s in [0.25, 4.0] {
        let at = ray.at((t * s) as f32);
        let back = camera
            .project(at, w, h)
            .unwrap_or_else(|| panic!("{name}: the ray at {s}·t leaves the image"));
        assert!(
            back.distance(pixel) < 2e-2,
            "{name}: the ray at {s}·t projects to {back}, not {pixel}"
        );
    }
}

#[test]
fn regression_bevy_default_reverse_z_perspective_looks_along_minus_z() {
    // glam's perspective_infinite_reverse_rh(0.8, 4/3, 0.1), Bevy's default
    // projection: the centre pixel's ray is the view axis, −z.
    let camera = Camera::from_matrices(
        Mat4::IDENTITY,
        dx::perspective_infinite_reverse(0.8, 4.0 / 3.0, 0.1),
    )
    .unwrap();
    let ray = camera.ray_through_pixel(400.0, 300.0, 800, 600);
    assert!(
        ray.direction.distance(Vec3::NEG_Z) < 1e-6,
        "{}",
        ray.direction
    );
    assert!(ray.origin.length() < 1e-6, "{}", ray.origin);
    // And it picks what is in front, not what is behind.
    let mut scene = Scene::new();
    let m = scene.add_model(Model::new(icosphere(2, 1.0, Vec3::ZERO)));
    let front = scene
        .add_instance(m, Affine3A::from_translation(Vec3::new(0.0, 0.0, -5.0)))
        .unwrap();
    scene
        .add_instance(m, Affine3A::from_translation(Vec3::new(0.0, 0.0, 5.0)))
        .unwrap();
    let hit = scene
        .cast_ray(&ray, &RayCastSettings::default())
        .expect("the sphere in front");
    assert_eq!(hit.instance, front);
}

#[test]
fn every_projection_casts_the_ray_through_what_it_projects_onto_the_pixel() {
    let mut rng = Rng::new(16);
    for kind in kinds() {
        for _ in 0..25 {
            let (eye, target, up) = pose(&mut rng);
            let (w, h) = (200 + rng.below(1600) as u32, 200 + rng.below(900) as u32);
            let aspect = w as f32 / h as f32;
            let view = look_at(eye, target, up);
            let camera = Camera::from_matrices(view, (kind.matrix)(aspect)).unwrap();
            let combined = Camera::from_view_projection((kind.matrix)(aspect) * view, kind.depth)
                .expect(kind.name);
            let world_from_view = view.inverse();
            for _ in 0..20 {
                let p = world_from_view.transform_point3(inside(&kind, aspect, &mut rng));
                assert_ray_through(kind.name, &camera, p, w, h);
                if kind.perspective || kind.y_up {
                    assert_ray_through(kind.name, &combined, p, w, h);
                }
            }
        }
    }
}

#[test]
fn from_view_projection_recovers_the_eye_and_the_near_plane() {
    // Oracle: the pose the matrix was made from. A perspective camera's eye
    // is the look_at eye; an orthographic camera's rays start on its near
    // plane, NEAR in front of the eye, whichever end of the depth range the
    // near plane maps to.
    let mut rng = Rng::new(17);
    for kind in kinds().into_iter().filter(|k| k.y_up || k.perspective) {
        for _ in 0..20 {
            let (eye, target, up) = pose(&mut rng);
            let view = look_at(eye, target, up);
            let camera = Camera::from_view_projection((kind.matrix)(1.5) * view, kind.depth)
                .expect(kind.name);
            let forward = (target - eye).normalize();
            let expected = if kind.perspective {
                eye
            } else {
                eye + forward * NEAR
            };
            assert!(
                camera.eye().distance(expected) < 1e-4 * (1.0 + eye.length()),
                "{}: eye {} vs {expected}",
                kind.name,
                camera.eye()
            );
            let ray = camera.ray_through_pixel(300.0, 200.0, 600, 400);
            assert!(
                ray.direction.distance(forward) < 1e-4,
                "{}: centre ray {} vs {forward}",
                kind.name,
                ray.direction
            );
            let r = camera.world_from_view().matrix3;
            let gram = r.transpose() * r;
            assert!(
                gram.abs_diff_eq(glam::DMat3::IDENTITY, 1e-9) && r.determinant() > 0.0,
                "{}: pose not a rotation",
                kind.name
            );
        }
    }
}

#[test]
fn regression_clip_from_world_as_the_projection_starts_rays_at_the_eye() {
    // An identity view and clip_from_world as the projection: the rays
    // start at the eye (where clip x, y, w vanish), not on world z = 0.
    let eye = Vec3::new(2.0, 3.0, 9.0);
    let view = look_at(eye, Vec3::ZERO, Vec3::Y);
    let camera = Camera::from_matrices(
        Mat4::IDENTITY,
        dx::perspective_infinite_reverse(FOV, 1.5, NEAR) * view,
    )
    .unwrap();
    let ray = camera.ray_through_pixel(10.0, 20.0, 600, 400);
    assert!(ray.origin.distance(eye) < 1e-4, "{}", ray.origin);
}

#[test]
fn a_view_matrix_that_is_not_rigid_is_refused() {
    let view = look_at(Vec3::new(1.0, 2.0, 5.0), Vec3::ZERO, Vec3::Y);
    let projection = gl::perspective(FOV, 1.5, NEAR, FAR);
    let not_rigid = [
        (
            "scaled",
            Mat4::from_scale(Vec3::splat(2.0)) * view,
            Some(false),
        ),
        (
            "slightly scaled",
            Mat4::from_scale(Vec3::splat(1.001)) * view,
            Some(false),
        ),
        (
            "sheared",
            Mat4::from_cols_array(&[
                1.0, 0.0, 0.0, 0.0, 0.3, 1.0, 0.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 0.0, 1.0,
            ]) * view,
            Some(false),
        ),
        (
            "mirrored",
            Mat4::from_scale(Vec3::new(-1.0, 1.0, 1.0)) * view,
            Some(true),
        ),
        ("a view-projection", projection * view, None),
    ];
    for (name, m, mirror) in not_rigid {
        match Camera::from_matrices(m, projection) {
            Err(CameraError::NotRigid { mirrored, .. }) => {
                assert!(mirror.is_none_or(|m| m == mirrored), "{name}")
            }
            other => panic!("{name}: {other:?}"),
        }
    }
    // A rigid view composed from a few f32 rotations is accepted.
    let wobble =
        Mat4::from_rotation_x(0.3) * Mat4::from_rotation_y(1.1) * Mat4::from_rotation_z(-2.0);
    assert!(Camera::from_matrices(wobble * view, projection).is_ok());
}

#[test]
fn from_view_projection_refuses_what_maps_to_no_image() {
    for m in [
        Mat4::ZERO,
        Mat4::from_diagonal(glam::Vec4::new(1.0, 1.0, 0.0, 1.0)),
        Mat4::NAN,
    ] {
        assert_eq!(
            Camera::from_view_projection(m, ClipDepth::ZeroToOne),
            Err(CameraError::InvalidProjection),
            "{m}"
        );
    }
}

#[test]
fn the_fov_and_height_forms_agree_with_their_matrices() {
    // Oracle: the same camera as a matrix (the shared construction must
    // give the analytic rays of the fov and height forms too).
    let mut rng = Rng::new(18);
    for _ in 0..50 {
        let (eye, target, up) = pose(&mut rng);
        let view = look_at(eye, target, up);
        let pairs = [
            (
                Projection::Perspective { fov_y: FOV },
                gl::perspective(FOV, 1.5, NEAR, FAR),
            ),
            (
                Projection::Orthographic {
                    height: 2.0 * HALF.1,
                },
                gl::orthographic(-1.5 * HALF.1, 1.5 * HALF.1, -HALF.1, HALF.1, NEAR, FAR),
            ),
        ];
        for (projection, matrix) in pairs {
            let a = Camera::look_at(eye, target, up, projection).unwrap();
            let b = Camera::from_matrices(view, matrix).unwrap();
            let (x, y) = (rng.range(0.0, 600.0), rng.range(0.0, 400.0));
            let (ra, rb) = (
                a.ray_through_pixel(x, y, 600, 400),
                b.ray_through_pixel(x, y, 600, 400),
            );
            assert!(ra.direction.distance(rb.direction) < 1e-5, "{projection:?}");
            assert!(ra.origin.distance(rb.origin) < 1e-4 * (1.0 + eye.length()));
        }
    }
}
