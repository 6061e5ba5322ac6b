//! raypick against tinybvh (feature `tinybvh`): on the bench's single-model
//! ladder meshes and the shared real models, on every ray set, the two
//! agree on hit or miss, on `t` within the f32 rounding band, and on the
//! triangle; where they do not, the f64 oracle decides who is right. A
//! disagreement both answers of which the oracle accepts is a tie (a shared
//! edge or vertex, a duplicated triangle); one where only raypick's is
//! accepted is tinybvh's error (its f32 Möller–Trumbore with an approximate
//! reciprocal and unwidened boxes can pass through a shared edge), named and
//! counted; one where raypick's is not accepted fails the test.
#![cfg(feature = "tinybvh")]

use glam::{Affine3A, Vec3};
use raypick::{Model, Ray, RayCastSettings, RayHit, Scene};
use raypick_eval::meshes::icosphere;
use raypick_eval::oracle::{agrees, slack, WorldTriangles};
use raypick_eval::tinybvh::{TinyBvhError, TinyBvhLayout, TinyBvhScene};
use raypick_eval::workload::{framed, grid_scene, RaySet, Workload};

/// The layouts this CPU runs: both on any x86_64 CPU with AVX2 and FMA, so
/// the fallback is checked too.
fn layouts() -> Vec<TinyBvhLayout> {
    let layouts: Vec<_> = TinyBvhLayout::ALL
        .into_iter()
        .filter(|l| l.supported())
        .collect();
    assert!(
        cfg!(not(target_arch = "x86_64")) || !layouts.is_empty(),
        "an x86_64 CPU without SSE4.2"
    );
    layouts
}

/// What one (mesh, layout, ray set) comparison found.
#[derive(Debug, Default)]
struct Tally {
    rays: usize,
    both_hit_same: usize,
    both_miss: usize,
    /// Different answers both accepted by the oracle.
    ties: usize,
    /// Answers only raypick's of which the oracle accepts.
    tinybvh_wrong: Vec<String>,
    /// Answers raypick's of which the oracle rejects, or the same triangle
    /// at a `t` outside the rounding band.
    failures: Vec<String>,
}

/// How far apart (in `t`) raypick and tinybvh may put a hit on the same
/// triangle: the oracle's rounding band ([`slack`], for the hit's distance,
/// the scene's coordinate magnitude and the ray's angle to the plane), four
/// times over as for Möller–Trumbore, which tinybvh runs.
fn same_t(ray: &Ray, a: &RayHit, b_t: f32, magnitude: f64) -> bool {
    let d = ray.direction.as_dvec3();
    let cos = (a.geometric_normal.as_dvec3().dot(d) / d.length()).abs();
    let band = 4.0 * slack(a.t as f64 * d.length(), magnitude, cos, 1.0);
    ((a.t - b_t) as f64).abs() * d.length() <= band
}

/// Compares raypick's bare closest hit (watertight) with tinybvh's on
/// `rays`; the oracle is built only if an answer differs.
fn compare(scene: &Scene, tiny: &TinyBvhScene, rays: &[Ray], label: &str) -> Tally {
    let settings = RayCastSettings::default();
    let mut oracle: Option<WorldTriangles> = None;
    let magnitude = rays.iter().map(|r| r.origin.abs().max_element()).fold(
        scene
            .world_bounds()
            .max
            .abs()
            .max(scene.world_bounds().min.abs())
            .max_element(),
        f32::max,
    ) as f64;
    let mut tally = Tally {
        rays: rays.len(),
        ..Tally::default()
    };
    for ray in rays {
        let ours = scene.cast_ray_bare(ray, &settings);
        let theirs = tiny.cast_ray(ray, f32::INFINITY);
        match (&ours, &theirs) {
            (None, None) => {
                tally.both_miss += 1;
                continue;
            }
            (Some(a), Some(b)) if (a.instance, a.triangle) == (b.instance, b.triangle) => {
                if same_t(ray, a, b.t, magnitude) {
                    tally.both_hit_same += 1;
                } else {
                    tally.failures.push(format!(
                        "{label}: same triangle, t {} vs tinybvh {} on {ray:?}",
                        a.t, b.t
                    ));
                }
                continue;
            }
            _ => {}
        }
        // The answers differ: the f64 oracle decides.
        let oracle = oracle.get_or_insert_with(|| WorldTriangles::new(scene));
        oracle.kernel_factor = 1.0;
        let for_ours = oracle.all(ray, &settings, |_| true);
        let ours_ok = agrees(ours.map(|h| (h.instance, h.triangle, h.t)), &for_ours);
        oracle.kernel_factor = 4.0; // tinybvh runs Möller–Trumbore
        let for_theirs = oracle.all(ray, &settings, |_| true);
        let theirs_ok = agrees(theirs.map(|h| (h.instance, h.triangle, h.t)), &for_theirs);
        let case = format!(
            "{label}: raypick {:?} vs tinybvh {:?}, oracle first {:?}, on {ray:?}",
            ours.map(|h| (h.instance, h.triangle, h.t)),
            theirs.map(|h| (h.instance, h.triangle, h.t)),
            for_ours
                .first()
                .map(|h| (h.instance, h.triangle, h.t, h.edge_gap)),
        );
        match (ours_ok, theirs_ok) {
            (Ok(()), Ok(())) => tally.ties += 1,
            (Ok(()), Err(e)) => tally.tinybvh_wrong.push(format!("{case}: {e}")),
            (Err(e), _) => tally.failures.push(format!("{case}: raypick {e}")),
        }
    }
    tally
}

/// Every layout on every ray set of `w`: no failure, tinybvh's own errors
/// at most one ray in 1,000 (each printed with the oracle's verdict), and
/// the sets are not vacuous.
fn check_workload(w: &Workload, per_set: usize, label: &str) {
    for layout in layouts() {
        let tiny = TinyBvhScene::try_new_with(&w.scene, layout).expect("tinybvh builds");
        assert_eq!(tiny.layout(), layout);
        for set in RaySet::ALL {
            let rays = set.rays(w, per_set, 7);
            let label = format!("{label} {} {}", layout.name(), set.name());
            let t = compare(&w.scene, &tiny, &rays, &label);
            eprintln!(
                "{label}: {} rays, {} same hit, {} both miss, {} ties, {} tinybvh wrong",
                t.rays,
                t.both_hit_same,
                t.both_miss,
                t.ties,
                t.tinybvh_wrong.len()
            );
            for case in &t.tinybvh_wrong {
                eprintln!("  tinybvh wrong (oracle): {case}");
            }
            assert!(t.failures.is_empty(), "{:#?}", t.failures);
            assert!(t.tinybvh_wrong.len() * 1000 <= t.rays, "{t:#?}");
            assert!(t.ties * 100 <= t.rays, "{t:#?}");
            assert!(t.rays * 10 >= per_set * 9, "{label}: {} rays", t.rays);
            // Every set has hits; the framing and incoherent ones misses too.
            assert!(t.both_hit_same * 50 >= t.rays, "{label}: {t:?}");
            if set != RaySet::Aimed {
                assert!(t.both_miss * 20 >= t.rays, "{label}: {t:?}");
            }
        }
    }
}

#[test]
fn tinybvh_agrees_with_raypick_on_the_single_model_ladder_rungs() {
    // The bench's one-instance rungs: a rotated, translated teapot of about
    // 1e3, 1e5 and 1e6 triangles.
    for (triangles, rays) in [(1_000, 3000), (100_000, 3000), (1_000_000, 1500)] {
        let w = grid_scene(1, triangles, 1);
        check_workload(&w, rays, &format!("teapot {triangles}"));
    }
}

/// The shared real meshes the independent comparison used (the UV teapot,
/// the bunny, the 202k-triangle dragon); skipped with a notice where the
/// folder is absent, failing under `RAYPICK_REQUIRE_MODELS=1`.
#[test]
fn tinybvh_agrees_with_raypick_on_the_shared_real_models() {
    for (_, file) in raypick_eval::models::SHARED_MESHES {
        let Some(loaded) = raypick_eval::models::load_model(file) else {
            return;
        };
        let scene = loaded.scene;
        check_workload(&framed(scene), 2000, file);
    }
}

#[test]
fn instances_map_back_and_removed_and_hidden_ones_are_left_out() {
    // The soup is instance after instance; removals leave gaps in raypick's
    // ids and mask-0 instances are left out, so the mapping back is tested
    // across all three, on both layouts.
    let mut scene = Scene::new();
    let small = scene.add_model(Model::new(icosphere(1, 1.0, Vec3::ZERO)));
    let big = scene.add_model(Model::new(icosphere(3, 1.0, Vec3::ZERO)));
    let at = |x: f32| Affine3A::from_translation(Vec3::new(x, 0.0, 0.0));
    let removed = scene.add_instance(small, at(0.0)).unwrap();
    let hidden = scene.add_instance(big, at(3.0)).unwrap();
    let a = scene.add_instance(small, at(6.0)).unwrap();
    let b = scene.add_instance(big, at(9.0)).unwrap();
    scene.remove_instance(removed).unwrap();
    scene.set_mask(hidden, 0).unwrap();
    scene.commit();
    for layout in layouts() {
        let tiny = TinyBvhScene::try_new_with(&scene, layout).unwrap();
        assert_eq!(tiny.triangles(), 80 + 1280);
        assert!(tiny.bytes() > 0 && tiny.bytes() < 1_000_000, "{tiny:?}");
        for (x, expect) in [(0.0, None), (3.0, None), (6.0, Some(a)), (9.0, Some(b))] {
            let ray = Ray::new(Vec3::new(x + 0.1, 0.05, 10.0), Vec3::NEG_Z);
            let h = tiny.cast_ray(&ray, f32::INFINITY);
            assert_eq!(h.map(|h| h.instance), expect, "{layout:?} at {x}");
            if let Some(h) = h {
                let r = scene
                    .cast_ray_bare(&ray, &RayCastSettings::default())
                    .unwrap();
                assert_eq!(
                    (h.instance, h.model, h.triangle),
                    (r.instance, r.model, r.triangle)
                );
                assert!((h.t - r.t).abs() < 1e-5 * r.t);
                assert!(
                    (h.u - r.u).abs() < 1e-4 && (h.v - r.v).abs() < 1e-4,
                    "{h:?} vs {r:?}"
                );
                // The completed hit is raypick's own record of that triangle.
                let full = tiny.cast_ray_hit(&scene, &ray, f32::INFINITY).unwrap();
                let ours = scene.cast_ray(&ray, &RayCastSettings::default()).unwrap();
                assert!(
                    full.point.distance(ours.point) < 1e-4,
                    "{full:?} vs {ours:?}"
                );
                assert!(full.geometric_normal.dot(ours.geometric_normal) > 1.0 - 1e-5);
                assert_eq!(full.front_face, ours.front_face);
            }
        }
    }
}

#[test]
fn t_max_bounds_the_segment_and_bad_rays_give_no_hit() {
    let w = grid_scene(1, 1_000, 3);
    for layout in layouts() {
        let tiny = TinyBvhScene::try_new_with(&w.scene, layout).unwrap();
        let mut hits = 0;
        for ray in RaySet::Aimed.rays(&w, 300, 5) {
            let Some(h) = tiny.cast_ray(&ray, f32::INFINITY) else {
                continue;
            };
            hits += 1;
            // Nothing is closer than the closest hit; it lies inside t_max.
            assert!(tiny.cast_ray(&ray, h.t * 0.999).is_none(), "{ray:?}");
            assert_eq!(tiny.cast_ray(&ray, h.t * 1.001), Some(h));
            assert_eq!(tiny.cast_ray(&ray, 1e35), Some(h));
        }
        assert!(hits > 250, "{hits}");
        let good = Ray::new(w.camera.eye(), (Vec3::ZERO - w.camera.eye()).normalize());
        assert!(tiny.cast_ray(&good, f32::INFINITY).is_some());
        for (ray, t_max) in [
            (Ray::new(Vec3::NAN, Vec3::NEG_Z), f32::INFINITY),
            (Ray::new(Vec3::ZERO, Vec3::ZERO), f32::INFINITY),
            (
                Ray::new(Vec3::ZERO, Vec3::new(f32::INFINITY, 0.0, 1.0)),
                1.0,
            ),
            (good, f32::NAN),
            (good, -1.0),
            (good, 0.0),
        ] {
            assert!(tiny.cast_ray(&ray, t_max).is_none(), "{ray:?} {t_max}");
        }
    }
}

#[test]
fn an_empty_or_hidden_scene_is_a_typed_error() {
    assert_eq!(
        TinyBvhScene::try_new(&Scene::new()).unwrap_err(),
        TinyBvhError::Empty
    );
    let mut scene = Scene::new();
    let m = scene.add_model(Model::new(icosphere(1, 1.0, Vec3::ZERO)));
    let id = scene.add_instance(m, Affine3A::IDENTITY).unwrap();
    scene.set_mask(id, 0).unwrap();
    assert_eq!(
        TinyBvhScene::try_new(&scene).unwrap_err(),
        TinyBvhError::Empty
    );
    // The best layout is the fastest this CPU runs.
    let best = TinyBvhLayout::best();
    assert_eq!(best, layouts().first().copied());
    if let Some(best) = best {
        scene.set_mask(id, 1).unwrap();
        assert_eq!(TinyBvhScene::try_new(&scene).unwrap().layout(), best);
    }
}

#[test]
fn the_comparison_fails_on_a_scene_that_differs_from_tinybvhs() {
    // The check can fail: tinybvh built before the teapot moved by 1 % of
    // its size, so most hits land at another t or on another triangle, and
    // the oracle (on the moved scene) rejects tinybvh's answers, not
    // raypick's.
    let mut w = grid_scene(1, 1_000, 1);
    let tiny = TinyBvhScene::try_new(&w.scene).unwrap();
    let (id, inst) = w.scene.instances().next().unwrap();
    let moved = Affine3A::from_translation(Vec3::new(0.03, 0.0, 0.0)) * inst.world_from_local;
    w.scene.set_transform(id, moved).unwrap();
    w.scene.commit();
    let rays = RaySet::Aimed.rays(&w, 500, 2);
    let t = compare(&w.scene, &tiny, &rays, "moved");
    assert!(
        t.failures.len() + t.tinybvh_wrong.len() > rays.len() / 2,
        "{t:?}"
    );
    assert!(
        t.failures.iter().all(|f| f.contains("same triangle")),
        "{:#?}",
        t.failures
    );
}

/// A scene of one instance of `mesh` at the identity.
fn one_mesh(positions: Vec<Vec3>, triangles: Vec<[u32; 3]>) -> Scene {
    let mut scene = Scene::new();
    let m = scene.add_model(Model::new(
        raypick::Mesh::new(positions, triangles).unwrap(),
    ));
    scene.add_instance(m, Affine3A::IDENTITY).unwrap();
    scene.commit();
    scene
}

#[test]
fn one_triangle_and_degenerate_triangles_build_and_answer() {
    // tinybvh exits the process on some bad inputs: one triangle, a stack
    // of zero-area triangles (every box flat, every split empty) and a
    // triangle beside them must build and answer like raypick.
    let one = one_mesh(vec![Vec3::ZERO, Vec3::X, Vec3::Y], vec![[0, 1, 2]]);
    let mut positions = vec![Vec3::ONE; 3];
    positions.extend([
        Vec3::new(0.0, 0.0, -1.0),
        Vec3::new(1.0, 0.0, -1.0),
        Vec3::new(0.0, 1.0, -1.0),
    ]);
    let mut triangles = vec![[0, 1, 2]; 200];
    triangles.push([3, 4, 5]);
    let degenerate = one_mesh(positions, triangles);
    for layout in layouts() {
        for (scene, z, triangle) in [(&one, 0.0, 0), (&degenerate, -1.0, 200)] {
            let tiny = TinyBvhScene::try_new_with(scene, layout).unwrap();
            let hit = tiny
                .cast_ray(
                    &Ray::new(Vec3::new(0.2, 0.3, 5.0), Vec3::NEG_Z),
                    f32::INFINITY,
                )
                .unwrap();
            assert_eq!(hit.triangle, triangle, "{layout:?}");
            assert!((hit.t - (5.0 - z)).abs() < 1e-5, "{hit:?}");
            assert!(
                (hit.u - 0.2).abs() < 1e-5 && (hit.v - 0.3).abs() < 1e-5,
                "{hit:?}"
            );
            assert!(tiny
                .cast_ray(
                    &Ray::new(Vec3::new(0.8, 0.8, 5.0), Vec3::NEG_Z),
                    f32::INFINITY
                )
                .is_none());
        }
    }
}
