//! Query settings against analytic answers and the f64 brute force:
//! `t_min` / `t_max` (inclusive ends; a hit at t = 5e-5 with `t_min` = 0 is
//! found: obvhs's CwBvh culled nodes with a fixed 1e-4),
//! masks, instance filters on all three queries, all-hits order and count,
//! and invalid input (NaN, infinite or zero rays; NaN or inverted t ranges):
//! no hit and no panic.

use glam::{Affine3A, Vec3};
use raypick::{BvhPreset, InstanceId, Kernel, Mesh, Model, Ray, RayCastSettings, Scene, Scoped};
use raypick_eval::meshes::{icosphere, soup};
use raypick_eval::oracle::WorldTriangles;
use raypick_eval::rng::Rng;

const KERNELS: [Kernel; 2] = [Kernel::MollerTrumbore, Kernel::Watertight];

/// One large triangle in the plane z = 0, (0,0), (4,0), (0,4), front +z.
fn floor_scene(preset: BvhPreset, world_from_local: Affine3A) -> Scene {
    let mesh = Mesh::new(
        vec![
            Vec3::ZERO,
            Vec3::new(4.0, 0.0, 0.0),
            Vec3::new(0.0, 4.0, 0.0),
        ],
        vec![[0, 1, 2]],
    )
    .expect("triangle");
    let mut scene = Scene::new();
    let m = scene.add_model(Model::with_preset(mesh, preset));
    scene.add_instance(m, world_from_local).expect("invertible");
    scene
}

#[test]
fn a_hit_at_t_5e_5_is_found_with_t_min_zero() {
    // Oracle: the plane z = 0 is 5e-5 below the origin, so t = 5e-5 (and
    // 5e-2 for a direction of length 1e-3: t is in units of the direction).
    for preset in BvhPreset::ALL {
        for kernel in KERNELS {
            for (xf, plane_z, origin, direction) in [
                (Affine3A::IDENTITY, 0.0, Vec3::new(0.5, 0.5, 5e-5), -Vec3::Z),
                (
                    Affine3A::IDENTITY,
                    0.0,
                    Vec3::new(0.5, 0.5, 5e-5),
                    -Vec3::Z * 1e-3,
                ),
                // Scaled down by 1e-3 and moved: the world plane is z = 7.
                (
                    Affine3A::from_scale_rotation_translation(
                        Vec3::splat(1e-3),
                        glam::Quat::IDENTITY,
                        Vec3::new(0.0, 0.0, 7.0),
                    ),
                    7.0,
                    Vec3::new(5e-4, 5e-4, 7.0 + 5e-5),
                    -Vec3::Z,
                ),
            ] {
                // From the f32 inputs in f64 (7 + 5e-5 rounds to 7.0000500679).
                let t = ((origin.z as f64 - plane_z) / -direction.z as f64) as f32;
                let scene = floor_scene(preset, xf);
                let settings = RayCastSettings::default().with_kernel(kernel);
                let hit = scene
                    .cast_ray(&Ray::new(origin, direction), &settings)
                    .unwrap_or_else(|| panic!("{preset:?} {kernel:?}: missed the hit at t = {t}"));
                assert!(
                    ((hit.t - t) / t).abs() < 1e-3,
                    "{preset:?} {kernel:?}: t {} vs {t}",
                    hit.t
                );
                assert!(scene.intersects(&Ray::new(origin, direction), &settings));
            }
        }
    }
}

#[test]
fn t_range_ends_are_inclusive_and_a_hit_just_beyond_is_not_found() {
    // Oracle: origin 1 above the plane along −z: t = 1 exactly, and the
    // kernels compute it exactly for these exactly representable inputs.
    let ray = Ray::new(Vec3::new(0.25, 0.5, 1.0), -Vec3::Z);
    let before = 1.0f32.next_down();
    let after = 1.0f32.next_up();
    for preset in BvhPreset::ALL {
        let scene = floor_scene(preset, Affine3A::IDENTITY);
        for kernel in KERNELS {
            let s = RayCastSettings::default().with_kernel(kernel);
            assert_eq!(
                scene.cast_ray(&ray, &s).map(|h| h.t),
                Some(1.0),
                "{preset:?} {kernel:?}"
            );
            for (settings, found) in [
                (s.with_t_max(1.0), true),
                (s.with_t_min(1.0), true),
                (s.with_t_min(1.0).with_t_max(1.0), true),
                (s.with_t_max(before), false),
                (s.with_t_max(1.0 - 1e-6), false),
                (s.with_t_min(after), false),
                (s.with_t_min(0.5).with_t_max(0.99), false),
                (s.with_t_min(-5.0), true),
            ] {
                let what = format!(
                    "{preset:?} {kernel:?} t ∈ [{}, {}]",
                    settings.t_min, settings.t_max
                );
                assert_eq!(
                    scene.cast_ray(&ray, &settings).is_some(),
                    found,
                    "cast_ray {what}"
                );
                assert_eq!(
                    scene.intersects(&ray, &settings),
                    found,
                    "intersects {what}"
                );
                assert_eq!(
                    scene.cast_ray_all(&ray, &settings).len(),
                    found as usize,
                    "cast_ray_all {what}"
                );
            }
        }
    }
}

/// Several overlapping instances (closed spheres and soups) with random
/// masks, so that rays pass through many surfaces.
fn layered_scene(rng: &mut Rng) -> Scene {
    let mut scene = Scene::new();
    let sphere = scene.add_model(Model::new(icosphere(2, 1.0, Vec3::ZERO)));
    let junk = scene.add_model(Model::new(soup(rng, 80)));
    for i in 0..14 {
        let model = if i % 3 == 0 { junk } else { sphere };
        let mask = 1u32 << rng.below(4);
        scene
            .add_instance_with(model, rng.transform(1.5), mask, raypick::Source::Code)
            .expect("invertible");
    }
    scene
}

fn random_ray(rng: &mut Rng) -> Ray {
    let origin = rng.unit_vec3() * 8.0;
    let target = rng.vec3(-1.5, 1.5);
    Ray::new(origin, (target - origin) * rng.range(0.2, 3.0))
}

/// An instance filter, as `Scoped::with_filter` takes.
type Filter = fn(InstanceId) -> bool;

#[test]
fn masks_filters_and_all_hits_agree_with_the_brute_force() {
    let mut rng = Rng(21);
    let filters: [(&str, Filter); 3] = [
        ("all", |_| true),
        ("not multiples of 3", |id| id.0 % 3 != 0),
        ("none", |_| false),
    ];
    let (mut multi, mut masked_out) = (0, 0);
    for _ in 0..6 {
        let scene = layered_scene(&mut rng);
        let oracle = WorldTriangles::new(&scene);
        for _ in 0..120 {
            let ray = random_ray(&mut rng);
            let mask = [u32::MAX, 0b0001, 0b0110, 0b1000, 0][rng.below(5)];
            for kernel in KERNELS {
                let settings = RayCastSettings::default()
                    .with_kernel(kernel)
                    .with_mask(mask);
                for (name, filter) in filters {
                    let expected = oracle.all(&ray, &settings, filter);
                    let unfiltered = settings;
                    let settings = settings.with_filter(&filter);
                    let what = || format!("{kernel:?} mask {mask:#b} filter {name} {ray:?}");
                    let hit = scene.cast_ray(&ray, &settings);
                    oracle
                        .check_closest(&ray, hit.as_ref(), &expected)
                        .unwrap_or_else(|e| panic!("cast_ray {}: {e}", what()));
                    // The bare query takes the same filter.
                    assert_eq!(
                        scene.cast_ray_bare(&ray, &settings),
                        hit.map(|h| h.ray_hit),
                        "cast_ray_bare {}",
                        what()
                    );
                    let all = scene.cast_ray_all(&ray, &settings);
                    oracle
                        .check_all(&ray, &all, &expected)
                        .unwrap_or_else(|e| panic!("cast_ray_all {}: {e}", what()));
                    for h in &all {
                        assert!(filter(h.instance), "filtered-out instance hit: {}", what());
                        let inst = scene.instance(h.instance).expect("live");
                        assert!(inst.mask & mask != 0, "masked-out instance hit: {}", what());
                    }
                    assert_eq!(
                        scene.intersects(&ray, &settings),
                        hit.is_some(),
                        "intersects {}",
                        what()
                    );
                    if name == "all" {
                        // The unfiltered queries are the filtered ones with
                        // every instance accepted.
                        assert_eq!(scene.cast_ray(&ray, &unfiltered), hit);
                        assert_eq!(scene.cast_ray_all(&ray, &unfiltered), all);
                        assert_eq!(scene.intersects(&ray, &unfiltered), hit.is_some());
                        multi += (all.len() >= 4) as usize;
                        let everything = oracle.all(&ray, &settings.with_mask(u32::MAX), filter);
                        masked_out += (everything.len() > expected.len()) as usize;
                    }
                }
            }
        }
    }
    eprintln!("{multi} rays with ≥ 4 hits, {masked_out} rays where the mask removed hits");
    assert!(multi > 100 && masked_out > 100, "{multi} {masked_out}");
}

#[test]
fn set_mask_takes_effect_on_the_next_query() {
    let scene_ray = Ray::new(Vec3::new(0.5, 0.5, 3.0), -Vec3::Z);
    let mut scene = floor_scene(BvhPreset::default(), Affine3A::IDENTITY);
    let id = InstanceId(0);
    let s = RayCastSettings::default().with_mask(0b10);
    assert!(scene.cast_ray(&scene_ray, &s).is_some());
    scene.set_mask(id, 0b01).expect("live");
    assert!(scene.cast_ray(&scene_ray, &s).is_none());
    assert!(!scene.intersects(&scene_ray, &s));
    assert!(scene.cast_ray(&scene_ray, &s.with_mask(0b11)).is_some());
}

#[test]
fn invalid_rays_and_t_ranges_give_no_hit_and_no_panic() {
    let mut rng = Rng(4);
    let scene = layered_scene(&mut rng);
    let good = Ray::new(Vec3::new(0.0, 0.0, 8.0), -Vec3::Z);
    let s = RayCastSettings::default();
    assert!(
        scene.cast_ray(&good, &s).is_some(),
        "the valid ray hits, so misses below mean something"
    );
    let (nan, inf) = (f32::NAN, f32::INFINITY);
    let rays = [
        Ray::new(Vec3::new(nan, 0.0, 8.0), -Vec3::Z),
        Ray::new(Vec3::new(0.0, 0.0, 8.0), Vec3::new(0.0, nan, -1.0)),
        Ray::new(Vec3::new(0.0, 0.0, inf), -Vec3::Z),
        Ray::new(Vec3::new(0.0, 0.0, 8.0), Vec3::new(0.0, 0.0, -inf)),
        Ray::new(Vec3::new(0.0, 0.0, 8.0), Vec3::ZERO),
        Ray::new(Vec3::new(0.0, 0.0, 8.0), Vec3::new(0.0, -0.0, 0.0)),
        Ray::new(Vec3::splat(nan), Vec3::splat(nan)),
    ];
    let settings = [
        s,
        s.with_t_min(nan),
        s.with_t_max(nan),
        s.with_t_min(5.0).with_t_max(1.0),
        s.with_t_min(inf),
        s.with_t_max(-inf),
    ];
    for kernel in KERNELS {
        for (i, settings) in settings.iter().enumerate() {
            let settings = settings.with_kernel(kernel);
            for ray in rays.iter().chain(if i > 0 { Some(&good) } else { None }) {
                let what = format!(
                    "{kernel:?} {ray:?} t ∈ [{}, {}]",
                    settings.t_min, settings.t_max
                );
                assert!(scene.cast_ray(ray, &settings).is_none(), "cast_ray {what}");
                assert!(!scene.intersects(ray, &settings), "intersects {what}");
                assert!(
                    scene.cast_ray_all(ray, &settings).is_empty(),
                    "cast_ray_all {what}"
                );
                let filtered = settings.with_filter(&|_| true);
                assert!(scene.cast_ray(ray, &filtered).is_none(), "{what}");
                assert!(scene.cast_ray_bare(ray, &filtered).is_none(), "{what}");
                assert!(!scene.intersects(ray, &filtered), "{what}");
                assert!(scene.cast_ray_all(ray, &filtered).is_empty(), "{what}");
            }
        }
    }
    // An empty scene answers too.
    let empty = Scene::new();
    assert!(empty.cast_ray(&good, &s).is_none() && !empty.intersects(&good, &s));
    assert!(empty.cast_ray_all(&good, &s).is_empty());
}

/// `cast_rays` (rayon with the `parallel` feature) answers each ray exactly
/// as `cast_ray` does, in order.
#[test]
fn batch_queries_equal_single_queries_in_order() {
    let scene = raypick::default_scene();
    let camera = raypick::Camera::look_at(
        glam::Vec3::new(0.0, 3.0, 14.0),
        glam::Vec3::new(0.0, 0.7, 0.0),
        glam::Vec3::Y,
        raypick::Projection::Perspective { fov_y: 0.8 },
    )
    .unwrap();
    let rays: Vec<Ray> = (0..2000)
        .map(|i| {
            camera.ray_through_pixel(
                (i % 50) as f32 * 16.0 + 0.5,
                (i / 50) as f32 * 15.0 + 0.5,
                800,
                600,
            )
        })
        .collect();
    let settings = RayCastSettings::default();
    let batch = scene.cast_rays(&rays, &settings);
    assert_eq!(batch.len(), rays.len());
    let mut hits = 0;
    for (ray, got) in rays.iter().zip(&batch) {
        assert_eq!(*got, scene.cast_ray(ray, &settings));
        hits += got.is_some() as usize;
    }
    assert!(hits > 50, "{hits}");
}
