//! The top level under duplicates (many instances with identical boxes made
//! obvhs's PLOC build a chain: depth n, quadratic time, and a stack overflow
//! in `build_cwbvh`). The first query builds the top level; it must be
//! shallow (depth and node count asserted, not time) and picks must
//! stay right.
//!
//! Oracles: with every instance identical, the closest hit is the pick of a
//! single-instance scene (same triangle, same `t`, bit for bit: the same
//! computation), on the smallest instance id (the tie rule (t, instance,
//! triangle)). With 10^4 distinct transforms plus duplicates, the f64 brute
//! force over a scene holding each distinct transform once, the instance
//! mapped back to the smallest id placed with that transform.

use std::time::Instant;

use glam::{Affine3A, Quat, Vec3};
use raypick::{InstanceId, Model, Ray, RayCastSettings, Scene, Scoped};
use raypick_eval::meshes::icosphere;
use raypick_eval::oracle::WorldTriangles;
use raypick_eval::rng::Rng;

/// A ray aimed at a random point near a unit sphere centred at `center`.
fn ray_at(rng: &mut Rng, center: Vec3) -> Ray {
    let target = center + rng.unit_vec3() * rng.range(0.0, 0.9);
    let origin = target + rng.unit_vec3() * rng.range(2.0, 10.0);
    Ray::new(origin, target - origin)
}

/// Adds `transforms` in order as instances of one icosphere model; returns
/// the scene and the time of its first query (which builds the top level).
fn build(transforms: &[Affine3A]) -> (Scene, f64) {
    let mut scene = Scene::new();
    let m = scene.add_model(Model::new(icosphere(1, 1.0, Vec3::ZERO)));
    for xf in transforms {
        scene.add_instance(m, *xf).expect("invertible");
    }
    let start = Instant::now();
    let _ = scene.cast_ray(
        &Ray::new(Vec3::splat(1e3), Vec3::ONE),
        &RayCastSettings::default(),
    );
    (scene, start.elapsed().as_secs_f64())
}

#[test]
fn hundred_thousand_identical_instances_build_and_pick_the_smallest_id() {
    let xf = Affine3A::from_scale_rotation_translation(
        Vec3::new(1.5, 0.7, -1.0),
        Quat::from_rotation_y(0.3),
        Vec3::new(4.0, -2.0, 1.0),
    );
    let (scene, seconds) = build(&vec![xf; 100_000]);
    eprintln!("10^5 identical instances: first query (top-level build) {seconds:.3} s");
    let (single, _) = build(&[xf]);
    let mut rng = Rng(8);
    let settings = RayCastSettings::default();
    let mut hits = 0;
    for _ in 0..12 {
        let ray = ray_at(&mut rng, xf.translation.into());
        let expected = single.cast_ray(&ray, &settings);
        let got = scene.cast_ray(&ray, &settings);
        assert_eq!(
            got.map(|h| (h.triangle, h.t)),
            expected.map(|h| (h.triangle, h.t)),
            "{ray:?}"
        );
        if let Some(h) = got {
            hits += 1;
            assert_eq!(h.instance, InstanceId(0), "tie rule: smallest instance");
            // With the smallest ids filtered out, the next smallest wins.
            let f = scene
                .cast_ray(&ray, &settings.with_filter(&|id| id.0 >= 777))
                .expect("hit");
            assert_eq!(
                (f.instance, f.triangle, f.t),
                (InstanceId(777), h.triangle, h.t)
            );
        }
        assert_eq!(scene.intersects(&ray, &settings), expected.is_some());
    }
    assert!(hits >= 10, "{hits}");
}

#[test]
fn ten_thousand_distinct_transforms_with_duplicates_pick_like_the_deduplicated_scene() {
    let mut rng = Rng(9);
    // 10^4 distinct placements on a 100 × 100 grid, spacing 3 (the unit
    // spheres, scaled by at most 1.4, may touch but rays still have a closest).
    let distinct: Vec<Affine3A> = (0..10_000)
        .map(|i| {
            let center = Vec3::new(
                (i % 100) as f32 * 3.0,
                (i / 100) as f32 * 3.0,
                rng.range(-0.5, 0.5),
            );
            Affine3A::from_scale_rotation_translation(
                Vec3::splat(rng.range(0.6, 1.4)),
                rng.quat(),
                center,
            )
        })
        .collect();
    // Each distinct placement once, then 40,000 duplicates of random ones,
    // shuffled so that the smallest id of a placement is anywhere.
    let mut placements: Vec<usize> = (0..distinct.len())
        .chain((0..40_000).map(|_| rng.below(distinct.len())))
        .collect();
    for i in (1..placements.len()).rev() {
        placements.swap(i, rng.below(i + 1));
    }
    let transforms: Vec<Affine3A> = placements.iter().map(|&p| distinct[p]).collect();
    let (scene, seconds) = build(&transforms);
    eprintln!("10^4 distinct + 4·10^4 duplicates: first query (top-level build) {seconds:.3} s");
    let mut smallest = vec![u32::MAX; distinct.len()];
    for (id, &p) in placements.iter().enumerate() {
        smallest[p] = smallest[p].min(id as u32);
    }
    let (dedup, _) = build(&distinct);
    let oracle = WorldTriangles::new(&dedup);
    let settings = RayCastSettings::default();
    let mut hits = 0;
    for _ in 0..150 {
        let p = rng.below(distinct.len());
        let ray = ray_at(&mut rng, distinct[p].translation.into());
        let expected = oracle.all(&ray, &settings, |_| true);
        let got = scene.cast_ray(&ray, &settings);
        // The engine's answer in the deduplicated scene's ids.
        let as_dedup = got.map(|mut h| {
            let p = placements[h.instance.0 as usize];
            assert_eq!(
                h.instance.0, smallest[p],
                "tie rule: smallest id among duplicates"
            );
            h.ray_hit.instance = InstanceId(p as u32);
            h
        });
        oracle
            .check_closest(&ray, as_dedup.as_ref(), &expected)
            .unwrap_or_else(|e| panic!("{ray:?}: {e}"));
        hits += got.is_some() as usize;
    }
    assert!(hits > 100, "{hits}");
}

/// Regression (fixed by `bvh::tie_broken`): boxes whose PLOC merge costs
/// tie, a regular row of equal objects and near-duplicates (distinct boxes,
/// nearly the same place), built the top level as a chain, in quadratic
/// time (10^5 in a row: 38 s; 10^5 near-duplicates: 21 s). The tree must be
/// shallow (a chain of 10^5 would be thousands of levels deep) and picks
/// stay right.
#[test]
fn regression_a_row_and_near_duplicates_build_and_pick_right() {
    let n = 100_000;
    // A row along x, spacing 3: a ray straight down through a sphere's
    // centre meets that sphere only, so the single-instance pick is exact.
    let row: Vec<Affine3A> = (0..n)
        .map(|i| Affine3A::from_translation(Vec3::X * (3 * i) as f32))
        .collect();
    let (scene, _) = build(&row);
    assert_shallow(&scene, n, "a row");
    let mut rng = Rng(10);
    let settings = RayCastSettings::default();
    for _ in 0..50 {
        let k = rng.below(n);
        let ray = Ray::new(row[k].transform_point3(Vec3::new(0.3, 0.2, 5.0)), -Vec3::Z);
        let (single, _) = build(&[row[k]]);
        let expected = single
            .cast_ray(&ray, &settings)
            .expect("the ray meets sphere k");
        let got = scene.cast_ray(&ray, &settings).expect("hit");
        assert_eq!(
            (got.instance, got.triangle, got.t),
            (InstanceId(k as u32), expected.triangle, expected.t)
        );
    }
    // Near-duplicates: instance i raised by i·1e-6 (distinct f32 boxes). A
    // ray straight down meets the highest first: t = t₀ − (n − 1)·1e-6,
    // within f32 rounding of t (≈ 5e-7 here) of the top few.
    let stack: Vec<Affine3A> = (0..n)
        .map(|i| Affine3A::from_translation(Vec3::Z * (i as f32 * 1e-6)))
        .collect();
    let (scene, _) = build(&stack);
    assert_shallow(&scene, n, "near-duplicates");
    let ray = Ray::new(Vec3::new(0.3, 0.2, 5.0), -Vec3::Z);
    let (single, _) = build(&[Affine3A::IDENTITY]);
    let t0 = single.cast_ray(&ray, &settings).expect("hit").t;
    let got = scene.cast_ray(&ray, &settings).expect("hit");
    let top_t = t0 - stack[n - 1].translation.z;
    assert!((got.t - top_t).abs() <= 4e-6, "t {} vs {top_t}", got.t);
    assert!(got.instance.0 as usize >= n - 8, "{:?}", got.instance);
}

/// The top level over `n` instances is a tree, not a chain: depth within a
/// few times `log8 n` (a chain collapsed eight-wide would be about `n / 7`
/// levels deep), fewer inner nodes than half the instances (measured for a
/// row of 10^5: depth 7, 34,940 nodes), every instance in a leaf.
fn assert_shallow(scene: &Scene, n: usize, what: &str) {
    let stats = scene.top_level_stats();
    eprintln!("{what}: {stats:?}");
    let log8 = (n as f64).log(8.0).ceil() as usize;
    assert!(stats.depth <= 4 * log8, "{what}: {stats:?}");
    assert!(stats.nodes <= n / 2, "{what}: {stats:?}");
    assert!(stats.leaves >= n / 8, "{what}: {stats:?}");
}
