//! BVH2 against CWBVH for single rays (issue: pick the faster for single
//! rays as the default). Same mesh (a 100k-triangle teapot), same rays, same
//! watertight kernel in every closure; only the tree and its traversal
//! differ:
//! - `raypick`: `Scene::cast_ray` on the one instance (obvhs's BVH2
//!   collapsed to our 8-wide tree, our conservative nearest-first traversal
//!   and 4-wide kernel, plus the instance overhead and the full `Hit`);
//! - `obvhs-bvh2`: obvhs's own `Bvh2::ray_traverse`;
//! - `obvhs-cwbvh`: obvhs's 8-wide compressed `CwBvh::ray_traverse`.
//!
//! obvhs's traversals are not conservative and CWBVH ignores `t_min` below
//! 1e-4 (ARCHITECTURE.md): this measures what their speed would buy.

use std::time::Duration;

use criterion::{criterion_group, criterion_main, Criterion};
use glam::Vec3A;
use obvhs::{
    bvh2::builder::build_bvh2_from_tris, cwbvh::builder::build_cwbvh_from_tris, ray::RayHit,
    triangle::Triangle, BvhBuildParams,
};
use raypick::kernel::{watertight, ShearedRay};
use raypick::RayCastSettings;
use raypick_eval::workload::{camera_rays, grid_scene};

fn layouts(c: &mut Criterion) {
    let w = grid_scene(1, 100_000, 1);
    let rays = camera_rays(&w.scene, &w.camera, 4096, 2);
    let mesh = w.scene.models()[0].mesh().clone();
    let inst = w
        .scene
        .instances()
        .next()
        .expect("one instance")
        .1
        .world_from_local;
    // obvhs works in model space: move the rays there once, outside the timing.
    let inv = inst.inverse();
    let local: Vec<(Vec3A, Vec3A)> = rays
        .iter()
        .map(|r| {
            (
                inv.transform_point3(r.origin).into(),
                inv.transform_vector3(r.direction).into(),
            )
        })
        .collect();
    let tris: Vec<Triangle> = (0..mesh.triangles().len())
        .map(|i| {
            let [v0, v1, v2] = mesh.triangle_positions(i).map(Vec3A::from);
            Triangle { v0, v1, v2 }
        })
        .collect();
    let params = BvhBuildParams::medium_build();
    let bvh2 = build_bvh2_from_tris(&tris, params, &mut Duration::default());
    let cwbvh = build_cwbvh_from_tris(&tris, params, &mut Duration::default());
    let kernel = |sr: &ShearedRay, tri: &Triangle, t_max: f32| {
        watertight(sr, [tri.v0, tri.v1, tri.v2], 0.0, t_max).map_or(f32::INFINITY, |h| h.t)
    };
    let mut group = c.benchmark_group("bvh_layout");
    let settings = RayCastSettings::default();
    let mut i = 0;
    group.bench_function("raypick", |b| {
        b.iter(|| {
            i = (i + 1) % rays.len();
            w.scene.cast_ray(&rays[i], &settings)
        })
    });
    // The same pick through either obvhs tree (both have `ray_traverse` and
    // `primitive_indices`, but no trait in common).
    macro_rules! obvhs_pick {
        ($name:literal, $tree:expr) => {
            group.bench_function($name, |b| {
                b.iter(|| {
                    i = (i + 1) % local.len();
                    let (o, d) = local[i];
                    let sr = ShearedRay::new(o, d);
                    let mut hit = RayHit::none();
                    $tree.ray_traverse(obvhs::ray::Ray::new_inf(o, d), &mut hit, |ray, id| {
                        kernel(&sr, &tris[$tree.primitive_indices[id] as usize], ray.tmax)
                    })
                })
            });
        };
    }
    obvhs_pick!("obvhs-bvh2", bvh2);
    obvhs_pick!("obvhs-cwbvh", cwbvh);
    group.finish();
}

criterion_group!(benches, layouts);
criterion_main!(benches);
