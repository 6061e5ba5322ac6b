//! Selection and snapping against their brute-force oracles
//! (`raypick_eval::select_oracle`) in the same run, on the grid workloads
//! (`workload::grid_scene`) seen by their framing camera at 800×600:
//! - `snap`: the visible vertex nearest the image centre within 8 px, one
//!   teapot of ~10^6 triangles (oracle: every vertex projected in f64, the
//!   candidates nearest first with an occlusion ray each);
//! - `visible`: a `Visible` marquee of the centre quarter of the view
//!   (400×300 px), 10^4 instances × 10^4 triangles (oracle: one ray per
//!   pixel centre);
//! - `touching`: a `Touching` marquee of the same quarter over 10^5
//!   instances of ~10^3 triangles; the oracle projects every triangle, so
//!   it is compared on 10^5 instances of 56 triangles (10^8 triangles
//!   would take seconds per iteration).
//!
//! `cargo bench -p raypick-eval --bench select`. Compare within one run:
//! the machine is shared and noisy.

use criterion::{criterion_group, criterion_main, BenchmarkId, Criterion};
use glam::{DVec2, Vec2};
use raypick::select::{Snap, SnapSettings};
use raypick::{Region, SelectMode, SelectSettings};
use raypick_eval::select_oracle::{self, Image};
use raypick_eval::workload::grid_scene;

const W: u32 = 800;
const H: u32 = 600;

fn quarter() -> (Region, Vec<DVec2>) {
    let (lo, hi) = (Vec2::new(200.0, 150.0), Vec2::new(600.0, 450.0));
    let polygon = vec![
        lo.as_dvec2(),
        DVec2::new(hi.x as f64, lo.y as f64),
        hi.as_dvec2(),
        DVec2::new(lo.x as f64, hi.y as f64),
    ];
    (Region::rect(lo, hi).expect("finite"), polygon)
}

fn snap(c: &mut Criterion) {
    let mut group = c.benchmark_group("select");
    group.sample_size(10);
    let w = grid_scene(1, 1_000_000, 1);
    let image = Image {
        camera: &w.camera,
        width: W,
        height: H,
        near: SelectSettings::default().near as f64,
    };
    let settings = SnapSettings::default()
        .with_to(Snap::Vertex)
        .with_radius(8.0);
    let (x, y) = (400.5, 300.5);
    let size = format!("1x{}", w.scene.instanced_triangles());
    group.bench_function(BenchmarkId::new("snap", &size), |b| {
        b.iter(|| w.scene.snap(&w.camera, x, y, W, H, &settings))
    });
    group.bench_function(BenchmarkId::new("snap_brute_force", &size), |b| {
        b.iter(|| {
            let cursor = DVec2::new(x as f64, y as f64);
            select_oracle::snap(&w.scene, &image, cursor, 8.0, Snap::Vertex, false)
        })
    });
    group.finish();
}

fn visible(c: &mut Criterion) {
    let mut group = c.benchmark_group("select");
    group.sample_size(10);
    let w = grid_scene(10_000, 10_000, 1);
    let image = Image {
        camera: &w.camera,
        width: W,
        height: H,
        near: SelectSettings::default().near as f64,
    };
    let (region, polygon) = quarter();
    let settings = SelectSettings::default().with_mode(SelectMode::Visible);
    group.bench_function(BenchmarkId::new("visible", "10000x10000"), |b| {
        b.iter(|| w.scene.select(&w.camera, W, H, &region, &settings))
    });
    group.bench_function(
        BenchmarkId::new("visible_brute_force", "10000x10000"),
        |b| {
            b.iter(|| {
                select_oracle::visible(&w.scene, &image, |p| select_oracle::in_poly(p, &polygon))
            })
        },
    );
    group.finish();
}

fn touching(c: &mut Criterion) {
    let mut group = c.benchmark_group("select");
    group.sample_size(10);
    let (region, polygon) = quarter();
    let settings = SelectSettings::default();
    for triangles in [56, 1_000] {
        let w = grid_scene(100_000, triangles, 1);
        let size = format!("100000x{}", w.scene.instanced_triangles() / 100_000);
        group.bench_function(BenchmarkId::new("touching", &size), |b| {
            b.iter(|| w.scene.select(&w.camera, W, H, &region, &settings))
        });
        if triangles <= 100 {
            let image = Image {
                camera: &w.camera,
                width: W,
                height: H,
                near: settings.near as f64,
            };
            group.bench_function(BenchmarkId::new("touching_brute_force", &size), |b| {
                b.iter(|| select_oracle::touching(&w.scene, &image, &polygon))
            });
        }
    }
    group.finish();
}

criterion_group!(benches, snap, visible, touching);
criterion_main!(benches);
