//! Ray/triangle kernels as pure functions.
//!
//! Both take the ray in the triangle's own (model) space, with a direction
//! that need not be unit: `t` is in units of that direction. Both return the
//! same cheap [`TriangleHit`] with barycentrics in the Möller–Trumbore /
//! Embree convention `P = (1 − u − v)·v0 + u·v1 + v·v2`, edges inclusive,
//! `t ∈ [t_min, t_max]` inclusive, and no absolute epsilon anywhere (a fixed
//! determinant epsilon rejects every triangle of a small mesh, FACTS.md).

use glam::{DVec2, Vec3A};

/// The small record traversal carries; the full surface record is built once
/// for the winner only.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct TriangleHit {
    /// Ray parameter, in units of the ray's direction.
    pub t: f32,
    /// Barycentric weight of `v1`.
    pub u: f32,
    /// Barycentric weight of `v2`.
    pub v: f32,
    /// The ray meets the triangle's front: `dot(direction, cross(v1 − v0,
    /// v2 − v0)) < 0`, in the space of the test.
    pub front_face: bool,
}

/// Möller–Trumbore, "Fast, Minimum Storage Ray/Triangle Intersection" (1997),
/// without the classic absolute determinant epsilon.
///
/// Fast, but not watertight: a ray aimed exactly at an edge shared by two
/// triangles can miss both (7–11 % of edge-aimed rays, FACTS.md), because each
/// triangle rounds its own `u`, `v` differently. Parallel rays (`det == 0`)
/// and non-finite intermediate values miss.
#[inline]
pub fn moller_trumbore(
    origin: Vec3A,
    direction: Vec3A,
    [v0, v1, v2]: [Vec3A; 3],
    t_min: f32,
    t_max: f32,
) -> Option<TriangleHit> {
    let e1 = v1 - v0;
    let e2 = v2 - v0;
    let p = direction.cross(e2);
    let det = e1.dot(p); // = −dot(direction, e1 × e2)
    if det == 0.0 {
        return None;
    }
    let inv_det = 1.0 / det;
    let s = origin - v0;
    let u = s.dot(p) * inv_det;
    // Written negated so that NaN fails the test.
    if !(u >= 0.0 && u <= 1.0) {
        return None;
    }
    let q = s.cross(e1);
    let v = direction.dot(q) * inv_det;
    if !(v >= 0.0 && u + v <= 1.0) {
        return None;
    }
    let t = e2.dot(q) * inv_det;
    if !(t >= t_min && t <= t_max) {
        return None;
    }
    Some(TriangleHit {
        t,
        u,
        v,
        front_face: det > 0.0,
    })
}

/// A ray prepared once for [`watertight`]: the permutation that makes the
/// dominant direction axis `z`, and the shear that maps the direction to
/// `(0, 0, 1)`.
#[derive(Clone, Copy, Debug)]
pub struct ShearedRay {
    origin: Vec3A,
    /// Axis indices: `kz` is the dominant axis of the direction; `kx`, `ky`
    /// follow it cyclically, swapped when `direction[kz] < 0` so that the
    /// permutation plus shear preserves winding.
    k: [usize; 3],
    /// Shear `(Sx, Sy, Sz)` = `(dx/dz, dy/dz, 1/dz)` in permuted axes.
    shear: [f32; 3],
}

impl ShearedRay {
    /// Prepares `origin + t·direction` (direction non-zero and finite).
    pub fn new(origin: Vec3A, direction: Vec3A) -> Self {
        let a = direction.abs();
        let kz = if a.x >= a.y && a.x >= a.z {
            0
        } else if a.y >= a.z {
            1
        } else {
            2
        };
        let (mut kx, mut ky) = ((kz + 1) % 3, (kz + 2) % 3);
        if direction[kz] < 0.0 {
            std::mem::swap(&mut kx, &mut ky);
        }
        let dz = direction[kz];
        Self {
            origin,
            k: [kx, ky, kz],
            shear: [direction[kx] / dz, direction[ky] / dz, 1.0 / dz],
        }
    }
}

/// Woop, Benthin, Wald, "Watertight Ray/Triangle Intersection", JCGT 2(1)
/// 2013: the triangle is moved into the ray's sheared space, where the ray is
/// the `z` axis, and the 2D edge functions `U`, `V`, `W` decide the hit.
///
/// Watertight: along an edge shared by two triangles both compute the same
/// edge function bit for bit (the same two sheared vertices, the same
/// operations), so a ray cannot slip between them. An edge function that
/// rounds to exactly 0 is recomputed in f64 (the f32 products are exact in
/// f64), as the paper prescribes, so that its sign is the true sign.
#[inline]
pub fn watertight(
    ray: &ShearedRay,
    [v0, v1, v2]: [Vec3A; 3],
    t_min: f32,
    t_max: f32,
) -> Option<TriangleHit> {
    let [kx, ky, kz] = ray.k;
    let [sx, sy, sz] = ray.shear;
    let a = v0 - ray.origin;
    let b = v1 - ray.origin;
    let c = v2 - ray.origin;
    let (ax, ay) = (a[kx] - sx * a[kz], a[ky] - sy * a[kz]);
    let (bx, by) = (b[kx] - sx * b[kz], b[ky] - sy * b[kz]);
    let (cx, cy) = (c[kx] - sx * c[kz], c[ky] - sy * c[kz]);
    let mut u = cx * by - cy * bx;
    let mut v = ax * cy - ay * cx;
    let mut w = bx * ay - by * ax;
    if u == 0.0 || v == 0.0 || w == 0.0 {
        let [a2, b2, c2] = [
            DVec2::new(ax as f64, ay as f64),
            DVec2::new(bx as f64, by as f64),
            DVec2::new(cx as f64, cy as f64),
        ];
        u = (c2.x * b2.y - c2.y * b2.x) as f32;
        v = (a2.x * c2.y - a2.y * c2.x) as f32;
        w = (b2.x * a2.y - b2.y * a2.x) as f32;
    }
    if (u < 0.0 || v < 0.0 || w < 0.0) && (u > 0.0 || v > 0.0 || w > 0.0) {
        return None;
    }
    let det = u + v + w;
    if det == 0.0 || !det.is_finite() {
        return None;
    }
    let t_scaled = u * (sz * a[kz]) + v * (sz * b[kz]) + w * (sz * c[kz]);
    let inv_det = 1.0 / det;
    let t = t_scaled * inv_det;
    if !(t >= t_min && t <= t_max) {
        return None;
    }
    Some(TriangleHit {
        t,
        u: v * inv_det,
        v: w * inv_det,
        // det = U + V + W is minus twice the signed area of the sheared
        // triangle seen along +z: positive exactly when the ray meets the
        // front face (checked against Möller–Trumbore in the tests).
        front_face: det > 0.0,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    fn tri() -> [Vec3A; 3] {
        [
            Vec3A::new(0.0, 0.0, 0.0),
            Vec3A::new(1.0, 0.0, 0.0),
            Vec3A::new(0.0, 1.0, 0.0),
        ]
    }

    fn both(o: Vec3A, d: Vec3A, t: [Vec3A; 3]) -> [Option<TriangleHit>; 2] {
        [
            moller_trumbore(o, d, t, 0.0, f32::INFINITY),
            watertight(&ShearedRay::new(o, d), t, 0.0, f32::INFINITY),
        ]
    }

    #[test]
    fn barycentrics_follow_the_embree_convention_and_t_is_in_direction_units() {
        // Oracle: the point (0.25, 0.5, 0) is 0.25·v1 + 0.5·v2 by hand.
        for hit in both(
            Vec3A::new(0.25, 0.5, 2.0),
            Vec3A::new(0.0, 0.0, -4.0),
            tri(),
        ) {
            let h = hit.expect("hit");
            assert!((h.t - 0.5).abs() < 1e-6);
            assert!((h.u - 0.25).abs() < 1e-6 && (h.v - 0.5).abs() < 1e-6);
            assert!(h.front_face);
        }
        for hit in both(
            Vec3A::new(0.25, 0.5, -2.0),
            Vec3A::new(0.0, 0.0, 1.0),
            tri(),
        ) {
            assert!(!hit.expect("back hit").front_face);
        }
    }

    #[test]
    fn front_face_agrees_between_kernels_for_every_dominant_axis_and_sign() {
        let mut s = 5u64;
        let mut next = || {
            s = s
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            ((s >> 40) as f32 / (1u64 << 24) as f32) * 2.0 - 1.0
        };
        let mut checked = 0;
        for _ in 0..20000 {
            let t = [0; 3].map(|_| Vec3A::new(next(), next(), next()));
            let o = Vec3A::new(next(), next(), next()) * 3.0;
            let target = t[0] * 0.3 + t[1] * 0.3 + t[2] * 0.4;
            let [mt, wt] = both(o, target - o, t);
            if let (Some(a), Some(b)) = (mt, wt) {
                assert_eq!(a.front_face, b.front_face);
                // t and u are ill-conditioned near grazing (an error δ of the
                // ray becomes δ / cos θ along the plane; MT's determinant also
                // cancels): compare them only at |cos θ| ≥ 0.05. (Without
                // this, seed 5 met a ray with t = 1.00057 vs 0.99993.)
                let n = (t[1] - t[0]).cross(t[2] - t[0]).normalize();
                if n.dot((target - o).normalize()).abs() >= 0.05 {
                    assert!(
                        (a.t - b.t).abs() < 1e-4 && (a.u - b.u).abs() < 1e-3,
                        "{a:?} {b:?}"
                    );
                }
                checked += 1;
            }
        }
        assert!(checked > 15000, "{checked}");
    }

    #[test]
    fn edges_and_vertices_are_inclusive_in_the_watertight_kernel() {
        let t = tri();
        for p in [
            Vec3A::new(0.5, 0.0, 0.0),
            Vec3A::new(0.0, 0.0, 0.0),
            Vec3A::new(0.5, 0.5, 0.0),
        ] {
            let o = p + Vec3A::Z;
            assert!(
                watertight(&ShearedRay::new(o, -Vec3A::Z), t, 0.0, 2.0).is_some(),
                "{p}"
            );
        }
    }

    #[test]
    fn tiny_triangles_hit_there_is_no_absolute_epsilon() {
        // Regression: MT with det < 1e-6 rejected every triangle of a mesh of radius 2e-3.
        let t = tri().map(|v| v * 1e-4);
        for hit in both(Vec3A::new(2e-5, 2e-5, 1e-3), -Vec3A::Z, t) {
            assert!(hit.is_some());
        }
    }

    #[test]
    fn degenerate_parallel_and_range_cases_miss() {
        let line = [Vec3A::ZERO, Vec3A::X, Vec3A::X * 2.0];
        assert_eq!(
            both(Vec3A::new(0.5, 0.0, 1.0), -Vec3A::Z, line),
            [None, None]
        );
        // Parallel to the plane.
        assert_eq!(
            both(Vec3A::new(-1.0, 0.2, 0.0), Vec3A::X, tri()),
            [None, None]
        );
        // Range: t = 1 excluded by t_max = 0.99, included by t_max = 1.
        let o = Vec3A::new(0.2, 0.2, 1.0);
        assert!(moller_trumbore(o, -Vec3A::Z, tri(), 0.0, 0.99).is_none());
        assert!(watertight(&ShearedRay::new(o, -Vec3A::Z), tri(), 0.0, 0.99).is_none());
        assert!(watertight(&ShearedRay::new(o, -Vec3A::Z), tri(), 0.0, 1.0).is_some());
        assert!(watertight(&ShearedRay::new(o, -Vec3A::Z), tri(), 1.01, 9.0).is_none());
    }

    #[test]
    fn watertight_never_leaks_on_a_shared_edge_where_mt_can() {
        // Oracle: a ray aimed at a point of the shared edge must hit one of
        // the two triangles of a quad. Counted for MT, asserted for watertight.
        let mut s = 99u64;
        let mut next = || {
            s = s
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            (s >> 40) as f32 / (1u64 << 24) as f32
        };
        let (mut mt_leaks, mut tested) = (0, 0);
        for _ in 0..20000 {
            let base = Vec3A::new(next(), next(), next()) * 1e3;
            let a = base + Vec3A::new(next(), next(), next());
            let b = base + Vec3A::new(next(), next(), next());
            let c = base + Vec3A::new(next(), next(), next()) + Vec3A::X;
            let d = base + Vec3A::new(next(), next(), next()) - Vec3A::X;
            let (t1, t2) = ([a, b, c], [b, a, d]);
            // Away from the quad's corners: a ray at a corner (a vertex on
            // the quad's boundary) may rightly pass outside both triangles.
            let on_edge = a + (b - a) * (0.05 + 0.9 * next());
            let o = on_edge + Vec3A::new(next() - 0.5, next() - 0.5, 1.0 + next()) * 4.0;
            // Only unfolded quads, c and d clearly on opposite sides of the
            // plane through o and the edge (in f64; sine of the angle to it
            // ≥ 0.01): a folded pair, or one triangle seen edge-on, covers
            // one side only, and the f32 rounding of `on_edge` (up to 3e-5
            // here) may put the ray just outside both, rightly.
            let side = |p: Vec3A| {
                let [a, b, p, o] = [a, b, p, o].map(|v| glam::Vec3::from(v).as_dvec3());
                let n = (b - a).cross(p - a);
                n.dot(o - a) / (n.length() * (o - a).length())
            };
            if !(side(c) * side(d) < 0.0 && side(c).abs().min(side(d).abs()) >= 0.01) {
                continue;
            }
            tested += 1;
            let dir = on_edge - o;
            let sr = ShearedRay::new(o, dir);
            let w =
                watertight(&sr, t1, 0.0, f32::INFINITY).or(watertight(&sr, t2, 0.0, f32::INFINITY));
            assert!(w.is_some(), "watertight leaked at {on_edge}");
            let m = moller_trumbore(o, dir, t1, 0.0, f32::INFINITY).or(moller_trumbore(
                o,
                dir,
                t2,
                0.0,
                f32::INFINITY,
            ));
            mt_leaks += m.is_none() as usize;
        }
        assert!(tested > 5000, "{tested}");
        eprintln!("shared-edge leaks: Möller–Trumbore {mt_leaks} of {tested}, watertight 0");
    }
}
