//! Ray/triangle kernels as pure functions.
//!
//! Both take the ray in the triangle's own (model) space, with a direction
//! that need not be unit: `t` is in units of that direction. Both return the
//! same cheap [`TriangleHit`] with barycentrics in the Möller–Trumbore /
//! Embree convention `P = (1 − u − v)·v0 + u·v1 + v·v2`, edges inclusive,
//! `t ∈ [t_min, t_max]` inclusive, and no absolute epsilon anywhere (a fixed
//! determinant epsilon rejects every triangle of a small mesh, FACTS.md).

use glam::{DVec2, Mat3A, Vec3, Vec3A, Vec4};

#[cfg(all(target_arch = "x86_64", target_feature = "avx"))]
use crate::lanes::F32x8;
use crate::lanes::Lanes;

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

/// A ray prepared once for [`watertight`]: the permutation that makes the
/// dominant direction axis `z`, and the shear that maps the direction to
/// `(0, 0, 1)`.
#[derive(Clone, Copy, Debug)]
pub struct ShearedRay {
    origin: Vec3A,
    /// Permutation and shear as one matrix: with `kz` the dominant axis of
    /// the direction and `kx`, `ky` following it cyclically (swapped when
    /// `direction[kz] < 0`, so winding is preserved), it maps `p − origin` to
    /// `(p[kx] − Sx·p[kz], p[ky] − Sy·p[kz], Sz·p[kz])` with
    /// `(Sx, Sy, Sz) = (d[kx]/d[kz], d[ky]/d[kz], 1/d[kz])`: the direction
    /// becomes `(0, 0, 1)`. Its columns hold only 0, 1, −Sx, −Sy and Sz, so
    /// the product rounds exactly like the paper's per-component formula
    /// (terms multiplied by 0 add exact zeros); every vertex is sheared the
    /// same way in every triangle that uses it, which watertightness needs.
    shear: Mat3A,
}

impl ShearedRay {
    /// Prepares `origin + t·direction` (direction non-zero and finite).
    pub fn new(origin: Vec3A, direction: Vec3A) -> Self {
        let (axes, column) = shear_of(direction);
        let [kx, ky, kz] = axes;
        let mut cols = [Vec3A::ZERO; 3];
        cols[kx] = Vec3A::X;
        cols[ky] = Vec3A::Y;
        cols[kz] = column;
        Self {
            origin,
            shear: Mat3A::from_cols(cols[0], cols[1], cols[2]),
        }
    }
}

/// The axes `[kx, ky, kz]` of [`ShearedRay`] for `direction`, and the shear
/// matrix's column `kz`, `(−Sx, −Sy, Sz)`: all the 4-wide kernel needs, and
/// what the scalar one builds its matrix from (so both shear alike).
#[inline(always)]
fn shear_of(direction: Vec3A) -> ([usize; 3], Vec3A) {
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
    let column = Vec3A::new(-direction[kx] / dz, -direction[ky] / dz, 1.0 / dz);
    ([kx, ky, kz], column)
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
    let a = ray.shear * (v0 - ray.origin);
    let b = ray.shear * (v1 - ray.origin);
    let c = ray.shear * (v2 - ray.origin);
    let (ax, ay, bx, by, cx, cy) = (a.x, a.y, b.x, b.y, c.x, c.y);
    let mut u = cx * by - cy * bx;
    let mut v = ax * cy - ay * cx;
    let mut w = bx * ay - by * ax;
    if u == 0.0 || v == 0.0 || w == 0.0 {
        [u, v, w] = edge_functions_f64([ax, ay], [bx, by], [cx, cy]);
    }
    if (u < 0.0 || v < 0.0 || w < 0.0) && (u > 0.0 || v > 0.0 || w > 0.0) {
        return None;
    }
    let det = u + v + w;
    if det == 0.0 || !det.is_finite() {
        return None;
    }
    let t_scaled = u * a.z + v * b.z + w * c.z;
    let inv_det = 1.0 / det;
    let t = t_scaled * inv_det;
    if !(t_min..=t_max).contains(&t) {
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

/// Four triangles side by side for the packet kernels
/// ([`moller_trumbore_packet`], [`watertight_packet`]): `corner[k][axis]`
/// holds, lane by lane, coordinate `axis` of corner `k` of four triangles
/// (structure of arrays, the same 36 bytes per triangle as `[Vec3; 3]`),
/// and `ids` the mesh triangle in each lane: 160 bytes. Unused lanes hold
/// zeros.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) struct TrianglePacket {
    corner: [[Vec4; 3]; 3],
    ids: [u32; 4],
}

impl TrianglePacket {
    /// Packs up to four `(mesh triangle, corners)`, the `i`-th into lane `i`.
    pub(crate) fn new(triangles: impl IntoIterator<Item = (u32, [Vec3; 3])>) -> Self {
        let mut corner = [[Vec4::ZERO; 3]; 3];
        let mut ids = [0; 4];
        for (lane, (id, tri)) in triangles.into_iter().enumerate() {
            assert!(lane < 4, "a packet holds four triangles");
            ids[lane] = id;
            for (k, p) in tri.iter().enumerate() {
                for axis in 0..3 {
                    corner[k][axis][lane] = p[axis];
                }
            }
        }
        Self { corner, ids }
    }
}

/// Triangles side by side in the lanes of [`Packed::Lanes`]: one
/// [`TrianglePacket`] (four lanes) or, with AVX, two adjacent ones (eight:
/// the first packet's triangles in lanes 0–3).
pub(crate) trait Packed {
    /// The lanes the kernels run on.
    type Lanes: Lanes;
    /// Coordinate `axis` of corner `k`, lane by lane.
    fn corner(&self, k: usize, axis: usize) -> Self::Lanes;
    /// The corners of the triangle in `lane`, exactly as packed.
    fn triangle(&self, lane: usize) -> [Vec3; 3];
    /// The mesh triangle in `lane`.
    fn id(&self, lane: usize) -> u32;
}

impl Packed for TrianglePacket {
    type Lanes = Vec4;
    #[inline(always)]
    fn corner(&self, k: usize, axis: usize) -> Vec4 {
        self.corner[k][axis]
    }
    #[inline(always)]
    fn triangle(&self, lane: usize) -> [Vec3; 3] {
        let corner = |k: usize| {
            let c = &self.corner[k];
            Vec3::new(c[0][lane], c[1][lane], c[2][lane])
        };
        [corner(0), corner(1), corner(2)]
    }
    #[inline(always)]
    fn id(&self, lane: usize) -> u32 {
        self.ids[lane]
    }
}

#[cfg(all(target_arch = "x86_64", target_feature = "avx"))]
impl Packed for [TrianglePacket; 2] {
    type Lanes = F32x8;
    #[inline(always)]
    fn corner(&self, k: usize, axis: usize) -> F32x8 {
        F32x8::from_halves(self[0].corner[k][axis], self[1].corner[k][axis])
    }
    #[inline(always)]
    fn triangle(&self, lane: usize) -> [Vec3; 3] {
        self[lane / 4].triangle(lane % 4)
    }
    #[inline(always)]
    fn id(&self, lane: usize) -> u32 {
        self[lane / 4].id(lane % 4)
    }
}

/// What a packet kernel found: bit `i` of `mask` is set when the triangle in
/// lane `i` is hit; the lanes of `t`, `u`, `v` and the bits of `front` then
/// hold its [`TriangleHit`] (meaningless elsewhere).
#[derive(Clone, Copy, Debug)]
pub(crate) struct PacketHits<L> {
    pub mask: u32,
    t: L,
    u: L,
    v: L,
    front: u32,
}

impl<L: Lanes> PacketHits<L> {
    /// The hit in `lane` (whose `mask` bit is set).
    #[inline(always)]
    pub(crate) fn hit(&self, lane: usize) -> TriangleHit {
        TriangleHit {
            t: self.t.lane(lane),
            u: self.u.lane(lane),
            v: self.v.lane(lane),
            front_face: self.front & (1 << lane) != 0,
        }
    }
}

/// A ray splatted for the packet kernels: each component of the origin and
/// of the direction in every lane (exact copies).
#[derive(Clone, Copy, Debug)]
pub(crate) struct RayLanes {
    origin: [Vec4; 3],
    direction: [Vec4; 3],
}

impl RayLanes {
    pub(crate) fn new(origin: Vec3A, direction: Vec3A) -> Self {
        Self {
            origin: [0, 1, 2].map(|a| Vec4::splat(origin[a])),
            direction: [0, 1, 2].map(|a| Vec4::splat(direction[a])),
        }
    }
}

/// Three splatted components repeated to the width of `L`.
#[inline(always)]
fn repeat<L: Lanes>(v: &[Vec4; 3]) -> [L; 3] {
    [L::repeat(v[0]), L::repeat(v[1]), L::repeat(v[2])]
}

/// The three coordinates of corner `k`, lane by lane.
#[inline(always)]
fn corner<P: Packed>(packet: &P, k: usize) -> [P::Lanes; 3] {
    [
        packet.corner(k, 0),
        packet.corner(k, 1),
        packet.corner(k, 2),
    ]
}

/// `(x0·y0 + x1·y1) + x2·y2` lane by lane: glam's `Vec3A::dot` order.
#[inline(always)]
fn dot<L: Lanes>(x: [L; 3], y: [L; 3]) -> L {
    x[0] * y[0] + x[1] * y[1] + x[2] * y[2]
}

/// `x × y` lane by lane, each component `a·b − c·d` as glam's `Vec3A::cross`.
#[inline(always)]
fn cross<L: Lanes>(x: [L; 3], y: [L; 3]) -> [L; 3] {
    [
        x[1] * y[2] - x[2] * y[1],
        x[2] * y[0] - x[0] * y[2],
        x[0] * y[1] - x[1] * y[0],
    ]
}

#[inline(always)]
fn sub<L: Lanes>(x: [L; 3], y: [L; 3]) -> [L; 3] {
    [x[0] - y[0], x[1] - y[1], x[2] - y[2]]
}

/// [`moller_trumbore`] on a packet's triangles at once: lane by lane the
/// same operations in the same order, so the same verdicts and the same
/// `t`, `u`, `v` bit for bit (tested against the scalar kernel, at four and
/// eight lanes).
#[inline(always)]
pub(crate) fn moller_trumbore_packet<P: Packed>(
    ray: &RayLanes,
    packet: &P,
    t_min: f32,
    t_max: f32,
) -> PacketHits<P::Lanes> {
    let [v0, v1, v2] = [corner(packet, 0), corner(packet, 1), corner(packet, 2)];
    let d = repeat(&ray.direction);
    let e1 = sub(v1, v0);
    let e2 = sub(v2, v0);
    let p = cross(d, e2);
    let det = dot(e1, p);
    let one = P::Lanes::splat(1.0);
    let inv_det = one / det;
    let s = sub(repeat(&ray.origin), v0);
    let u = dot(s, p) * inv_det;
    let q = cross(s, e1);
    let v = dot(d, q) * inv_det;
    let t = dot(e2, q) * inv_det;
    let zero = P::Lanes::splat(0.0);
    let hit = det.cmpne(zero)
        & u.cmpge(zero)
        & u.cmple(one)
        & v.cmpge(zero)
        & (u + v).cmple(one)
        & in_range(t, t_min, t_max);
    PacketHits {
        mask: P::Lanes::bitmask(hit),
        t,
        u,
        v,
        front: P::Lanes::bitmask(det.cmpgt(zero)),
    }
}

/// `t_min ≤ t ≤ t_max` lane by lane (false for NaN).
#[inline(always)]
fn in_range<L: Lanes>(t: L, t_min: f32, t_max: f32) -> L::Mask {
    t.cmpge(L::splat(t_min)) & t.cmple(L::splat(t_max))
}

/// A [`ShearedRay`] splatted for [`watertight_packet`].
#[derive(Clone, Copy, Debug)]
pub(crate) struct ShearedLanes {
    /// The origin's components, in the order `kx, ky, kz`.
    origin: [Vec4; 3],
    /// `[kx, ky, kz]`.
    axes: [usize; 3],
    /// `−Sx`, `−Sy`, `Sz`: the shear matrix's column `kz`.
    shear: [Vec4; 3],
}

impl ShearedLanes {
    /// The lanes of `ShearedRay::new(origin, direction)`.
    pub(crate) fn new(origin: Vec3A, direction: Vec3A) -> Self {
        let (axes, column) = shear_of(direction);
        Self {
            origin: axes.map(|a| Vec4::splat(origin[a])),
            axes,
            shear: [0, 1, 2].map(|i| Vec4::splat(column[i])),
        }
    }
}

/// [`watertight`] on a packet's triangles at once: lane by lane the same
/// operations in the same order (the shear's multiplications by 1 and
/// additions of 0 are exact, so they are left out), hence the same verdicts
/// and the same `t`, `u`, `v` bit for bit (tested against the scalar
/// kernel, at four and eight lanes), and watertight in the same way. Lanes
/// with an edge function of exactly 0 get the scalar kernel's f64
/// recomputation.
#[inline(always)]
pub(crate) fn watertight_packet<P: Packed>(
    ray: &ShearedLanes,
    packet: &P,
    t_min: f32,
    t_max: f32,
) -> PacketHits<P::Lanes> {
    let [kx, ky, kz] = ray.axes;
    let origin = repeat::<P::Lanes>(&ray.origin);
    let shear = repeat::<P::Lanes>(&ray.shear);
    // The corner read from the packet at the permuted axes.
    let sheared = |k: usize| {
        let x = packet.corner(k, kx) - origin[0];
        let y = packet.corner(k, ky) - origin[1];
        let z = packet.corner(k, kz) - origin[2];
        [x + shear[0] * z, y + shear[1] * z, shear[2] * z]
    };
    // Three calls, not `map`: array `map` is not inlined here (callgrind: a
    // third of the kernel's instructions).
    let [a, b, c] = [sheared(0), sheared(1), sheared(2)];
    let mut u = c[0] * b[1] - c[1] * b[0];
    let mut v = a[0] * c[1] - a[1] * c[0];
    let mut w = b[0] * a[1] - b[1] * a[0];
    let zero = P::Lanes::splat(0.0);
    let mut exact_zero = P::Lanes::bitmask(u.cmpeq(zero) | v.cmpeq(zero) | w.cmpeq(zero));
    while exact_zero != 0 {
        let lane = exact_zero.trailing_zeros() as usize;
        exact_zero &= exact_zero - 1;
        let xy = |p: [P::Lanes; 3]| [p[0].lane(lane), p[1].lane(lane)];
        let [ul, vl, wl] = edge_functions_f64(xy(a), xy(b), xy(c));
        u.set_lane(lane, ul);
        v.set_lane(lane, vl);
        w.set_lane(lane, wl);
    }
    let negative = u.cmplt(zero) | v.cmplt(zero) | w.cmplt(zero);
    let positive = u.cmpgt(zero) | v.cmpgt(zero) | w.cmpgt(zero);
    let det = u + v + w;
    let t_scaled = u * a[2] + v * b[2] + w * c[2];
    let inv_det = P::Lanes::splat(1.0) / det;
    let t = t_scaled * inv_det;
    let hit = !(negative & positive)
        & det.cmpne(zero)
        & det.abs().cmplt(P::Lanes::splat(f32::INFINITY))
        & in_range(t, t_min, t_max);
    PacketHits {
        mask: P::Lanes::bitmask(hit),
        t,
        u: v * inv_det,
        v: w * inv_det,
        front: P::Lanes::bitmask(det.cmpgt(zero)),
    }
}

/// The watertight kernel's edge functions `U`, `V`, `W` of the sheared
/// corners' `(x, y)`, recomputed in f64 (the f32 products are exact there),
/// for when one rounded to exactly 0 in f32 and its sign must be the true
/// one. Shared by [`watertight`] and [`watertight_packet`].
fn edge_functions_f64(a: [f32; 2], b: [f32; 2], c: [f32; 2]) -> [f32; 3] {
    let [a, b, c] = [a, b, c].map(|p| DVec2::new(p[0] as f64, p[1] as f64));
    [
        (c.x * b.y - c.y * b.x) as f32,
        (a.x * c.y - a.y * c.x) as f32,
        (b.x * a.y - b.y * a.x) as f32,
    ]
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
            let d = target - o;
            // Well-conditioned only: the ray at least ~6° off the plane.
            let n = (t[1] - t[0]).cross(t[2] - t[0]);
            if n.dot(d).abs() < 0.1 * n.length() * d.length() {
                continue;
            }
            let [mt, wt] = both(o, d, t);
            if let (Some(a), Some(b)) = (mt, wt) {
                assert_eq!(a.front_face, b.front_face);
                assert!(
                    (a.t - b.t).abs() < 1e-4 && (a.u - b.u).abs() < 1e-3,
                    "{a:?} {b:?}"
                );
                checked += 1;
            }
        }
        assert!(checked > 10000, "{checked}");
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

    /// f64 Möller–Trumbore on f32 inputs, edges inclusive.
    fn hits_f64(o: Vec3A, d: Vec3A, t: [Vec3A; 3]) -> bool {
        let [o, d] = [o, d].map(|v| glam::DVec3::from(glam::Vec3::from(v)));
        let [v0, v1, v2] = t.map(|v| glam::DVec3::from(glam::Vec3::from(v)));
        let (e1, e2) = (v1 - v0, v2 - v0);
        let p = d.cross(e2);
        let det = e1.dot(p);
        let s = o - v0;
        let q = s.cross(e1);
        let (u, v) = (s.dot(p) / det, d.dot(q) / det);
        det != 0.0 && u >= 0.0 && v >= 0.0 && u + v <= 1.0 && e2.dot(q) / det >= 0.0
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
        let (mut mt_leaks, mut checked, n) = (0, 0, 20000);
        for _ in 0..n {
            let base = Vec3A::new(next(), next(), next()) * 1e3;
            let a = base + Vec3A::new(next(), next(), next());
            let b = base + Vec3A::new(next(), next(), next());
            let c = base + Vec3A::new(next(), next(), next()) + Vec3A::X;
            let d = base + Vec3A::new(next(), next(), next()) - Vec3A::X;
            let (t1, t2) = ([a, b, c], [b, a, d]);
            // Away from the ends: near a vertex, two triangles do not cover the
            // neighbourhood (a closed mesh's other triangles would).
            let on_edge = a + (b - a) * (0.05 + 0.9 * next());
            let o = on_edge + Vec3A::new(next() - 0.5, next() - 0.5, 1.0 + next()) * 4.0;
            let dir = on_edge - o;
            // Oracle, in f64 on the same f32 inputs: the ray truly passes
            // through the pair, and seen from `o` the pair does not fold over
            // the edge (c and d on opposite sides of the plane through `o` and
            // the edge, as on a closed surface; at a fold the edge is a
            // silhouette and a grazing miss is right).
            let [a64, b64, c64, d64, o64] =
                [a, b, c, d, o].map(|v| glam::DVec3::from(glam::Vec3::from(v)));
            let side = (b64 - a64).cross(o64 - a64);
            let folded = side.dot(c64 - a64).signum() == side.dot(d64 - a64).signum();
            if folded || !(hits_f64(o, dir, t1) || hits_f64(o, dir, t2)) {
                continue;
            }
            checked += 1;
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
        assert!(checked > n / 2, "{checked}");
        eprintln!("shared-edge leaks: Möller–Trumbore {mt_leaks} of {checked}, watertight 0");
    }

    /// The packet kernels must give, lane by lane, exactly the scalar
    /// kernels' answers, at four lanes and (with AVX) at eight, two packets
    /// at once (the model traversal runs only the packet kernels, so every
    /// watertightness and accuracy property of the scalar kernels depends
    /// on this). Rays are random, aimed at a lane's shared edges and
    /// vertices (the exact-zero f64 path), axis-aligned (zero direction
    /// components) and far from the origin.
    #[test]
    fn packet_kernels_equal_the_scalar_kernels_lane_by_lane() {
        let mut rng = crate::rng::SplitMix64::new(44);
        let point = |rng: &mut crate::rng::SplitMix64, scale: f32| {
            Vec3::new(rng.next_f32(), rng.next_f32(), rng.next_f32()) * 2.0 * scale - scale
        };
        let (mut hits, mut exact_zero_lanes) = (0, 0);
        for case in 0..40_000 {
            let (scale, offset) = match case % 4 {
                0 => (1.0, Vec3::ZERO),
                1 => (1e-3, Vec3::ZERO),
                2 => (10.0, Vec3::splat(1e5)),
                _ => (1.0, Vec3::new(0.0, 3.0, 0.0)),
            };
            // Lanes 0 and 1 share an edge; lane 2 shares a vertex with them.
            let shared = [point(&mut rng, scale), point(&mut rng, scale)];
            let tris: Vec<[Vec3; 3]> = (0..4)
                .map(|lane| match lane {
                    0 => [shared[0], shared[1], point(&mut rng, scale)],
                    1 => [shared[1], shared[0], point(&mut rng, scale)],
                    2 => [shared[0], point(&mut rng, scale), point(&mut rng, scale)],
                    _ => [0; 3].map(|_| point(&mut rng, scale)),
                })
                .map(|t| t.map(|p| p + offset))
                .collect();
            let packet = TrianglePacket::new((0..).zip(tris.iter().copied()));
            let origin = point(&mut rng, 4.0 * scale) + offset;
            let target = match case % 3 {
                0 => shared[0] + offset,
                1 => shared[0].lerp(shared[1], rng.next_f32()) + offset,
                _ => point(&mut rng, scale) + offset,
            };
            let mut direction = target - origin;
            if case % 7 == 0 {
                direction[case % 3] = 0.0;
            }
            if direction == Vec3::ZERO {
                continue;
            }
            let (o, d) = (Vec3A::from(origin), Vec3A::from(direction));
            let (t_min, t_max) = if case % 5 == 0 {
                (0.5, 1.0)
            } else {
                (0.0, f32::INFINITY)
            };
            let sheared = ShearedRay::new(o, d);
            let lanes = ShearedLanes::new(o, d);
            let ray_lanes = RayLanes::new(o, d);
            let wt4 = watertight_packet(&lanes, &packet, t_min, t_max);
            let mt4 = moller_trumbore_packet(&ray_lanes, &packet, t_min, t_max);
            #[cfg(all(target_arch = "x86_64", target_feature = "avx"))]
            let (pair, wt8, mt8) = {
                // The second packet: the same triangles in the opposite lane
                // order, so that each is tested in both halves of the eight
                // lanes.
                let pair = [
                    packet,
                    TrianglePacket::new((10..).zip(tris.iter().rev().copied())),
                ];
                let wt8 = watertight_packet(&lanes, &pair, t_min, t_max);
                let mt8 = moller_trumbore_packet(&ray_lanes, &pair, t_min, t_max);
                (pair, wt8, mt8)
            };
            for (lane, tri) in tris.iter().enumerate() {
                assert_eq!(packet.triangle(lane), *tri);
                assert_eq!(packet.id(lane), lane as u32);
                let c = tri.map(Vec3A::from);
                let a = sheared.shear * (c[0] - o);
                let b = sheared.shear * (c[1] - o);
                let e = sheared.shear * (c[2] - o);
                if a.x * e.y == a.y * e.x || b.x * a.y == b.y * a.x || e.x * b.y == e.y * b.x {
                    exact_zero_lanes += 1;
                }
                for (scalar, packed) in [
                    (watertight(&sheared, c, t_min, t_max), wt4),
                    (moller_trumbore(o, d, c, t_min, t_max), mt4),
                ] {
                    let packed_hit = (packed.mask & (1 << lane) != 0).then(|| packed.hit(lane));
                    assert_eq!(scalar, packed_hit, "case {case} lane {lane}");
                    hits += scalar.is_some() as usize;
                }
                #[cfg(all(target_arch = "x86_64", target_feature = "avx"))]
                for (lane8, id) in [(lane, lane), (7 - lane, 13 - lane)] {
                    assert_eq!(pair.triangle(lane8), *tri);
                    assert_eq!(pair.id(lane8), id as u32);
                    for (scalar, packed) in [
                        (watertight(&sheared, c, t_min, t_max), wt8),
                        (moller_trumbore(o, d, c, t_min, t_max), mt8),
                    ] {
                        let packed_hit =
                            (packed.mask & (1 << lane8) != 0).then(|| packed.hit(lane8));
                        assert_eq!(scalar, packed_hit, "case {case} lane {lane8} of eight");
                    }
                }
            }
        }
        assert!(hits > 20_000, "{hits}");
        assert!(exact_zero_lanes > 1_000, "{exact_zero_lanes}");
    }
}
