//! Shapes that made the BVH build quadratic (a polygon fan: every triangle
//! shares one corner; a fan round a centre; a strip; stacked slivers; one
//! triangle repeated; needles across the mesh) build a tree of bounded
//! depth and size, and picks on them stay exact.
//!
//! Oracles: the depth of a balanced tree (`log₂ n` binary levels, about a
//! third as many 8-wide ones) and the brute-force f64 ray–triangle test of
//! `raypick_eval::oracle` (every triangle tested, no hierarchy). Time is
//! measured by the `build_shapes` bench, not here.

use glam::{Affine3A, Vec3};
use raypick::{Model, Ray, RayCastSettings, Scene};
use raypick_eval::build_shapes::BuildShape;
use raypick_eval::oracle::{agrees, oracle_all};
use raypick_eval::rng::Rng;

#[test]
fn regression_fans_strips_slivers_and_duplicates_build_shallow_trees() {
    for n in [10_000usize, 100_000] {
        let log2 = (usize::BITS - n.leading_zeros()) as usize;
        for shape in BuildShape::ALL {
            let stats = Model::new(shape.mesh(n)).bvh_stats();
            // 8-wide levels: a balanced tree has about log₂ n / 3 (6 at
            // 10^5); the build keeps the binary tree within 4·log₂ n + 8
            // levels, and the wide tree is no deeper. The polygon fan had
            // 349 at 10^4.
            let bound = 4 * log2 + 8;
            assert!(
                stats.depth <= bound,
                "{} at {n}: depth {} > {bound}",
                shape.name(),
                stats.depth,
            );
            // At least two triangles per leaf on average, at least two
            // children per inner node.
            assert!(
                stats.leaves <= n / 2 && stats.nodes <= stats.leaves,
                "{} at {n}: {stats:?}",
                shape.name()
            );
        }
    }
}

#[test]
fn picks_on_the_hard_shapes_agree_with_brute_force() {
    let mut rng = Rng::new(4);
    for shape in BuildShape::ALL {
        let mut scene = Scene::new();
        let mesh = shape.mesh(20_000);
        let m = scene.add_model(Model::new(mesh.clone()));
        scene.add_instance(m, Affine3A::IDENTITY).unwrap();
        let settings = RayCastSettings::default();
        let mut hits = 0;
        for _ in 0..200 {
            // Rays from above or below towards a point inside the cube
            // (not grazing the plane z = 0 most shapes lie in).
            let side = if rng.f32() < 0.5 { 3.0 } else { -3.0 };
            let origin = Vec3::new(rng.range(-2.0, 2.0), rng.range(-2.0, 2.0), side);
            // Half at a random triangle's centroid (slivers are too thin
            // to meet by chance), half at a random point.
            let target = if rng.f32() < 0.5 {
                let [a, b, c] = mesh.triangle_positions(rng.below(mesh.triangles().len()));
                (a + b + c) / 3.0
            } else {
                rng.vec3(-1.0, 1.0) * Vec3::new(1.0, 1.0, 0.1)
            };
            let ray = Ray::new(origin, (target - origin).normalize());
            let engine = scene
                .cast_ray(&ray, &settings)
                .map(|h| (h.instance, h.triangle, h.t));
            hits += engine.is_some() as usize;
            let oracle = oracle_all(&scene, &ray, &settings, |_| true);
            if let Err(e) = agrees(engine, &oracle) {
                panic!("{}: {e}", shape.name());
            }
        }
        assert!(hits >= 50, "{}: {hits} rays hit", shape.name());
    }
}
