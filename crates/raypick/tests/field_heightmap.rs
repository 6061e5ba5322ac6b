//! Heightmap casts (`raypick::field::Heightmap::cast`) against two oracles:
//! the engine picking the same heightmap as a mesh (`Heightmap::to_mesh`,
//! placed by a translation to the heightmap's origin), and brute force over
//! every triangle of that mesh in f64 (Möller–Trumbore, edges inclusive,
//! corners `origin + local` in f64).
//!
//! Agreement rule. A ray is *ambiguous* when the f64 oracle's closest hit is
//! within 1e-5 (barycentric) of an edge of its triangle, or another
//! triangle is hit within the `t` tolerance of it, or the ray grazes the
//! surface (|cos| < 1e-3 between the ray and the normal): rounding may then
//! pick either triangle or, for a grazing ray, miss; so is a cast hit within
//! the point tolerance of an edge of its triangle (a ray touching a ridge or
//! a peak). Otherwise the cast must
//! hit the same triangle (and so the same cell) as both oracles, at a point
//! within `tol = 1e-5 · (1 + the map's extent + |t·d|)` (plus the f32
//! rounding of the point) of the f64 point, and within
//! `tol · max(1, 0.1 / |cos θ|)` of the engine's point (the engine's f32
//! kernel slides its hit along the plane by its rounding over `|cos θ|`). At most 3 % of rays may be ambiguous (measured: 1.8 %).
//!
//! Rays are aimed at random points of random cells from above, from below,
//! at grazing angles, vertically, along cell edges (a zero x or z direction
//! on a vertex column) and through vertices; heightmaps are random, with
//! plateaus, and 1e5 from the world origin.

use glam::{Affine3A, DVec3, Vec3};
use raypick::field::{FieldError, Heightmap};
use raypick::{Model, Ray, RayCastSettings, Scene};
use raypick_eval::rng::Rng;

/// f64 Möller–Trumbore, edges inclusive: `(t, u, v)`.
fn mt64(o: DVec3, d: DVec3, c: [DVec3; 3]) -> Option<(f64, f64, f64)> {
    let (e1, e2) = (c[1] - c[0], c[2] - c[0]);
    let p = d.cross(e2);
    let det = e1.dot(p);
    if det == 0.0 {
        return None;
    }
    let s = o - c[0];
    let u = s.dot(p) / det;
    let q = s.cross(e1);
    let v = d.dot(q) / det;
    let t = e2.dot(q) / det;
    (u >= 0.0 && v >= 0.0 && u + v <= 1.0).then_some((t, u, v))
}

/// Distance from `p` to the segment `ab`.
fn segment_distance(p: DVec3, a: DVec3, b: DVec3) -> f64 {
    let ab = b - a;
    let s = ((p - a).dot(ab) / ab.length_squared()).clamp(0.0, 1.0);
    p.distance(a + ab * s)
}

struct Case {
    map: Heightmap,
    scene: Scene,
    corners: Vec<[DVec3; 3]>,
    extent: f64,
}

impl Case {
    fn new(map: Heightmap) -> Self {
        let mesh = map.to_mesh();
        let origin = map.origin();
        let corners = (0..mesh.triangles().len())
            .map(|k| mesh.triangle_positions(k).map(|p| origin + p.as_dvec3()))
            .collect();
        let extent = mesh
            .positions()
            .iter()
            .fold(0.0f64, |m, p| m.max(p.abs().max_element() as f64));
        let mut scene = Scene::new();
        let model = scene.add_model(Model::new(mesh));
        scene
            .add_instance(model, Affine3A::from_translation(origin.as_vec3()))
            .unwrap();
        Self {
            map,
            scene,
            corners,
            extent,
        }
    }

    /// The surface height under `p`, from a vertical f64 ray against every
    /// triangle (`None` off the map).
    fn height_at(&self, p: DVec3) -> Option<f64> {
        let top = DVec3::new(p.x, 1e9, p.z);
        self.corners
            .iter()
            .find_map(|c| mt64(top, DVec3::NEG_Y, *c))
            .map(|(t, ..)| top.y - t)
    }

    /// Checks one ray; returns whether it was ambiguous.
    fn check(&self, ray: &Ray, what: &str) -> bool {
        let (o, d) = (ray.origin.as_dvec3(), ray.direction.as_dvec3());
        let mut hits: Vec<(f64, u32, f64)> = Vec::new();
        for (k, c) in self.corners.iter().enumerate() {
            if let Some((t, u, v)) = mt64(o, d, *c) {
                if t >= 0.0 {
                    hits.push((t, k as u32, u.min(v).min(1.0 - u - v)));
                }
            }
        }
        hits.sort_by(|a, b| a.0.total_cmp(&b.0));
        let field = self.map.cast(ray, 0.0, f32::INFINITY);
        let engine = self.scene.cast_ray(ray, &RayCastSettings::default());
        // Tolerance at the hit (the oracle's, or the cast's when the oracle
        // misses), plus the f32 rounding of the world point.
        let t_ref = hits
            .first()
            .map_or_else(|| field.map_or(0.0, |f| f.t as f64), |h| h.0);
        let tol = 1e-5 * (1.0 + self.extent + t_ref * d.length())
            + (o + d * t_ref).abs().max_element() * f32::EPSILON as f64;
        // A cast hit on an edge of its triangle (a ray touching a ridge or
        // a peak, which f64 may see as a near miss) is a tie.
        let on_edge = field.is_some_and(|f| {
            let c = self.corners[f.triangle as usize];
            (0..3).any(|k| segment_distance(f.point.as_dvec3(), c[k], c[(k + 1) % 3]) <= tol)
        });
        let Some(&(t, triangle, margin)) = hits.first() else {
            assert!(
                field.is_none() || on_edge,
                "{what}: the f64 oracle misses, the cast hits {field:?}"
            );
            return on_edge;
        };
        let c = self.corners[triangle as usize];
        let n = (c[1] - c[0]).cross(c[2] - c[0]).normalize();
        let cos = n.dot(d.normalize()).abs();
        let grazing = cos < 1e-3;
        let tie = hits.get(1).is_some_and(|h| (h.0 - t) * d.length() < tol);
        if margin < 1e-5 || tie || grazing || on_edge {
            return true;
        }
        let point = o + d * t;
        let f = field.unwrap_or_else(|| {
            panic!("{what}: the cast misses, the oracle hits triangle {triangle} at t {t}")
        });
        assert_eq!(
            f.triangle,
            triangle,
            "{what}: triangle (oracle t {t}, cast t {}) {ray:?} {:?}",
            f.t,
            &hits[..hits.len().min(4)]
        );
        let w = self.map.width() - 1;
        assert_eq!(
            f.cell,
            [(triangle / 2) % w, (triangle / 2) / w],
            "{what}: cell"
        );
        assert!(
            f.point.as_dvec3().distance(point) <= tol,
            "{what}: point {} vs {point}",
            f.point
        );
        assert!(
            (f.t as f64 - t).abs() * d.length() <= tol,
            "{what}: t {} vs {t}",
            f.t
        );
        let e = engine.unwrap_or_else(|| panic!("{what}: the engine misses"));
        // The engine's f32 kernel slides a hit along the plane by its
        // rounding over |cos θ| (the oracle test's slack).
        let tol_e = tol * (0.1 / cos).max(1.0);
        // The engine may break a tie the other way: a different triangle is
        // fine where its own hit is on an edge of that triangle.
        let ec = self.corners[e.triangle as usize];
        let engine_on_edge =
            (0..3).any(|k| segment_distance(e.point.as_dvec3(), ec[k], ec[(k + 1) % 3]) <= tol_e);
        assert!(
            e.triangle == triangle || engine_on_edge,
            "{what}: engine triangle {} vs {triangle}",
            e.triangle
        );
        // (A touch of a ridge or peak on the way, on the engine's side.)
        assert!(
            e.triangle != triangle || e.point.distance(f.point) as f64 <= tol_e,
            "{what}: engine point {} vs {} (cos {cos})",
            e.point,
            f.point
        );
        assert!(
            f.normal.as_dvec3().distance(n) < 1e-4,
            "{what}: normal {} vs {n}",
            f.normal
        );
        // The documented winding: counter-clockwise seen from +y.
        assert_eq!(e.front_face, d.dot(n) < 0.0, "{what}: front face");
        false
    }
}

fn random_map(rng: &mut Rng, origin: DVec3) -> Heightmap {
    let (w, h) = (2 + rng.below(14) as u32, 2 + rng.below(14) as u32);
    let size = [0.25 + 2.0 * rng.f64(), 0.25 + 2.0 * rng.f64()];
    let plateau = rng.below(3) == 0;
    let heights = (0..w * h)
        .map(|_| {
            let v = rng.range(-2.0, 3.0);
            if plateau {
                v.round()
            } else {
                v
            }
        })
        .collect();
    Heightmap::new(origin, size, w, h, heights).unwrap()
}

/// A point on the surface of cell `(i, j)` at `(fx, fz)`, in world f64.
fn surface_point(case: &Case, rng: &mut Rng) -> DVec3 {
    let k = rng.below(case.corners.len());
    let c = case.corners[k];
    let (mut a, mut b) = (rng.f64(), rng.f64());
    if a + b > 1.0 {
        (a, b) = (1.0 - a, 1.0 - b);
    }
    c[0] + (c[1] - c[0]) * a + (c[2] - c[0]) * b
}

#[test]
fn cast_matches_engine_and_brute_force() {
    let mut rng = Rng::new(20);
    let (mut rays, mut ambiguous) = (0, 0);
    for origin in [
        DVec3::ZERO,
        DVec3::new(-3.0, 1.0, 7.0),
        DVec3::new(1.0e5, -50.0, -1.0e5),
    ] {
        for m in 0..30 {
            let case = Case::new(random_map(&mut rng, origin));
            for r in 0..60 {
                let target = surface_point(&case, &mut rng);
                let kind = r % 6;
                let from = match kind {
                    // From above, steep or shallow.
                    0 | 1 => {
                        target
                            + DVec3::new(
                                rng.f64() * 8.0 - 4.0,
                                1.0 + 6.0 * rng.f64(),
                                rng.f64() * 8.0 - 4.0,
                            )
                    }
                    // Grazing: nearly horizontal.
                    2 => {
                        target
                            + DVec3::new(
                                10.0 * rng.f64() - 5.0,
                                0.3 * rng.f64(),
                                10.0 * rng.f64() - 5.0,
                            )
                    }
                    // From below.
                    3 => {
                        target
                            - DVec3::new(
                                rng.f64() * 4.0 - 2.0,
                                1.0 + 3.0 * rng.f64(),
                                rng.f64() * 4.0 - 2.0,
                            )
                    }
                    // Vertical, from above.
                    4 => target + DVec3::new(0.0, 5.0, 0.0),
                    // Random origin above the map, random direction (often a miss).
                    _ => origin + DVec3::new(rng.f64() * 30.0 - 5.0, 4.0, rng.f64() * 30.0 - 5.0),
                };
                let dir = if kind == 5 {
                    DVec3::new(rng.f64() - 0.5, -rng.f64(), rng.f64() - 0.5)
                } else {
                    target - from
                };
                let ray = Ray::new(from.as_vec3(), (dir * (0.5 + rng.f64())).as_vec3());
                rays += 1;
                ambiguous += case.check(
                    &ray,
                    &format!("origin {origin} map {m} ray {r} kind {kind}"),
                ) as usize;
            }
        }
    }
    println!("{ambiguous} of {rays} rays ambiguous");
    assert!(
        ambiguous * 100 <= 3 * rays,
        "{ambiguous} of {rays} ambiguous"
    );
}

/// Rays in the vertical plane of a vertex column (x direction zero, x on the
/// lattice), through vertices, and along the diagonal: edges of the mesh.
/// Ties are allowed (`Case::check`); leaks are not: a ray from above the
/// surface aimed just below a vertex must hit by then.
#[test]
fn rays_along_edges_and_through_vertices_do_not_leak() {
    let mut rng = Rng::new(7);
    for m in 0..40 {
        let mut map = random_map(&mut rng, DVec3::new(16.0, 0.0, -32.0));
        while map.width() < 3 || map.depth() < 3 {
            map = random_map(&mut rng, DVec3::new(16.0, 0.0, -32.0));
        }
        let case = Case::new(map);
        let (w, h) = (case.map.width(), case.map.depth());
        for r in 0..40 {
            // Interior vertices: a ray aimed at a rim vertex leaves the map
            // exactly at its hit, where rounding decides hit or miss.
            let (i, j) = (
                1 + rng.below(w as usize - 2) as u32,
                1 + rng.below(h as usize - 2) as u32,
            );
            let mesh = case.map.to_mesh();
            let v = case.map.origin() + mesh.positions()[(i + w * j) as usize].as_dvec3();
            let from = match r % 3 {
                // Through a vertex.
                0 => {
                    v + DVec3::new(
                        rng.f64() * 6.0 - 3.0,
                        2.0 + rng.f64() * 4.0,
                        rng.f64() * 6.0 - 3.0,
                    )
                }
                // In the plane x = vertex x.
                1 => v + DVec3::new(0.0, 2.0 + rng.f64() * 4.0, rng.f64() * 6.0 - 3.0),
                // In the plane z = vertex z.
                _ => v + DVec3::new(rng.f64() * 6.0 - 3.0, 2.0 + rng.f64() * 4.0, 0.0),
            };
            let ray = Ray::new(from.as_vec3(), (v - from).as_vec3());
            // Aimed just below the vertex from a point above the surface,
            // the ray crosses the surface before t = 1: it must hit.
            let below = v - DVec3::new(0.0, 1e-4, 0.0);
            let sunk = Ray::new(from.as_vec3(), (below - from).as_vec3());
            if case.height_at(from).is_some_and(|h| from.y > h) {
                let hit = case.map.cast(&sunk, 0.0, f32::INFINITY);
                let hit = hit.unwrap_or_else(|| panic!("map {m} ray {r}: leaked by vertex {v}"));
                assert!(
                    hit.t <= 1.0 + 1e-5,
                    "map {m} ray {r}: t {} beyond the aimed point",
                    hit.t
                );
                case.check(&sunk, &format!("sunk map {m} ray {r}"));
            }
            case.check(&ray, &format!("edge map {m} ray {r}"));
        }
    }
}

/// A large flat map with one peak: long grazing rays skip most of it through
/// the pyramid and must still find the peak (brute force says where).
#[test]
fn pyramid_skips_and_still_finds_the_peak() {
    let n = 129u32;
    let mut heights = vec![0.0f32; (n * n) as usize];
    heights[(100 + n * 37) as usize] = 5.0;
    let case = Case::new(
        Heightmap::new(DVec3::new(-64.0, 0.0, -64.0), [1.0, 1.0], n, n, heights).unwrap(),
    );
    let peak = DVec3::new(-64.0 + 100.0, 5.0, -64.0 + 37.0);
    let mut rng = Rng::new(3);
    for r in 0..20 {
        let from = DVec3::new(
            -80.0 + 10.0 * rng.f64(),
            2.0 + 2.0 * rng.f64(),
            -80.0 + 140.0 * rng.f64(),
        );
        let target = peak - DVec3::new(0.1 * rng.f64(), 1.0 + rng.f64(), 0.1 * rng.f64());
        let ray = Ray::new(from.as_vec3(), (target - from).as_vec3());
        assert!(
            !case.check(&ray, &format!("peak ray {r}")),
            "peak ray {r} ambiguous"
        );
        assert!(case.map.cast(&ray, 0.0, f32::INFINITY).is_some());
        // A ray passing high above everything misses.
        let high = Ray::new(Vec3::new(-70.0, 6.0, 0.0), Vec3::new(1.0, 0.001, 0.2));
        assert!(case.map.cast(&high, 0.0, f32::INFINITY).is_none());
    }
}

#[test]
fn vertical_rays_t_range_and_bad_input() {
    let map = Heightmap::new(
        DVec3::new(1.0, 10.0, 1.0),
        [2.0, 2.0],
        2,
        2,
        vec![0.0, 2.0, 4.0, 6.0],
    )
    .unwrap();
    // Straight down onto (x, z) = (2, 2) local (1, 1): below the diagonal
    // (fx = fz = 0.5, a tie: fx ≥ fz picks triangle 0), height h00 + 0.5·2 + 0.5·4 = 3.
    let down = Ray::new(Vec3::new(2.0, 20.0, 2.0), Vec3::new(0.0, -2.0, 0.0));
    let hit = map.cast(&down, 0.0, f32::INFINITY).unwrap();
    assert_eq!(
        (hit.triangle, hit.t, hit.point),
        (0, 3.5, Vec3::new(2.0, 13.0, 2.0))
    );
    // The far corner of the map belongs to it.
    let corner = Ray::new(Vec3::new(3.0, 20.0, 3.0), Vec3::new(0.0, -1.0, 0.0));
    assert_eq!(
        map.cast(&corner, 0.0, f32::INFINITY).map(|h| h.point),
        Some(Vec3::new(3.0, 16.0, 3.0))
    );
    assert!(map.cast(&down, 0.0, 3.0).is_none());
    assert!(map.cast(&down, 4.0, 9.0).is_none());
    assert!(map
        .cast(
            &Ray::new(Vec3::new(3.5, 20.0, 2.0), Vec3::NEG_Y),
            0.0,
            f32::INFINITY
        )
        .is_none());
    assert!(map
        .cast(&Ray::new(Vec3::ONE, Vec3::ZERO), 0.0, f32::INFINITY)
        .is_none());
    assert!(map
        .cast(
            &Ray::new(Vec3::ONE, Vec3::new(f32::NAN, 1.0, 0.0)),
            0.0,
            f32::INFINITY
        )
        .is_none());
    assert_eq!(
        Heightmap::new(DVec3::ZERO, [1.0, 1.0], 1, 3, vec![0.0; 3]),
        Err(FieldError::EmptyAxis { axis: 0 })
    );
    assert_eq!(
        Heightmap::new(
            DVec3::ZERO,
            [1.0, 1.0],
            2,
            2,
            vec![0.0, 1.0, f32::INFINITY, 0.0]
        ),
        Err(FieldError::BadValue {
            index: 2,
            value: f32::INFINITY
        })
    );
    assert!(matches!(
        Heightmap::new(DVec3::ZERO, [1.0, -1.0], 2, 2, vec![0.0; 4]),
        Err(FieldError::BadCellSize { axis: 1, .. })
    ));
    assert!(matches!(
        Heightmap::new(DVec3::ZERO, [1.0, 1.0], 2, 2, vec![0.0; 5]),
        Err(FieldError::LengthMismatch {
            expected: 4,
            got: 5
        })
    ));
}
