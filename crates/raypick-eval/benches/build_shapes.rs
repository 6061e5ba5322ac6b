//! How long `Model::new` (the default preset's BVH build) takes on the
//! shapes that used to build in quadratic time (a polygon fan, a centre
//! fan, a strip, slivers, one triangle repeated, needles), against random
//! triangles of the same count, from 10^4 to 10^6 triangles. Compare each
//! shape's time with `random` at the same count from the same run.
//!
//! `cargo bench -p raypick-eval --bench build_shapes` (set
//! `BUILD_SHAPES_MAX=100000` to stop at 10^5).

use criterion::{criterion_group, criterion_main, BenchmarkId, Criterion};
use raypick::Model;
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

criterion_group!(benches, build_shapes);
criterion_main!(benches);
