//! Coordinates near the f32 limit: a mesh beyond `COORDINATE_LIMIT` (2^40)
//! is refused with a `MeshError` that says why, an instance whose world
//! bounds would pass it with a `SceneError`; at the limit every derived
//! bound and sphere is finite and a ray still hits.
//!
//! Oracle: the analytic hit of an axis-aligned ray on a triangle in the
//! plane z = 0 (t is the origin's z), and the definition of the limit.

use glam::{Affine3A, Vec3};
use raypick::{Mesh, MeshError, Model, Ray, RayCastSettings, Scene, SceneError, COORDINATE_LIMIT};

fn triangle(scale: f32) -> Mesh {
    Mesh::new(
        vec![
            Vec3::new(-scale, -scale, 0.0),
            Vec3::new(scale, -scale, 0.0),
            Vec3::new(0.0, scale, 0.0),
        ],
        vec![[0, 1, 2]],
    )
    .unwrap()
}

#[test]
fn regression_a_triangle_at_2e38_is_refused_with_the_reason() {
    for value in [2e38f32, -2e38, f32::MAX, COORDINATE_LIMIT * 2.0] {
        let err = Mesh::new(
            vec![
                Vec3::ZERO,
                Vec3::new(value, 0.0, 0.0),
                Vec3::new(0.0, 1.0, 0.0),
            ],
            vec![[0, 1, 2]],
        )
        .unwrap_err();
        assert_eq!(
            err,
            MeshError::CoordinateOutOfRange {
                vertex: 1,
                value: value.abs(),
                limit: COORDINATE_LIMIT,
            }
        );
        let text = err.to_string();
        assert!(
            text.contains("position 1") && text.contains("limit"),
            "{text}"
        );
    }
}

#[test]
fn a_mesh_at_the_limit_has_finite_bounds_and_is_picked() {
    assert_eq!(COORDINATE_LIMIT, 2f32.powi(40));
    let model = Model::new(triangle(COORDINATE_LIMIT));
    let (b, s) = (model.aabb(), model.bounding_sphere());
    assert!(b.min.is_finite() && b.max.is_finite(), "{b:?}");
    assert!(s.center.is_finite() && s.radius.is_finite(), "{s:?}");
    let mut scene = Scene::new();
    let m = scene.add_model(model);
    scene.add_instance(m, Affine3A::IDENTITY).unwrap();
    let world = scene.world_bounds();
    assert!(world.min.is_finite() && world.max.is_finite(), "{world:?}");
    let z = 1e9f32;
    let ray = Ray::new(Vec3::new(1e11, -1e11, z), Vec3::NEG_Z);
    let hit = scene
        .cast_ray(&ray, &RayCastSettings::default())
        .expect("the triangle at the limit");
    assert!((hit.t - z).abs() <= z * 1e-6, "t {} vs {z}", hit.t);
}

#[test]
fn regression_an_instance_moved_past_the_limit_is_refused() {
    let mut scene = Scene::new();
    let m = scene.add_model(Model::new(triangle(1.0)));
    let bad = [
        Affine3A::from_translation(Vec3::new(2e38, 0.0, 0.0)),
        Affine3A::from_translation(Vec3::new(0.0, -2e38, 0.0)),
        Affine3A::from_scale(Vec3::splat(1e30)),
        Affine3A::from_translation(Vec3::splat(2.0 * COORDINATE_LIMIT)),
    ];
    for transform in bad {
        match scene.add_instance(m, transform) {
            Err(SceneError::WorldBoundsOutOfRange { extent, limit }) => {
                assert!(extent.is_nan() || extent > limit, "{extent} within {limit}")
            }
            other => panic!("{transform:?}: {other:?}"),
        }
    }
    // A move there is refused too, and leaves the instance where it was.
    let near = Affine3A::from_translation(Vec3::new(1e11, 0.0, 0.0));
    let id = scene.add_instance(m, near).unwrap();
    for transform in bad {
        assert!(matches!(
            scene.set_transform(id, transform),
            Err(SceneError::WorldBoundsOutOfRange { .. })
        ));
    }
    assert_eq!(scene.instance(id).unwrap().world_from_local, near);
    let bounds = scene.world_bounds();
    assert!(bounds.min.is_finite() && bounds.max.is_finite() && bounds.max.x > 1e11);
}
