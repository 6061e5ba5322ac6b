//! What an edit costs before the next pick, at 10^3 to 10^5 instances of a
//! 1e3-triangle model, each edit followed by `Scene::commit`: adding one
//! instance to a queried scene (inserted into the top level), moving one
//! (refitted), both amortised over the rebuilds a worn tree takes, and a
//! burst of two additions with no query between (one full rebuild).

use criterion::{criterion_group, criterion_main, BenchmarkId, Criterion};
use glam::{Affine3A, Vec3};
use raypick_eval::workload::grid_scene;

fn edit(c: &mut Criterion) {
    let mut group = c.benchmark_group("edit");
    group.sample_size(10);
    for instances in [1_000, 10_000, 100_000] {
        let mut w = grid_scene(instances, 1_000, 1);
        let (id, model) = {
            let (id, inst) = w.scene.instances().next().expect("an instance");
            (id, inst.model)
        };
        let above = |k: usize| Affine3A::from_translation(Vec3::new(k as f32 % 100.0, 10.0, 0.0));
        let mut k = 0;
        group.bench_function(BenchmarkId::new("add", instances), |b| {
            b.iter(|| {
                k += 1;
                w.scene.add_instance(model, above(k)).expect("invertible");
                w.scene.commit();
            })
        });
        group.bench_function(BenchmarkId::new("move", instances), |b| {
            b.iter(|| {
                k += 1;
                w.scene.set_transform(id, above(k)).expect("invertible");
                w.scene.commit();
            })
        });
        group.bench_function(BenchmarkId::new("burst", instances), |b| {
            b.iter(|| {
                for _ in 0..2 {
                    k += 1;
                    w.scene.add_instance(model, above(k)).expect("invertible");
                }
                w.scene.commit();
            })
        });
    }
    group.finish();
}

criterion_group!(benches, edit);
criterion_main!(benches);
