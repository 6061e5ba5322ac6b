//! Edits: random sequences of `add_instance`, `remove_instance`,
//! `set_transform` and `set_mask` interleaved with picks; every pick is
//! checked against the f64 brute force of the scene as it is at that moment
//! (`WorldTriangles::new(&scene)` rebuilt from the live instances before the
//! pick), so a stale top level, a stale bounding sphere or a removed instance
//! still answering is a failure. Moves dominate the sequences, so the refit
//! path (boxes grown in place) and its rebuild threshold (more than
//! `64 + instances / 4` moves) are both crossed many times.
//!
//! Then the errors: singular and non-finite transforms, unknown ids. Each is
//! refused with its `SceneError` and leaves the scene unchanged: the next
//! pick equals the pick before, field for field.

use glam::{Affine3A, Vec3};
use raypick::{
    InstanceId, Kernel, Model, ModelId, Ray, RayCastSettings, Scene, SceneError, Scoped, Source,
};
use raypick_eval::meshes::{icosphere, soup};
use raypick_eval::oracle::WorldTriangles;
use raypick_eval::rng::Rng;

/// A ray aimed at a random point near a random live instance (or anywhere
/// when there is none).
fn ray_near(rng: &mut Rng, scene: &Scene) -> Ray {
    let live: Vec<_> = scene
        .instances()
        .map(|(_, i)| i.world_from_local.translation)
        .collect();
    let target = if live.is_empty() {
        rng.vec3(-5.0, 5.0)
    } else {
        Vec3::from(live[rng.below(live.len())]) + rng.vec3(-1.0, 1.0)
    };
    let origin = target + rng.unit_vec3() * rng.range(3.0, 12.0);
    Ray::new(origin, target - origin)
}

/// Picks with both kernels and one mask, against the brute force of `scene`
/// now.
fn check_picks(rng: &mut Rng, scene: &Scene, step: usize) -> usize {
    let oracle = WorldTriangles::new(scene);
    let mut hits = 0;
    for _ in 0..3 {
        let ray = ray_near(rng, scene);
        let mask = [u32::MAX, 0b01, 0b10][rng.below(3)];
        for kernel in [Kernel::MollerTrumbore, Kernel::Watertight] {
            let settings = RayCastSettings::default()
                .with_kernel(kernel)
                .with_mask(mask);
            let expected = oracle.all(&ray, &settings, |_| true);
            let hit = scene.cast_ray(&ray, &settings);
            oracle
                .check_closest(&ray, hit.as_ref(), &expected)
                .unwrap_or_else(|e| {
                    panic!("step {step}, {kernel:?}, mask {mask:#b}, {ray:?}: {e}")
                });
            if let Some(h) = &hit {
                assert!(
                    scene.instance(h.instance).is_some(),
                    "step {step}: removed instance hit"
                );
            }
            let all = scene.cast_ray_all(&ray, &settings);
            oracle
                .check_all(&ray, &all, &expected)
                .unwrap_or_else(|e| panic!("step {step}, all hits, {kernel:?}: {e}"));
            hits += hit.is_some() as usize;
        }
    }
    hits
}

fn models(scene: &mut Scene, rng: &mut Rng) -> Vec<ModelId> {
    vec![
        scene.add_model(Model::new(icosphere(1, 1.0, Vec3::ZERO))),
        scene.add_model(Model::new(icosphere(2, 0.6, Vec3::new(0.3, 0.0, 0.0)))),
        scene.add_model(Model::new(soup(rng, 40))),
    ]
}

#[test]
fn random_edit_sequences_pick_like_the_brute_force_on_the_current_scene() {
    let (mut hits, mut moves, mut adds, mut removes, mut masks) = (0, 0, 0, 0, 0);
    for seed in 0..6 {
        let mut rng = Rng(100 + seed);
        let mut scene = Scene::new();
        let ms = models(&mut scene, &mut rng);
        for _ in 0..12 {
            scene
                .add_instance(ms[rng.below(3)], rng.transform(6.0))
                .expect("invertible");
        }
        for step in 0..400 {
            let live: Vec<InstanceId> = scene.instances().map(|(id, _)| id).collect();
            let pick = |rng: &mut Rng| live[rng.below(live.len())];
            match rng.below(20) {
                0..=1 => {
                    let mask = if rng.f32() < 0.5 { 0b01 } else { 0b10 };
                    scene
                        .add_instance_with(ms[rng.below(3)], rng.transform(6.0), mask, Source::Code)
                        .expect("invertible");
                    adds += 1;
                }
                2 if live.len() > 2 => {
                    let id = pick(&mut rng);
                    scene.remove_instance(id).expect("live");
                    assert!(scene.instance(id).is_none());
                    removes += 1;
                }
                3 if !live.is_empty() => {
                    let mask = [0b01, 0b10, 0b11, 0][rng.below(4)];
                    scene.set_mask(pick(&mut rng), mask).expect("live");
                    masks += 1;
                }
                _ if !live.is_empty() => {
                    // Mostly small moves (the refit path), some jumps across
                    // the scene (boxes grow a lot: rebuild threshold).
                    let id = pick(&mut rng);
                    let xf = if rng.f32() < 0.7 {
                        let old = scene.instance(id).expect("live").world_from_local;
                        Affine3A::from_translation(rng.vec3(-0.5, 0.5)) * old
                    } else {
                        rng.transform(6.0)
                    };
                    scene.set_transform(id, xf).expect("invertible");
                    assert_eq!(scene.instance(id).expect("live").world_from_local, xf);
                    moves += 1;
                }
                _ => {}
            }
            // Picks after most edits (so the top level exists while moves
            // refit it), none after some (so several edits pile up).
            if rng.f32() < 0.8 {
                hits += check_picks(&mut rng, &scene, step);
            }
        }
    }
    eprintln!(
        "{moves} moves, {adds} adds, {removes} removes, {masks} mask changes; {hits} hits checked"
    );
    assert!(
        hits > 3000 && moves > 1500 && removes > 50,
        "{hits} {moves} {removes}"
    );
}

/// Everything a pick answers, for "unchanged" comparisons.
fn picks(scene: &Scene, rays: &[Ray]) -> Vec<(Option<raypick::Hit>, Vec<raypick::Hit>)> {
    let s = RayCastSettings::default();
    rays.iter()
        .map(|r| (scene.cast_ray(r, &s), scene.cast_ray_all(r, &s)))
        .collect()
}

#[test]
fn refused_edits_leave_the_scene_unchanged() {
    let mut rng = Rng(7);
    let mut scene = Scene::new();
    let ms = models(&mut scene, &mut rng);
    let ids: Vec<InstanceId> = (0..6)
        .map(|_| {
            scene
                .add_instance(ms[rng.below(3)], rng.transform(3.0))
                .expect("invertible")
        })
        .collect();
    let rays: Vec<Ray> = (0..40).map(|_| ray_near(&mut rng, &scene)).collect();
    let before = picks(&scene, &rays);
    assert!(
        before.iter().filter(|(h, _)| h.is_some()).count() > 20,
        "the rays must hit for this to mean anything"
    );
    let good = scene.instance(ids[2]).expect("live").world_from_local;
    let (nan, inf) = (f32::NAN, f32::INFINITY);
    let singular = [
        Affine3A::from_scale(Vec3::new(1.0, 0.0, 1.0)),
        Affine3A::from_scale(Vec3::ZERO),
        // Rank 2: the third column is the sum of the first two.
        Affine3A::from_cols_array(&[1.0, 2.0, 0.0, 0.0, 1.0, 1.0, 1.0, 3.0, 1.0, 0.0, 0.0, 0.0]),
        // Determinant 1e-90 underflows to 0 in f32.
        Affine3A::from_scale(Vec3::splat(1e-30)),
    ];
    let non_finite = [
        Affine3A::from_translation(Vec3::new(nan, 0.0, 0.0)),
        Affine3A::from_translation(Vec3::new(0.0, inf, 0.0)),
        Affine3A::from_scale(Vec3::new(1.0, nan, 1.0)),
        Affine3A::from_scale(Vec3::new(inf, 1.0, 1.0)),
    ];
    for xf in singular {
        assert!(
            matches!(
                scene.set_transform(ids[2], xf),
                Err(SceneError::SingularTransform(_))
            ),
            "{xf:?}"
        );
        assert!(matches!(
            scene.add_instance(ms[0], xf),
            Err(SceneError::SingularTransform(_))
        ));
    }
    for xf in non_finite {
        assert_eq!(
            scene.set_transform(ids[2], xf),
            Err(SceneError::NonFiniteTransform),
            "{xf:?}"
        );
        assert_eq!(
            scene.add_instance(ms[0], xf),
            Err(SceneError::NonFiniteTransform)
        );
    }
    assert_eq!(
        scene.add_instance(ModelId(99), Affine3A::IDENTITY),
        Err(SceneError::UnknownModel(ModelId(99)))
    );
    assert_eq!(scene.instance(ids[2]).expect("live").world_from_local, good);
    assert_eq!(
        picks(&scene, &rays),
        before,
        "a refused edit changed a pick"
    );
    let gone = ids[4];
    scene.remove_instance(gone).expect("live");
    let after_remove = picks(&scene, &rays);
    assert!(
        matches!(scene.remove_instance(gone), Err(SceneError::UnknownInstance(id)) if id == gone)
    );
    assert_eq!(
        scene.set_transform(gone, Affine3A::IDENTITY),
        Err(SceneError::UnknownInstance(gone))
    );
    assert_eq!(
        scene.set_mask(gone, 1),
        Err(SceneError::UnknownInstance(gone))
    );
    assert_eq!(
        scene.set_mask(InstanceId(1000), 1),
        Err(SceneError::UnknownInstance(InstanceId(1000)))
    );
    // Unchanged: the transform, the instance count and every pick.
    assert_eq!(scene.instance(ids[2]).expect("live").world_from_local, good);
    assert_eq!(scene.instances().count(), 5);
    assert_eq!(picks(&scene, &rays), after_remove);
    // And the picks before the removal differ only where the removed
    // instance was involved.
    for ((b, _), (a, _)) in before.iter().zip(&after_remove) {
        if b.is_none_or(|h| h.instance != gone) {
            assert_eq!(
                b.map(|h| (h.instance, h.triangle)),
                a.map(|h| (h.instance, h.triangle))
            );
        }
    }
    // Ids are never reused.
    let fresh = scene
        .add_instance(ms[0], Affine3A::IDENTITY)
        .expect("invertible");
    assert_eq!(fresh, InstanceId(6));
}

/// A bare hit kept across edits (hovered, then clicked later): completing it
/// after its instance is removed gives `None`, never a record of a dead
/// instance or a panic; after a move it gives the record on the new
/// transform (what `cast_ray` returns there for the moved ray); a forged
/// triangle index out of range gives `None`.
#[test]
fn bare_hits_complete_on_the_scene_as_it_is_now() {
    let mut rng = Rng(11);
    let mut scene = Scene::new();
    let m = scene.add_model(Model::new(icosphere(2, 1.0, Vec3::ZERO)));
    let a = scene
        .add_instance(m, Affine3A::IDENTITY)
        .expect("invertible");
    let b = scene
        .add_instance(m, Affine3A::from_translation(Vec3::X * 5.0))
        .expect("invertible");
    let settings = RayCastSettings::default();
    let mut checked = 0;
    for _ in 0..200 {
        let ray = ray_near(&mut rng, &scene);
        let Some(bare) = scene.cast_ray_bare(&ray, &settings) else {
            continue;
        };
        checked += 1;
        assert_eq!(scene.complete_hit(&bare), scene.cast_ray(&ray, &settings));
        let forged = raypick::RayHit {
            triangle: 1 << 30,
            ..bare
        };
        assert_eq!(scene.complete_hit(&forged), None);
    }
    assert!(checked > 100, "{checked} of 200 rays hit");
    // Move `b` by a translation and the ray with it (exact in f32: the
    // model-space ray is bit for bit the same), so the kept hit is the moved
    // ray's hit and its record must be the one on the new transform.
    let ray = Ray::new(Vec3::new(5.0, 0.25, 9.0), Vec3::new(0.0, 0.0, -1.0));
    let bare = scene.cast_ray_bare(&ray, &settings).expect("hits b");
    assert_eq!(bare.instance, b);
    let shift = Vec3::new(0.0, 2.0, 0.0);
    scene
        .set_transform(b, Affine3A::from_translation(Vec3::X * 5.0 + shift))
        .expect("invertible");
    let moved = Ray::new(ray.origin + shift, ray.direction);
    assert_eq!(scene.complete_hit(&bare), scene.cast_ray(&moved, &settings));
    scene.remove_instance(b).expect("live");
    assert_eq!(scene.complete_hit(&bare), None);
    assert!(scene.instance(a).is_some());
}
