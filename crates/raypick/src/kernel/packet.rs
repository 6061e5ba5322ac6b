//! Triangles four to a packet, structure of arrays, and the two kernels
//! written once over [`Lanes`]: four lanes in glam's `Vec4`, eight (two
//! packets) in AVX. The same operations in the same order as the scalar
//! kernels, so the same bits.

use glam::{Vec3, Vec3A, Vec4};

#[cfg(target_arch = "x86_64")]
use super::lanes::F32x8;
use super::lanes::Lanes;
use super::watertight::{edge_functions_f64, shear_of};
use super::TriangleHit;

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

#[cfg(target_arch = "x86_64")]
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

/// Corner `k` of the packet's triangles read at the permuted axes `kx, ky,
/// kz` and sheared into the ray's space, as [`watertight`] does.
#[inline(always)]
fn sheared<P: Packed>(
    packet: &P,
    k: usize,
    [kx, ky, kz]: [usize; 3],
    origin: &[P::Lanes; 3],
    shear: &[P::Lanes; 3],
) -> [P::Lanes; 3] {
    let x = packet.corner(k, kx) - origin[0];
    let y = packet.corner(k, ky) - origin[1];
    let z = packet.corner(k, kz) - origin[2];
    [x + shear[0] * z, y + shear[1] * z, shear[2] * z]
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
    let origin = repeat::<P::Lanes>(&ray.origin);
    let shear = repeat::<P::Lanes>(&ray.shear);
    // Three calls, not `map` (array `map` is not inlined here, and its call
    // would dominate the kernel), and a function, not a closure
    // (see `crate::isa`).
    let [a, b, c] = [
        sheared(packet, 0, ray.axes, &origin, &shear),
        sheared(packet, 1, ray.axes, &origin, &shear),
        sheared(packet, 2, ray.axes, &origin, &shear),
    ];
    let mut u = c[0] * b[1] - c[1] * b[0];
    let mut v = a[0] * c[1] - a[1] * c[0];
    let mut w = b[0] * a[1] - b[1] * a[0];
    let zero = P::Lanes::splat(0.0);
    let mut exact_zero = P::Lanes::bitmask(u.cmpeq(zero) | v.cmpeq(zero) | w.cmpeq(zero));
    while exact_zero != 0 {
        let lane = exact_zero.trailing_zeros() as usize;
        exact_zero &= exact_zero - 1;
        let [ul, vl, wl] = edge_functions_f64(
            [a[0].lane(lane), a[1].lane(lane)],
            [b[0].lane(lane), b[1].lane(lane)],
            [c[0].lane(lane), c[1].lane(lane)],
        );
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
