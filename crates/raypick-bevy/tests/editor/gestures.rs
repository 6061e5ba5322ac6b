//! Click-cycling, the trackball drag of the selection and the marquee.

use bevy_math::{Affine3A, DVec3, Quat, Vec2, Vec3};
use bevy_picking::pointer::{PointerAction, PointerButton};
use bevy_picking::Pickable;
use bevy_transform::components::{GlobalTransform, Transform};
use raypick::select::{Region, SelectSettings};
use raypick::trackball::{Trackball, TrackballDrag};
use raypick_bevy::editor::{EditorGesture, Marquee, Selection};
use raypick_bevy::RaypickScene;
use raypick_eval::rng::Rng;

use crate::support::{add_mesh, random_placement, shapes, spawn};
use crate::*;

fn selected(app: &bevy_app::App) -> Vec<Entity> {
    app.world().resource::<Selection>().entities.clone()
}

fn world_of(app: &bevy_app::App, e: Entity) -> Affine3A {
    app.world()
        .get::<GlobalTransform>(e)
        .expect("a transform")
        .affine()
}

/// Three boxes one behind the other on the view axis, at 5, 8 and 11:
/// repeated clicks at the centre (within the tolerance of the first) select
/// them nearest first and wrap; a click beyond the tolerance starts again
/// from the nearest; a click on nothing clears the selection.
#[test]
fn repeated_clicks_cycle_in_depth_order_and_wrap() {
    let (mut app, _) = editor_app(Vec3::ZERO, Vec3::NEG_Z);
    let cube = add_mesh(&mut app, shapes().remove(1));
    // Spawned farthest first, so instance order is not depth order.
    let far = spawn(&mut app, &cube, Transform::from_xyz(0.0, 0.0, -11.0));
    let mid = spawn(&mut app, &cube, Transform::from_xyz(0.0, 0.0, -8.0));
    let near = spawn(&mut app, &cube, Transform::from_xyz(0.0, 0.0, -5.0));
    app.update();
    let centre = Vec2::new(WIDTH as f32 / 2.0, HEIGHT as f32 / 2.0);
    let jitter = [
        Vec2::ZERO,
        Vec2::new(1.0, -1.0),
        Vec2::new(-2.0, 0.5),
        Vec2::new(0.0, 2.9),
        Vec2::ZERO,
        Vec2::new(2.0, 2.0),
        Vec2::ZERO,
    ];
    let expected = [near, mid, far, near, mid, far, near];
    for (i, (&j, &e)) in jitter.iter().zip(&expected).enumerate() {
        click(&mut app, centre + j);
        assert_eq!(selected(&app), vec![e], "click {i}");
    }
    // 3 px is the tolerance: 3.5 px away (still over all three) restarts.
    click(&mut app, centre + Vec2::new(3.5, 0.0));
    assert_eq!(
        selected(&app),
        vec![near],
        "a new spot starts from the nearest"
    );
    click(&mut app, centre + Vec2::new(3.5, 0.0));
    assert_eq!(selected(&app), vec![mid]);
    click(&mut app, Vec2::new(4.0, 4.0));
    assert_eq!(selected(&app), Vec::<Entity>::new(), "nothing there");
    click(&mut app, centre);
    assert_eq!(selected(&app), vec![near], "after a miss, from the nearest");
}

/// The pixel of a world point, through the independent camera.
fn pixel_of(camera: &raypick::Camera, p: Vec3) -> Vec2 {
    camera
        .project(p, WIDTH, HEIGHT)
        .expect("in front of the camera")
}

/// Seeded cameras and off-axis boxes under random rotations and
/// non-uniform scales: a click selects the box, a press on it and a path
/// of moves turn it exactly as raypick's `TrackballDrag` over the same
/// pixels says (`T_w · R' · R_w · S_w`, the axis through `R_vᵀ`), its
/// origin untouched; releasing ends the drag, and moves after it change
/// nothing.
#[test]
fn drag_turns_the_selection_as_the_trackball_does() {
    let mut rng = Rng::new(4242);
    for case in 0..12 {
        let eye = rng.unit_vec3() * rng.range(6.0, 12.0);
        let look = rng.vec3(-1.0, 1.0);
        let (mut app, camera) = editor_app(eye, look);
        let cube = add_mesh(&mut app, shapes().remove(1));
        let centre = look + rng.vec3(-1.0, 1.0);
        let start = Transform {
            translation: centre,
            rotation: Quat::from_axis_angle(rng.unit_vec3(), rng.range(0.0, 6.0)),
            scale: Vec3::new(
                rng.range(0.5, 1.5),
                rng.range(0.5, 1.5),
                rng.range(0.5, 1.5),
            ),
        };
        let e = spawn(&mut app, &cube, start);
        app.update();
        let at = pixel_of(&camera, centre);
        click(&mut app, at);
        assert_eq!(selected(&app), vec![e], "case {case}: the box is selected");

        let mut path = vec![at];
        for _ in 0..6 {
            let last = *path.last().expect("a point");
            path.push(last + Vec2::new(rng.range(-25.0, 25.0), rng.range(-25.0, 25.0)));
        }
        let before = world_of(&app, e);
        drag(&mut app, &path);
        let after = world_of(&app, e);
        let trackball = Trackball::new(camera, HEIGHT);
        let mut oracle = TrackballDrag::new(before);
        for w in path.windows(2) {
            oracle.update(&trackball, w[0], w[1]);
        }
        let expected = oracle.world_from_local();
        assert!(
            (Vec3::from(after.translation) - centre).length() < 1e-6,
            "case {case}: the origin stays"
        );
        for (a, x) in after
            .matrix3
            .to_cols_array()
            .iter()
            .zip(expected.matrix3.to_cols_array())
        {
            assert!(
                (a - x).abs() < 2e-4,
                "case {case}: {after:?} vs {expected:?}"
            );
        }
        assert!(
            oracle.rotation().angle_between(Quat::IDENTITY) > 0.05,
            "case {case}: the drag turned it"
        );
        assert!(matches!(
            *app.world().resource::<EditorGesture>(),
            EditorGesture::Idle
        ));
        move_to(&mut app, at + Vec2::new(40.0, 0.0));
        assert_eq!(world_of(&app, e), after, "case {case}: released");
    }
}

/// Two boxes selected by a marquee turn together about the mean of their
/// origins: each ends at `c + R·(t − c)` with linear part `R · L`, `R` the
/// trackball's rotation for the path.
#[test]
fn drag_turns_a_selection_of_two_about_its_centre() {
    let (mut app, camera) = editor_app(Vec3::new(0.0, 1.0, 6.0), Vec3::ZERO);
    let cube = add_mesh(&mut app, shapes().remove(1));
    let starts = [
        Transform::from_xyz(-1.5, 0.0, 0.0).with_rotation(Quat::from_rotation_y(0.4)),
        Transform::from_xyz(1.0, 0.5, -0.5).with_scale(Vec3::new(1.0, 0.5, 2.0)),
    ];
    let entities: Vec<Entity> = starts.iter().map(|&t| spawn(&mut app, &cube, t)).collect();
    app.update();
    drag(
        &mut app,
        &[
            Vec2::new(10.0, 10.0),
            Vec2::new(WIDTH as f32 - 10.0, HEIGHT as f32 - 10.0),
        ],
    );
    let mut both = selected(&app);
    both.sort();
    let mut want = entities.clone();
    want.sort();
    assert_eq!(both, want, "the marquee selects both");

    let on_first = pixel_of(&camera, starts[0].translation);
    let path = [
        on_first,
        on_first + Vec2::new(30.0, 5.0),
        on_first + Vec2::new(45.0, -20.0),
    ];
    drag(&mut app, &path);
    let trackball = Trackball::new(camera, HEIGHT);
    let mut rotation = TrackballDrag::new(Affine3A::IDENTITY);
    for w in path.windows(2) {
        rotation.update(&trackball, w[0], w[1]);
    }
    let r = rotation.rotation().as_dquat();
    let c = (starts[0].translation.as_dvec3() + starts[1].translation.as_dvec3()) / 2.0;
    for (&e, start) in entities.iter().zip(&starts) {
        let after = world_of(&app, e);
        let t: DVec3 = c + r * (start.translation.as_dvec3() - c);
        assert!(
            (Vec3::from(after.translation).as_dvec3() - t).length() < 1e-5,
            "{} vs {t}",
            after.translation
        );
        let linear = bevy_math::DMat3::from_quat(r) * start.compute_affine().matrix3.as_dmat3();
        for (a, x) in after
            .matrix3
            .to_cols_array()
            .iter()
            .zip(linear.to_cols_array())
        {
            assert!((*a as f64 - x).abs() < 2e-4, "{after:?} vs {linear:?}");
        }
    }
    let mean = (Vec3::from(world_of(&app, entities[0]).translation)
        + Vec3::from(world_of(&app, entities[1]).translation))
        / 2.0;
    assert!((mean.as_dvec3() - c).length() < 1e-5, "the centre stays");
}

/// Seeded worlds with ignored entities, seeded rectangles: while dragged
/// the marquee is in `Marquee`; on release the selection is exactly what
/// `Scene::select` (`Touching`) says for the same rectangle through the
/// independent camera, ignored entities left out.
#[test]
fn marquee_selects_what_scene_select_says() {
    let mut rng = Rng::new(9191);
    let (mut app, camera) = editor_app(Vec3::new(0.0, 3.0, 24.0), Vec3::ZERO);
    let meshes: Vec<_> = shapes()
        .into_iter()
        .map(|m| add_mesh(&mut app, m))
        .collect();
    let mut ignored = Vec::new();
    for i in 0..40 {
        let e = spawn(&mut app, &meshes[i % 3], random_placement(&mut rng));
        if i % 7 == 0 {
            app.world_mut().entity_mut(e).insert(Pickable::IGNORE);
            ignored.push(e);
        }
    }
    app.update();
    let mut sizes = Vec::new();
    for round in 0..25 {
        app.world_mut().resource_mut::<Selection>().entities.clear();
        let a = Vec2::new(rng.range(0.0, WIDTH as f32), rng.range(0.0, HEIGHT as f32));
        let b = a + Vec2::new(rng.range(-200.0, 200.0), rng.range(-150.0, 150.0));
        move_to(&mut app, a);
        send(&mut app, a, PointerAction::Press(PointerButton::Primary));
        move_to(&mut app, (a + b) / 2.0);
        move_to(&mut app, b);
        assert_eq!(
            app.world().resource::<Marquee>().0,
            Some((a, b)),
            "round {round}"
        );
        send(&mut app, b, PointerAction::Release(PointerButton::Primary));
        assert_eq!(app.world().resource::<Marquee>().0, None);

        let scene = app.world().resource::<RaypickScene>();
        let region = Region::rect(a, b).expect("finite");
        let mut expected: Vec<Entity> = scene
            .scene()
            .select(&camera, WIDTH, HEIGHT, &region, &SelectSettings::default())
            .into_iter()
            .filter_map(|id| scene.entity(id))
            .filter(|e| !ignored.contains(e))
            .collect();
        let mut ours = selected(&app);
        expected.sort();
        ours.sort();
        assert_eq!(ours, expected, "round {round}: {a} to {b}");
        sizes.push(ours.len());
    }
    assert!(
        sizes.contains(&0) && sizes.iter().any(|&n| n >= 3),
        "{sizes:?}"
    );
}
