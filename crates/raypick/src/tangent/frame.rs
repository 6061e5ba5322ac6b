//! The orthonormal shading frame at a point of a triangle, from its
//! corners' normals and tangents.

use glam::{Mat3, Vec2, Vec3, Vec3A, Vec4};

use super::methods::lengyel_triangle;
use super::{gram_schmidt, sign_or, unit};

/// Orthonormal frame from an interpolated normal and tangent: Gram–Schmidt
/// the tangent against the normal; fall back to `any_orthonormal_pair` when
/// degenerate; returns `(n, t, b = w·cross(n, t))`, all unit, never NaN.
///
/// - `normal` is normalised; if it is zero or not finite, `n = +Z` (pass the
///   geometric normal instead if you have one).
/// - `tangent` need not be unit or perpendicular; if it is zero, not finite,
///   or within 0.057° of the normal, `t` is the first vector of
///   `n.any_orthonormal_pair()`.
/// - `w = -1` when `handedness < 0`, else `+1` (NaN and `±0` give `+1`).
#[inline(always)]
pub fn orthonormal_frame(normal: Vec3, tangent: Vec3, handedness: f32) -> (Vec3, Vec3, Vec3) {
    let n = unit(normal.into()).unwrap_or(Vec3A::Z);
    let t = gram_schmidt(n, tangent.into()).unwrap_or_else(|| n.any_orthonormal_pair().0);
    let w = if handedness < 0.0 { -1.0 } else { 1.0 };
    (n.into(), t.into(), (w * n.cross(t)).into())
}

/// The tangent `(t.xyz, w)` at barycentric `weights` of a triangle with
/// model-space corners `p`, texture coordinates `uv` and vertex tangents
/// `tangents`: the vertex tangents interpolated (`w` of the result: its sign
/// is the handedness), except where the corners disagree in handedness. A
/// vertex on a UV mirror line carries one side's tangent only, so
/// interpolating there blends the two sides (measured: 12.6–14.5 % of points
/// in triangles touching a mirror line got the wrong `w`). There the
/// triangle's own `∂P/∂s` (Lengyel's solve for this triangle alone) and its
/// own UV orientation against `normal` are used: exact for the flat triangle
/// and always of the right handedness. Without UVs, or for a triangle of zero
/// UV area, the interpolation stands.
#[inline(always)]
pub fn interpolated_tangent(
    p: [Vec3; 3],
    uv: Option<[Vec2; 3]>,
    tangents: [Vec4; 3],
    normal: Vec3,
    weights: [f32; 3],
) -> Vec4 {
    let mixed = tangents.iter().any(|t| t.w < 0.0) && tangents.iter().any(|t| t.w >= 0.0);
    if let (true, Some(uv)) = (mixed, uv) {
        if let Some(own) = lengyel_triangle(p, uv).filter(|a| a.s_scale > 0.0) {
            return own.s.extend(sign_or(normal.cross(own.s).dot(own.t), 1.0));
        }
    }
    barycentric_mix(tangents, weights)
}

/// `a₀·w₀ + a₁·w₁ + a₂·w₂` in f32: a vertex attribute at barycentric
/// `weights` of a triangle.
#[inline(always)]
pub(crate) fn barycentric_mix<T>(a: [T; 3], weights: [f32; 3]) -> T
where
    T: Copy + std::ops::Mul<f32, Output = T> + std::ops::Add<Output = T>,
{
    a[0] * weights[0] + a[1] * weights[1] + a[2] * weights[2]
}

/// `M_vt`, the view-to-tangent matrix of normal mapping, whose **rows** are
/// `p_s = t`, `p_t = b` and `n`. It takes a direction from the frame's space
/// (view or world) to tangent coordinates: `M_vt · L = (L·t, L·b, L·n)`.
///
/// For an orthonormal frame (as from [`orthonormal_frame`]) it is a rotation
/// (or a reflection when `w = −1`) and its inverse, back from tangent
/// coordinates, is `M_vt.transpose()`, the matrix with columns `t, b, n`.
/// For a non-orthogonal frame the transpose is not the inverse.
pub fn tangent_from_frame(t: Vec3, b: Vec3, n: Vec3) -> Mat3 {
    Mat3::from_cols(t, b, n).transpose()
}
