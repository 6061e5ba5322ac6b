//! `raypick::field` against a naive fixed-step march, on the same rays in
//! the same run: speed (criterion) and error (printed before the timings).
//!
//! - grid: a 64³ voxel terrain, `Grid3::first_filled` (Amanatides–Woo)
//!   against marching the ray in steps of ½ and ⅛ cell and taking the
//!   first filled sample; error: rays whose first cell differs, and the mean
//!   `|Δt|` in cells;
//! - heightmap: a 257² terrain, `Heightmap::cast` (exact, with the
//!   max-height pyramid) against marching in steps of ½ and ⅛ cell until
//!   the ray is below `Heightmap::height_at`; error: mean `|Δt|` in cells
//!   and rays that disagree on hit or miss;
//! - volume: a 32³ smooth density, `Volume::optical_depth` (Simpson per
//!   cell, exact for the interpolant) against the midpoint rule in steps of
//!   1 and ¼ cell; error: mean relative error of `τ`.
//!
//! `cargo bench -p raypick-eval --bench field -- --quick` (about a
//! minute). Figures on a shared machine are noisy: read ratios.

use std::hint::black_box;
use std::time::Duration;

use criterion::{criterion_group, criterion_main, BenchmarkId, Criterion};
use raypick::field::{Grid3, Heightmap, Lattice3, Volume};
use raypick::glam::{DVec3, Vec3};
use raypick::Ray;
use raypick_eval::rng::Rng;

/// Unit-speed rays from a box around `[lo, hi]`, aimed at points inside.
fn rays(rng: &mut Rng, lo: Vec3, hi: Vec3, n: usize) -> Vec<Ray> {
    let ext = hi - lo;
    (0..n)
        .map(|_| {
            let from = lo
                + ext
                    * Vec3::new(
                        rng.range(-0.2, 1.2),
                        rng.range(0.6, 1.3),
                        rng.range(-0.2, 1.2),
                    );
            let to = lo + ext * Vec3::new(rng.f32(), rng.range(0.0, 0.4), rng.f32());
            Ray::new(from, (to - from).normalize())
        })
        .collect()
}

/// The first filled sample at `t = k·step` (a naive voxel march).
fn march_grid(grid: &Grid3, ray: &Ray, step: f32, t_end: f32) -> Option<([u32; 3], f32)> {
    let o = Vec3::from(grid.lattice().origin().map(|v| v as f32));
    let mut t = 0.0;
    while t <= t_end {
        let p = ray.at(t) - o;
        if p.min_element() >= 0.0 {
            let cell = [p.x as u32, p.y as u32, p.z as u32];
            if grid.is_filled(cell) {
                return Some((cell, t));
            }
        }
        t += step;
    }
    None
}

fn march_heightmap(map: &Heightmap, ray: &Ray, step: f32, t_end: f32) -> Option<f32> {
    let mut t = 0.0;
    while t <= t_end {
        let p = ray.at(t);
        if map
            .height_at(p.x as f64, p.z as f64)
            .is_some_and(|h| (p.y as f64) <= h)
        {
            return Some(t);
        }
        t += step;
    }
    None
}

fn march_volume(v: &Volume, ray: &Ray, step: f32, t_end: f32) -> f64 {
    let mut tau = 0.0;
    let mut t = 0.5 * step;
    while t < t_end {
        tau += v.density_at(ray.at(t).as_dvec3()) * step as f64;
        t += step;
    }
    tau * ray.direction.length() as f64
}

fn config<'a>(
    c: &'a mut Criterion,
    name: &str,
) -> criterion::BenchmarkGroup<'a, criterion::measurement::WallTime> {
    let mut group = c.benchmark_group(name);
    group
        .sample_size(10)
        .warm_up_time(Duration::from_millis(300))
        .measurement_time(Duration::from_secs(1));
    group
}

fn bench_grid(c: &mut Criterion) {
    let n = 64u32;
    let mut grid = Grid3::empty(Lattice3::new([0.0; 3], [1.0; 3], [n; 3]).unwrap());
    for x in 0..n {
        for z in 0..n {
            let top = (16.0 + 8.0 * (x as f32 * 0.2).sin() * (z as f32 * 0.15).cos()) as u32;
            for y in 0..top {
                grid.set([x, y, z], true);
            }
        }
    }
    let rays = rays(&mut Rng::new(1), Vec3::ZERO, Vec3::splat(n as f32), 256);
    let t_end = 3.0 * n as f32;
    for step in [0.5f32, 0.125] {
        let (mut wrong, mut dt, mut both) = (0, 0.0, 0);
        for r in &rays {
            let exact = grid.first_filled(r, 0.0, f32::INFINITY);
            let naive = march_grid(&grid, r, step, t_end);
            match (exact, naive) {
                (Some(e), Some((cell, t))) => {
                    wrong += (e.cell != cell) as usize;
                    dt += (t - e.t_enter).abs() as f64;
                    both += 1;
                }
                (None, None) => {}
                _ => wrong += 1,
            }
        }
        println!(
            "field_grid march step {step}: {wrong} of {} rays with another first cell, mean |dt| {:.4} cells",
            rays.len(),
            dt / both.max(1) as f64
        );
    }
    exact_and_marches(
        c,
        ("field_grid", "amanatides-woo", "march"),
        n,
        &rays,
        |r| grid.first_filled(r, 0.0, f32::INFINITY).is_some() as u32 as f64,
        [0.5, 0.125],
        |r, step| march_grid(&grid, r, step, t_end).is_some() as u32 as f64,
    );
}

fn bench_heightmap(c: &mut Criterion) {
    let n = 257u32;
    let heights = (0..n * n)
        .map(|k| {
            let (x, z) = ((k % n) as f32 / 20.0, (k / n) as f32 / 20.0);
            10.0 * (x.sin() * z.cos()) + 3.0 * (2.3 * x + 1.7 * z).sin()
        })
        .collect();
    let map = Heightmap::new(DVec3::ZERO, [1.0, 1.0], n, n, heights).unwrap();
    let size = (n - 1) as f32;
    let rays = rays(
        &mut Rng::new(2),
        Vec3::new(0.0, -13.0, 0.0),
        Vec3::new(size, 40.0, size),
        256,
    );
    let t_end = 2.0 * size;
    for step in [0.5f32, 0.125] {
        let (mut disagree, mut dt, mut both) = (0, 0.0, 0);
        for r in &rays {
            match (
                map.cast(r, 0.0, t_end),
                march_heightmap(&map, r, step, t_end),
            ) {
                (Some(e), Some(t)) => {
                    dt += (t - e.t).abs() as f64;
                    both += 1;
                }
                (None, None) => {}
                _ => disagree += 1,
            }
        }
        println!(
            "field_heightmap march step {step}: {disagree} of {} rays disagree on hit/miss, mean |dt| {:.4} cells",
            rays.len(),
            dt / both.max(1) as f64
        );
    }
    exact_and_marches(
        c,
        ("field_heightmap", "exact-pyramid", "march"),
        n,
        &rays,
        |r| map.cast(r, 0.0, t_end).is_some() as u32 as f64,
        [0.5, 0.125],
        |r, step| march_heightmap(&map, r, step, t_end).is_some() as u32 as f64,
    );
}

fn bench_volume(c: &mut Criterion) {
    let n = 32u32;
    let lattice = Lattice3::new([0.0; 3], [1.0; 3], [n; 3]).unwrap();
    let v = Volume::from_fn(lattice, |p| {
        (1.0 + 0.8 * (p.x * 0.4).sin() * (p.y * 0.3).cos() * (p.z * 0.5).sin()) as f32
    })
    .unwrap();
    let rays = rays(&mut Rng::new(3), Vec3::ZERO, Vec3::splat(n as f32), 256);
    let t_end = 3.0 * n as f32;
    for step in [1.0f32, 0.25] {
        let mut err = 0.0;
        for r in &rays {
            let exact = v.optical_depth(r, 0.0, t_end);
            if exact > 0.0 {
                err += (march_volume(&v, r, step, t_end) - exact).abs() / exact;
            }
        }
        println!(
            "field_volume midpoint step {step}: mean relative error of tau {:.2e}",
            err / rays.len() as f64
        );
    }
    exact_and_marches(
        c,
        ("field_volume", "simpson-per-cell", "midpoint"),
        n,
        &rays,
        |r| v.optical_depth(r, 0.0, t_end),
        [1.0, 0.25],
        |r, step| march_volume(&v, r, step, t_end),
    );
}

/// One group `names.0`: the exact query (`names.1`) and the march
/// (`names.2`) at each step, all over the same rays, each ray's answer
/// summed as a number so that none is dropped unread.
fn exact_and_marches(
    c: &mut Criterion,
    names: (&str, &str, &str),
    n: u32,
    rays: &[Ray],
    exact: impl Fn(&Ray) -> f64,
    steps: [f32; 2],
    march: impl Fn(&Ray, f32) -> f64,
) {
    let mut group = config(c, names.0);
    group.bench_function(BenchmarkId::new(names.1, n), |b| {
        b.iter(|| {
            rays.iter()
                .map(|r| black_box(exact(black_box(r))))
                .sum::<f64>()
        })
    });
    for step in steps {
        group.bench_function(BenchmarkId::new(format!("{}-{step}", names.2), n), |b| {
            b.iter(|| {
                rays.iter()
                    .map(|r| black_box(march(black_box(r), step)))
                    .sum::<f64>()
            })
        });
    }
    group.finish();
}

criterion_group!(benches, bench_grid, bench_heightmap, bench_volume);
criterion_main!(benches);
