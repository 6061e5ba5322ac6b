//! Line and point picking against its brute-force oracle
//! (`raypick_eval::line_oracle`) in the same run: 100 teapots of ~10^3
//! triangles on the grid workload (`workload::grid_scene`), each with an
//! instance of one wire model over it (5,000 random segments, a polyline
//! through their ends, 10,000 points: ~1.7·10^4 primitives, ~1.7·10^6 in
//! the scene), the visible segment or point nearest the image centre of
//! the framing camera at 800×600 within 8 px. The oracle projects every
//! segment and point in f64 and tries the candidates nearest first with an
//! f64 occlusion ray against every triangle. On the same scene: a
//! `Touching` marquee over the middle quarter of the image against the
//! oracle over every triangle, segment and point (`lines_touching`), and
//! snapping to the nearest visible vertex and edge (segment ends, points,
//! segments among them) against every vertex and edge (`lines_snap`).
//!
//! `cargo bench -p raypick-eval --bench lines`. Compare within one run:
//! the machine is shared and noisy.

use std::collections::BTreeSet;

use criterion::{criterion_group, criterion_main, BenchmarkId, Criterion};
use glam::{Affine3A, DVec2, Vec2, Vec3};
use raypick::select::{Region, Snap, SnapSettings};
use raypick::{Model, SelectSettings};
use raypick_eval::line_oracle::{self, random_wires};
use raypick_eval::rng::Rng;
use raypick_eval::select_oracle::{self, Image};
use raypick_eval::workload::{grid_scene, Workload};

const W: u32 = 800;
const H: u32 = 600;

/// The grid of teapots with a wire instance over each, committed.
fn line_scene() -> Workload {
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
    w
}

/// "100x<primitives of the wire model>".
fn size(w: &Workload) -> String {
    let mesh = w.scene.models().last().expect("the wire model").mesh();
    format!("100x{}", mesh.lines().len() + mesh.points().len())
}

fn image(w: &Workload) -> Image<'_> {
    Image {
        camera: &w.camera,
        width: W,
        height: H,
        near: SelectSettings::default().near as f64,
    }
}

fn pick_lines(c: &mut Criterion) {
    let mut group = c.benchmark_group("lines");
    group.sample_size(10);
    let w = line_scene();
    let image = image(&w);
    let settings = SnapSettings::default().with_radius(8.0);
    let (x, y) = (400.5, 300.5);
    let size = size(&w);
    // Build the wire BVH outside the timing.
    let got = w.scene.pick_lines(&w.camera, x, y, W, H, &settings);
    let want =
        line_oracle::pick_lines(&w.scene, &image, DVec2::new(x as f64, y as f64), 8.0, false);
    assert!(want.is_some(), "nothing to pick at the centre");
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

/// A `Touching` marquee over the middle quarter of the image, and its
/// brute-force oracle over every triangle, segment and point.
fn touching(c: &mut Criterion) {
    let mut group = c.benchmark_group("lines_touching");
    group.sample_size(10);
    let w = line_scene();
    let image = image(&w);
    let size = size(&w);
    let (lo, hi) = (Vec2::new(200.0, 150.0), Vec2::new(600.0, 450.0));
    let region = Region::rect(lo, hi).expect("finite");
    let polygon = [
        lo.as_dvec2(),
        DVec2::new(hi.x as f64, lo.y as f64),
        hi.as_dvec2(),
        DVec2::new(lo.x as f64, hi.y as f64),
    ];
    let settings = SelectSettings::default();
    let got: BTreeSet<u32> = w
        .scene
        .select(&w.camera, W, H, &region, &settings)
        .into_iter()
        .map(|i| i.0)
        .collect();
    assert_eq!(got, line_oracle::touching(&w.scene, &image, &polygon));
    group.bench_function(BenchmarkId::new("marquee", &size), |b| {
        b.iter(|| w.scene.select(&w.camera, W, H, &region, &settings))
    });
    group.bench_function(BenchmarkId::new("marquee_brute_force", &size), |b| {
        b.iter(|| line_oracle::touching(&w.scene, &image, &polygon))
    });
    group.finish();
}

/// Snapping to the visible vertex, then edge, nearest the image centre
/// within 8 px (segment ends and points, segments), and the brute-force
/// oracle over every vertex and edge with an f64 occlusion ray.
fn snap(c: &mut Criterion) {
    let mut group = c.benchmark_group("lines_snap");
    group.sample_size(10);
    let w = line_scene();
    let image = image(&w);
    let size = size(&w);
    let (x, y) = (400.5, 300.5);
    for (name, to) in [("vertex", Snap::Vertex), ("edge", Snap::Edge)] {
        let settings = SnapSettings::default().with_radius(8.0).with_to(to);
        let cursor = DVec2::new(x as f64, y as f64);
        let got = w.scene.snap(&w.camera, x, y, W, H, &settings);
        let want = select_oracle::snap(&w.scene, &image, cursor, 8.0, to, false);
        assert!(want.is_some(), "{name}: nothing to snap to");
        assert_eq!(
            got.map(|g| (g.instance, g.feature, g.primitive)),
            want.map(|w| (w.instance, w.feature, w.primitive))
        );
        group.bench_function(BenchmarkId::new(name, &size), |b| {
            b.iter(|| w.scene.snap(&w.camera, x, y, W, H, &settings))
        });
        group.bench_function(
            BenchmarkId::new(format!("{name}_brute_force"), &size),
            |b| b.iter(|| select_oracle::snap(&w.scene, &image, cursor, 8.0, to, false)),
        );
    }
    group.finish();
}

criterion_group!(benches, pick_lines, touching, snap);
criterion_main!(benches);
