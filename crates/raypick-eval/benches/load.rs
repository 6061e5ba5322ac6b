//! Load time and memory of real OBJ models: parsing (tobj + our conversion
//! into meshes) and BVH build measured apart, plus the bytes the mesh and
//! the BVH hold. Models from `../shared/models` (skipped with a notice where
//! absent).
//!
//! `cargo bench --bench load -- --quick`

use std::sync::Arc;
use std::time::Duration;

use criterion::{criterion_group, criterion_main, Criterion};
use raypick::{load_scene, LoadOptions, Model};

fn load(c: &mut Criterion) {
    let Some(dir) = raypick_eval::models::models_dir() else {
        return;
    };
    let options = LoadOptions::default();
    let mut group = c.benchmark_group("load");
    group
        .sample_size(10)
        .warm_up_time(Duration::from_millis(500))
        .measurement_time(Duration::from_secs(3));
    for (name, file) in raypick_eval::models::SHARED_MESHES {
        let path = dir.join(file);
        let loaded = load_scene(&path, &options).expect("model loads");
        let (mut vertices, mut triangles, mut mesh_bytes, mut bvh_bytes) = (0, 0, 0, 0);
        for model in loaded.scene.models() {
            let mesh = model.mesh();
            vertices += mesh.positions().len();
            triangles += mesh.triangles().len();
            mesh_bytes += std::mem::size_of_val(mesh.positions())
                + std::mem::size_of_val(mesh.triangles())
                + mesh.normals().map_or(0, std::mem::size_of_val)
                + mesh.uvs().map_or(0, std::mem::size_of_val)
                + mesh.tangents().map_or(0, std::mem::size_of_val);
            bvh_bytes += model.bvh_bytes();
        }
        println!(
            "{name}: {vertices} vertices, {triangles} triangles; mesh {:.2} MiB (positions + triangles + attributes), BVH {:.2} MiB ({:.1} B/triangle)",
            mesh_bytes as f64 / (1 << 20) as f64,
            bvh_bytes as f64 / (1 << 20) as f64,
            bvh_bytes as f64 / triangles as f64
        );
        // Parsing: the loader's own clock around its parse phase, summed over
        // iterations (each iteration is a full load).
        group.bench_function(format!("{name}/parse"), |b| {
            b.iter_custom(|iters| {
                (0..iters)
                    .map(|_| load_scene(&path, &options).expect("loads").timings.parse)
                    .sum()
            })
        });
        // BVH build of the already-parsed meshes (the Arc is shared, not copied).
        let meshes: Vec<_> = loaded
            .scene
            .models()
            .iter()
            .map(|m| Arc::clone(m.mesh()))
            .collect();
        group.bench_function(format!("{name}/bvh"), |b| {
            b.iter(|| {
                meshes
                    .iter()
                    .map(|m| {
                        let model = Model::with_preset(Arc::clone(m), options.preset);
                        model.build();
                        model
                    })
                    .collect::<Vec<_>>()
            })
        });
    }
    group.finish();
}

criterion_group!(benches, load);
criterion_main!(benches);
