//! Watertightness: a closed icosphere (subdivision 4, 5,120 triangles, every
//! edge shared by two triangles), ray origins inside it, rays aimed at shared
//! edges and at shared vertices (see `aimed_rays` for the three recipes) and
//! in random directions. Oracle: topology. A ray from a point inside a closed
//! surface must cross it, so every ray must hit; no f64 reference is needed.
//!
//! Meshes are centred at 0, 1e3, 1e5 and 1e6 with radius 2 and 2e-3, placed
//! three ways: built with those coordinates in model space (identity
//! instance), built at the origin with the centre as the instance
//! translation, and the same with a mirrored, sheared, non-uniform scale. A
//! combination is run when f32 can represent it: the spacing of f32 values
//! at the centre must be at most radius / 16, or the mesh (in model space) and
//! the ray origins and aimed points (in world space) collapse onto a few grid
//! points (radius 2e-3 at 1e5 has a spacing of 7.8e-3, four times the
//! radius). The skipped combinations are printed.
//!
//! The watertight kernel must leak on 0 rays, through every BVH preset.
//! Möller–Trumbore's leak rate is printed, not asserted (measured 2–12 %).

use std::collections::HashSet;

use glam::{Affine3A, DVec3, Vec3};
use raypick::{BvhPreset, Kernel, Model, Ray, RayCastSettings, Scene};
use raypick_eval::meshes::icosphere;
use raypick_eval::oracle::world_corners;
use raypick_eval::rng::Rng;

/// The f32 spacing at `x`: one ulp of its magnitude.
fn ulp(x: f32) -> f32 {
    let a = x.abs();
    f32::from_bits(a.to_bits() + 1) - a
}

/// The aimed rays of one placement, origins inside (within half the radius
/// of the centre, f32 world coordinates), by kind:
/// - `edge (f32 lerp)`: at `wa + (wb − wa)·s`, the lerp of the two f32 world
///   vertices computed in f32 (the literal recipe; far from the origin its
///   rounding puts the target up to half an f32 spacing off the edge);
/// - `edge`: the direction `(1 − s)·(a − o) + s·(b − o)` formed in f64 from
///   the exact (f64) world images `a`, `b` of the model-space vertices and
///   rounded to f32 once, so the ray passes within one rounding of the
///   direction (ε of the distance) of the edge at every centre;
/// - `vertex`: the direction `a − o` formed the same way.
fn aimed_rays(
    scene: &Scene,
    center: Vec3,
    inner: f32,
    rng: &mut Rng,
) -> Vec<(&'static str, Vec<Ray>)> {
    let (id, inst) = scene.instances().next().expect("one instance");
    let mesh = scene.model(inst.model).expect("model").mesh();
    let world32: Vec<Vec3> = mesh
        .positions()
        .iter()
        .map(|&p| inst.world_from_local.transform_point3(p))
        .collect();
    // Exact f64 images: a triangle's corners, by vertex index.
    let mut world64 = vec![DVec3::ZERO; mesh.positions().len()];
    for (t, tri) in mesh.triangles().iter().enumerate() {
        for (k, c) in world_corners(scene, id, t as u32).into_iter().enumerate() {
            world64[tri[k] as usize] = c;
        }
    }
    let inside = |rng: &mut Rng| center + rng.unit_vec3() * (inner * rng.f32());
    let mut edges = HashSet::new();
    for t in mesh.triangles() {
        for k in 0..3 {
            let (a, b) = (t[k], t[(k + 1) % 3]);
            edges.insert((a.min(b), a.max(b)));
        }
    }
    let mut edges: Vec<_> = edges.into_iter().collect();
    edges.sort_unstable();
    let (mut lerp32, mut edge64) = (Vec::new(), Vec::new());
    for (a, b) in edges {
        let (a, b) = (a as usize, b as usize);
        let s = rng.f32();
        let origin = inside(rng);
        let target = world32[a] + (world32[b] - world32[a]) * s;
        lerp32.push(Ray::new(origin, target - origin));
        let o = origin.as_dvec3();
        let d = (world64[a] - o) * (1.0 - s as f64) + (world64[b] - o) * s as f64;
        edge64.push(Ray::new(origin, d.as_vec3()));
    }
    let vertex = world64
        .iter()
        .map(|&target| {
            let origin = inside(rng);
            Ray::new(origin, (target - origin.as_dvec3()).as_vec3())
        })
        .collect();
    vec![
        ("edge (f32 lerp)", lerp32),
        ("edge", edge64),
        ("vertex", vertex),
    ]
}

/// Rays (among those with a valid direction) that hit nothing.
fn leaks(scene: &Scene, rays: &[Ray], kernel: Kernel) -> (usize, usize) {
    let settings = RayCastSettings::default().with_kernel(kernel);
    let valid: Vec<_> = rays.iter().filter(|r| r.is_valid()).collect();
    let missed = valid
        .iter()
        .filter(|r| scene.cast_ray(r, &settings).is_none())
        .count();
    (missed, valid.len())
}

fn scene_of(model: Model, world_from_local: Affine3A) -> Scene {
    let mut scene = Scene::new();
    let m = scene.add_model(model);
    scene.add_instance(m, world_from_local).expect("invertible");
    scene
}

#[test]
fn watertight_kernel_never_leaks_from_inside_a_closed_mesh() {
    const SUBDIVISIONS: u32 = 4; // 5,120 triangles
    let mut rng = Rng(2);
    let mut checked = 0;
    for center in [0.0f32, 1e3, 1e5, 1e6] {
        for radius in [2.0f32, 2e-3] {
            let c = Vec3::splat(center);
            if ulp(center) > radius / 16.0 {
                eprintln!(
                    "centre {center:e}, radius {radius:e}: skipped, f32 spacing {:e} > radius / 16",
                    ulp(center)
                );
                continue;
            }
            for placement in [
                "model-space coordinates",
                "instance translation",
                "general transform",
            ] {
                // Origins within `inner` of the centre are inside the mesh.
                let (mesh, xf, inner) = match placement {
                    "instance translation" => (
                        icosphere(SUBDIVISIONS, radius, Vec3::ZERO),
                        Affine3A::from_translation(c),
                        0.5 * radius,
                    ),
                    // Mirrored, rotated, non-uniformly scaled (0.6–1.6) and
                    // sheared (0.3): its smallest singular value exceeds 0.4,
                    // so the image holds the ball of 0.4 radius.
                    "general transform" => (
                        icosphere(SUBDIVISIONS, radius, Vec3::ZERO),
                        Affine3A::from_scale_rotation_translation(
                            Vec3::new(-1.6, 0.8, 1.2),
                            rng.quat(),
                            c,
                        ) * Affine3A::from_cols_array(&[
                            1.0, 0.3, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0,
                        ]),
                        0.2 * radius,
                    ),
                    _ => (
                        icosphere(SUBDIVISIONS, radius, c),
                        Affine3A::IDENTITY,
                        0.5 * radius,
                    ),
                };
                assert_eq!(mesh.triangles().len(), 5120);
                let scene = scene_of(Model::new(mesh.clone()), xf);
                let mut kinds = aimed_rays(&scene, c, inner, &mut rng);
                let random_rays: Vec<Ray> = (0..2000)
                    .map(|_| Ray::new(c + rng.unit_vec3() * (inner * rng.f32()), rng.unit_vec3()))
                    .collect();
                kinds.push(("random", random_rays));
                let mut mt = Vec::new();
                for (name, rays) in &kinds {
                    let (missed, n) = leaks(&scene, rays, Kernel::MollerTrumbore);
                    mt.push(format!(
                        "{name} {missed}/{n} = {:.2} %",
                        100.0 * missed as f64 / n as f64
                    ));
                    // Nearly every aimed ray has a valid direction (origin
                    // and target differ in f32): the test is not vacuous.
                    assert!(n * 10 >= rays.len() * 9, "{name}: only {n} valid rays");
                    for preset in BvhPreset::ALL {
                        let s = if preset == BvhPreset::default() {
                            &scene
                        } else {
                            &scene_of(Model::with_preset(mesh.clone(), preset), xf)
                        };
                        let (missed, n) = leaks(s, rays, Kernel::Watertight);
                        assert_eq!(
                            missed, 0,
                            "watertight leaked on {missed} of {n} {name}-aimed rays: centre {center:e}, \
                             radius {radius:e}, {placement}, {preset:?}"
                        );
                        checked += n;
                    }
                }
                eprintln!(
                    "centre {center:e}, radius {radius:e}, {placement}: Möller–Trumbore leaks: {}",
                    mt.join(", ")
                );
            }
        }
    }
    eprintln!("watertight: 0 leaks on {checked} rays (all presets)");
}
