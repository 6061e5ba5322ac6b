//! Line of sight (`Scene::line_of_sight`, `Scene::lines_of_sight`) against
//! brute force over every triangle of every instance (raypick-eval's f64
//! oracle, `WorldTriangles`), on random scenes of triangle soups and closed
//! icospheres under random affine transforms (rotation, non-uniform scale,
//! shear, mirror), with point pairs at random, pairs aimed through triangles,
//! and pairs whose end lies on a triangle.
//!
//! A pair is blocked by the oracle when some triangle is hit with
//! `t ∈ [t_min, min(t_max, 1)]`. It is *undecided* (skipped) when every such
//! hit lies within its slack of an edge of its triangle or of an end of the
//! range (`|t − bound|·|d|` within the slack), where f32 rounding decides
//! (every pair ending on a triangle without a margin, by construction); at
//! most 2 % of the other pairs may be undecided, every other pair must agree, for both
//! kernels, and the batch must equal the pairs one by one.

use glam::{Affine3A, Vec3};
use raypick::{Kernel, Model, Ray, RayCastSettings, Scene, Scoped};
use raypick_eval::meshes::{icosphere, soup};
use raypick_eval::oracle::WorldTriangles;
use raypick_eval::rng::Rng;

fn random_scene(rng: &mut Rng) -> Scene {
    let mut scene = Scene::new();
    for m in 0..3 {
        let mesh = if m == 2 {
            icosphere(2, 0.7, Vec3::ZERO)
        } else {
            let n = 5 + rng.below(40);
            soup(rng, n)
        };
        let model = scene.add_model(Model::new(mesh));
        for _ in 0..1 + rng.below(4) {
            scene.add_instance(model, rng.transform(6.0)).unwrap();
        }
    }
    scene
}

/// The oracle's answer, or `None` when rounding decides.
fn oracle(tris: &WorldTriangles, from: Vec3, to: Vec3, settings: &RayCastSettings) -> Option<bool> {
    let ray = Ray::new(from, to - from);
    let t_max = settings.t_max.min(1.0);
    // Hits a little beyond the range too, to see the ones near its ends.
    let wide = settings
        .with_t_min(settings.t_min - 1e-3)
        .with_t_max(t_max + 1e-3);
    let hits = tris.all(&ray, &wide, |_| true);
    let speed = (to - from).as_dvec3().length();
    let mut blocked = false;
    let mut undecided = false;
    for h in &hits {
        let near_end = ((h.t - settings.t_min as f64).abs() * speed <= h.slack)
            || ((h.t - t_max as f64).abs() * speed <= h.slack);
        if h.near_edge() || near_end {
            undecided = true;
        } else if h.t >= settings.t_min as f64 && h.t <= t_max as f64 {
            blocked = true;
        }
    }
    if blocked {
        Some(false)
    } else if undecided {
        None
    } else {
        Some(true)
    }
}

#[test]
fn matches_brute_force_over_every_triangle() {
    let mut rng = Rng::new(44);
    let (mut pairs_total, mut undecided, mut blocked) = (0, 0, 0);
    for s in 0..25 {
        let scene = random_scene(&mut rng);
        let tris = WorldTriangles::new(&scene);
        let mut pairs = Vec::new();
        for p in 0..80 {
            let from = rng.vec3(-8.0, 8.0);
            let to = match p % 4 {
                // At random.
                0 | 1 => rng.vec3(-8.0, 8.0),
                // Through a random triangle, beyond it.
                2 => {
                    let w = &tris.tris[rng.below(tris.tris.len())];
                    let c = w.corners.map(|c| c.as_vec3());
                    let aim = (c[0] + c[1] + c[2]) / 3.0;
                    from + (aim - from) * (1.0 + rng.f32())
                }
                // Ending on a triangle (and short of it).
                _ => {
                    let w = &tris.tris[rng.below(tris.tris.len())];
                    let c = w.corners.map(|c| c.as_vec3());
                    (c[0] + c[1] + c[2]) / 3.0
                }
            };
            pairs.push((from, to));
        }
        for kernel in Kernel::ALL {
            let judge = WorldTriangles::new(&scene).for_kernel(kernel);
            for settings in [
                RayCastSettings::default().with_kernel(kernel),
                // A margin at both ends, as for points on surfaces.
                RayCastSettings::default()
                    .with_kernel(kernel)
                    .with_t_min(1e-3)
                    .with_t_max(1.0 - 1e-3),
            ] {
                let batch = scene.lines_of_sight(&pairs, &settings);
                for (k, &(from, to)) in pairs.iter().enumerate() {
                    let got = scene.line_of_sight(from, to, &settings);
                    assert_eq!(batch[k], got, "scene {s} pair {k}: batch differs");
                    pairs_total += 1;
                    match oracle(&judge, from, to, &settings) {
                        Some(want) => {
                            assert_eq!(
                                got, want,
                                "scene {s} pair {k} {kernel:?} {settings:?}: {from} -> {to}"
                            );
                            blocked += !want as usize;
                        }
                        // Pairs ending on a triangle with no margin are
                        // rounding's to decide by construction.
                        None if k % 4 == 3 && settings.t_min == 0.0 => {}
                        None => undecided += 1,
                    }
                }
            }
        }
    }
    println!("{pairs_total} pairs, {blocked} blocked, {undecided} undecided");
    assert!(
        blocked * 5 >= pairs_total,
        "too few blocked pairs to mean anything: {blocked}"
    );
    assert!(
        undecided * 50 <= pairs_total,
        "{undecided} of {pairs_total} undecided"
    );
}

#[test]
fn ends_degenerate_pairs_and_masks() {
    let mut scene = Scene::new();
    let model = scene.add_model(Model::new(icosphere(2, 1.0, Vec3::ZERO)));
    let id = scene
        .add_instance_with(
            model,
            Affine3A::from_translation(Vec3::new(0.0, 0.0, 5.0)),
            0b10,
            raypick::Source::Code,
        )
        .unwrap();
    let all = RayCastSettings::default();
    let (a, b) = (Vec3::ZERO, Vec3::new(0.0, 0.0, 10.0));
    assert!(!scene.line_of_sight(a, b, &all));
    assert!(!scene.line_of_sight(b, a, &all), "symmetric");
    // Short of the sphere: clear, whatever t_max says beyond 1.
    assert!(scene.line_of_sight(a, Vec3::new(0.0, 0.0, 3.0), &all.with_t_max(100.0)));
    // Masked out, filtered out.
    assert!(scene.line_of_sight(a, b, &all.with_mask(0b01)));
    let not_it = |i: raypick::InstanceId| i != id;
    assert!(scene.line_of_sight(a, b, &all.with_filter(&not_it)));
    // A point sees itself; non-finite points see nothing.
    assert!(scene.line_of_sight(b, b, &all));
    assert!(!scene.line_of_sight(Vec3::NAN, b, &all));
    assert!(!scene.line_of_sight(a, Vec3::new(f32::INFINITY, 0.0, 0.0), &all));
    // An end on the surface is blocked by it, unless a margin is left.
    let on = scene.cast_ray(&Ray::new(a, b), &all).unwrap().point;
    assert!(!scene.line_of_sight(a, on, &all));
    assert!(scene.line_of_sight(a, on, &all.with_t_max(1.0 - 1e-4)));
    assert_eq!(
        scene.lines_of_sight(&[(a, b), (a, on), (b, b)], &all),
        vec![false, false, true]
    );
    assert!(scene.lines_of_sight(&[], &all).is_empty());
}
