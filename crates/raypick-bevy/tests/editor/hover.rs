//! Hover and the tangent frame at the hovered hit.

use bevy_math::{Quat, Vec2, Vec3};
use bevy_picking::Pickable;
use bevy_transform::components::Transform;
use raypick::{RayCastSettings, Scoped};
use raypick_bevy::editor::{FrameSegments, Hovered, TangentFrameGizmo};
use raypick_bevy::RaypickScene;

use crate::support::{add_mesh, shapes, spawn};
use crate::*;

fn hovered(app: &bevy_app::App) -> Option<(Entity, raypick::Hit)> {
    app.world().resource::<Hovered>().0
}

/// Two boxes side by side and an ignored one above: the pointer over each
/// box hovers it, with the hit on its front face where the analytic ray
/// meets it; over the ignored box or empty space nothing is hovered.
#[test]
fn hover_follows_the_pointer() {
    let (mut app, camera) = editor_app(Vec3::ZERO, Vec3::NEG_Z);
    let cube = add_mesh(&mut app, shapes().remove(1));
    let a = spawn(&mut app, &cube, Transform::from_xyz(-2.0, 0.0, -8.0));
    let b = spawn(&mut app, &cube, Transform::from_xyz(2.0, 0.0, -8.0));
    let ignored = spawn(&mut app, &cube, Transform::from_xyz(0.0, 2.0, -8.0));
    app.world_mut().entity_mut(ignored).insert(Pickable::IGNORE);
    app.update();
    for (entity, x) in [(a, -2.0), (b, 2.0)] {
        // The front face (z = -7.75) at (x, 0.1): the ray from the eye.
        let front = Vec3::new(x, 0.1, -7.75);
        let pixel = camera.project(front, WIDTH, HEIGHT).expect("in front");
        move_to(&mut app, pixel);
        let (hovered_entity, hit) = hovered(&app).expect("a box is hovered");
        assert_eq!(hovered_entity, entity);
        assert!(
            (hit.t - front.length()).abs() < 1e-4 * front.length(),
            "t {}",
            hit.t
        );
        assert!((hit.point - front).length() < 1e-3, "point {}", hit.point);
    }
    let over_ignored = camera
        .project(Vec3::new(0.0, 2.0, -7.75), WIDTH, HEIGHT)
        .expect("in front");
    move_to(&mut app, over_ignored);
    assert_eq!(hovered(&app).map(|h| h.0), None, "Pickable::IGNORE");
    move_to(&mut app, Vec2::new(5.0, 5.0));
    assert_eq!(hovered(&app).map(|h| h.0), None, "empty space");
    assert_eq!(app.world().resource::<TangentFrameGizmo>().0, None);
}

/// A turned UV sphere, hovered at seeded pixels over it: the segments are
/// the frame of raypick's own hit through the same pixel (an independent
/// camera), a tenth of the distance long, orthonormal and right-handed by
/// the hit's handedness; the normal is within the facets' error of the
/// sphere's radial direction, the tangent (∂P/∂u, along a parallel) nearly
/// orthogonal to the sphere's polar axis (Bevy's UV sphere has its
/// poles on local ±z).
#[test]
fn tangent_frame_is_the_hits_frame() {
    let (mut app, camera) = editor_app(Vec3::new(1.0, 2.0, 4.0), Vec3::new(0.5, 0.3, -6.0));
    let sphere = add_mesh(&mut app, shapes().remove(0));
    let turn = Quat::from_axis_angle(Vec3::new(1.0, 2.0, -0.5).normalize(), 0.9);
    let centre = Vec3::new(0.5, 0.3, -6.0);
    let e = spawn(
        &mut app,
        &sphere,
        Transform::from_translation(centre).with_rotation(turn),
    );
    app.update();
    let mut rng = raypick_eval::rng::Rng::new(7);
    let mid = camera.project(centre, WIDTH, HEIGHT).expect("in front");
    let mut checked = 0;
    for _ in 0..40 {
        // Within the sphere's outline (radius 1 at distance ~11: ~40 px).
        let pixel = mid + Vec2::new(rng.range(-30.0, 30.0), rng.range(-30.0, 30.0));
        move_to(&mut app, pixel);
        let ours = app.world().resource::<TangentFrameGizmo>().0;
        let oracle = app.world().resource::<RaypickScene>().scene().cast_ray(
            &camera.ray_through_pixel(pixel.x, pixel.y, WIDTH, HEIGHT),
            &RayCastSettings::default().with_backfaces(raypick::Backfaces::Cull),
        );
        let Some(oracle) = oracle else {
            assert_eq!(ours, None, "nothing under {pixel}");
            continue;
        };
        assert_eq!(hovered(&app).map(|h| h.0), Some(e));
        let ours = ours.expect("a frame");
        let expected = FrameSegments::of(&oracle, 0.1 * oracle.t).expect("the sphere has UVs");
        for (o, x) in [
            (ours.origin, expected.origin),
            (ours.tangent, expected.tangent),
            (ours.bitangent, expected.bitangent),
            (ours.normal, expected.normal),
        ] {
            assert!((o - x).length() < 1e-4, "{o} vs {x} at {pixel}");
        }
        let length = 0.1 * oracle.t;
        let axis = |end: Vec3| (end - ours.origin) / length;
        let (t, b, n) = (axis(ours.tangent), axis(ours.bitangent), axis(ours.normal));
        for v in [t, b, n] {
            assert!((v.length() - 1.0).abs() < 1e-4, "unit axes");
        }
        assert!(t.dot(n).abs() < 1e-4 && b.dot(n).abs() < 1e-4 && t.dot(b).abs() < 1e-4);
        let h = oracle.frame.expect("a frame").handedness;
        assert!((b - h * n.cross(t)).length() < 1e-4, "bitangent = h n × t");
        let radial = (ours.origin - centre).normalize();
        assert!(
            n.dot(radial) > 0.15f32.cos(),
            "normal {n} vs radial {radial}"
        );
        assert!(
            t.dot(turn * Vec3::Z).abs() < 0.05,
            "tangent {t} along a parallel"
        );
        checked += 1;
    }
    assert!(checked > 20, "{checked} pixels over the sphere");
}

/// A camera drawing into a viewport at (100, 40) of a larger target: the
/// pointer's position is taken into the viewport's pixels, so the box at
/// the view's centre is under the viewport's centre, not the target's.
#[test]
fn pointer_positions_are_taken_into_the_viewport() {
    let (mut app, camera) = editor_app(Vec3::ZERO, Vec3::NEG_Z);
    let cube = add_mesh(&mut app, shapes().remove(1));
    let e = spawn(&mut app, &cube, Transform::from_xyz(0.0, 0.0, -20.0));
    let cam = app
        .world_mut()
        .query_filtered::<Entity, bevy_ecs::query::With<raypick_bevy::editor::EditorCamera>>()
        .single(app.world())
        .expect("one editor camera");
    let origin = Vec2::new(100.0, 40.0);
    app.world_mut().entity_mut(cam).insert((
        bevy_camera::Camera {
            viewport: Some(bevy_camera::Viewport {
                physical_position: origin.as_uvec2(),
                physical_size: bevy_math::UVec2::new(WIDTH, HEIGHT),
                ..Default::default()
            }),
            ..Default::default()
        },
        bevy_camera::RenderTarget::None {
            size: bevy_math::UVec2::new(1000, 700),
        },
    ));
    app.update();
    let view = app
        .world()
        .resource::<raypick_bevy::editor::EditorView>()
        .0
        .expect("a view");
    assert_eq!(
        (view.width, view.height, view.origin),
        (WIDTH, HEIGHT, origin.as_uvec2())
    );
    // The box's 1.5 × 1 front face at distance 19.75 is about 43 × 29 px
    // on screen: the target's centre, (100, 40) px off, misses it.
    let centre = Vec2::new(WIDTH as f32, HEIGHT as f32) / 2.0;
    for (pointer, expected) in [(origin + centre, Some(e)), (centre, None)] {
        move_to(&mut app, pointer);
        assert_eq!(hovered(&app).map(|h| h.0), expected, "pointer at {pointer}");
    }
    let at = camera
        .project(Vec3::new(0.7, 0.45, -19.75), WIDTH, HEIGHT)
        .expect("in front");
    move_to(&mut app, origin + at);
    assert_eq!(hovered(&app).map(|h| h.0), Some(e), "near the corner");
}
