//! The AVX2 instance of every query gives the baseline instance's answers
//! bit for bit (the baseline is the oracle: it is the one tested against the
//! f64 brute force elsewhere), query by query, on varied scenes and rays:
//! hits, misses, rays at shared edges and vertices, axis-aligned and
//! grazing rays, limited ranges, both kernels and both face settings.

use glam::{Affine3A, Vec3};
use raypick_eval::rng::Rng;

use super::all::CastRayAll;
use super::any::Intersects;
use super::closest::Closest;
use super::{Backfaces, Kernel, Ray, RayCastSettings, Scoped};
use crate::isa::{cpu_has_avx2, run_avx2, Baseline, PerIsa};
use crate::shapes::teapot_mesh;
use crate::{Mesh, Model, Scene};

/// A query's answer in both instruction sets, compared through `Debug`
/// (which prints every `f32` exactly, `-0.0` and NaN included).
fn both<F: PerIsa + Copy>(query: F) -> (String, String)
where
    F::Output: std::fmt::Debug,
{
    let baseline = format!("{:?}", query.run::<Baseline>());
    // SAFETY: the caller checked `cpu_has_avx2`.
    let avx2 = format!("{:?}", unsafe { run_avx2(query) });
    (baseline, avx2)
}

/// A flat grid of `n × n` squares (two triangles each) in the xz-plane:
/// shared edges and vertices everywhere, and a plane to graze.
fn grid(n: u32) -> Mesh {
    let mut positions = Vec::new();
    for z in 0..=n {
        for x in 0..=n {
            positions.push(Vec3::new(x as f32, 0.0, z as f32) / n as f32 - 0.5);
        }
    }
    let mut triangles = Vec::new();
    let at = |x: u32, z: u32| z * (n + 1) + x;
    for z in 0..n {
        for x in 0..n {
            triangles.push([at(x, z), at(x + 1, z), at(x + 1, z + 1)]);
            triangles.push([at(x, z), at(x + 1, z + 1), at(x, z + 1)]);
        }
    }
    Mesh::new(positions, triangles).expect("a valid grid")
}

/// The scenes: one teapot; a grid; 60 instances of a small teapot (turned,
/// scaled, some mirrored) and of the grid; the same far from the origin.
fn scenes() -> Vec<Scene> {
    let mut rng = Rng::new(5);
    let mut one = Scene::new();
    let teapot = one.add_model(Model::new(teapot_mesh(10)));
    one.add_instance(teapot, Affine3A::IDENTITY).unwrap();
    let mut flat = Scene::new();
    let g = flat.add_model(Model::new(grid(30)));
    flat.add_instance(g, Affine3A::IDENTITY).unwrap();
    let many = |offset: Vec3, rng: &mut Rng| {
        let mut scene = Scene::new();
        let models = [
            scene.add_model(Model::new(teapot_mesh(3))),
            scene.add_model(Model::new(grid(6))),
        ];
        for i in 0..60 {
            let scale = Vec3::splat(0.5 + rng.f32()) * if i % 7 == 0 { -1.0 } else { 1.0 };
            let at = offset + (rng.vec3(0.0, 1.0) * 8.0 - 4.0);
            let xf = Affine3A::from_scale_rotation_translation(scale, rng.quat(), at);
            scene.add_instance(models[i % 2], xf).unwrap();
        }
        scene
    };
    let near = many(Vec3::ZERO, &mut rng);
    let far = many(Vec3::splat(1e5), &mut rng);
    vec![one, flat, near, far]
}

/// Rays for `scene`: aimed at points, edges and vertices of its triangles
/// (hits and shared edges), random directions from around and inside its
/// bounds (mostly misses), axis-aligned, and grazing its instances' planes.
fn rays(scene: &Scene, rng: &mut Rng, n: usize) -> Vec<Ray> {
    let bounds = scene.world_bounds();
    let (center, size) = (bounds.center(), bounds.max - bounds.min);
    let instances: Vec<_> = scene.instances().collect();
    (0..n)
        .map(|i| {
            let (_, inst) = instances[rng.below(instances.len())];
            let mesh = scene.model(inst.model).unwrap().mesh();
            let [a, b, c] = mesh.triangle_positions(rng.below(mesh.triangles().len()));
            let (u, v) = match i % 4 {
                0 => (rng.f32() * 0.5, rng.f32() * 0.5),
                1 => (rng.f32(), 0.0),
                2 => (0.0, 0.0),
                _ => (0.5, 0.5),
            };
            let target = inst
                .world_from_local
                .transform_point3(a + (b - a) * u + (c - a) * v);
            let around = center + size * (rng.vec3(0.0, 1.0) * 3.0 - 1.5);
            match i % 6 {
                // Axis-aligned, through the target.
                4 => {
                    let mut d = Vec3::ZERO;
                    d[i % 3] = if rng.f32() < 0.5 { -1.0 } else { 1.0 };
                    Ray::new(target - d * size.max_element(), d)
                }
                // Grazing: along the triangle's plane, into the target.
                5 => {
                    let (a, b) = (
                        inst.world_from_local.transform_point3(a),
                        inst.world_from_local.transform_point3(b),
                    );
                    Ray::new(target + (a - b) * 3.0, b - a)
                }
                // From inside or around the bounds, any direction.
                3 => Ray::new(around, rng.unit_vec3()),
                _ => Ray::new(around, target - around),
            }
        })
        .collect()
}

#[test]
fn avx2_queries_give_the_baseline_answers_bit_for_bit() {
    if !cpu_has_avx2() {
        return; // Such a CPU never runs the AVX2 instance.
    }
    let mut rng = Rng::new(17);
    let (mut hits, mut misses, mut all_hits) = (0, 0, 0);
    for (s, scene) in scenes().iter().enumerate() {
        for (r, ray) in rays(scene, &mut rng, 3_000).iter().enumerate() {
            let kernel = [Kernel::Watertight, Kernel::MollerTrumbore][r % 2];
            let backfaces = [Backfaces::Include, Backfaces::Cull][r / 2 % 2];
            let (t_min, t_max) = match r % 5 {
                0 => (0.3, 2.0),
                _ => (0.0, f32::INFINITY),
            };
            let settings = RayCastSettings::default()
                .with_kernel(kernel)
                .with_backfaces(backfaces)
                .with_t_min(t_min)
                .with_t_max(t_max);
            let (ray, settings) = (ray, &settings);
            let why = format!("scene {s} ray {r}: {ray:?} {settings:?}");
            let (a, b) = both(Closest::<true> {
                scene,
                ray,
                settings,
            });
            assert_eq!(a, b, "cast_ray, {why}");
            if a == "None" {
                misses += 1;
            } else {
                hits += 1;
            }
            let (a, b) = both(Closest::<false> {
                scene,
                ray,
                settings,
            });
            assert_eq!(a, b, "cast_ray_bare, {why}");
            let (a, b) = both(Intersects {
                scene,
                ray,
                settings,
            });
            assert_eq!(a, b, "intersects, {why}");
            if r % 10 == 0 {
                let (a, b) = both(CastRayAll {
                    scene,
                    ray,
                    settings,
                });
                assert_eq!(a, b, "cast_ray_all, {why}");
                all_hits += a.matches("local_point").count();
            }
        }
    }
    assert!(
        hits > 4_000 && misses > 2_000 && all_hits > 1_000,
        "{hits} hits, {misses} misses, {all_hits} in all-hits"
    );
}
