//! Orthographic, axis-aligned rays: what an editor's top, front and side
//! views cast. An orthographic camera (`Camera::look_at` with
//! `Projection::Orthographic`) straight down each axis (±x, ±y, ±z) over a
//! UV sphere of 101,760 triangles, from distances 3, 10, 100, 1e3 and 1e4.
//!
//! A trap found in obvhs 0.4: its own slab test clamps `1/0` to 2^23 and culled
//! nodes wrongly when the ray origin lay within about `t·2^-23` of a node
//! face: 1.14 % of such picks were wrong at distance 1000. Our traversal
//! (crates/raypick/src/bvh/slab.rs) takes IEEE reciprocals and ignores the `0·∞` NaN lane; this
//! test checks it. Node faces lie at vertex coordinates, so besides a grid of
//! camera pixels it casts rays through exact vertex coordinates (the origin
//! exactly on node faces, the NaN case).
//!
//! Oracle: the f64 brute force over every triangle (`WorldTriangles`, with
//! its exact f64 line/box reject per triangle, still no hierarchy). Every
//! pick agrees with it (`check_closest`, ties as in tests/oracle.rs) for
//! every BVH preset and both kernels; and, the sphere being closed, the
//! watertight kernel must hit every ray that passes within 0.9 radius of the
//! centre (no tie excuse).

use glam::Vec3;
use raypick::{BvhPreset, Camera, Kernel, Model, Projection, Ray, RayCastSettings, Scene};
use raypick_eval::meshes::uv_sphere;
use raypick_eval::oracle::WorldTriangles;
use raypick_eval::rng::Rng;

const RADIUS: f32 = 1.0;

/// The six view axes (direction from the target to the eye) and an up
/// vector not parallel to each.
const VIEWS: [(Vec3, Vec3); 6] = [
    (Vec3::X, Vec3::Z),
    (Vec3::NEG_X, Vec3::Z),
    (Vec3::Y, Vec3::Z),
    (Vec3::NEG_Y, Vec3::Z),
    (Vec3::Z, Vec3::Y),
    (Vec3::NEG_Z, Vec3::Y),
];

#[test]
fn orthographic_axis_views_pick_what_the_brute_force_picks() {
    let center = Vec3::new(0.25, -0.5, 0.125);
    let mesh = uv_sphere(320, 160, RADIUS, center);
    assert!(
        mesh.triangles().len() >= 100_000,
        "{}",
        mesh.triangles().len()
    );
    let scenes: Vec<(BvhPreset, Scene)> = BvhPreset::ALL
        .iter()
        .map(|&preset| {
            let mut scene = Scene::new();
            let m = scene.add_model(Model::with_preset(mesh.clone(), preset));
            scene
                .add_instance(m, glam::Affine3A::IDENTITY)
                .expect("identity");
            (preset, scene)
        })
        .collect();
    let oracle = WorldTriangles::new(&scenes[0].1);
    let mut rng = Rng(5);
    let (size, grid) = (64u32, 14u32);
    let (mut rays_cast, mut hits) = (0, 0);
    for (axis, up) in VIEWS {
        for distance in [3.0f32, 10.0, 100.0, 1e3, 1e4] {
            let eye = center + axis * distance;
            let camera = Camera::look_at(
                eye,
                center,
                up,
                Projection::Orthographic {
                    height: 2.2 * RADIUS,
                },
            )
            .expect("camera");
            let mut rays: Vec<Ray> = Vec::new();
            for i in 0..grid {
                for j in 0..grid {
                    let x = (i as f32 + rng.f32()) * size as f32 / grid as f32;
                    let y = (j as f32 + rng.f32()) * size as f32 / grid as f32;
                    rays.push(camera.ray_through_pixel(x, y, size, size));
                }
            }
            // Through exact vertex coordinates: the origin on node faces.
            for _ in 0..80 {
                let p = mesh.positions()[rng.below(mesh.positions().len())];
                let k = axis.abs().max_position();
                let mut origin = p;
                origin[k] = eye[k];
                rays.push(Ray::new(origin, -axis));
            }
            for ray in &rays {
                // The camera's rays are exactly axis-aligned, as the views need.
                let zeros = ray
                    .direction
                    .to_array()
                    .iter()
                    .filter(|c| **c == 0.0)
                    .count();
                assert_eq!(zeros, 2, "{ray:?}");
                let expected = oracle.all(ray, &RayCastSettings::default(), |_| true);
                let lateral = (ray.origin - center).reject_from(axis).length();
                let must_hit = lateral <= 0.9 * RADIUS;
                rays_cast += 1;
                hits += !expected.is_empty() as usize;
                for (preset, scene) in &scenes {
                    for kernel in [Kernel::MollerTrumbore, Kernel::Watertight] {
                        let settings = RayCastSettings::default().with_kernel(kernel);
                        let hit = scene.cast_ray(ray, &settings);
                        oracle
                            .check_closest(ray, hit.as_ref(), &expected)
                            .unwrap_or_else(|e| {
                                panic!("{axis} at {distance:e}, {preset:?} {kernel:?} {ray:?}: {e}")
                            });
                        if kernel == Kernel::Watertight && must_hit {
                            assert!(
                                hit.is_some(),
                                "watertight missed the closed sphere: {axis} at {distance:e}, {preset:?} {ray:?}"
                            );
                        }
                    }
                }
            }
        }
    }
    eprintln!("{rays_cast} orthographic rays, {hits} hit the sphere, × 6 presets × 2 kernels");
    assert!(hits * 2 > rays_cast, "{hits} of {rays_cast}");
}
