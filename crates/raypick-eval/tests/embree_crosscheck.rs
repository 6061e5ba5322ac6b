//! raypick against Embree (feature `embree`): Embree's answers checked
//! against the f64 oracle first (so the reference itself is trusted), then
//! the cross-check on procedural scenes with mirrored and sheared instances.
//! The meshes are procedural, so that every case is built in code.
#![cfg(feature = "embree")]

use glam::{Affine3A, Vec3};
use raypick::{Kernel, Model, Ray, RayCastSettings, Scene};
use raypick_eval::crosscheck::{crosscheck, crosscheck_with, RayClass, GRAZING_COS};
use raypick_eval::embree::{EmbreeLayout, EmbreeQuality, EmbreeScene};
use raypick_eval::meshes::{icosphere, soup};
use raypick_eval::oracle::{agrees, oracle_all, world_corners};
use raypick_eval::rng::Rng;

/// A random rotation, non-uniform scale in [0.5, 2] (mirrored one time in
/// three), shear up to 0.3, translation within 6 units of `offset`. Milder
/// than `Rng::transform` (scale down to 0.2, shear 0.5), so that the
/// conditioning of u, v stays where the 1e-4 target is meaningful for f32.
fn mild_transform(rng: &mut Rng, offset: Vec3) -> Affine3A {
    let mut scale = rng.vec3(0.5, 2.0);
    if rng.below(3) == 0 {
        scale.y = -scale.y;
    }
    let (a, b, c) = (
        rng.range(-0.3, 0.3),
        rng.range(-0.3, 0.3),
        rng.range(-0.3, 0.3),
    );
    let shear = Affine3A::from_cols_array(&[1.0, a, 0.0, 0.0, 1.0, b, c, 0.0, 1.0, 0.0, 0.0, 0.0]);
    Affine3A::from_scale_rotation_translation(scale, rng.quat(), offset + rng.vec3(-6.0, 6.0))
        * shear
}

/// Icospheres and soups under random mirrored and sheared transforms within
/// 6 units of `offset`, plus an explicit mirrored and sheared instance
/// duplicated in place.
fn procedural_scene(seed: u64, offset: Vec3) -> Scene {
    let mut rng = Rng(seed);
    let mut scene = Scene::new();
    let spheres = [2, 3, 4].map(|s| scene.add_model(Model::new(icosphere(s, 1.0, Vec3::ZERO))));
    let off_centre = scene.add_model(Model::new(icosphere(3, 0.5, Vec3::new(0.3, -0.2, 0.1))));
    let soups = [150, 400].map(|n| scene.add_model(Model::new(soup(&mut rng, n))));
    let models: Vec<_> = spheres
        .iter()
        .chain(&soups)
        .copied()
        .chain([off_centre])
        .collect();
    for i in 0..14 {
        let m = models[i % models.len()];
        scene
            .add_instance(m, mild_transform(&mut rng, offset))
            .unwrap();
    }
    let mirrored_sheared = Affine3A::from_translation(offset + Vec3::new(3.0, -2.0, 1.0))
        * Affine3A::from_cols_array(&[-1.5, 0.4, 0.0, 0.0, 0.8, 0.3, 0.2, 0.0, 1.2, 0.0, 0.0, 0.0]);
    scene.add_instance(spheres[2], mirrored_sheared).unwrap();
    // The same sphere twice in the same place: every hit there is a same-t tie.
    scene.add_instance(spheres[2], mirrored_sheared).unwrap();
    scene
}

fn is_sheared(a: &Affine3A) -> bool {
    let m = a.matrix3;
    let (x, y, z) = (
        Vec3::from(m.x_axis),
        Vec3::from(m.y_axis),
        Vec3::from(m.z_axis),
    );
    let c = |a: Vec3, b: Vec3| a.normalize().dot(b.normalize()).abs();
    c(x, y).max(c(y, z)).max(c(x, z)) > 1e-3
}

#[test]
fn the_procedural_scene_has_mirrored_and_sheared_instances() {
    let scene = procedural_scene(1, Vec3::ZERO);
    let mirrored = scene.instances().filter(|(_, i)| i.is_mirrored()).count();
    let sheared = scene
        .instances()
        .filter(|(_, i)| is_sheared(&i.world_from_local))
        .count();
    assert!(
        mirrored >= 2 && sheared >= 2,
        "{mirrored} mirrored, {sheared} sheared"
    );
}

/// Rays aimed at random points of random triangles (and some random
/// directions), origins around the scene.
fn aimed_rays(scene: &Scene, rng: &mut Rng, n: usize) -> Vec<Ray> {
    let ids: Vec<_> = scene.instances().map(|(id, _)| id).collect();
    (0..n)
        .map(|i| {
            let origin = rng.vec3(-12.0, 12.0);
            if i % 4 == 0 {
                return Ray::new(origin, rng.unit_vec3());
            }
            let id = ids[rng.below(ids.len())];
            let inst = scene.instance(id).unwrap();
            let tris = scene.model(inst.model).unwrap().mesh().triangles().len();
            let c = world_corners(scene, id, rng.below(tris) as u32);
            let (s, t) = (rng.f64() * 0.5, rng.f64() * 0.5);
            let target = c[0] + (c[1] - c[0]) * s + (c[2] - c[0]) * t;
            Ray::new(origin, (target - origin.as_dvec3()).as_vec3())
        })
        .collect()
}

#[test]
fn embree_answers_match_the_f64_oracle_in_our_terms() {
    // Oracle: f64 brute force over world corners; checks our mapping of
    // instID, primID, t, u, v, the world normal and front face.
    let scene = procedural_scene(2, Vec3::ZERO);
    let embree = EmbreeScene::from_scene(&scene);
    let mut rng = Rng(7);
    let (mut hits, mut exact) = (0, 0);
    let mut uv_errors = Vec::new();
    for ray in aimed_rays(&scene, &mut rng, 1500) {
        let oracle = oracle_all(&scene, &ray, &RayCastSettings::default(), |_| true);
        // Grazing rays (θ > 87°) move t by δ/|cos θ|: Embree's f32 inverse
        // then misses the oracle's 1e-5 in t; the cross-check counts them.
        if oracle.first().is_some_and(|h| {
            let c = world_corners(&scene, h.instance, h.triangle);
            let n = (c[1] - c[0]).cross(c[2] - c[0]).normalize();
            n.dot(ray.direction.as_dvec3().normalize()).abs() < GRAZING_COS
        }) {
            continue;
        }
        let e = embree.cast_ray(&ray, 0.0, f32::INFINITY);
        agrees(e.map(|h| (h.instance, h.triangle, h.t)), &oracle)
            .unwrap_or_else(|err| panic!("{ray:?}: {err}"));
        let (Some(e), Some(best)) = (e, oracle.first()) else {
            continue;
        };
        hits += 1;
        assert_eq!(e.model, scene.instance(e.instance).unwrap().model);
        if (e.instance, e.triangle) != (best.instance, best.triangle) {
            continue;
        }
        exact += 1;
        let err = (e.u as f64 - best.u).abs().max((e.v as f64 - best.v).abs());
        assert!(err < 1e-2, "u, v mapped wrongly? {e:?} vs {best:?}");
        uv_errors.push(err);
        let c = world_corners(&scene, e.instance, e.triangle);
        let n = (c[1] - c[0]).cross(c[2] - c[0]).normalize();
        assert!(
            e.geometric_normal.as_dvec3().dot(n) > 1.0 - 1e-6,
            "normal {:?} vs {n:?} on {:?}",
            e.geometric_normal,
            e.instance
        );
        assert_eq!(e.front_face, best.front_face);
    }
    assert!(
        hits > 800 && exact > hits * 9 / 10,
        "{hits} hits, {exact} exact"
    );
}

/// `cast_ray_hit` completes Embree's answer with the engine's own code: on
/// the same triangle it must give the engine's `Hit` (a UV sphere among
/// mirrored and sheared instances, so the frame and the winding flip are
/// both exercised). Oracle: the engine's `cast_ray`, itself checked
/// against f64 brute force elsewhere.
#[test]
fn cast_ray_hit_gives_the_engines_hit_on_the_same_triangle() {
    let mut scene = procedural_scene(4, Vec3::ZERO);
    let sphere = scene.add_model(Model::new(raypick_eval::meshes::uv_sphere(
        24,
        12,
        1.5,
        Vec3::ZERO,
    )));
    let mut rng = Rng(21);
    for _ in 0..4 {
        scene
            .add_instance(sphere, mild_transform(&mut rng, Vec3::ZERO))
            .unwrap();
    }
    let embree = EmbreeScene::from_scene(&scene);
    let (mut same, mut framed, mut mirrored) = (0, 0, 0);
    for ray in aimed_rays(&scene, &mut rng, 2000) {
        let (Some(e), Some(h)) = (
            embree.cast_ray_hit(&scene, &ray, 0.0, f32::INFINITY),
            scene.cast_ray(&ray, &RayCastSettings::default()),
        ) else {
            continue;
        };
        if (e.instance, e.triangle) != (h.instance, h.triangle) {
            continue; // a tie: another triangle at the same t
        }
        same += 1;
        mirrored += scene.instance(h.instance).unwrap().is_mirrored() as usize;
        assert_eq!(e.front_face, h.front_face, "{ray:?}");
        // Embree's own u, v (f32 inverse into the instance, its robust
        // kernel) differ from ours by up to ~5e-4 on grazing rays: the
        // tolerances check the completion, not Embree's precision.
        assert!(e.point.distance(h.point) < 5e-3, "{e:?} vs {h:?}");
        assert!(e.geometric_normal.dot(h.geometric_normal) > 1.0 - 1e-6);
        match (e.uv, h.uv) {
            (Some(a), Some(b)) => assert!(a.distance(b) < 5e-3, "{a} vs {b}"),
            (a, b) => assert_eq!(a.is_some(), b.is_some()),
        }
        match (e.frame, h.frame) {
            (Some(a), Some(b)) => {
                framed += 1;
                assert!(a.normal.dot(b.normal) > 0.999 && a.tangent.dot(b.tangent) > 0.999);
                assert_eq!(a.handedness, b.handedness);
            }
            (a, b) => assert_eq!(a.is_some(), b.is_some()),
        }
    }
    assert!(
        same > 1000 && framed > 100 && mirrored > 50,
        "{same} {framed} {mirrored}"
    );
}

#[test]
fn intersects_agrees_with_cast_ray_and_respects_t_max() {
    let scene = procedural_scene(3, Vec3::ZERO);
    let embree = EmbreeScene::from_scene(&scene);
    let mut rng = Rng(11);
    let mut hits = 0;
    for ray in aimed_rays(&scene, &mut rng, 1000) {
        let hit = embree.cast_ray(&ray, 0.0, f32::INFINITY);
        assert_eq!(embree.intersects(&ray, 0.0, f32::INFINITY), hit.is_some());
        if let Some(h) = hit {
            hits += 1;
            // Nothing is closer than the closest hit; it lies inside t_max.
            assert!(!embree.intersects(&ray, 0.0, h.t * 0.999));
            assert!(embree.intersects(&ray, 0.0, h.t * 1.001));
            assert!(embree.cast_ray(&ray, 0.0, h.t * 0.999).is_none());
            // t_min past the hit finds the next one (or none), never this t.
            if let Some(next) = embree.cast_ray(&ray, h.t * 1.001, f32::INFINITY) {
                assert!(next.t > h.t);
            }
        }
    }
    assert!(hits > 500, "{hits}");
}

#[test]
fn invalid_queries_and_an_empty_scene_give_no_hit() {
    let scene = procedural_scene(4, Vec3::ZERO);
    let embree = EmbreeScene::from_scene(&scene);
    let good = Ray::new(Vec3::new(0.0, 0.0, 30.0), Vec3::NEG_Z);
    for (ray, t_min, t_max) in [
        (Ray::new(Vec3::NAN, Vec3::NEG_Z), 0.0, f32::INFINITY),
        (Ray::new(Vec3::ZERO, Vec3::ZERO), 0.0, f32::INFINITY),
        (
            Ray::new(Vec3::ZERO, Vec3::new(f32::INFINITY, 0.0, 1.0)),
            0.0,
            1.0,
        ),
        (good, -1.0, f32::INFINITY),
        (good, 5.0, 1.0),
        (good, f32::NAN, 1.0),
    ] {
        assert!(embree.cast_ray(&ray, t_min, t_max).is_none(), "{ray:?}");
        assert!(!embree.intersects(&ray, t_min, t_max), "{ray:?}");
    }
    let empty = EmbreeScene::from_scene(&Scene::new());
    assert!(empty.cast_ray(&good, 0.0, f32::INFINITY).is_none());
    let report = crosscheck(&Scene::new(), 100, 1);
    assert!(report.passed() && report.rows.iter().all(|r| r.rays == 0));
}

#[test]
fn removed_and_mask_zero_instances_are_left_out_and_ids_still_map() {
    // Embree numbers its instances densely; ours keep gaps after removals
    // and skip mask-0 instances (no raypick query can hit those).
    let mut scene = Scene::new();
    let m = scene.add_model(Model::new(icosphere(2, 1.0, Vec3::ZERO)));
    let at = |z: f32| Affine3A::from_translation(Vec3::new(0.0, 0.0, z));
    let removed = scene.add_instance(m, at(0.0)).unwrap();
    let hidden = scene.add_instance(m, at(-5.0)).unwrap();
    let seen = scene.add_instance(m, at(-10.0)).unwrap();
    scene.remove_instance(removed).unwrap();
    scene.set_mask(hidden, 0).unwrap();
    let embree = EmbreeScene::from_scene(&scene);
    let ray = Ray::new(Vec3::new(0.1, 0.05, 10.0), Vec3::NEG_Z);
    let e = embree.cast_ray(&ray, 0.0, f32::INFINITY).unwrap();
    let r = scene.cast_ray(&ray, &RayCastSettings::default()).unwrap();
    assert_eq!((e.instance, e.triangle), (seen, r.triangle));
    assert!((e.t - r.t).abs() < 1e-5 * r.t);
    assert!(crosscheck(&scene, 200, 5).passed());
}

/// `f32::MIN_POSITIVE / 2` is a denormal unless the thread flushes to zero.
fn flushes_denormals() -> bool {
    std::hint::black_box(f32::MIN_POSITIVE) / std::hint::black_box(2.0f32) == 0.0
}

#[test]
fn building_and_querying_leave_the_callers_fpu_state_alone() {
    assert!(!flushes_denormals());
    // The detector works: a thread that creates a Device itself flushes.
    let flushed = std::thread::spawn(|| {
        let _device = embree3::Device::new().unwrap();
        flushes_denormals()
    })
    .join()
    .unwrap();
    assert!(
        flushed,
        "embree3::Device::new no longer sets FTZ/DAZ: update the docs"
    );
    let scene = procedural_scene(5, Vec3::ZERO);
    let embree = EmbreeScene::from_scene(&scene);
    assert!(
        !flushes_denormals(),
        "from_scene changed this thread's MXCSR"
    );
    let ray = Ray::new(Vec3::new(0.0, 0.0, 30.0), Vec3::NEG_Z);
    let _ = embree.cast_ray(&ray, 0.0, f32::INFINITY);
    let _ = embree.intersects(&ray, 0.0, f32::INFINITY);
    assert!(!flushes_denormals(), "a query changed this thread's MXCSR");
}

#[test]
fn queries_from_several_threads_agree_and_memory_is_reported() {
    fn send_sync<T: Send + Sync>() {}
    send_sync::<EmbreeScene>();
    let scene = procedural_scene(6, Vec3::ZERO);
    let embree = EmbreeScene::with_quality(&scene, EmbreeQuality::High);
    let rays = aimed_rays(&scene, &mut Rng(13), 400);
    let answers = |rays: &[Ray]| -> Vec<_> {
        rays.iter()
            .map(|r| embree.cast_ray(r, 0.0, f32::INFINITY))
            .collect()
    };
    let single = answers(&rays);
    let (a, b) = std::thread::scope(|s| {
        let a = s.spawn(|| answers(&rays));
        let b = s.spawn(|| answers(&rays));
        (a.join().unwrap(), b.join().unwrap())
    });
    assert!(single == a && a == b);
    // Embree's copies of the buffers alone are 12 B per vertex and triangle.
    let tris = embree.model_triangles();
    let bytes = embree.bytes().expect("Embree reports its memory");
    assert!(bytes > 24 * tris, "{bytes} bytes for {tris} triangles");
    let small = EmbreeScene::from_scene(&{
        let mut s = Scene::new();
        let m = s.add_model(Model::new(icosphere(1, 1.0, Vec3::ZERO)));
        s.add_instance(m, Affine3A::IDENTITY).unwrap();
        s
    });
    assert!(small.bytes().unwrap() < bytes);
}

#[test]
fn crosscheck_on_procedural_scenes_has_no_disagreements_and_meets_the_targets() {
    for seed in [1, 2] {
        let scene = procedural_scene(seed, Vec3::ZERO);
        let report = crosscheck(&scene, 1500, seed);
        eprintln!("{report}");
        // No non-tie disagreement, and every agreeing hit within 1e-5 in t
        // and 1e-4 in u, v unless its own f32 rounding band is wider.
        assert!(report.passed(), "{report}");
        for kernel in [Kernel::Watertight, Kernel::MollerTrumbore] {
            // A loose bound on the raw maxima that a mapping bug (u and v
            // swapped, a wrong transform) would break even where the band
            // is wide.
            let (t, u, v) = report.max_errors(kernel);
            assert!(
                t <= 1e-4 && u <= 1e-2 && v <= 1e-2,
                "{kernel:?}: {t:e} {u:e} {v:e}"
            );
        }
        // Not vacuous: every class cast its rays, and many hit (the camera
        // views see mostly the gaps of this sparse scene). And the
        // watertight kernel never slipped through an edge or vertex.
        for class in RayClass::ALL {
            let row = report.row(class, Kernel::Watertight).unwrap();
            assert_eq!(row.raypick_leaks, 0, "{class:?}: {row:?}");
            assert!(row.rays >= 1400, "{class:?}: {} rays", row.rays);
            assert!(row.agree_hits >= 50, "{class:?}: {row:?}");
        }
    }
}

#[test]
fn crosscheck_far_from_the_origin_still_has_no_disagreements() {
    // The same scene around (600, −300, 200): D/s ≤ 1e3 for every instance.
    // Embree's f32 inverse drifts here, so only the absence of
    // non-tie disagreements is asserted; the errors are printed.
    let scene = procedural_scene(3, Vec3::new(600.0, -300.0, 200.0));
    let report = crosscheck(&scene, 1000, 3);
    eprintln!("{report}");
    assert!(report.passed(), "{report}");
}

#[test]
fn crosscheck_reports_a_scene_that_differs_from_embrees() {
    // The check can fail: Embree built before one sphere moved by a tenth of
    // its radius, which changes the answers of the rays that hit it.
    let mut scene = Scene::new();
    let m = scene.add_model(Model::new(icosphere(3, 1.0, Vec3::ZERO)));
    let a = scene.add_instance(m, Affine3A::IDENTITY).unwrap();
    scene
        .add_instance(m, Affine3A::from_translation(Vec3::new(3.0, 0.0, 0.0)))
        .unwrap();
    let embree = EmbreeScene::from_scene(&scene);
    assert!(crosscheck_with(&scene, &embree, 300, 3).passed());
    scene
        .set_transform(a, Affine3A::from_translation(Vec3::new(0.1, 0.0, 0.0)))
        .unwrap();
    let report = crosscheck_with(&scene, &embree, 300, 3);
    assert!(!report.passed());
    let listed = &report.rows[0].disagreements;
    assert!(listed
        .iter()
        .all(|d| d.raypick.is_some() || d.embree.is_some()));
    let text = report.to_string();
    assert!(text.contains("DISAGREE"), "{text}");
}

#[test]
fn crosscheck_reports_hits_that_agree_only_roughly_as_imprecise() {
    // The same triangles but shifted by 2e-3 (1/75 of an edge): t and u, v
    // move far beyond any rounding band, and the check must say so.
    let sphere = |x: f32| {
        let mut scene = Scene::new();
        let m = scene.add_model(Model::new(icosphere(3, 1.0, Vec3::ZERO)));
        scene
            .add_instance(m, Affine3A::from_translation(Vec3::new(x, 0.0, 0.0)))
            .unwrap();
        scene
    };
    let embree = EmbreeScene::from_scene(&sphere(2e-3));
    let report = crosscheck_with(&sphere(0.0), &embree, 300, 4);
    let camera = report.row(RayClass::Camera, Kernel::Watertight).unwrap();
    assert!(camera.imprecise.len() > camera.agree_hits / 2, "{report}");
    assert!(!report.passed());
}

#[test]
fn on_a_closed_sphere_watertight_never_leaks_and_mt_does() {
    // Oracle for a leak: the f64 brute force confirms the surface that the
    // other side hit. Watertight must never pass through a shared edge or
    // vertex; Möller–Trumbore does, which shows the count works.
    let mut scene = Scene::new();
    let m = scene.add_model(Model::new(icosphere(3, 1.0, Vec3::ZERO)));
    scene.add_instance(m, Affine3A::IDENTITY).unwrap();
    let report = crosscheck(&scene, 2000, 9);
    eprintln!("{report}");
    assert!(report.passed(), "{report}");
    let mut mt_leaks = 0;
    for class in [RayClass::Edge, RayClass::Vertex] {
        let wt = report.row(class, Kernel::Watertight).unwrap();
        assert_eq!(wt.raypick_leaks, 0, "{wt:?}");
        assert!(wt.agree_hits > wt.rays / 2, "{wt:?}");
        mt_leaks += report
            .row(class, Kernel::MollerTrumbore)
            .unwrap()
            .raypick_leaks;
    }
    assert!(mt_leaks > 0);
}

#[test]
fn crosscheck_on_the_built_in_teapots_has_no_disagreements() {
    let report = crosscheck(&raypick::default_scene(), 1500, 21);
    eprintln!("{report}");
    assert!(report.passed(), "{report}");
}

/// Real models (read from ../shared/models; skipped with a notice where the
/// folder is absent, as in a user's fresh clone).
#[test]
fn crosscheck_on_the_shared_real_models_has_no_disagreements() {
    for file in [
        "obj/stanford_bunny/stanford-bunny.obj",
        "obj/spot/spot_triangulated.obj",
        "obj/cornell_box/CornellBox-Original.obj",
        "gltf/NegativeScaleTest/NegativeScaleTest.glb",
        "gltf/OrientationTest/OrientationTest.glb",
        "gltf/CesiumMilkTruck/CesiumMilkTruck.glb",
        "gltf/SimpleInstancing/SimpleInstancing.glb",
        "gltf/WaterBottle/WaterBottle.gltf",
    ] {
        let Some(loaded) = raypick_eval::models::load_model(file) else {
            return;
        };
        let report = crosscheck(&loaded.scene, 600, 33);
        eprintln!("{file}\n{report}");
        assert!(report.passed(), "{file}\n{report}");
    }
}

#[test]
fn the_flat_layout_answers_as_the_instanced_one() {
    // The flat layout (world-space triangles, no instance level) is the
    // bench's reference for one-instance scenes: it must give the same
    // instance, triangle and face as the instanced layout, with t, u, v and
    // the normal equal up to Embree's f32 transforms. Oracle: the instanced
    // layout, itself checked against the f64 oracle above.
    let scene = procedural_scene(7, Vec3::ZERO);
    let instanced = EmbreeScene::try_new(&scene, EmbreeQuality::Medium).unwrap();
    let flat =
        EmbreeScene::try_new_with(&scene, EmbreeQuality::Medium, EmbreeLayout::Flat).unwrap();
    let mut rng = Rng(8);
    let (mut same, mut hits) = (0, 0);
    for ray in aimed_rays(&scene, &mut rng, 2000) {
        let (a, b) = (
            instanced.cast_ray(&ray, 0.0, f32::INFINITY),
            flat.cast_ray(&ray, 0.0, f32::INFINITY),
        );
        assert_eq!(a.is_some(), b.is_some(), "{ray:?}: {a:?} vs {b:?}");
        let (Some(a), Some(b)) = (a, b) else { continue };
        hits += 1;
        if (a.instance, a.triangle) != (b.instance, b.triangle) {
            assert!((a.t - b.t).abs() <= 1e-4 * a.t.max(1.0), "{a:?} vs {b:?}");
            continue; // a tie between duplicated spheres or at an edge
        }
        same += 1;
        assert_eq!(a.front_face, b.front_face, "{ray:?}");
        assert!((a.t - b.t).abs() <= 1e-4 * a.t.max(1.0), "{a:?} vs {b:?}");
        assert!(
            a.geometric_normal.dot(b.geometric_normal) > 0.9999,
            "{a:?} vs {b:?}"
        );
    }
    assert!(hits > 1500 && same * 10 > hits * 9, "{same} of {hits}");
}
