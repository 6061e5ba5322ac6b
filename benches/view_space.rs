//! View-space brute force against the engine's pick, on the same rays, for
//! meshes of about 10^3, 10^4 and 10^5 triangles (one instance).
//! `cargo bench --bench view_space -- --quick` runs in well under a minute.

use std::hint::black_box;
use std::time::Duration;

use criterion::{criterion_group, criterion_main, BenchmarkId, Criterion};
use glam::{Affine3A, Quat, Vec3};
use raypick::{
    pick_view_space, Camera, Kernel, Mesh, Model, Projection, Ray, RayCastSettings, Scene,
    ViewSpaceFlavour,
};

/// A wavy height field over [-1, 1]², `2·n²` triangles.
fn grid(n: usize) -> Mesh {
    let mut positions = Vec::with_capacity((n + 1) * (n + 1));
    for j in 0..=n {
        for i in 0..=n {
            let (x, y) = (
                2.0 * i as f32 / n as f32 - 1.0,
                2.0 * j as f32 / n as f32 - 1.0,
            );
            positions.push(Vec3::new(x, y, 0.1 * (5.0 * x).sin() * (4.0 * y).cos()));
        }
    }
    let at = |i: usize, j: usize| (j * (n + 1) + i) as u32;
    let mut triangles = Vec::with_capacity(2 * n * n);
    for j in 0..n {
        for i in 0..n {
            triangles.push([at(i, j), at(i + 1, j), at(i + 1, j + 1)]);
            triangles.push([at(i, j), at(i + 1, j + 1), at(i, j + 1)]);
        }
    }
    Mesh::new(positions, triangles).expect("grid is valid")
}

fn bench(c: &mut Criterion) {
    let mut group = c.benchmark_group("pick");
    group
        .sample_size(10)
        .warm_up_time(Duration::from_millis(300))
        .measurement_time(Duration::from_secs(2));
    // n = 22, 71, 224: 968, 10,082 and 100,352 triangles.
    for n in [22, 71, 224] {
        let mut scene = Scene::new();
        let model = scene.add_model(Model::new(grid(n)));
        let transform = Affine3A::from_rotation_translation(
            Quat::from_rotation_x(0.3),
            Vec3::new(0.5, -0.2, 0.1),
        );
        scene.add_instance(model, transform).expect("valid");
        scene.commit();
        let camera = Camera::look_at(
            Vec3::new(0.4, -2.0, 2.5),
            Vec3::new(0.5, -0.2, 0.1),
            Vec3::Z,
            Projection::Perspective { fov_y: 0.8 },
        )
        .expect("valid camera");
        // 64 camera rays over the middle of a 64×64 image.
        let rays: Vec<Ray> = (0..64)
            .map(|k| {
                camera.ray_through_pixel(
                    16.5 + 4.0 * (k % 8) as f32,
                    16.5 + 4.0 * (k / 8) as f32,
                    64,
                    64,
                )
            })
            .collect();
        let triangles = 2 * n * n;
        for (name, kernel) in [
            ("raypick-mt", Kernel::MollerTrumbore),
            ("raypick-watertight", Kernel::Watertight),
        ] {
            let settings = RayCastSettings::default().with_kernel(kernel);
            group.bench_with_input(BenchmarkId::new(name, triangles), &rays, |b, rays| {
                let mut k = 0;
                b.iter(|| {
                    k = (k + 1) % rays.len();
                    black_box(scene.cast_ray(black_box(&rays[k]), &settings))
                })
            });
        }
        for (name, flavour) in [
            ("view-naive", ViewSpaceFlavour::Naive),
            ("view-relative", ViewSpaceFlavour::CameraRelative),
        ] {
            group.bench_with_input(BenchmarkId::new(name, triangles), &rays, |b, rays| {
                let mut k = 0;
                b.iter(|| {
                    k = (k + 1) % rays.len();
                    black_box(pick_view_space(
                        &scene,
                        &camera,
                        black_box(&rays[k]),
                        flavour,
                    ))
                })
            });
        }
    }
    group.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
