//! Möller–Trumbore, the fast baseline kernel.

use glam::Vec3A;

use super::TriangleHit;

/// Möller–Trumbore, "Fast, Minimum Storage Ray/Triangle Intersection" (1997),
/// without the classic absolute determinant epsilon.
///
/// Fast, but not watertight: a ray aimed exactly at an edge shared by two
/// triangles can miss both (2–12 % of edge-aimed rays in
/// `tests/watertight.rs`), because each triangle rounds its own `u`, `v`
/// differently. Parallel rays (`det == 0`)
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
    // `contains` is false for NaN, so NaN fails the test.
    if !(0.0..=1.0).contains(&u) {
        return None;
    }
    let q = s.cross(e1);
    let v = direction.dot(q) * inv_det;
    if !(v >= 0.0 && u + v <= 1.0) {
        return None;
    }
    let t = e2.dot(q) * inv_det;
    if !(t_min..=t_max).contains(&t) {
        return None;
    }
    Some(TriangleHit {
        t,
        u,
        v,
        front_face: det > 0.0,
    })
}
