//! View-space brute force against the engine's pick, on the same rays in the
//! same run, for one teapot of about 10^3, 10^4 and 10^5 triangles (the
//! `raypick bench` workload). `cargo bench --bench view_space -- --quick`
//! runs in under a minute.

use std::hint::black_box;
use std::time::Duration;

use criterion::{criterion_group, criterion_main, BenchmarkId, Criterion};
use raypick::{Kernel, RayCastSettings};
use raypick_eval::view_space::{pick_view_space, ViewSpaceFlavour};
use raypick_eval::workload::{camera_rays, grid_scene};

fn bench(c: &mut Criterion) {
    let mut group = c.benchmark_group("view_space");
    // View space at 10^5 triangles takes about a millisecond per pick.
    group
        .sample_size(10)
        .warm_up_time(Duration::from_millis(300))
        .measurement_time(Duration::from_secs(2));
    for triangles in [1_000, 10_000, 100_000] {
        let w = grid_scene(1, triangles, 1);
        let (scene, camera) = (&w.scene, &w.camera);
        let rays = camera_rays(scene, camera, 256, 2);
        let size = scene.instanced_triangles();
        for (name, kernel) in [
            ("raypick-mt", Kernel::MollerTrumbore),
            ("raypick-watertight", Kernel::Watertight),
        ] {
            let settings = RayCastSettings::default().with_kernel(kernel);
            group.bench_with_input(BenchmarkId::new(name, size), &rays, |b, rays| {
                let mut i = 0;
                b.iter(|| {
                    i = (i + 1) % rays.len();
                    black_box(scene.cast_ray(black_box(&rays[i]), &settings))
                })
            });
        }
        for (name, flavour) in [
            ("view-naive", ViewSpaceFlavour::Naive),
            ("view-relative", ViewSpaceFlavour::CameraRelative),
        ] {
            group.bench_with_input(BenchmarkId::new(name, size), &rays, |b, rays| {
                let mut i = 0;
                b.iter(|| {
                    i = (i + 1) % rays.len();
                    black_box(pick_view_space(scene, camera, black_box(&rays[i]), flavour))
                })
            });
        }
    }
    group.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
