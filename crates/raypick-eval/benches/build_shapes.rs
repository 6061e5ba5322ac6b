//! How long `Model::new` (the default preset's BVH build) takes on the
//! shapes that used to build in quadratic time (a polygon fan, a centre
//! fan, a strip, slivers, one triangle repeated, needles), against random
//! triangles of the same count, from 10^4 to 10^6 triangles. Compare each
//! shape's time with `random` at the same count from the same run.
//!
//! The group `build_models` builds the shared real models (teapot, bunny,
//! 202k dragon; skipped with a notice where the folder is absent) with
//! raypick's `Medium` and `Fast` presets, obvhs's own `medium_build`
//! pipeline on the same triangles (PLOC on the triangles' real boxes, no
//! tie-breaking stand-ins, no 8-wide collapse or leaf packets), and, with
//! the `embree` feature, Embree's medium flat build (its own build time,
//! on as many threads as raypick's build): where a model build's time goes
//! against the references, in one run.
//!
//! `cargo bench -p raypick-eval --bench build_shapes` (set
//! `BUILD_SHAPES_MAX=100000` to stop at 10^5; `-- build_models` for the
//! real models only).

use std::time::Duration;

use criterion::{criterion_group, criterion_main, BenchmarkId, Criterion};
use glam::Vec3A;
use obvhs::{bvh2::builder::build_bvh2_from_tris, triangle::Triangle, BvhBuildParams};
use raypick::{BvhPreset, Model};
use raypick_eval::build_shapes::BuildShape;

fn build_shapes(c: &mut Criterion) {
    let max: usize = std::env::var("BUILD_SHAPES_MAX")
        .ok()
        .and_then(|s| s.parse().ok())
        .unwrap_or(1_000_000);
    let mut group = c.benchmark_group("build_shapes");
    group.sample_size(10);
    for n in [10_000, 100_000, 1_000_000]
        .into_iter()
        .filter(|&n| n <= max)
    {
        for shape in BuildShape::ALL {
            let mesh = shape.mesh(n);
            group.bench_with_input(BenchmarkId::new(shape.name(), n), &mesh, |b, mesh| {
                b.iter(|| Model::new(mesh.clone()))
            });
        }
    }
    group.finish();
}

fn build_models(c: &mut Criterion) {
    let meshes = raypick_eval::models::shared_meshes().unwrap_or_else(|e| panic!("{e}"));
    let mut group = c.benchmark_group("build_models");
    group.sample_size(10);
    for (name, mesh) in &meshes {
        let mesh = std::sync::Arc::new(mesh.clone());
        for preset in [BvhPreset::Medium, BvhPreset::Fast] {
            let id = BenchmarkId::new(format!("raypick-{preset:?}"), name);
            group.bench_function(id, |b| {
                b.iter(|| Model::with_preset(mesh.clone(), preset).build())
            });
        }
        let tris: Vec<Triangle> = (0..mesh.triangles().len())
            .map(|i| {
                let [v0, v1, v2] = mesh.triangle_positions(i).map(Vec3A::from);
                Triangle { v0, v1, v2 }
            })
            .collect();
        group.bench_function(BenchmarkId::new("obvhs-medium", name), |b| {
            b.iter(|| {
                build_bvh2_from_tris(
                    &tris,
                    BvhBuildParams::medium_build(),
                    &mut Duration::default(),
                )
            })
        });
        #[cfg(feature = "embree")]
        {
            use raypick_eval::embree::{EmbreeLayout, EmbreeQuality, EmbreeScene};
            let scene = raypick_eval::workload::model_scene(mesh.clone(), BvhPreset::Fastest).scene;
            // Embree's own build time, as raypick's and obvhs's: its device
            // creation and buffer copies are left out; on as many threads as
            // raypick's build.
            let threads = raypick_eval::preset_bench::build_threads();
            group.bench_function(BenchmarkId::new("embree-medium", name), |b| {
                b.iter_custom(|iterations| {
                    (0..iterations)
                        .map(|_| {
                            let embree = EmbreeScene::try_new_on_threads(
                                &scene,
                                EmbreeQuality::Medium,
                                EmbreeLayout::Flat,
                                threads,
                            )
                            .expect("Embree builds");
                            let t = embree.build_time();
                            t.models + t.top
                        })
                        .sum()
                })
            });
        }
    }
    group.finish();
}

criterion_group!(benches, build_shapes, build_models);
criterion_main!(benches);
