//! The fill rule over whole meshes: every sample inside a planar mesh is
//! drawn by exactly one of its triangles, under random cameras and with
//! vertices and edges placed exactly on samples. Oracle: counting, against
//! the mesh's outline (a square, projected in f64).

use glam::{DVec2, Vec3};
use raypick_eval::rng::Rng;

use super::raster::Setup;
use super::screen::Screen;
use crate::camera::{Camera, Projection};
use crate::mesh::Mesh;
use crate::model::Model;
use crate::scene::Scene;

/// An `n × n` grid on the unit square of the plane `z = 0`, interior
/// vertices jittered by up to `jitter` cells, each cell cut along a random
/// diagonal (both windings: every other cell's triangles reversed).
fn grid(rng: &mut Rng, n: usize, jitter: f32, scale: f32) -> Mesh {
    let mut positions = Vec::new();
    for j in 0..=n {
        for i in 0..=n {
            let interior = i > 0 && j > 0 && i < n && j < n;
            let (dx, dy) = if interior {
                (rng.range(-jitter, jitter), rng.range(-jitter, jitter))
            } else {
                (0.0, 0.0)
            };
            positions.push(Vec3::new(
                (i as f32 + dx) * scale / n as f32,
                (j as f32 + dy) * scale / n as f32,
                0.0,
            ));
        }
    }
    let at = |i: usize, j: usize| (j * (n + 1) + i) as u32;
    let mut triangles = Vec::new();
    for j in 0..n {
        for i in 0..n {
            let (a, b, c, d) = (at(i, j), at(i + 1, j), at(i + 1, j + 1), at(i, j + 1));
            let mut cell = if rng.below(2) == 0 {
                [[a, b, c], [a, c, d]]
            } else {
                [[a, b, d], [b, c, d]]
            };
            if (i + j) % 2 == 1 {
                for t in &mut cell {
                    t.swap(1, 2);
                }
            }
            triangles.extend(cell);
        }
    }
    Mesh::new(positions, triangles).expect("a grid")
}

/// For every sample of a `w × h` image, how many triangles of the scene's
/// one instance cover it, and whether its centre lies inside the square
/// `corners` (pixel positions, f64) by more than `margin` pixels, on it
/// (within `margin`), or outside.
fn coverage(scene: &Scene, camera: &Camera, (w, h): (u32, u32)) -> Vec<(DVec2, usize)> {
    let screen = Screen::new(camera, w, h).expect("a camera");
    let (_, inst) = scene.instances().next().expect("one instance");
    let mesh = scene.models()[0].mesh();
    let rows = screen.rows_for(inst);
    let setups: Vec<Setup> = mesh
        .triangles()
        .iter()
        .filter_map(|t| {
            let c = t.map(|i| rows.local_corner(mesh.positions()[i as usize]));
            Setup::new(c.each_ref(), screen.front_sign(), false)
        })
        .collect();
    let mut out = Vec::new();
    for y in 0..h {
        for x in 0..w {
            let p = DVec2::new(x as f64 + 0.5, y as f64 + 0.5);
            let n = setups
                .iter()
                .filter(|s| s.sample(p.x, p.y, 0.0).is_some())
                .count();
            out.push((p, n));
        }
    }
    out
}

/// Whether `p` is inside the convex quadrilateral `q` by more than
/// `margin`, and whether it is outside by more than `margin`.
fn inside_outside(q: [DVec2; 4], p: DVec2, margin: f64) -> (bool, bool) {
    let side: Vec<f64> = (0..4)
        .map(|k| {
            let (a, b) = (q[k], q[(k + 1) % 4]);
            let e = b - a;
            e.perp_dot(p - a) / e.length()
        })
        .collect();
    let sign = if side.iter().sum::<f64>() > 0.0 {
        1.0
    } else {
        -1.0
    };
    let inside = side.iter().all(|s| s * sign > margin);
    let outside = side.iter().any(|s| s * sign < -margin);
    (inside, outside)
}

#[test]
fn every_sample_inside_a_planar_mesh_is_drawn_by_exactly_one_triangle() {
    let mut rng = Rng::new(0x1dbf);
    for case in 0..24 {
        let n = 3 + rng.below(6);
        let mesh = grid(&mut rng, n, 0.35, 1.0);
        let mut scene = Scene::new();
        let model = scene.add_model(Model::new(mesh));
        // A rotation, a uniform scale (mirrored one time in three) and a
        // translation.
        let scale = rng.range(0.3, 3.0);
        let mirror = if rng.below(3) == 0 { -1.0 } else { 1.0 };
        let inst = glam::Affine3A::from_scale_rotation_translation(
            Vec3::new(scale * mirror, scale, scale),
            rng.quat(),
            rng.vec3(-2.0, 2.0),
        );
        scene.add_instance(model, inst).expect("invertible");
        let square = [(0.0, 0.0), (1.0, 0.0), (1.0, 1.0), (0.0, 1.0)]
            .map(|(x, y)| inst.transform_point3(Vec3::new(x, y, 0.0)));
        let centre = inst.transform_point3(Vec3::new(0.5, 0.5, 0.0));
        let normal = inst.transform_vector3(Vec3::Z).normalize();
        // From the front or the back, at a slant, both projections.
        let side = if rng.below(2) == 0 { 1.0 } else { -1.0 };
        let towards = (normal * side + rng.unit_vec3() * 0.4).normalize();
        let up = if towards.cross(Vec3::Y).length() > 0.1 {
            Vec3::Y
        } else {
            Vec3::X
        };
        let projection = if case % 2 == 0 {
            Projection::Perspective { fov_y: 0.9 }
        } else {
            Projection::Orthographic {
                height: 1.6 * scale,
            }
        };
        let camera = Camera::look_at(centre + towards * 2.0 * scale, centre, up, projection)
            .expect("camera");
        let size = (48, 36);
        let screen = Screen::new(&camera, size.0, size.1).unwrap();
        let q = square.map(|p| screen.world_corner(p.as_dvec3()).pixel);
        let mut inside = 0;
        for (p, n) in coverage(&scene, &camera, size) {
            let (is_in, is_out) = inside_outside(q, p, 1e-9);
            if is_in {
                inside += 1;
                assert_eq!(n, 1, "case {case}: sample {p} inside drawn {n} times");
            } else if is_out {
                assert_eq!(n, 0, "case {case}: sample {p} outside drawn");
            } else {
                assert!(
                    n <= 1,
                    "case {case}: sample {p} on the outline drawn {n} times"
                );
            }
        }
        assert!(inside > 30, "case {case}: only {inside} samples inside");
    }
}

#[test]
fn vertices_and_edges_exactly_on_samples_are_drawn_once() {
    // An orthographic camera whose pixel centres are the grid's vertices
    // (cells 2 px wide), its edges' midpoints and its cells' centres: every
    // vertex, edge and diagonal passes exactly through samples (the pixel
    // positions are exact in binary).
    let mut rng = Rng::new(7);
    let (w, h) = (64u32, 48u32);
    let mesh = grid(&mut rng, 12, 0.0, 24.0);
    let mut scene = Scene::new();
    let model = scene.add_model(Model::new(mesh));
    // World x is pixel x and world y is h − pixel y, so the grid's vertex
    // (i, j) at (2i + 8.5, 2j + 8.5) is a pixel centre.
    let offset = Vec3::new(8.5, 8.5, 0.0);
    scene
        .add_instance(model, glam::Affine3A::from_translation(offset))
        .unwrap();
    let middle = Vec3::new(w as f32 * 0.5, h as f32 * 0.5, 0.0);
    let camera = Camera::look_at(
        middle + Vec3::Z * 10.0,
        middle,
        Vec3::Y,
        Projection::Orthographic { height: h as f32 },
    )
    .unwrap();
    let mut on_vertices = 0;
    for (p, n) in coverage(&scene, &camera, (w, h)) {
        let world = DVec2::new(p.x, h as f64 - p.y) - DVec2::new(8.5, 8.5);
        let strictly_inside = world.x > 0.0 && world.y > 0.0 && world.x < 24.0 && world.y < 24.0;
        let outside = world.x < 0.0 || world.y < 0.0 || world.x > 24.0 || world.y > 24.0;
        if strictly_inside {
            assert_eq!(n, 1, "sample {p} (grid {world}) drawn {n} times");
            on_vertices += (world % 2.0 == DVec2::ZERO) as usize;
        } else if outside {
            assert_eq!(n, 0, "sample {p} outside drawn");
        } else {
            assert!(n <= 1, "sample {p} on the outline drawn {n} times");
        }
    }
    assert_eq!(on_vertices, 11 * 11, "interior vertices on samples");
}
