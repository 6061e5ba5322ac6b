//! Model BVHs are built on first need: by the first ray that reaches the
//! model, by `Model::build` or by `Scene::commit`. Oracles: the answers of
//! the same scene built up front (`commit` before any query), and which
//! instances a ray can reach, worked out from the scene's layout.

use glam::{Affine3A, Vec3};
use raypick::{Model, Ray, RayCastSettings, Scene};
use raypick_eval::meshes::icosphere;
use raypick_eval::rng::Rng;

/// Five unit spheres, one model each, on the x axis 10 apart.
fn row_of_spheres() -> Scene {
    let mut scene = Scene::new();
    for i in 0..5 {
        let model = scene.add_model(Model::new(icosphere(3, 1.0, Vec3::ZERO)));
        scene
            .add_instance(
                model,
                Affine3A::from_translation(Vec3::new(10.0 * i as f32, 0.0, 0.0)),
            )
            .unwrap();
    }
    scene
}

fn built(scene: &Scene) -> Vec<bool> {
    scene.models().iter().map(Model::is_built).collect()
}

#[test]
fn a_new_model_has_no_bvh_until_something_needs_it() {
    let model = Model::new(icosphere(2, 1.0, Vec3::ZERO));
    assert!(!model.is_built());
    // Its box and sphere are there without the BVH.
    assert!(model.aabb().is_valid());
    assert!(!model.is_built());
    model.build();
    assert!(model.is_built());
}

#[test]
fn a_pick_builds_only_the_models_its_ray_reaches() {
    let scene = row_of_spheres();
    // Straight down onto sphere 2: no other sphere's bounding sphere is on
    // the ray, so no other model is reached.
    let ray = Ray::new(Vec3::new(20.0, 10.0, 0.0), -Vec3::Y);
    let hit = scene.cast_ray(&ray, &RayCastSettings::default()).unwrap();
    assert_eq!(hit.model.0, 2);
    assert_eq!(built(&scene), [false, false, true, false, false]);
    // A ray through empty space builds nothing more.
    let miss = Ray::new(Vec3::new(5.0, 10.0, 0.0), -Vec3::Y);
    assert!(scene.cast_ray(&miss, &RayCastSettings::default()).is_none());
    assert_eq!(built(&scene), [false, false, true, false, false]);
    // Along the row: every sphere is on the ray, but the nearest hit prunes
    // the rest: only sphere 0 needs its BVH.
    // Off the axis, so that the ray meets no vertex or edge of the
    // icospheres: two hits per sphere.
    let along = Ray::new(Vec3::new(-10.0, 0.13, 0.07), Vec3::X);
    assert_eq!(
        scene
            .cast_ray(&along, &RayCastSettings::default())
            .unwrap()
            .model
            .0,
        0
    );
    assert_eq!(built(&scene), [true, false, true, false, false]);
    // All hits need every model on the ray.
    assert_eq!(
        scene
            .cast_ray_all(&along, &RayCastSettings::default())
            .len(),
        10
    );
    assert_eq!(built(&scene), [true; 5]);
}

#[test]
fn commit_builds_every_model() {
    let scene = row_of_spheres();
    scene.commit();
    assert_eq!(built(&scene), [true; 5]);
}

#[test]
fn lazy_answers_are_the_answers_of_a_scene_built_up_front() {
    let mut rng = Rng::new(11);
    let (lazy, eager) = (row_of_spheres(), row_of_spheres());
    eager.commit();
    let settings = RayCastSettings::default();
    for _ in 0..2000 {
        let origin = Vec3::new(rng.range(-5.0, 45.0), rng.range(-3.0, 3.0), 6.0);
        let target = Vec3::new(rng.range(-2.0, 42.0), rng.range(-1.5, 1.5), 0.0);
        let ray = Ray::new(origin, target - origin);
        assert_eq!(
            format!("{:?}", lazy.cast_ray(&ray, &settings)),
            format!("{:?}", eager.cast_ray(&ray, &settings)),
            "{ray:?}"
        );
        assert_eq!(
            lazy.intersects(&ray, &settings),
            eager.intersects(&ray, &settings)
        );
    }
}

#[test]
fn first_picks_from_several_threads_agree_with_one_thread() {
    let scene = row_of_spheres();
    let reference = row_of_spheres();
    let rays: Vec<Ray> = (0..200)
        .map(|i| {
            let x = (i % 50) as f32 * 0.8 - 0.5;
            Ray::new(Vec3::new(x, 5.0, 5.0), Vec3::new(0.0, -1.0, -1.0))
        })
        .collect();
    let settings = RayCastSettings::default();
    let expected: Vec<String> = rays
        .iter()
        .map(|r| format!("{:?}", reference.cast_ray(r, &settings)))
        .collect();
    std::thread::scope(|s| {
        for _ in 0..4 {
            s.spawn(|| {
                for (ray, want) in rays.iter().zip(&expected) {
                    assert_eq!(&format!("{:?}", scene.cast_ray(ray, &settings)), want);
                }
            });
        }
    });
}
