//! The ID buffer's passes and rules, each against an oracle that is not the
//! rasteriser: the frame pass for the 1×1 pass (which walks the BVHs), the
//! fov and height cameras for every glam projection matrix, a closed mesh
//! around the eye for gaps, ray picks (through `cast_ray_all` and a view
//! depth filter for the near plane) for faces, masks and completed hits.

#[path = "support/projections.rs"]
mod projections;
use glam::{Affine3A, DVec2, Quat, Vec3};
use projections::{dx, gl, look_at, vulkan};
use raypick::idbuffer::{IdBuffer, IdBufferSettings, PixelHit, Rect};
use raypick::{
    default_scene, Backfaces, BvhPreset, Camera, InstanceId, Mesh, Model, Projection,
    RayCastSettings, Scene, Scoped,
};
use raypick_eval::idbuffer::{compare, nearest_edge, Answer};
use raypick_eval::meshes::icosphere;
use raypick_eval::rng::Rng;
use raypick_eval::workload::grid_scene;

fn look(eye: Vec3, target: Vec3, projection: Projection) -> Camera {
    Camera::look_at(eye, target, Vec3::Y, projection).expect("camera")
}

fn answer(p: Option<PixelHit>) -> Answer {
    p.map(|p| (p.instance, p.triangle))
}

#[test]
fn the_one_pixel_pass_draws_what_the_frame_pass_draws() {
    // Oracle: the frame pass, which draws every triangle of every instance
    // without the BVHs. Bit for bit, barycentrics included, at every pixel
    // centre; a scissored pass equals the frame inside its rectangle.
    let mut split = Scene::new();
    let model = split.add_model(Model::with_preset(
        raypick::shapes::teapot_mesh(6),
        BvhPreset::Slow,
    ));
    split.add_instance(model, Affine3A::IDENTITY).unwrap();
    let grid = grid_scene(64, 1000, 3);
    let scenes: [(&str, &Scene, Vec<Camera>); 3] = [
        (
            "default",
            &default_scene(),
            vec![
                look(
                    Vec3::new(0.0, 2.0, 12.0),
                    Vec3::new(0.0, 0.7, 0.0),
                    Projection::Perspective { fov_y: 0.8 },
                ),
                look(
                    Vec3::new(3.0, 4.0, 6.0),
                    Vec3::new(0.0, 0.5, 0.0),
                    Projection::Orthographic { height: 5.0 },
                ),
            ],
        ),
        (
            "split triangles",
            &split,
            vec![look(
                Vec3::new(1.0, 2.0, 4.0),
                Vec3::new(0.0, 0.7, 0.0),
                Projection::Perspective { fov_y: 0.9 },
            )],
        ),
        ("grid of 64", &grid.scene, vec![grid.camera]),
    ];
    let settings = IdBufferSettings::default();
    for (name, scene, cameras) in scenes {
        for camera in cameras {
            let (w, h) = (160, 120);
            let frame = scene.render_ids(&camera, w, h, &settings);
            assert!(
                frame.covered() > 1000,
                "{name}: {} covered",
                frame.covered()
            );
            for y in 0..h {
                for x in 0..w {
                    let one =
                        scene.pick_id(&camera, x as f32 + 0.5, y as f32 + 0.5, w, h, &settings);
                    assert_eq!(one, frame.get(x, y), "{name}: pixel ({x}, {y})");
                }
            }
            let rect = Rect::new(37, 20, 101, 77);
            let part = scene.render_ids_in(&camera, w, h, rect, &settings);
            assert_eq!(part.scissor(), rect);
            for y in 0..h {
                for x in 0..w {
                    let expected = if rect.contains(x, y) {
                        frame.get(x, y)
                    } else {
                        None
                    };
                    assert_eq!(part.get(x, y), expected, "{name}: scissored ({x}, {y})");
                }
            }
        }
    }
}

/// Pixels where two buffers differ, each checked to lie within `within`
/// pixels of an edge of one of the two triangles (f64, in `camera`'s image).
fn differences(
    scene: &Scene,
    camera: &Camera,
    a: &IdBuffer,
    b: &IdBuffer,
    flip_y: bool,
    within: f64,
) -> usize {
    let (w, h) = (a.width(), a.height());
    let mut n = 0;
    for y in 0..h {
        for x in 0..w {
            let other = if flip_y { h - 1 - y } else { y };
            let (pa, pb) = (answer(a.get(x, y)), answer(b.get(x, other)));
            if pa != pb {
                n += 1;
                let centre = DVec2::new(x as f64 + 0.5, y as f64 + 0.5);
                let (d, _) =
                    nearest_edge(scene, camera, (w, h), centre, &[pa, pb]).expect("an edge");
                assert!(
                    d <= within,
                    "pixel ({x}, {y}): {pa:?} vs {pb:?}, {d} px from an edge"
                );
            }
        }
    }
    n
}

#[test]
fn every_glam_projection_draws_the_image_of_its_fov_or_height_camera() {
    // Oracle: the same pose as `Projection::Perspective` / `Orthographic`
    // (checked against rays in tests/idbuffer_agreement.rs). The matrices
    // are f32, so pixels may move by their rounding: differences only within
    // 1e-4 px of an edge. OpenGL, DirectX, infinite reverse-Z (Bevy's
    // default), Vulkan (y down: the image upside down), and orthographic
    // with both depth ranges; culled, so that the facing sign is tested too.
    let scene = default_scene();
    let (eye, target) = (Vec3::new(2.0, 3.0, 7.0), Vec3::new(0.0, 0.6, 0.0));
    let (w, h) = (320u32, 240u32);
    let aspect = w as f32 / h as f32;
    let view = look_at(eye, target, Vec3::Y);
    let settings = IdBufferSettings::default().with_backfaces(Backfaces::Cull);
    let fov = look(eye, target, Projection::Perspective { fov_y: 0.8 });
    let ortho = look(eye, target, Projection::Orthographic { height: 6.0 });
    let cases = [
        (
            "opengl",
            &fov,
            gl::perspective(0.8, aspect, 0.1, 100.0),
            false,
        ),
        (
            "directx",
            &fov,
            dx::perspective(0.8, aspect, 0.1, 100.0),
            false,
        ),
        (
            "infinite reverse-z",
            &fov,
            dx::perspective_infinite_reverse(0.8, aspect, 0.1),
            false,
        ),
        (
            "vulkan, y down",
            &fov,
            vulkan::perspective_infinite(0.8, aspect, 0.1),
            true,
        ),
        (
            "opengl ortho",
            &ortho,
            gl::orthographic(-4.0, 4.0, -3.0, 3.0, 0.1, 100.0),
            false,
        ),
        (
            "directx ortho, reversed depth",
            &ortho,
            dx::orthographic(-4.0, 4.0, -3.0, 3.0, 100.0, 0.1),
            false,
        ),
    ];
    for (name, reference, matrix, flip_y) in cases {
        let expected = scene.render_ids(reference, w, h, &settings);
        let camera = Camera::from_matrices(view, matrix).expect(name);
        let drawn = scene.render_ids(&camera, w, h, &settings);
        assert!(
            expected.covered() > 5000 && drawn.covered() > 5000,
            "{name}"
        );
        let n = differences(&scene, reference, &expected, &drawn, flip_y, 1e-4);
        eprintln!(
            "{name}: {n} of {} pixels differ (within 1e-4 px of an edge)",
            expected.covered()
        );
    }
}

#[test]
fn an_eye_inside_a_closed_mesh_sees_it_at_every_pixel_and_only_back_faces() {
    // Oracle: a closed mesh around the eye covers every direction, so no
    // pixel may be empty (a gap between triangles would show); its
    // triangles wind counter-clockwise seen from outside, so from inside
    // every one is a back face and culling leaves nothing.
    let mut rng = Rng::new(0x1ad);
    let mut scene = Scene::new();
    let model = scene.add_model(Model::new(icosphere(3, 1.0, Vec3::ZERO)));
    scene.add_instance(model, Affine3A::IDENTITY).unwrap();
    for case in 0..12 {
        let eye = rng.unit_vec3() * rng.range(0.0, 0.5);
        let target = eye + rng.unit_vec3();
        let projection = if case % 3 == 2 {
            Projection::Orthographic { height: 0.3 }
        } else {
            Projection::Perspective {
                fov_y: rng.range(0.3, 2.6),
            }
        };
        let Ok(camera) = Camera::look_at(eye, target, Vec3::Y, projection) else {
            continue;
        };
        let (w, h) = (96, 72);
        let all = scene.render_ids(&camera, w, h, &IdBufferSettings::default());
        assert_eq!(all.covered(), (w * h) as usize, "case {case}: a gap");
        let culled = scene.render_ids(
            &camera,
            w,
            h,
            &IdBufferSettings::default().with_backfaces(Backfaces::Cull),
        );
        assert_eq!(culled.covered(), 0, "case {case}: a front face from inside");
    }
}

/// A scene with a mirrored teapot beside the default three, the left one
/// masked out of bit 1.
fn mixed_scene() -> Scene {
    let mut scene = default_scene();
    let mirrored = Affine3A::from_scale_rotation_translation(
        Vec3::new(-1.0, 1.0, 1.0),
        Quat::from_rotation_y(0.7),
        Vec3::new(0.0, 0.0, -4.0),
    );
    scene.add_instance(raypick::ModelId(0), mirrored).unwrap();
    scene.set_mask(InstanceId(0), 2).unwrap();
    scene
}

#[test]
fn faces_masks_and_filters_are_what_rays_see() {
    // Oracle: ray picks with the same settings, pixel by pixel; every
    // difference explained (at an edge or a depth tie).
    let scene = mixed_scene();
    let camera = look(
        Vec3::new(1.0, 7.0, 8.0),
        Vec3::new(0.0, 0.3, -1.5),
        Projection::Perspective { fov_y: 0.9 },
    );
    let not_two = |id: InstanceId| id.0 != 2;
    let cases: [(&str, IdBufferSettings, RayCastSettings); 4] = [
        (
            "both faces",
            IdBufferSettings::default(),
            RayCastSettings::default(),
        ),
        (
            "culled",
            IdBufferSettings::default().with_backfaces(Backfaces::Cull),
            RayCastSettings::default().with_backfaces(Backfaces::Cull),
        ),
        (
            "mask 1",
            IdBufferSettings::default().with_mask(1),
            RayCastSettings::default().with_mask(1),
        ),
        (
            "filter",
            IdBufferSettings::default().with_filter(&not_two),
            RayCastSettings::default().with_filter(&not_two),
        ),
    ];
    let (w, h) = (320, 240);
    for (name, ids, rays) in cases {
        let buffer = scene.render_ids(&camera, w, h, &ids);
        let a = compare(&scene, &camera, &buffer, &rays);
        eprintln!(
            "{name}: {} covered, {} differ, {} unexplained",
            a.buffer_covered,
            a.disagreements.len(),
            a.unexplained()
        );
        assert_eq!(a.unexplained(), 0, "{name}");
        let shown = buffer.instances();
        match name {
            "mask 1" => assert_eq!(shown, [1, 2, 3].map(InstanceId)),
            "filter" => assert_eq!(shown, [0, 1, 3].map(InstanceId)),
            _ => assert_eq!(shown, [0, 1, 2, 3].map(InstanceId)),
        }
    }
}

#[test]
fn the_near_plane_hides_what_is_nearer_than_it() {
    // Oracle: all hits of the ray through each pixel centre, the first
    // whose point has a view depth (distance in front of the eye along the
    // view axis) of at least `near`. Differences only where the pixel lies
    // within rounding of an edge or its first remaining hit within rounding
    // of the near plane.
    let scene = default_scene();
    let eye = Vec3::new(0.4, 1.2, 3.0);
    let camera = look(
        eye,
        Vec3::new(0.0, 0.6, 0.0),
        Projection::Perspective { fov_y: 1.0 },
    );
    let axis = (Vec3::new(0.0, 0.6, 0.0) - eye).normalize();
    let (w, h) = (160u32, 120u32);
    for near in [2.4f32, 3.0] {
        let buffer = scene.render_ids(&camera, w, h, &IdBufferSettings::default().with_near(near));
        let (mut differ, mut clipped) = (0, 0);
        for y in 0..h {
            for x in 0..w {
                let ray = camera.ray_through_pixel(x as f32 + 0.5, y as f32 + 0.5, w, h);
                let hits = scene.cast_ray_all(&ray, &RayCastSettings::default());
                clipped += hits
                    .first()
                    .is_some_and(|h| (h.point - eye).dot(axis) < near)
                    as usize;
                let first = hits.iter().find(|h| (h.point - eye).dot(axis) >= near);
                let expected = first.map(|h| (h.instance, h.triangle));
                let got = answer(buffer.get(x, y));
                if expected != got {
                    differ += 1;
                    let centre = DVec2::new(x as f64 + 0.5, y as f64 + 0.5);
                    let at_edge = nearest_edge(&scene, &camera, (w, h), centre, &[expected, got])
                        .is_some_and(|(d, _)| d < 1e-3);
                    let at_plane = hits
                        .iter()
                        .any(|h| ((h.point - eye).dot(axis) - near).abs() < 1e-4 * near);
                    assert!(
                        at_edge || at_plane,
                        "near {near} pixel ({x}, {y}): {expected:?} vs {got:?}"
                    );
                }
            }
        }
        eprintln!("near {near}: {clipped} pixels' first hit clipped, {differ} differ");
        assert!(
            clipped > 500,
            "near {near}: the plane cuts nothing ({clipped})"
        );
    }
}

#[test]
fn an_eye_inside_the_scene_draws_triangles_that_cross_the_eye_plane() {
    // Inside the middle teapot, near 0: triangles pass behind the eye on
    // every side. Oracle: ray picks from the eye.
    let scene = default_scene();
    for (eye, target) in [
        (Vec3::new(0.0, 0.7, 0.0), Vec3::new(1.0, 0.6, 0.3)),
        (Vec3::new(0.2, 0.9, 0.1), Vec3::new(-1.0, 0.2, -0.5)),
    ] {
        let camera = look(eye, target, Projection::Perspective { fov_y: 1.4 });
        let buffer = scene.render_ids(&camera, 200, 150, &IdBufferSettings::default());
        let a = compare(&scene, &camera, &buffer, &RayCastSettings::default());
        assert!(
            buffer.covered() > 200 * 150 / 2,
            "the teapot is around the eye"
        );
        assert_eq!(a.unexplained(), 0, "{:?}", a.disagreements.first());
    }
}

#[test]
fn a_pixel_completes_to_the_hit_a_ray_pick_gives() {
    // Oracle: cast_ray through the same pixel centre. Where both show the
    // same triangle, the completed hit's point, t and barycentrics are the
    // ray's within f32 rounding, and the record (normals, UV, frame) is
    // built by the same code.
    let scene = default_scene();
    let camera = look(
        Vec3::new(-1.0, 2.5, 5.0),
        Vec3::new(0.0, 0.6, 0.0),
        Projection::Perspective { fov_y: 0.9 },
    );
    let (w, h) = (200, 150);
    let buffer = scene.render_ids(&camera, w, h, &IdBufferSettings::default());
    let bare = scene.render_ids(
        &camera,
        w,
        h,
        &IdBufferSettings::default().with_barycentrics(false),
    );
    assert!(bare.bytes() * 3 == buffer.bytes() * 2);
    let mut compared = 0;
    let mut worst = 0f32;
    for y in 0..h {
        for x in 0..w {
            let ray = camera.ray_through_pixel(x as f32 + 0.5, y as f32 + 0.5, w, h);
            let (Some(pixel), Some(hit)) = (
                buffer.get(x, y),
                scene.cast_ray(&ray, &RayCastSettings::default()),
            ) else {
                continue;
            };
            if (pixel.instance, pixel.triangle) != (hit.instance, hit.triangle) {
                continue;
            }
            assert_eq!(bare.get(x, y).map(|p| p.barycentrics), Some(None));
            assert!(bare.get(x, y).unwrap().ray_hit(&scene, &ray).is_none());
            let ray_hit = pixel.ray_hit(&scene, &ray).expect("barycentrics kept");
            let full = scene.complete_hit(&ray_hit).expect("live");
            let scale = hit.t.max(hit.point.abs().max_element());
            let error = full.point.distance(hit.point) / scale;
            worst = worst.max(error);
            assert!(error < 1e-5, "({x}, {y}): {error}");
            assert!((full.t - hit.t).abs() <= 1e-5 * hit.t);
            assert_eq!(full.geometric_normal, hit.geometric_normal);
            assert_eq!(full.front_face, hit.front_face);
            let (fu, hu) = (full.uv.unwrap(), hit.uv.unwrap());
            assert!(fu.distance(hu) < 1e-3, "({x}, {y}): uv {fu} vs {hu}");
            compared += 1;
        }
    }
    eprintln!("{compared} pixels completed; largest point error {worst:e} of the distance");
    assert!(compared > 3000);
}

#[test]
fn visible_instances_in_a_rectangle_are_those_rays_through_its_centres_hit() {
    // Oracle: the distinct instances hit by rays through every pixel
    // centre of the rectangle (the `Visible` marquee's definition).
    let grid = grid_scene(100, 1000, 9);
    let (w, h) = (320, 240);
    let rect = Rect::new(80, 60, 240, 180);
    let buffer = grid
        .scene
        .render_ids_in(&grid.camera, w, h, rect, &IdBufferSettings::default());
    let mut hit: Vec<InstanceId> = (rect.y0..rect.y1)
        .flat_map(|y| (rect.x0..rect.x1).map(move |x| (x, y)))
        .filter_map(|(x, y)| {
            let ray = grid
                .camera
                .ray_through_pixel(x as f32 + 0.5, y as f32 + 0.5, w, h);
            grid.scene
                .cast_ray_bare(&ray, &RayCastSettings::default())
                .map(|h| h.instance)
        })
        .collect();
    hit.sort_unstable();
    hit.dedup();
    assert!(hit.len() > 10, "{} instances", hit.len());
    assert_eq!(buffer.instances(), hit);
    assert_eq!(buffer.instances_in(Rect::full(w, h)), hit);
}

#[test]
fn bad_input_gets_an_empty_answer_and_no_panic() {
    let scene = default_scene();
    let camera = look(
        Vec3::new(0.0, 2.0, 12.0),
        Vec3::new(0.0, 0.7, 0.0),
        Projection::Perspective { fov_y: 0.8 },
    );
    let s = IdBufferSettings::default();
    // No pixels.
    for (w, h) in [(0, 0), (0, 100), (100, 0)] {
        let b = scene.render_ids(&camera, w, h, &s);
        assert_eq!((b.covered(), b.bytes(), b.get(0, 0)), (0, 0, None));
        assert_eq!(scene.pick_id(&camera, 0.5, 0.5, w, h, &s), None);
    }
    // A scissor outside the image, reads outside it.
    let b = scene.render_ids_in(&camera, 64, 48, Rect::new(100, 100, 200, 200), &s);
    assert!(b.scissor().is_empty() && b.covered() == 0 && b.get(100, 100).is_none());
    assert!(scene.render_ids(&camera, 64, 48, &s).get(64, 10).is_none());
    // Samples that are not numbers, or far outside the image.
    for (x, y) in [(f32::NAN, 1.0), (1.0, f32::INFINITY), (-1e30, 5.0)] {
        assert_eq!(scene.pick_id(&camera, x, y, 800, 600, &s), None);
    }
    // A near plane that is not a number or negative draws as 0; beyond the
    // scene, nothing.
    let at_eye = scene.render_ids(&camera, 64, 48, &s);
    for near in [f32::NAN, -3.0, f32::NEG_INFINITY] {
        assert_eq!(
            scene.render_ids(&camera, 64, 48, &s.with_near(near)),
            at_eye
        );
    }
    for near in [1e6, f32::INFINITY] {
        assert_eq!(
            scene
                .render_ids(&camera, 64, 48, &s.with_near(near))
                .covered(),
            0
        );
    }
    // Looking away; an empty scene; a removed instance.
    let away = look(
        Vec3::new(0.0, 2.0, 12.0),
        Vec3::new(0.0, 2.0, 20.0),
        Projection::Perspective { fov_y: 0.8 },
    );
    assert_eq!(scene.render_ids(&away, 64, 48, &s).covered(), 0);
    assert_eq!(Scene::new().render_ids(&camera, 64, 48, &s).covered(), 0);
    assert_eq!(Scene::new().pick_id(&camera, 32.5, 24.5, 64, 48, &s), None);
    let mut edited = default_scene();
    let pixel = edited
        .pick_id(&camera, 400.5, 300.5, 800, 600, &s)
        .expect("the middle teapot");
    edited.remove_instance(pixel.instance).unwrap();
    let ray = camera.ray_through_pixel(400.5, 300.5, 800, 600);
    assert!(pixel.ray_hit(&edited, &ray).is_none());
    assert!(edited
        .render_ids(&camera, 800, 600, &s)
        .instances()
        .iter()
        .all(|&i| i != pixel.instance));
    // Coordinates at the mesh limit (2^40; beyond it, as at 2e38, meshes
    // are refused): drawn, no overflow.
    let l = raypick::COORDINATE_LIMIT;
    let huge = Mesh::new(
        vec![
            Vec3::new(-l, -l, -0.5 * l),
            Vec3::new(l, -l, -0.5 * l),
            Vec3::new(0.0, l, -0.5 * l),
        ],
        vec![[0, 1, 2]],
    )
    .unwrap();
    let mut big = Scene::new();
    let m = big.add_model(Model::new(huge));
    big.add_instance(m, Affine3A::IDENTITY).unwrap();
    let origin = look(
        Vec3::ZERO,
        Vec3::NEG_Z,
        Projection::Perspective { fov_y: 0.8 },
    );
    assert_eq!(big.render_ids(&origin, 32, 24, &s).covered(), 32 * 24);
}
