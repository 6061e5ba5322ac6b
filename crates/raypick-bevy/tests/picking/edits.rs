//! Edits between frames never leave a stale hit: after every frame,
//! raypick's casts equal Bevy's `MeshRayCast`, which reads the world
//! itself, and what was removed, hidden or moved away is not hit.

use bevy_asset::Assets;
use bevy_camera::visibility::ViewVisibility;
use bevy_ecs::entity::Entity;
use bevy_mesh::{Mesh, Mesh3d, VertexAttributeValues};
use bevy_picking::mesh_picking::ray_cast::RayCastVisibility;
use bevy_transform::components::Transform;
use raypick_eval::rng::Rng;

use crate::support::*;

#[derive(Clone, Copy, Debug)]
enum Edit {
    Spawn,
    Despawn,
    Move,
    RemoveMesh,
    SwapMesh,
    ChangeAsset,
    RemoveAsset,
    AddAsset,
    Hide,
    Show,
}

const EDITS: [Edit; 10] = [
    Edit::Spawn,
    Edit::Despawn,
    Edit::Move,
    Edit::RemoveMesh,
    Edit::SwapMesh,
    Edit::ChangeAsset,
    Edit::RemoveAsset,
    Edit::AddAsset,
    Edit::Hide,
    Edit::Show,
];

/// 120 frames of seeded edits, several per frame (spawn, despawn, move,
/// `Mesh3d` removed or swapped, a mesh asset's vertices edited, an asset
/// removed or added, `ViewVisibility` off and on), 60 rays after each
/// frame: both casts agree (every entity along the ray, and the first),
/// and no hit is on an entity that is gone, hidden or meshless.
#[test]
fn seeded_edits_never_leave_a_stale_hit() {
    let mut rng = Rng::new(2117);
    let mut app = app();
    let mut meshes: Vec<_> = shapes()
        .into_iter()
        .map(|m| add_mesh(&mut app, m))
        .collect();
    let mut live: Vec<Entity> = (0..40)
        .map(|i| spawn(&mut app, &meshes[i % 3], random_placement(&mut rng)))
        .collect();
    app.update();
    let mut hits = 0;
    let mut counts = [0usize; EDITS.len()];
    for frame in 0..120 {
        for _ in 0..3 {
            let k = rng.below(EDITS.len());
            counts[k] += 1;
            let pick = rng.below(live.len().max(1));
            match EDITS[k] {
                Edit::Spawn => {
                    let mesh = meshes[rng.below(meshes.len())].clone();
                    live.push(spawn(&mut app, &mesh, random_placement(&mut rng)));
                }
                Edit::Despawn if !live.is_empty() => {
                    app.world_mut().despawn(live.swap_remove(pick));
                }
                Edit::Move if !live.is_empty() => {
                    app.world_mut()
                        .entity_mut(live[pick])
                        .insert(random_placement(&mut rng));
                }
                Edit::RemoveMesh if !live.is_empty() => {
                    app.world_mut().entity_mut(live[pick]).remove::<Mesh3d>();
                }
                Edit::SwapMesh if !live.is_empty() => {
                    let mesh = meshes[rng.below(meshes.len())].clone();
                    app.world_mut().entity_mut(live[pick]).insert(Mesh3d(mesh));
                }
                Edit::ChangeAsset => {
                    let id = meshes[rng.below(meshes.len())].id();
                    let s = rng.range(0.6, 1.6);
                    if let Some(mut mesh) =
                        app.world_mut().resource_mut::<Assets<Mesh>>().get_mut(id)
                    {
                        if let Some(VertexAttributeValues::Float32x3(p)) =
                            mesh.attribute_mut(Mesh::ATTRIBUTE_POSITION)
                        {
                            p.iter_mut().for_each(|p| p[1] *= s);
                        }
                    }
                }
                Edit::RemoveAsset if meshes.len() > 1 => {
                    let handle = meshes.swap_remove(rng.below(meshes.len()));
                    app.world_mut()
                        .resource_mut::<Assets<Mesh>>()
                        .remove(&handle);
                }
                Edit::AddAsset => {
                    let mesh = shapes().swap_remove(rng.below(3));
                    meshes.push(add_mesh(&mut app, mesh));
                }
                Edit::Hide if !live.is_empty() => {
                    app.world_mut()
                        .entity_mut(live[pick])
                        .insert(ViewVisibility::HIDDEN);
                }
                Edit::Show if !live.is_empty() => {
                    app.world_mut()
                        .entity_mut(live[pick])
                        .insert(ViewVisibility::VISIBLE);
                }
                _ => {}
            }
        }
        app.update();
        for r in 0..60 {
            let ray = random_ray(&mut rng);
            for every in [false, true] {
                let (bevy, ours, _) =
                    cast_both(&mut app, ray, RayCastVisibility::VisibleInView, every);
                assert_same(&bevy, &ours, &format!("frame {frame} ray {r}"));
                for hit in &ours {
                    let e = app.world().entity(hit.entity);
                    assert!(e.contains::<Mesh3d>());
                    assert_eq!(e.get::<ViewVisibility>(), Some(&ViewVisibility::VISIBLE));
                }
                hits += ours.len();
            }
        }
    }
    assert!(
        counts.iter().all(|&c| c > 10),
        "every edit often: {counts:?}"
    );
    assert!(hits > 1500, "{hits} hits compared");
}

/// A moved entity is hit where it went and not where it was, the frame
/// after the move (the scene is synchronised after transform propagation).
#[test]
fn a_moved_entity_is_hit_where_it_went() {
    let mut app = app();
    let sphere = add_mesh(&mut app, shapes().remove(0));
    let e = spawn(&mut app, &sphere, Transform::from_xyz(0.0, 0.0, 0.0));
    app.update();
    let at = |x: f32| {
        // Off the sphere's vertices (one is at its +z pole of the equator).
        bevy_shape::Ray3d::new(
            bevy_math::Vec3::new(x + 0.13, 0.07, 10.0),
            bevy_math::Dir3::NEG_Z,
        )
    };
    assert_eq!(
        cast_both(&mut app, at(0.0), RayCastVisibility::Any, false).1[0].entity,
        e
    );
    app.world_mut()
        .entity_mut(e)
        .insert(Transform::from_xyz(5.0, 0.0, 0.0));
    app.update();
    let (bevy, ours, _) = cast_both(&mut app, at(0.0), RayCastVisibility::Any, false);
    assert!(bevy.is_empty() && ours.is_empty(), "nothing where it was");
    let (bevy, ours, _) = cast_both(&mut app, at(5.0), RayCastVisibility::Any, false);
    assert_same(&bevy, &ours, "where it went");
    assert_eq!(ours[0].entity, e);
}
