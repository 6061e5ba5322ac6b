//! Line and point picking against its brute-force oracle
//! (`raypick_eval::line_oracle`) in the same run: 100 teapots of ~10^3
//! triangles on the grid workload (`workload::grid_scene`), each with an
//! instance of one wire model over it (5,000 random segments, a polyline
//! through their ends, 10,000 points: ~1.7·10^4 primitives, ~1.7·10^6 in
//! the scene), the visible segment or point nearest the image centre of
//! the framing camera at 800×600 within 8 px. The oracle projects every
//! segment and point in f64 and tries the candidates nearest first with an
//! f64 occlusion ray against every triangle.
//!
//! `cargo bench -p raypick-eval --bench lines`. Compare within one run:
//! the machine is shared and noisy.

use criterion::{criterion_group, criterion_main, BenchmarkId, Criterion};
use glam::{Affine3A, DVec2, Vec3};
use raypick::select::SnapSettings;
use raypick::{Model, SelectSettings};
use raypick_eval::line_oracle::{self, random_wires};
use raypick_eval::rng::Rng;
use raypick_eval::select_oracle::Image;
use raypick_eval::workload::grid_scene;

const W: u32 = 800;
const H: u32 = 600;

fn pick_lines(c: &mut Criterion) {
    let mut group = c.benchmark_group("lines");
    group.sample_size(10);
    let mut w = grid_scene(100, 1_000, 1);
    let mut rng = Rng::new(7);
    let wires = w.scene.add_model(Model::new(random_wires(&mut rng, 5_000)));
    let teapots: Vec<Affine3A> = w
        .scene
        .instances()
        .map(|(_, i)| i.world_from_local)
        .collect();
    for t in teapots {
        let t = t * Affine3A::from_scale(Vec3::splat(1.5));
        w.scene.add_instance(wires, t).expect("invertible");
    }
    w.scene.commit();
    let image = Image {
        camera: &w.camera,
        width: W,
        height: H,
        near: SelectSettings::default().near as f64,
    };
    let settings = SnapSettings::default().with_radius(8.0);
    let (x, y) = (400.5, 300.5);
    let mesh = w.scene.models()[wires.0 as usize].mesh();
    let size = format!("100x{}", mesh.lines().len() + mesh.points().len());
    // Build the wire BVH outside the timing.
    let got = w.scene.pick_lines(&w.camera, x, y, W, H, &settings);
    let want =
        line_oracle::pick_lines(&w.scene, &image, DVec2::new(x as f64, y as f64), 8.0, false);
    assert_eq!(
        got.map(|g| g.instance()),
        want.map(|w| w.instance),
        "{got:?} vs {want:?}"
    );
    group.bench_function(BenchmarkId::new("pick_lines", &size), |b| {
        b.iter(|| w.scene.pick_lines(&w.camera, x, y, W, H, &settings))
    });
    group.bench_function(BenchmarkId::new("pick_lines_brute_force", &size), |b| {
        b.iter(|| {
            let cursor = DVec2::new(x as f64, y as f64);
            line_oracle::pick_lines(&w.scene, &image, cursor, 8.0, false)
        })
    });
    group.finish();
}

criterion_group!(benches, pick_lines);
criterion_main!(benches);
