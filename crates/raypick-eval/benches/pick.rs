//! Single-pick latency over the scene ladder (instances × triangles per
//! model). Every rung casts the same kind of camera rays; compare rungs
//! within one run (machines are shared and noisy).

use criterion::{criterion_group, criterion_main, BenchmarkId, Criterion};
use raypick::{Kernel, RayCastSettings};
use raypick_eval::workload::{camera_rays, grid_scene};

const LADDER: [(usize, usize); 8] = [
    (1, 1_000),
    (1, 100_000),
    (1, 1_000_000),
    (100, 1_000),
    (100, 10_000),
    (10_000, 1_000),
    (10_000, 10_000),
    (100_000, 1_000),
];

fn pick(c: &mut Criterion) {
    let mut group = c.benchmark_group("pick");
    group.sample_size(30);
    for (instances, triangles) in LADDER {
        let w = grid_scene(instances, triangles, 1);
        let (scene, rays) = (&w.scene, camera_rays(&w.scene, &w.camera, 4096, 2));
        for kernel in [Kernel::Watertight, Kernel::MollerTrumbore] {
            let settings = RayCastSettings::default().with_kernel(kernel);
            let id = BenchmarkId::new(format!("{kernel:?}"), format!("{instances}x{triangles}"));
            group.bench_with_input(id, &rays, |b, rays| {
                let mut i = 0;
                b.iter(|| {
                    i = (i + 1) % rays.len();
                    scene.cast_ray(&rays[i], &settings)
                })
            });
        }
        // The same pick without the surface record (`cast_ray_bare`).
        let id = BenchmarkId::new("Bare", format!("{instances}x{triangles}"));
        group.bench_with_input(id, &rays, |b, rays| {
            let mut i = 0;
            let settings = RayCastSettings::default();
            b.iter(|| {
                i = (i + 1) % rays.len();
                scene.cast_ray_bare(&rays[i], &settings)
            })
        });
    }
    group.finish();
}

criterion_group!(benches, pick);
criterion_main!(benches);
