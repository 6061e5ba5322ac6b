//! The engine against the f64 brute force (`common::WorldTriangles`: every
//! triangle of every instance, world corners in f64, f64 Möller–Trumbore),
//! over random scenes: triangle soups, icosphere pieces (shared edges) and
//! whole icospheres (closed, so some ray origins are inside), placed by random
//! affine transforms (rotation, non-uniform scale, shear, mirror: `Rng::transform`),
//! hit by rays aimed at random points of random triangles, rays in random
//! directions, and rays from inside closed objects; for every `BvhPreset` and
//! both kernels.
//!
//! Tie classification (`common::agrees`, `WorldTriangles::check_closest`,
//! `check_all`). Each oracle hit carries a *slack*, how far (world units)
//! f32 rounding may move the engine's hit point along the plane:
//! `1e-5 · max(hit distance, scene coordinate magnitude) · max(1, 0.1 / |cos θ|)`
//! (`common::slack` gives the derivation: the model-space ray is rounded
//! relative to the coordinates, and a ray at angle θ to the normal turns a
//! perturbation δ into a slide of δ / |cos θ|). Then:
//! - same (instance, triangle) as the oracle's closest: `t` must agree
//!   within the slack, i.e. to 1e-5 relative for a hit farther than the
//!   scene's coordinates reach and not grazing;
//! - a different triangle is a *true tie* only if its `t` agrees with the
//!   oracle's closest within the slack and either the oracle hits that
//!   triangle too (two surfaces meet the ray at one distance: a shared edge
//!   or vertex, coincident copies) or the oracle's closest lies within the
//!   slack of an edge of its triangle, where rounding decides the side;
//! - a miss is accepted only when every oracle hit lies within its slack of
//!   an edge (a grazing ray), and a hit the oracle lacks only when the
//!   engine's own barycentrics put it within the slack of an edge.
//!
//! The slack grows with `common::conditioning` (slivers, ill-conditioned
//! transforms) and is 4× wider for Möller–Trumbore, whose `t` cancels more
//! (both found by seeds kept in tests/oracle.proptest-regressions); the
//! watertight kernel, the default, is held to the plain budget.
//!
//! Everything else is a failure: wrong instance, wrong triangle, wrong `t`,
//! a point off its triangle, an all-hits list out of order or with a missing
//! or extra hit, `intersects` disagreeing with the oracle.

use glam::Vec3;
use proptest::prelude::*;
use raypick::{BvhPreset, Kernel, Mesh, Model, Ray, RayCastSettings, Scene};
use raypick_eval::meshes::{icosphere, soup};
use raypick_eval::oracle::{point_error, WorldTriangles};
use raypick_eval::rng::Rng;

/// A model's mesh and, for a closed icosphere, its (centre, radius) in model
/// space, so that rays can start inside.
struct Piece {
    mesh: Mesh,
    closed: Option<(Vec3, f32)>,
}

fn piece(rng: &mut Rng, max_tris: usize) -> Piece {
    match rng.below(3) {
        0 => {
            let n = 1 + rng.below(max_tris);
            Piece {
                mesh: soup(rng, n),
                closed: None,
            }
        }
        kind => {
            let (radius, center) = (rng.range(0.3, 1.5), rng.vec3(-1.0, 1.0));
            let full = icosphere(rng.below(3) as u32, radius, center);
            if kind == 2 {
                return Piece {
                    mesh: full,
                    closed: Some((center, radius)),
                };
            }
            // A piece: a random subset of the triangles, still sharing edges.
            let keep = rng.range(0.2, 0.9);
            let mut tris: Vec<[u32; 3]> = full
                .triangles()
                .iter()
                .copied()
                .filter(|_| rng.f32() < keep)
                .collect();
            if tris.is_empty() {
                tris.push(full.triangles()[0]);
            }
            Piece {
                mesh: Mesh::new(full.positions().to_vec(), tris).expect("piece is valid"),
                closed: None,
            }
        }
    }
}

/// One random world: the pieces, and per preset a scene with the same
/// instances (same ids, same transforms).
struct World {
    pieces: Vec<Piece>,
    scenes: Vec<(BvhPreset, Scene)>,
}

fn world(seed: u64, models: usize, instances: usize, max_tris: usize) -> World {
    let mut rng = Rng(seed);
    let pieces: Vec<Piece> = (0..models).map(|_| piece(&mut rng, max_tris)).collect();
    let placements: Vec<_> = (0..instances)
        .map(|_| (rng.below(models), rng.transform(3.0)))
        .collect();
    let scenes = BvhPreset::ALL
        .iter()
        .map(|&preset| {
            let mut scene = Scene::new();
            let ids: Vec<_> = pieces
                .iter()
                .map(|p| scene.add_model(Model::with_preset(p.mesh.clone(), preset)))
                .collect();
            for &(m, xf) in &placements {
                scene.add_instance(ids[m], xf).expect("invertible");
            }
            (preset, scene)
        })
        .collect();
    World { pieces, scenes }
}

/// Rays: a third aimed at a random point of a random triangle (origin at a
/// random distance, direction of random length), a third random, a third
/// from inside a closed instance when there is one.
fn rays(rng: &mut Rng, w: &World, n: usize) -> Vec<Ray> {
    let scene = &w.scenes[0].1;
    let live: Vec<_> = scene.instances().collect();
    (0..n)
        .map(|i| {
            let (_, inst) = live[rng.below(live.len())];
            let piece = &w.pieces[inst.model.0 as usize];
            match (i % 3, piece.closed) {
                (0, _) => {
                    let mesh = &piece.mesh;
                    let c = mesh.triangle_positions(rng.below(mesh.triangles().len()));
                    let (a, b) = (rng.f32(), rng.f32());
                    let (a, b) = if a + b > 1.0 {
                        (1.0 - a, 1.0 - b)
                    } else {
                        (a, b)
                    };
                    let local = c[0] + (c[1] - c[0]) * a + (c[2] - c[0]) * b;
                    let target = inst.world_from_local.transform_point3(local);
                    let origin = target + rng.unit_vec3() * rng.range(0.5, 8.0);
                    Ray::new(origin, (target - origin) * rng.range(0.1, 10.0))
                }
                (2, Some((center, radius))) => {
                    let local = center + rng.unit_vec3() * radius * 0.5 * rng.f32();
                    let origin = inst.world_from_local.transform_point3(local);
                    Ray::new(origin, rng.unit_vec3() * rng.range(0.1, 10.0))
                }
                _ => Ray::new(rng.vec3(-6.0, 6.0), rng.unit_vec3() * rng.range(0.1, 10.0)),
            }
        })
        .collect()
}

/// Every check of one ray on one scene with one kernel.
fn check_ray(
    scene: &Scene,
    oracle: &WorldTriangles,
    ray: &Ray,
    kernel: Kernel,
) -> Result<(), String> {
    let settings = RayCastSettings::default().with_kernel(kernel);
    let expected = oracle.all(ray, &settings, |_| true);
    let hit = scene.cast_ray(ray, &settings);
    oracle
        .check_closest(ray, hit.as_ref(), &expected)
        .map_err(|e| format!("closest: {e}"))?;
    if let Some(h) = &hit {
        let (distance, tolerance) = point_error(scene, h);
        if distance.is_nan() || distance > tolerance {
            return Err(format!(
                "point {} is {distance:e} from its triangle (tolerance {tolerance:e}): {h:?}",
                h.point
            ));
        }
    }
    // The bare query finds the same hit, and completing it gives the very
    // record `cast_ray` built (bit for bit: the same code on the same corners).
    let bare = scene.cast_ray_bare(ray, &settings);
    let same_brief = match (&bare, &hit) {
        (None, None) => true,
        (Some(b), Some(h)) => {
            (b.instance, b.model, b.triangle, b.t, b.u, b.v)
                == (h.instance, h.model, h.triangle, h.t, h.u, h.v)
                && b.geometric_normal == h.geometric_normal
                && b.front_face == h.front_face
        }
        _ => false,
    };
    let completed = bare.as_ref().and_then(|b| scene.complete_hit(b));
    if !same_brief || completed != hit {
        return Err(format!(
            "cast_ray_bare {bare:?} completes to {completed:?}, cast_ray {hit:?}"
        ));
    }
    let all = scene.cast_ray_all(ray, &settings);
    oracle
        .check_all(ray, &all, &expected)
        .map_err(|e| format!("all hits: {e}"))?;
    let any = scene.intersects(ray, &settings);
    let ambiguous = expected.iter().all(|o| o.near_edge())
        && all.iter().all(|h| oracle.engine_near_edge(ray, h));
    if any == expected.is_empty() && !ambiguous {
        return Err(format!(
            "intersects {any}, oracle has {} hits",
            expected.len()
        ));
    }
    if any != hit.is_some() {
        return Err(format!("intersects {any} but cast_ray {hit:?}"));
    }
    Ok(())
}

/// Checks every ray of a world; returns how many rays the oracle says hit.
fn check_world(
    seed: u64,
    models: usize,
    instances: usize,
    max_tris: usize,
    n_rays: usize,
) -> Result<usize, String> {
    let w = world(seed, models, instances, max_tris);
    let oracles = [Kernel::MollerTrumbore, Kernel::Watertight]
        .map(|k| (k, WorldTriangles::new(&w.scenes[0].1).for_kernel(k)));
    let mut rng = Rng(seed ^ 0x5EED);
    let mut hits = 0;
    for ray in rays(&mut rng, &w, n_rays) {
        hits += !oracles[1]
            .1
            .all(&ray, &RayCastSettings::default(), |_| true)
            .is_empty() as usize;
        for (preset, scene) in &w.scenes {
            for (kernel, oracle) in &oracles {
                let kernel = *kernel;
                check_ray(scene, oracle, &ray, kernel)
                    .map_err(|e| format!("{preset:?} {kernel:?} {ray:?}: {e}"))?;
            }
        }
    }
    Ok(hits)
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 512, ..ProptestConfig::default() })]

    #[test]
    fn picks_agree_with_the_f64_brute_force(
        seed in any::<u64>(),
        models in 1usize..=3,
        instances in 1usize..=6,
        max_tris in 1usize..=150,
    ) {
        check_world(seed, models, instances, max_tris, 48).map_err(TestCaseError::fail)?;
    }
}

/// A larger fixed-seed world (many instances of few models overlapping):
/// reproducible without proptest's random seeds.
#[test]
fn crowded_world_agrees_with_the_f64_brute_force() {
    let (mut hits, mut rays) = (0, 0);
    for seed in 0..4 {
        hits += check_world(seed, 3, 24, 120, 150).unwrap_or_else(|e| panic!("seed {seed}: {e}"));
        rays += 150;
    }
    // The test is only as good as its hits: most aimed and inside rays hit.
    eprintln!("crowded world: {hits} of {rays} rays hit");
    assert!(hits * 2 > rays, "{hits} of {rays}");
}
