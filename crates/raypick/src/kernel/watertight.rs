//! The watertight kernel of Woop, Benthin and Wald (2013), with an f64
//! recomputation of edge functions that round to exactly 0.

use glam::{DVec2, Mat3A, Vec3A};

use super::TriangleHit;

/// A ray prepared once for [`watertight`]: the permutation that makes the
/// dominant direction axis `z`, and the shear that maps the direction to
/// `(0, 0, 1)`.
#[derive(Clone, Copy, Debug)]
pub struct ShearedRay {
    pub(super) origin: Vec3A,
    /// Permutation and shear as one matrix: with `kz` the dominant axis of
    /// the direction and `kx`, `ky` following it cyclically (swapped when
    /// `direction[kz] < 0`, so winding is preserved), it maps `p − origin` to
    /// `(p[kx] − Sx·p[kz], p[ky] − Sy·p[kz], Sz·p[kz])` with
    /// `(Sx, Sy, Sz) = (d[kx]/d[kz], d[ky]/d[kz], 1/d[kz])`: the direction
    /// becomes `(0, 0, 1)`. Its columns hold only 0, 1, −Sx, −Sy and Sz, so
    /// the product rounds exactly like the paper's per-component formula
    /// (terms multiplied by 0 add exact zeros); every vertex is sheared the
    /// same way in every triangle that uses it, which watertightness needs.
    pub(super) shear: Mat3A,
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
pub(super) fn shear_of(direction: Vec3A) -> ([usize; 3], Vec3A) {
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

/// The watertight kernel's edge functions `U`, `V`, `W` of the sheared
/// corners' `(x, y)`, recomputed in f64 (the f32 products are exact there),
/// for when one rounded to exactly 0 in f32 and its sign must be the true
/// one. Shared by [`watertight`] and [`watertight_packet`].
pub(super) fn edge_functions_f64(a: [f32; 2], b: [f32; 2], c: [f32; 2]) -> [f32; 3] {
    let [a, b, c] = [a, b, c].map(|p| DVec2::new(p[0] as f64, p[1] as f64));
    [
        (c.x * b.y - c.y * b.x) as f32,
        (a.x * c.y - a.y * c.x) as f32,
        (b.x * a.y - b.y * a.x) as f32,
    ]
}
