//! Where raypick and Bevy's mesh ray cast disagree, raypick's f64 oracle
//! (every triangle, world corners in f64, no epsilon) says which is right.
//! Each test names the case.

use bevy_asset::RenderAssetUsages;
use bevy_math::{DVec3, Dir3, Quat, Vec3};
use bevy_mesh::{Indices, Mesh, PrimitiveTopology};
use bevy_picking::mesh_picking::ray_cast::{RayCastBackfaces, RayCastVisibility};
use bevy_shape::Ray3d;
use bevy_transform::components::Transform;
use raypick::{Backfaces, RayCastSettings, Scoped};
use raypick_bevy::{to_raypick_mesh, ConvertError, RaypickScene};
use raypick_eval::oracle::{oracle_all, world_corners, OracleHit};

use crate::support::*;

fn triangles(positions: Vec<[f32; 3]>, indices: Vec<u32>) -> Mesh {
    Mesh::new(
        PrimitiveTopology::TriangleList,
        RenderAssetUsages::default(),
    )
    .with_inserted_attribute(Mesh::ATTRIBUTE_POSITION, positions)
    .with_inserted_indices(Indices::U32(indices))
}

/// The oracle's hits of `ray` on the app's raypick scene, both faces.
fn oracle(app: &bevy_app::App, ray: Ray3d) -> Vec<OracleHit> {
    let scene = app.world().resource::<RaypickScene>().scene();
    let ray = raypick::Ray::new(ray.origin, *ray.direction);
    let settings = RayCastSettings::default().with_backfaces(Backfaces::Include);
    oracle_all(scene, &ray, &settings, |_| true)
}

/// Small meshes: Bevy rejects every triangle whose determinant, computed
/// in mesh units with the ray re-normalised there, is below
/// `f32::EPSILON`, so a box 2e-4 across (a 0.2 mm part modelled in metres)
/// is never hit, and neither is a mesh modelled in such units and scaled
/// up by its transform. raypick has no determinant epsilon: it hits both,
/// where the oracle does.
#[test]
fn small_meshes_bevy_never_hits_are_hit_where_the_oracle_hits() {
    for (size, scale) in [(1e-4f32, 1.0f32), (1e-4, 1e4)] {
        let mut app = app();
        let cube = bevy_shape::Cuboid::from_length(2.0 * size);
        let mesh = add_mesh(
            &mut app,
            bevy_mesh::MeshBuilder::build(&bevy_mesh::Meshable::mesh(&cube)),
        );
        let e = spawn(&mut app, &mesh, Transform::from_scale(Vec3::splat(scale)));
        app.update();
        let world_size = size * scale;
        let ray = Ray3d::new(Vec3::new(0.3, 0.4, 5.0) * world_size, Dir3::NEG_Z);
        let (bevy, ours, _) = cast_both(&mut app, ray, RayCastVisibility::Any, false);
        assert!(
            bevy.is_empty(),
            "size {size} scale {scale}: Bevy misses the box"
        );
        let truth = oracle(&app, ray);
        let first = truth
            .iter()
            .find(|h| h.front_face)
            .expect("the oracle hits the box");
        assert_eq!(ours.len(), 1);
        assert_eq!(ours[0].entity, e);
        assert!(
            ((ours[0].depth as f64 - first.t) / first.t).abs() < 1e-5,
            "t {} vs {}",
            ours[0].depth,
            first.t
        );
        assert!((first.t - 4.0 * world_size as f64).abs() < 1e-5 * first.t);
    }
}

/// Mirrored instances: a transform with negative determinant flips the
/// winding in world space, and the rasteriser culls by the world
/// (screen) winding, so the outside of a mirrored box faces away and its
/// inside faces the viewer. Bevy's backend culls by the mesh's own
/// winding and hits the near side; raypick culls by the world winding
/// and hits the far side from within, where the oracle finds the first
/// front face. With `RayCastBackfaces` both hit the near side.
#[test]
fn mirrored_meshes_are_culled_by_their_world_winding() {
    let mut app = app();
    let mesh = add_mesh(&mut app, shapes().remove(1));
    let e = spawn(
        &mut app,
        &mesh,
        Transform::from_scale(Vec3::new(-1.0, 1.0, 1.0)),
    );
    app.update();
    let ray = Ray3d::new(Vec3::new(0.1, 0.2, 10.0), Dir3::NEG_Z);
    let (bevy, ours, _) = cast_both(&mut app, ray, RayCastVisibility::Any, false);
    let truth = oracle(&app, ray);
    assert_eq!(truth.len(), 2, "in and out");
    assert!(
        !truth[0].front_face && truth[1].front_face,
        "the outside faces away"
    );
    assert_eq!((bevy[0].entity, ours[0].entity), (e, e));
    assert!(
        (bevy[0].depth - 9.75).abs() < 1e-5,
        "Bevy: the near side, {}",
        bevy[0].depth
    );
    assert!(
        (ours[0].depth as f64 - truth[1].t).abs() < 1e-5,
        "raypick: the first front face"
    );
    assert!((truth[1].t - 10.25).abs() < 1e-9);

    app.world_mut().entity_mut(e).insert(RayCastBackfaces);
    app.update();
    let (bevy, ours, _) = cast_both(&mut app, ray, RayCastVisibility::Any, false);
    assert_same(&bevy, &ours, "both faces");
    assert!((ours[0].depth as f64 - truth[0].t).abs() < 1e-5);
}

/// Non-uniform scale: Bevy moves normals by the transform's linear part,
/// which tilts a slanted face's normal off the surface; raypick uses the
/// inverse transpose, and its normal is the oracle's (the cross product of
/// the world corners in f64) to 1e-6 rad, where Bevy's is off by 0.5 rad.
#[test]
fn normals_under_non_uniform_scale_stay_perpendicular_to_the_surface() {
    let mut app = app();
    let n = [
        std::f32::consts::FRAC_1_SQRT_2,
        std::f32::consts::FRAC_1_SQRT_2,
        0.0,
    ];
    let mesh = triangles(
        vec![[1.0, 0.0, -1.0], [0.0, 1.0, -1.0], [0.5, 0.5, 1.0]],
        vec![0, 1, 2],
    )
    .with_inserted_attribute(Mesh::ATTRIBUTE_NORMAL, vec![n; 3]);
    let mesh = add_mesh(&mut app, mesh);
    let e = spawn(
        &mut app,
        &mesh,
        Transform::from_scale(Vec3::new(4.0, 1.0, 1.0)).with_rotation(Quat::from_rotation_z(0.3)),
    );
    app.update();
    let centre = Transform::from_scale(Vec3::new(4.0, 1.0, 1.0))
        .with_rotation(Quat::from_rotation_z(0.3))
        .transform_point(Vec3::new(0.5, 0.5, 0.0));
    let origin = centre + Vec3::new(3.0, 2.0, 0.5);
    let ray = Ray3d::new(origin, Dir3::new(centre - origin).unwrap());
    let (bevy, ours, _) = cast_both(&mut app, ray, RayCastVisibility::Any, false);
    assert_eq!((bevy[0].entity, ours[0].entity), (e, e));
    let scene = app.world().resource::<RaypickScene>().scene();
    let instance = app.world().resource::<RaypickScene>().instance(e).unwrap();
    let [a, b, c] = world_corners(scene, instance, 0);
    let truth: DVec3 = (b - a).cross(c - a).normalize();
    let angle = |v: Vec3| v.as_dvec3().normalize().dot(truth).clamp(-1.0, 1.0).acos();
    assert!(
        angle(ours[0].normal) < 1e-6,
        "raypick {}",
        angle(ours[0].normal)
    );
    assert!(
        angle(bevy[0].normal) > 0.5,
        "Bevy {}",
        angle(bevy[0].normal)
    );
}

/// Bad meshes are refused with a typed error and never hit, without a
/// panic: a line strip (not a triangle list), a mesh with an index out of
/// range (Bevy's backend skips that triangle and hits the other; raypick
/// refuses the whole asset, as it refuses bad input), and an index count
/// that is not a multiple of three (neither hits).
#[test]
fn bad_meshes_are_refused_and_never_hit() {
    let strip = Mesh::new(PrimitiveTopology::LineStrip, RenderAssetUsages::default())
        .with_inserted_attribute(
            Mesh::ATTRIBUTE_POSITION,
            vec![[0.0f32, 0.0, 0.0], [1.0, 0.0, 0.0]],
        );
    assert!(matches!(
        to_raypick_mesh(&strip),
        Err(ConvertError::Topology(PrimitiveTopology::LineStrip))
    ));
    let corners = vec![[-1.0, -1.0, 0.0], [1.0, -1.0, 0.0], [0.0, 1.0, 0.0]];
    let out_of_range = triangles(corners.clone(), vec![0, 1, 2, 0, 1, 7]);
    assert!(matches!(
        to_raypick_mesh(&out_of_range),
        Err(ConvertError::Mesh(_))
    ));
    let ragged = triangles(corners, vec![0, 1, 2, 0]);
    assert!(matches!(
        to_raypick_mesh(&ragged),
        Err(ConvertError::Mesh(_))
    ));

    let mut app = app();
    let ray = Ray3d::new(Vec3::new(0.0, 0.0, 5.0), Dir3::NEG_Z);
    for (mesh, bevy_hits) in [(strip, false), (out_of_range, true), (ragged, false)] {
        let handle = add_mesh(&mut app, mesh);
        let e = spawn(&mut app, &handle, Transform::IDENTITY);
        app.update();
        app.update();
        let (bevy, ours, _) = cast_both(&mut app, ray, RayCastVisibility::Any, false);
        assert!(ours.is_empty());
        assert_eq!(!bevy.is_empty(), bevy_hits);
        app.world_mut().despawn(e);
    }
}
