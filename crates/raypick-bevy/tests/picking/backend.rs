//! The backend in Bevy's picking pipeline: the `PointerHits` it sends
//! equal those of Bevy's `MeshPickingPlugin` in the same frames, and hover
//! and click reach the entity under the pointer with raypick's hit.

use bevy_camera::visibility::RenderLayers;
use bevy_camera::{Camera, NormalizedRenderTarget};
use bevy_ecs::message::Messages;
use bevy_math::{Dir3, Vec2, Vec3};
use bevy_picking::backend::ray::{RayId, RayMap};
use bevy_picking::backend::{HitData, PointerHits};
use bevy_picking::events::PointerClick;
use bevy_picking::hover::HoverMap;
use bevy_picking::mesh_picking::{MeshPickingCamera, MeshPickingPlugin, MeshPickingSettings};
use bevy_picking::pointer::{
    Location, PointerAction, PointerButton, PointerId, PointerInput, PointerLocation,
};
use bevy_picking::{InteractionPlugin, Pickable};
use bevy_shape::Ray3d;
use bevy_transform::components::Transform;
use raypick::Hit;
use raypick_eval::rng::Rng;

use crate::support::*;

/// This frame's `PointerHits`, Bevy's backend's and ours (ours carry
/// raypick's hit as their extra), each sorted by pointer.
fn pointer_hits(app: &bevy_app::App) -> (Vec<PointerHits>, Vec<PointerHits>) {
    let messages = app.world().resource::<Messages<PointerHits>>();
    let (mut ours, mut bevy): (Vec<PointerHits>, Vec<PointerHits>) = messages
        .iter_current_update_messages()
        .cloned()
        .partition(|h| h.picks.iter().all(|(_, d)| d.extra_as::<Hit>().is_some()));
    let key = |h: &PointerHits| format!("{:?}", h.pointer);
    ours.sort_by_key(key);
    bevy.sort_by_key(key);
    (bevy, ours)
}

fn seen(picks: &[(bevy_ecs::entity::Entity, HitData)]) -> Vec<Seen> {
    picks
        .iter()
        .map(|(entity, data)| Seen {
            entity: *entity,
            depth: data.depth,
            position: data.position.expect("a position"),
            normal: data.normal.expect("a normal").normalize(),
            triangle: None,
        })
        .collect()
}

/// Twenty pointers a frame over a seeded world whose entities mix what the
/// backends read: `Pickable::IGNORE`, non-blocking `Pickable`s, blocking
/// ones, none; render layers on the camera and entities; then
/// `require_markers` with a marked camera and marked entities. Every frame
/// both backends send the same hits per pointer, in the same order, with
/// the camera's order.
#[test]
fn pointer_hits_equal_those_of_bevys_backend() {
    let mut app = app();
    app.add_plugins(MeshPickingPlugin);
    let mut rng = Rng::new(2121);
    let meshes: Vec<_> = shapes()
        .into_iter()
        .map(|m| add_mesh(&mut app, m))
        .collect();
    let camera = app
        .world_mut()
        .spawn((
            Camera {
                order: 3,
                ..Default::default()
            },
            RenderLayers::from_layers(&[0, 2]),
        ))
        .id();
    let mut entities = Vec::new();
    for i in 0..80 {
        let e = spawn(&mut app, &meshes[i % 3], random_placement(&mut rng));
        let mut entity = app.world_mut().entity_mut(e);
        match i % 5 {
            0 => {}
            1 => {
                entity.insert(Pickable::IGNORE);
            }
            2 => {
                entity.insert(Pickable {
                    should_block_lower: false,
                    is_hoverable: true,
                });
            }
            3 => {
                entity.insert(Pickable::default());
            }
            _ => {
                entity.insert(RenderLayers::layer(1 + i % 2));
            }
        }
        entities.push(e);
    }
    // Bevy's backend needs each entity's `Aabb`, computed at the end of the
    // first frame; raypick's scene has them from the start.
    app.update();
    let mut compared = 0;
    for frame in 0..12 {
        if frame == 6 {
            app.world_mut()
                .resource_mut::<MeshPickingSettings>()
                .require_markers = true;
            app.world_mut().entity_mut(camera).insert(MeshPickingCamera);
            for &e in entities.iter().step_by(2) {
                app.world_mut()
                    .entity_mut(e)
                    .insert_if_new(Pickable::default());
            }
        }
        let mut map = RayMap::default();
        for p in 0..20 {
            map.map.insert(
                RayId::new(camera, PointerId::Touch(p)),
                random_ray(&mut rng),
            );
        }
        app.insert_resource(map);
        app.update();
        let (bevy, ours) = pointer_hits(&app);
        assert_eq!(bevy.len(), ours.len(), "frame {frame}: pointers with hits");
        for (b, o) in bevy.iter().zip(&ours) {
            assert_eq!((b.pointer, b.order), (o.pointer, o.order));
            assert_eq!(o.order, 3.0);
            assert!(o.picks.iter().all(|(_, d)| d.camera == camera));
            assert_same(
                &seen(&b.picks),
                &seen(&o.picks),
                &format!("frame {frame} {:?}", b.pointer),
            );
            compared += o.picks.len();
        }
    }
    assert!(compared > 100, "{compared} picks compared");
}

/// Hover and click through Bevy's interaction plugin, unchanged: the
/// entity under the mouse is hovered, a press and release on it sends a
/// `PointerClick` whose hit is raypick's (triangle, barycentrics), and
/// moving the entity away ends the hover.
#[test]
fn hover_and_click_reach_the_entity_under_the_pointer() {
    let mut app = app();
    app.add_plugins(InteractionPlugin);
    let cube = add_mesh(&mut app, shapes().remove(1));
    let target = spawn(&mut app, &cube, Transform::from_xyz(0.0, 0.0, -5.0));
    let camera = app.world_mut().spawn(Camera::default()).id();
    let location = Location {
        target: NormalizedRenderTarget::None {
            width: 2,
            height: 2,
        },
        position: Vec2::ONE,
    };
    app.world_mut()
        .spawn((PointerId::Mouse, PointerLocation::new(location.clone())));
    let ray = Ray3d::new(Vec3::new(0.1, 0.2, 0.0), Dir3::NEG_Z);
    let mut map = RayMap::default();
    map.map.insert(RayId::new(camera, PointerId::Mouse), ray);
    app.insert_resource(map);
    app.update();
    app.update();
    let hovered = |app: &bevy_app::App| {
        app.world()
            .resource::<HoverMap>()
            .get(&PointerId::Mouse)
            .is_some_and(|m| m.contains_key(&target))
    };
    assert!(hovered(&app), "the cube is hovered");

    for action in [
        PointerAction::Press(PointerButton::Primary),
        PointerAction::Release(PointerButton::Primary),
    ] {
        app.world_mut()
            .resource_mut::<Messages<PointerInput>>()
            .write(PointerInput::new(
                PointerId::Mouse,
                location.clone(),
                action,
            ));
        app.update();
    }
    let clicks: Vec<PointerClick> = app
        .world()
        .resource::<Messages<PointerClick>>()
        .iter_current_update_messages()
        .cloned()
        .collect();
    assert_eq!(clicks.len(), 1, "one click");
    assert_eq!(clicks[0].entity, target);
    let hit = clicks[0].hit.extra_as::<Hit>().expect("raypick's hit");
    // The cube's front face (z = +0.25) at distance 4.75, at (0.1, 0.2).
    assert!((hit.t - 4.75).abs() < 1e-5 && (clicks[0].hit.depth - 4.75).abs() < 1e-5);
    assert!((hit.point - Vec3::new(0.1, 0.2, -4.75)).length() < 1e-5);
    assert!((clicks[0].hit.normal.unwrap() - Vec3::Z).length() < 1e-6);

    app.world_mut()
        .entity_mut(target)
        .insert(Transform::from_xyz(10.0, 0.0, -5.0));
    app.update();
    app.update();
    assert!(
        !hovered(&app),
        "the moved cube is no longer under the pointer"
    );
}
