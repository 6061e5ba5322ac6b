//! Where Bevy's mesh ray cast is right, raypick's answers equal it.

use bevy_camera::visibility::{InheritedVisibility, ViewVisibility};
use bevy_picking::mesh_picking::ray_cast::{RayCastBackfaces, RayCastVisibility};
use raypick_eval::rng::Rng;

use crate::support::*;

/// Seeded worlds of 60 spheres, boxes and tori (shared meshes, rigid
/// motions with uniform scale), 400 rays each: both casts report the same
/// entities, triangles, depths, points and normals, stopping at the first
/// hit and reporting every entity, with back faces culled (Bevy's default
/// for 3D) and, on a third of the entities, `RayCastBackfaces`.
#[test]
fn seeded_worlds_hit_as_bevy_does() {
    let mut hits = 0;
    let mut multi = 0;
    for seed in 0..3 {
        let mut rng = Rng::new(2100 + seed);
        let mut app = app();
        let meshes: Vec<_> = shapes()
            .into_iter()
            .map(|m| add_mesh(&mut app, m))
            .collect();
        for i in 0..60 {
            let e = spawn(
                &mut app,
                &meshes[i % meshes.len()],
                random_placement(&mut rng),
            );
            if i % 3 == 1 {
                app.world_mut().entity_mut(e).insert(RayCastBackfaces);
            }
        }
        app.update();
        for r in 0..400 {
            let ray = random_ray(&mut rng);
            for every in [false, true] {
                let (bevy, ours, _) =
                    cast_both(&mut app, ray, RayCastVisibility::VisibleInView, every);
                assert_same(&bevy, &ours, &format!("seed {seed} ray {r} every {every}"));
                hits += usize::from(!ours.is_empty());
                multi += usize::from(ours.len() > 1);
            }
        }
    }
    // The worlds are dense enough that most rays hit and many cross
    // several entities: the comparison is not of empty lists.
    assert!(hits > 1000, "{hits} casts hit");
    assert!(multi > 200, "{multi} casts crossed several entities");
}

/// The three visibility modes read the same components as Bevy's: an
/// entity hidden in the hierarchy is skipped by `Visible` and
/// `VisibleInView`, one only out of every view by `VisibleInView`, and
/// `Any` hits both.
#[test]
fn visibility_modes_skip_what_bevy_skips() {
    let mut app = app();
    let sphere = add_mesh(&mut app, shapes().remove(0));
    let place = |z: f32| bevy_transform::components::Transform::from_xyz(0.0, 0.0, z);
    let hidden = spawn(&mut app, &sphere, place(0.0));
    let out_of_view = spawn(&mut app, &sphere, place(-4.0));
    let shown = spawn(&mut app, &sphere, place(-8.0));
    app.world_mut()
        .entity_mut(hidden)
        .insert((InheritedVisibility::HIDDEN, ViewVisibility::HIDDEN));
    app.world_mut()
        .entity_mut(out_of_view)
        .insert(ViewVisibility::HIDDEN);
    app.update();
    let ray = bevy_shape::Ray3d::new(bevy_math::Vec3::new(0.1, 0.2, 10.0), bevy_math::Dir3::NEG_Z);
    for (mode, first) in [
        (RayCastVisibility::Any, hidden),
        (RayCastVisibility::Visible, out_of_view),
        (RayCastVisibility::VisibleInView, shown),
    ] {
        let (bevy, ours, _) = cast_both(&mut app, ray, mode, false);
        assert_same(&bevy, &ours, "visibility");
        assert_eq!(ours[0].entity, first);
        let (bevy, ours, _) = cast_both(&mut app, ray, mode, true);
        assert_same(&bevy, &ours, "visibility, every entity");
    }
}
