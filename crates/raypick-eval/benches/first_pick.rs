//! Load to first pick: the time from a file on disk to the answer of the
//! first ray cast into it, for raypick with lazy model BVHs (the first ray
//! builds the top level and only the models it reaches), raypick with
//! `Scene::commit` (every model built before the first ray), and, with the
//! `embree` feature, Embree given the same parsed meshes and committed
//! (flat for a scene of one instance, instanced otherwise; medium quality).
//! Every iteration is a cold load: the file is parsed again and nothing is
//! kept between iterations except the operating system's file cache.
//!
//! Scenes: the Stanford bunny and the 202k-triangle dragon (OBJ, from
//! `../shared/models`; skipped with a notice where absent), and a glTF file
//! written by this bench of 1,000 distinct meshes of 1,280 triangles each on
//! a 10×10×10 grid, one node per mesh: the first ray, from outside towards
//! the centre, stops at the first sphere it meets, so of the thousand models
//! it builds the BVHs of those whose spheres it reaches before that hit (the
//! bench prints how many).
//!
//! `cargo bench -p raypick-eval --features embree --bench first_pick`

use std::path::{Path, PathBuf};
use std::time::{Duration, Instant};

use criterion::{criterion_group, criterion_main, Criterion};
use glam::Vec3;
use raypick::{load_scene, LoadOptions, LoadedScene, Ray, RayCastSettings};

const OBJ_MODELS: [(&str, &str); 2] = [
    ("bunny", "obj/stanford_bunny/stanford-bunny.obj"),
    ("dragon", "obj/stanford_dragon/dragon_vrip_res2.obj"),
];

/// Meshes per side of the generated grid scene.
const GRID_SIDE: usize = 10;

/// Subdivisions of each generated icosphere (1,280 triangles).
const SPHERE_SUBDIVISIONS: u32 = 3;

/// A ray from outside the scene's world bounds through their centre, from
/// a direction off every axis so that it crosses the grid scene diagonally.
fn first_ray(loaded: &LoadedScene) -> Ray {
    let bounds = loaded.scene.world_bounds();
    let centre = (bounds.min + bounds.max) * 0.5;
    let reach = (bounds.max - bounds.min).length().max(1.0);
    let from = Vec3::new(0.31, 0.42, 0.85).normalize();
    Ray::new(centre + from * reach, -from)
}

/// Appends `bytes` to the buffer, 4-byte aligned, and returns its bufferView
/// JSON.
fn push_view(bin: &mut Vec<u8>, bytes: &[u8]) -> String {
    while bin.len() % 4 != 0 {
        bin.push(0);
    }
    let view = format!(
        r#"{{"buffer":0,"byteOffset":{},"byteLength":{}}}"#,
        bin.len(),
        bytes.len()
    );
    bin.extend_from_slice(bytes);
    view
}

/// Writes the grid scene as a binary glTF: every mesh its own positions,
/// indices and accessors (distinct meshes, so the loader makes distinct
/// models), each sphere's radius varied so that no two are equal.
fn write_grid_glb(path: &Path) {
    let unit = raypick_eval::accuracy::unit_icosphere(SPHERE_SUBDIVISIONS);
    let (mut bin, mut views, mut accessors, mut meshes, mut nodes) =
        (Vec::new(), Vec::new(), Vec::new(), Vec::new(), Vec::new());
    let count = GRID_SIDE * GRID_SIDE * GRID_SIDE;
    for i in 0..count {
        let radius = 0.3 + 0.1 * (i as f32 / count as f32);
        let positions: Vec<Vec3> = unit.positions().iter().map(|p| *p * radius).collect();
        let (lo, hi) = positions
            .iter()
            .fold((Vec3::MAX, Vec3::MIN), |(lo, hi), p| {
                (lo.min(*p), hi.max(*p))
            });
        let position_bytes: Vec<u8> = positions
            .iter()
            .flat_map(|p| p.to_array())
            .flat_map(f32::to_le_bytes)
            .collect();
        let index_bytes: Vec<u8> = unit
            .triangles()
            .iter()
            .flatten()
            .flat_map(|v| v.to_le_bytes())
            .collect();
        views.push(push_view(&mut bin, &position_bytes));
        views.push(push_view(&mut bin, &index_bytes));
        accessors.push(format!(
            r#"{{"bufferView":{},"componentType":5126,"count":{},"type":"VEC3","min":[{},{},{}],"max":[{},{},{}]}}"#,
            2 * i,
            positions.len(),
            lo.x,
            lo.y,
            lo.z,
            hi.x,
            hi.y,
            hi.z
        ));
        accessors.push(format!(
            r#"{{"bufferView":{},"componentType":5125,"count":{},"type":"SCALAR"}}"#,
            2 * i + 1,
            3 * unit.triangles().len()
        ));
        meshes.push(format!(
            r#"{{"primitives":[{{"attributes":{{"POSITION":{}}},"indices":{}}}]}}"#,
            2 * i,
            2 * i + 1
        ));
        let (x, y, z) = (
            i % GRID_SIDE,
            i / GRID_SIDE % GRID_SIDE,
            i / GRID_SIDE / GRID_SIDE,
        );
        nodes.push(format!(r#"{{"mesh":{i},"translation":[{x},{y},{z}]}}"#));
    }
    while bin.len() % 4 != 0 {
        bin.push(0);
    }
    let roots: Vec<String> = (0..count).map(|i| i.to_string()).collect();
    let mut json = format!(
        r#"{{"asset":{{"version":"2.0"}},"scene":0,"scenes":[{{"nodes":[{}]}}],"nodes":[{}],"meshes":[{}],"accessors":[{}],"bufferViews":[{}],"buffers":[{{"byteLength":{}}}]}}"#,
        roots.join(","),
        nodes.join(","),
        meshes.join(","),
        accessors.join(","),
        views.join(","),
        bin.len()
    )
    .into_bytes();
    while json.len() % 4 != 0 {
        json.push(b' ');
    }
    let total = 12 + 8 + json.len() + 8 + bin.len();
    let mut glb = Vec::with_capacity(total);
    glb.extend_from_slice(b"glTF");
    glb.extend_from_slice(&2u32.to_le_bytes());
    glb.extend_from_slice(&(total as u32).to_le_bytes());
    glb.extend_from_slice(&(json.len() as u32).to_le_bytes());
    glb.extend_from_slice(b"JSON");
    glb.extend_from_slice(&json);
    glb.extend_from_slice(&(bin.len() as u32).to_le_bytes());
    glb.extend_from_slice(b"BIN\0");
    glb.extend_from_slice(&bin);
    std::fs::write(path, glb).expect("the grid scene is written");
}

/// The scenes measured: name and file.
fn scenes(grid: &Path) -> Vec<(String, PathBuf)> {
    let mut out = Vec::new();
    if let Some(dir) = raypick_eval::models::models_dir() {
        out.extend(OBJ_MODELS.map(|(name, file)| (name.to_string(), dir.join(file))));
    }
    out.push(("grid1000".to_string(), grid.to_path_buf()));
    out
}

/// One cold load, then the first pick, with the scene's BVHs built as
/// `prepare` says; returns the whole time.
fn cold(path: &Path, ray: &Ray, prepare: impl Fn(&LoadedScene)) -> Duration {
    let start = Instant::now();
    let loaded = load_scene(path, &LoadOptions::default()).expect("scene loads");
    prepare(&loaded);
    let hit = loaded.scene.cast_ray_bare(ray, &RayCastSettings::default());
    let elapsed = start.elapsed();
    assert!(hit.is_some(), "the first ray hits");
    elapsed
}

fn first_pick(c: &mut Criterion) {
    let grid = std::env::temp_dir().join(format!("raypick-first-pick-{}.glb", std::process::id()));
    write_grid_glb(&grid);
    let mut group = c.benchmark_group("first_pick");
    group
        .sample_size(10)
        .warm_up_time(Duration::from_millis(200))
        .measurement_time(Duration::from_secs(4));
    for (name, path) in scenes(&grid) {
        let probe = load_scene(&path, &LoadOptions::default()).expect("scene loads");
        let ray = first_ray(&probe);
        let built_by_first_ray = {
            let _ = probe.scene.cast_ray_bare(&ray, &RayCastSettings::default());
            probe.scene.models().iter().filter(|m| m.is_built()).count()
        };
        println!(
            "{name}: {} models, {} instances, {} triangles; the first ray builds {built_by_first_ray} model BVHs",
            probe.scene.models().len(),
            probe.scene.instances().count(),
            probe.scene.instanced_triangles()
        );
        let measure = |b: &mut criterion::Bencher, prepare: &dyn Fn(&LoadedScene)| {
            b.iter_custom(|iters| (0..iters).map(|_| cold(&path, &ray, prepare)).sum())
        };
        group.bench_function(format!("{name}/raypick_lazy"), |b| measure(b, &|_| {}));
        group.bench_function(format!("{name}/raypick_commit"), |b| {
            measure(b, &|l| l.scene.commit())
        });
        #[cfg(feature = "embree")]
        group.bench_function(format!("{name}/embree"), |b| {
            use raypick_eval::embree::{EmbreeLayout, EmbreeQuality, EmbreeScene};
            let layout = if probe.scene.instances().count() == 1 {
                EmbreeLayout::Flat
            } else {
                EmbreeLayout::Instanced
            };
            b.iter_custom(|iters| {
                (0..iters)
                    .map(|_| {
                        let start = Instant::now();
                        let loaded = load_scene(&path, &LoadOptions::default()).expect("loads");
                        let embree =
                            EmbreeScene::try_new_with(&loaded.scene, EmbreeQuality::Medium, layout)
                                .expect("Embree builds");
                        let hit = embree.cast_ray(&ray, 0.0, f32::INFINITY);
                        let elapsed = start.elapsed();
                        assert!(hit.is_some(), "the first ray hits");
                        elapsed
                    })
                    .sum()
            })
        });
    }
    group.finish();
    let _ = std::fs::remove_file(&grid);
}

criterion_group!(benches, first_pick);
criterion_main!(benches);
