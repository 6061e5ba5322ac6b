//! Where an ID buffer fails, shown: objects smaller or thinner than a
//! pixel, and coplanar instances fighting for the same depth. Each case
//! says which method misses what, against ray picks through the same
//! points (the oracle a buffer is meant to reproduce).

use glam::{Affine3A, Quat, Vec3};
use raypick::idbuffer::color::{ColorCode, ColorImage, Palette};
use raypick::idbuffer::{IdBufferSettings, Rect};
use raypick::{Camera, InstanceId, Mesh, Model, Projection, RayCastSettings, Scene};
use raypick_eval::idbuffer::{compare, Cause};
use raypick_eval::meshes::icosphere;

const W: u32 = 200;
const H: u32 = 150;

fn front_camera() -> Camera {
    Camera::look_at(
        Vec3::new(0.0, 0.0, 10.0),
        Vec3::ZERO,
        Vec3::Y,
        Projection::Perspective { fov_y: 0.6 },
    )
    .unwrap()
}

/// World units per pixel at depth 10 for [`front_camera`].
fn pixel_size() -> f32 {
    2.0 * 10.0 * (0.3f32).tan() / H as f32
}

/// A scene of one mesh, one instance at `transform`.
fn one(mesh: Mesh, transform: Affine3A) -> Scene {
    let mut scene = Scene::new();
    let m = scene.add_model(Model::new(mesh));
    scene.add_instance(m, transform).unwrap();
    scene
}

#[test]
fn a_sub_pixel_object_between_pixel_centres_is_missed_by_the_frame_but_not_at_the_mouse() {
    // A sphere 0.4 px across centred on a pixel corner: no pixel centre is
    // within 0.7 px of it. The frame pass shows nothing, and neither do
    // rays through the pixel centres; the 1×1 pass and the ray at the
    // mouse's own position (the corner) both find it.
    let camera = front_camera();
    let corner = (101.0f32, 73.0f32);
    let ray = camera.ray_through_pixel(corner.0, corner.1, W, H);
    let centre = ray.at(10.0);
    let scene = one(
        icosphere(2, 0.2 * pixel_size(), Vec3::ZERO),
        Affine3A::from_translation(centre),
    );
    let s = IdBufferSettings::default();
    let frame = scene.render_ids(&camera, W, H, &s);
    assert_eq!(frame.covered(), 0, "the frame shows a sub-pixel object");
    let a = compare(&scene, &camera, &frame, &RayCastSettings::default());
    assert_eq!(
        (a.ray_covered, a.disagreements.len()),
        (0, 0),
        "rays through centres hit it"
    );
    assert!(scene
        .pick_id(&camera, corner.0, corner.1, W, H, &s)
        .is_some());
    assert!(scene.cast_ray(&ray, &RayCastSettings::default()).is_some());
    // Moved onto a pixel centre it is drawn there, at one pixel.
    let on = camera.ray_through_pixel(101.5, 73.5, W, H).at(10.0);
    let scene = one(
        icosphere(2, 0.2 * pixel_size(), Vec3::ZERO),
        Affine3A::from_translation(on),
    );
    let frame = scene.render_ids(&camera, W, H, &s);
    assert_eq!(frame.covered(), 1);
    assert!(frame.get(101, 73).is_some());
}

#[test]
fn a_thin_object_shows_only_where_it_covers_a_centre_and_a_multisampled_colour_read_loses_it() {
    // A sliver 0.05 px wide and 160 px long, diagonal across the image in
    // front of a backdrop. It crosses about 230 pixels but covers the
    // centre of only a few: the ID buffer shows it there, and so do rays
    // through the centres (the same pixels, up to rounding at its edges).
    // A 4×4-multisampled colour read gives it at most a share of 1 or 2
    // samples of 16 in any pixel, and the tolerance look-up never names it.
    let camera = front_camera();
    let p = pixel_size();
    let along = Vec3::new(1.0, 0.7, 0.0).normalize();
    let across = Vec3::new(-along.y, along.x, 0.0) * (0.05 * p);
    let half = along * (80.0 * p);
    let sliver = Mesh::new(
        vec![-half, half, half + across, -half + across],
        vec![[0, 1, 2], [0, 2, 3]],
    )
    .unwrap();
    let backdrop = Mesh::new(
        vec![
            Vec3::new(-20.0, -20.0, -1.0),
            Vec3::new(20.0, -20.0, -1.0),
            Vec3::new(20.0, 20.0, -1.0),
            Vec3::new(-20.0, 20.0, -1.0),
        ],
        vec![[0, 1, 2], [0, 2, 3]],
    )
    .unwrap();
    let mut scene = Scene::new();
    let (a, b) = (
        scene.add_model(Model::new(sliver)),
        scene.add_model(Model::new(backdrop)),
    );
    let thin = scene.add_instance(a, Affine3A::IDENTITY).unwrap();
    scene.add_instance(b, Affine3A::IDENTITY).unwrap();
    let s = IdBufferSettings::default();
    let frame = scene.render_ids(&camera, W, H, &s);
    let shown = (0..H)
        .flat_map(|y| (0..W).map(move |x| (x, y)))
        .filter(|&(x, y)| frame.instance(x, y) == Some(thin))
        .count();
    let hit = (0..H)
        .flat_map(|y| (0..W).map(move |x| (x, y)))
        .filter(|&(x, y)| {
            let ray = camera.ray_through_pixel(x as f32 + 0.5, y as f32 + 0.5, W, H);
            scene
                .cast_ray_bare(&ray, &RayCastSettings::default())
                .is_some_and(|h| h.instance == thin)
        })
        .count();
    let agreement = compare(&scene, &camera, &frame, &RayCastSettings::default());
    eprintln!(
        "sliver: {shown} pixels in the ID buffer, {hit} by rays, {} differ (all at its edges: {})",
        agreement.disagreements.len(),
        agreement.edges()
    );
    assert!((1..20).contains(&shown), "{shown}");
    assert_eq!(agreement.unexplained(), 0);
    let palette = Palette::new(&scene, ColorCode::new(64, 3, 16).unwrap()).unwrap();
    let fine = scene.render_ids(&camera, W * 4, H * 4, &s.with_barycentrics(false));
    let colors = ColorImage::resolve(&fine, &palette, 4);
    let named = colors
        .pixels()
        .iter()
        .filter(|&&c| palette.lookup(c) == Some(thin))
        .count();
    let sampled = (0..H * 4)
        .flat_map(|y| (0..W * 4).map(move |x| (x, y)))
        .filter(|&(x, y)| fine.instance(x, y) == Some(thin))
        .count();
    eprintln!("sliver: {sampled} of the 4×4 samples; the colour read names it at {named} pixels");
    assert!(sampled > shown);
    assert_eq!(named, 0);
}

/// An 8×8 grid of the unit square in the plane z = 0.
fn square_grid() -> Mesh {
    let n = 8;
    let positions = (0..=n)
        .flat_map(|j| {
            (0..=n)
                .map(move |i| Vec3::new(i as f32 / n as f32 - 0.5, j as f32 / n as f32 - 0.5, 0.0))
        })
        .collect();
    let at = |i: u32, j: u32| j * (n + 1) + i;
    let triangles = (0..n)
        .flat_map(|j| {
            (0..n).flat_map(move |i| {
                [
                    [at(i, j), at(i + 1, j), at(i + 1, j + 1)],
                    [at(i, j), at(i + 1, j + 1), at(i, j + 1)],
                ]
            })
        })
        .collect();
    Mesh::new(positions, triangles).unwrap()
}

#[test]
fn coplanar_instances_fight_and_both_methods_break_ties_the_same_way_only_when_exact() {
    let camera = Camera::look_at(
        Vec3::new(0.6, 0.9, 2.5),
        Vec3::ZERO,
        Vec3::Y,
        Projection::Perspective { fov_y: 0.7 },
    )
    .unwrap();
    let s = IdBufferSettings::default();
    let tilt = Affine3A::from_rotation_translation(
        Quat::from_euler(glam::EulerRot::XYZ, 0.4, -0.3, 0.2),
        Vec3::new(0.1, 0.0, 0.0),
    );
    // Duplicated in place: the depths are bit-identical, and equal depths
    // go to the smaller (instance, triangle) in both methods: instance 0
    // everywhere, no difference.
    let mut same = Scene::new();
    let m = same.add_model(Model::new(square_grid()));
    for _ in 0..2 {
        same.add_instance(m, tilt).unwrap();
    }
    let frame = same.render_ids(&camera, W, H, &s);
    assert_eq!(frame.instances(), vec![InstanceId(0)]);
    let a = compare(&same, &camera, &frame, &RayCastSettings::default());
    assert_eq!(a.disagreements.len(), 0);
    assert!(a.ray_covered > 2000, "{}", a.ray_covered);
    // The same plane by another transform (turned a quarter about its
    // normal and slid within it): in exact arithmetic the depths tie
    // everywhere; rounded, each pixel goes to whichever rounds nearer. Both
    // methods show a speckle of both instances, and they differ at depth
    // ties only.
    let mut fight = Scene::new();
    let m = fight.add_model(Model::new(square_grid()));
    fight.add_instance(m, tilt).unwrap();
    let turned = tilt
        * Affine3A::from_rotation_translation(
            Quat::from_rotation_z(std::f32::consts::FRAC_PI_2),
            Vec3::new(0.0137, -0.021, 0.0),
        );
    fight.add_instance(m, turned).unwrap();
    let frame = fight.render_ids(&camera, W, H, &s);
    let a = compare(&fight, &camera, &frame, &RayCastSettings::default());
    let count = |id: u32| {
        (0..H)
            .flat_map(|y| (0..W).map(move |x| (x, y)))
            .filter(|&(x, y)| frame.instance(x, y) == Some(InstanceId(id)))
            .count()
    };
    let by_ray = |id: u32| {
        (0..H)
            .flat_map(|y| (0..W).map(move |x| (x, y)))
            .filter(|&(x, y)| {
                let ray = camera.ray_through_pixel(x as f32 + 0.5, y as f32 + 0.5, W, H);
                fight
                    .cast_ray_bare(&ray, &RayCastSettings::default())
                    .is_some_and(|h| h.instance.0 == id)
            })
            .count()
    };
    let (b0, b1, r0, r1) = (count(0), count(1), by_ray(0), by_ray(1));
    eprintln!(
        "z-fighting: ID buffer {b0} / {b1} pixels, rays {r0} / {r1}; {} differ, {} of them depth ties (largest {:.1e}), {} at edges",
        a.disagreements.len(),
        a.depth_ties(),
        a.max_tie(),
        a.edges()
    );
    assert!(b0 > 0 && b1 > 0 && r0 > 0 && r1 > 0, "no fight");
    assert!(a.depth_ties() > 0);
    assert_eq!(a.unexplained(), 0);
    assert!(a
        .disagreements
        .iter()
        .all(|d| matches!(d.cause, Cause::DepthTie { .. } | Cause::Edge { .. })));
    // A scissored pass fights the same way at the same pixels.
    let rect = Rect::new(50, 40, 150, 110);
    let part = fight.render_ids_in(&camera, W, H, rect, &s);
    for (x, y) in (rect.y0..rect.y1).flat_map(|y| (rect.x0..rect.x1).map(move |x| (x, y))) {
        assert_eq!(part.get(x, y), frame.get(x, y));
    }
}
