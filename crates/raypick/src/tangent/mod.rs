//! Per-vertex tangent generation (the methods of normal and bump mapping's
//! tangent space: a cross product with a fixed axis, Lengyel's per-triangle
//! matrix inverse, the edge-sum approximation and its least-squares repair,
//! MikkTSpace) and the shading frame at a point ([`orthonormal_frame`]).
//!
//! # Convention
//!
//! Every generator returns one `Vec4` per vertex in the glTF layout
//! `(t.xyz, w)`: `t` is a unit vector perpendicular to the vertex normal along
//! `∂P/∂u` (the seed's `p_s`), `w` is exactly `+1.0` or `-1.0`, and the
//! bitangent is `w · cross(n, t)`, which points along `+∂P/∂v` (the seed's
//! `p_t`) **in the UV coordinates as given**. MikkTSpace fed the same UVs
//! produces the same sign, so every method here agrees.
//!
//! glTF stores `v` pointing *down* the image (v = 0 is the top row), while its
//! normal textures store `+Y` pointing *up* the image. Tangents baked by tools
//! that work with `v` up (Blender's exporter) therefore carry the opposite `w`
//! from what MikkTSpace computes on the glTF UVs as stored (see
//! KhronosGroup/glTF-Sample-Models#174 and KhronosGroup/glTF#2046, which leave
//! the wiring undefined). This module does not guess: `w` follows the UVs it is
//! given; [`crate::normal_map::NormalMapConvention`] maps the texture's green
//! channel onto this frame.
//!
//! # Robustness
//!
//! All generators are total: for any finite positions and in-range indices
//! they return unit, finite tangents perpendicular to the (sanitised) vertex
//! normal, whatever the UVs (zero, repeated, collinear, mirrored, NaN).
//!
//! - A vertex normal that is zero or not finite is replaced by the normalised
//!   sum of the unit face normals of its triangles, or `+Z` if that sum is
//!   zero too (an isolated vertex or a fan of degenerate triangles).
//! - A triangle of zero 3D area (including a zero-length edge) contributes
//!   nothing to any method. A triangle of zero UV area contributes nothing to
//!   [`TangentMethod::Lengyel`] (its matrix has no inverse); it still
//!   contributes its edges to the edge-based methods.
//! - **Mirrored UVs.** Triangles are split by the sign of their UV determinant
//!   (UV orientation relative to the winding). At each vertex only the
//!   dominant side contributes: the side with more incident triangles, `+` on
//!   a tie. A vertex on a mirror line therefore gets the frame of one side;
//!   triangles of the other side that touch it interpolate between opposite
//!   tangents. The only full fix is to split such vertices in the mesh.
//! - A vertex left with no usable contribution, or whose contributions cancel,
//!   gets `any_orthonormal_pair` of its normal and `w = +1` (or the sign of
//!   its dominant side).

mod frame;
mod methods;

use std::borrow::Cow;

use glam::{Vec2, Vec3, Vec3A, Vec4};

pub(crate) use frame::barycentric_mix;
pub use frame::{interpolated_tangent, orthonormal_frame, tangent_from_frame};
use methods::{cross_axis, edge_least_squares, edge_sum, lengyel, mikktspace};

/// Which way tangents are generated. See the module docs for the convention
/// and the fallbacks shared by all methods.
///
/// Measured mean / max angle to the analytic `∂P/∂u` over interior vertices
/// (`raypick accuracy --tangents`), and cost in a release build on a 2-core
/// x86_64 machine (fastest of several runs):
///
/// | method | torus 128×64 | jittered torus 128×64 | sheared-UV torus 128×64 | ns / triangle |
/// |---|---|---|---|---|
/// | `CrossAxis` | 90° / 180° | 90° / 180° | 90° / 180° | 7–15 |
/// | `Lengyel` | 0.0097° / 0.019° | 0.099° / 0.45° | 0.0097° / 0.019° | 65–110 |
/// | `EdgeSum` | 20.1° / 26.5° | 19.8° / 35.4° | 42.1° / 49.7° | 100–115 |
/// | `EdgeLeastSquares` | 0.044° / 0.084° | 0.25° / 1.2° | 0.044° / 0.084° | 95–120 |
/// | `MikkTSpace` | 0° / 0° ¹ | 0.055° / 0.30° | 0° / 0° ¹ | 550–5,400 ² |
///
/// ¹ Exact by symmetry: on a grid over a surface of revolution the
/// angle-weighted fan is mirror-balanced about each meridian.
/// ² Grows with the mesh: 1.1 µs at 256 triangles, 4–5 µs at 16k.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Default)]
#[non_exhaustive]
pub enum TangentMethod {
    /// The "cheating" method of the normal-mapping literature: `t = normalize(x̂ × n)`, `w = +1`
    /// (so the bitangent is `n × t`). Falls back to `ŷ × n` within 0.057° of
    /// `±x̂`.
    ///
    /// Cost: one cross product per vertex, no triangle pass.
    /// Fails: it ignores the UVs, so the tangent does not follow the texture
    /// at all (tens of degrees off on any real mapping), and it jumps where the
    /// normal crosses `±x̂`. Fine for structureless bump noise only.
    CrossAxis,
    /// Lengyel's method ("Computing Tangent Space Basis Vectors for an
    /// Arbitrary Mesh", 2001): per triangle solve
    /// `[ab ac] = [s t]·[[ds1 ds2][dt1 dt2]]`, sum the unnormalised `s`, `t`
    /// of the incident triangles (dominant UV side only), Gram–Schmidt
    /// against the vertex normal, `w = sign(dot(cross(n, s), t))`.
    ///
    /// Cost: one pass over triangles, one over vertices (14–27× cheaper than
    /// MikkTSpace at 256–16k triangles, docs/tangents.md). Converges to `∂P/∂u` under refinement: second order on
    /// regular grids, first order on irregular ones.
    /// Fails: a triangle with zero UV area has no solution (here: skipped);
    /// vertices shared across a UV mirror line get one side's frame (module
    /// docs); nearly degenerate UV triangles produce huge `s` that dominate
    /// the sum.
    Lengyel,
    /// The approximate edge-sum method: every edge `a→b` of every
    /// triangle adds `(b − a)/|b − a| · (s_b − s_a)` to `s` (likewise `t`) of
    /// the triangle's three vertices; then Gram–Schmidt and `w` as Lengyel.
    ///
    /// Cost: like Lengyel. Fails: it estimates `M·∇s` (`M` the edge structure
    /// tensor), not `∂P/∂s`; the two agree only when the UV axes are
    /// orthogonal and equally scaled on the surface *and* the edges are
    /// isotropic. The error is a bias of tens of degrees that does **not**
    /// shrink with refinement.
    EdgeSum,
    /// The corrected edge method: at each vertex, a least-squares fit of
    /// `∇s` and `∇t` in the tangent plane from the incident edges (dominant
    /// UV side), then the inverse of the 2×2 Jacobian `[∇s; ∇t]` gives
    /// `∂P/∂s`; `w = sign(det J)`.
    ///
    /// Cost: like Lengyel plus a 2×2 solve per vertex. Converges, with 2.5–4.5×
    /// Lengyel's error on the test surfaces. Fails like
    /// Lengyel at mirror lines; a vertex whose edges project onto one line in
    /// the tangent plane gets the fallback; where `∇t` vanishes (UVs collapsed
    /// to a line) the tangent follows `∇s`.
    EdgeLeastSquares,
    /// Morten Mikkelsen's MikkTSpace through `bevy_mikktspace` (the algorithm
    /// glTF 2.0 names for generating missing tangents): angle-weighted, splits
    /// vertices by handedness internally.
    ///
    /// Cost: 14–27× Lengyel, growing with the mesh size (about 5 µs per
    /// triangle at 16k triangles).
    /// This is the default because glTF 2.0 says implementations SHOULD
    /// generate missing tangents with it, so normal maps baked by tools match.
    ///
    /// MikkTSpace writes one tangent per triangle *corner*; this API has one
    /// per vertex. Where the corners of a vertex disagree in sign (a mirror
    /// line), the sign with more corners wins (ties: the dominant UV side) and
    /// the tangents of that sign are averaged. Where MikkTSpace gives no
    /// tangent (it returns `None` for corners of degenerate faces with no
    /// neighbours, or an error), the vertex gets the [`Self::Lengyel`] tangent.
    #[default]
    MikkTSpace,
}

impl TangentMethod {
    /// Every method, in the order the tables list them.
    pub const ALL: [TangentMethod; 5] = [
        Self::CrossAxis,
        Self::Lengyel,
        Self::EdgeSum,
        Self::EdgeLeastSquares,
        Self::MikkTSpace,
    ];
}

/// Per-vertex tangents in glTF convention: `(t.xyz unit, w = ±1)`, bitangent
/// `= w · cross(n, t)` along `+∂P/∂v` for the UVs as given (module docs).
///
/// `positions`, `normals` and `uvs` are per vertex and must have equal
/// lengths; every index in `triangles` must be in range. The `Mesh` type
/// validates both; here they are `debug_assert`ed, and in release builds
/// missing attributes are treated as zero (normals fall back to face
/// normals) and out-of-range triangles are skipped, so this never panics.
///
/// The result has one entry per position; every `t` is unit and finite, and
/// perpendicular to the vertex normal (normalised, or the face-normal
/// fallback) to rounding; `w` is exactly `±1.0`.
pub fn generate_tangents(
    method: TangentMethod,
    positions: &[Vec3],
    normals: &[Vec3],
    uvs: &[Vec2],
    triangles: &[[u32; 3]],
) -> Vec<Vec4> {
    let n = positions.len();
    debug_assert_eq!(normals.len(), n, "one normal per position");
    debug_assert_eq!(uvs.len(), n, "one uv per position");
    let in_range = |tri: &[u32; 3]| tri.iter().all(|&i| (i as usize) < n);
    debug_assert!(
        triangles.iter().all(in_range),
        "triangle index out of range"
    );
    let normals = fit_len(normals, n, Vec3::ZERO);
    let uvs = fit_len(uvs, n, Vec2::ZERO);
    let triangles: Cow<[[u32; 3]]> = if triangles.iter().all(in_range) {
        Cow::Borrowed(triangles)
    } else {
        Cow::Owned(triangles.iter().copied().filter(in_range).collect())
    };

    let normals = vertex_normals(positions, &normals, &triangles);
    let mesh = || Prepared::new(positions, &uvs, &triangles);
    match method {
        TangentMethod::CrossAxis => normals.iter().map(|&n| cross_axis(n)).collect(),
        TangentMethod::Lengyel => lengyel(&mesh(), &normals),
        TangentMethod::EdgeSum => edge_sum(&mesh(), &normals),
        TangentMethod::EdgeLeastSquares => edge_least_squares(&mesh(), &normals),
        TangentMethod::MikkTSpace => mikktspace(&mesh(), &normals),
    }
}

// ---------------------------------------------------------------------------
// Tolerances. Each is relative, so no result depends on the mesh's scale.

/// A 2×2 determinant `a·d − b·c` (UV area of a triangle, or a fitted
/// Jacobian) is treated as zero when `|det| ≤ DET_REL_EPS·(|a·d| + |b·c|)`:
/// the subtraction of two f32 products (themselves of rounded differences)
/// carries an error of a few ulps of those terms, so below this neither the
/// sign nor the size of `det` means anything, and `1/det` would be noise (or
/// `inf`, whose product with a zero edge is the NaN the seed warns about).
const DET_REL_EPS: f32 = 4.0 * f32::EPSILON;

/// A triangle has zero 3D area when `|ab × ac| ≤ AREA_REL_EPS·|ab|·|ac|`,
/// i.e. the sine of its angle at `a` is rounding noise. Covers zero-length
/// edges and collinear vertices.
const AREA_REL_EPS: f32 = 4.0 * f32::EPSILON;

/// A per-vertex sum `Σ sᵢ` has cancelled when `|Σ sᵢ| ≤ CANCEL_REL_EPS·Σ|sᵢ|`.
/// The rounding of a sum of up to ~100 f32 terms is below `1e-5·Σ|sᵢ|`, so at
/// this threshold the direction of the sum is still good to about 0.01 rad;
/// below it the contributions disagree too much for the sum to mean anything
/// (folds, opposing UV islands).
const CANCEL_REL_EPS: f32 = 1e-3;

/// Gram–Schmidt gives up when the unit tangent's component perpendicular to
/// the normal is shorter than this, i.e. the tangent is within 0.057° of the
/// normal: the rounding of the projection (about `2ε/|p|` rad) would already
/// turn the in-plane direction by 0.014°, and the input carried no in-plane
/// information worth keeping.
const GRAM_SCHMIDT_EPS: f32 = 1e-3;

/// CrossAxis switches from `x̂ × n` to `ŷ × n` when `|x̂ × n|² < 1e-6`, i.e.
/// `n` within 0.057° of `±x̂`: normalising a shorter cross product would
/// amplify its rounding by more than 1e3 (and it is exactly zero at `±x̂`).
const CROSS_AXIS_MIN_SIN2: f32 = 1e-6;

/// The least-squares normal matrix `A = Σ xxᵀ` of a vertex's projected edges
/// is singular when `det A ≤ FIT_COND_EPS·(tr A)²`. The ratio is 1/4 for an
/// isotropic fan and tends to 0 as the edges become collinear; below `1e-6`
/// the condition number exceeds ~1e6 and f32 rounding (`ε·cond ≈ 0.1`)
/// dominates the fitted gradients.
const FIT_COND_EPS: f32 = 1e-6;

// ---------------------------------------------------------------------------
// Shared helpers.

/// `data` padded (with `fill`) or cut to `len` entries.
fn fit_len<T: Copy>(data: &[T], len: usize, fill: T) -> Cow<'_, [T]> {
    if data.len() == len {
        Cow::Borrowed(data)
    } else {
        let mut v: Vec<T> = data.iter().copied().take(len).collect();
        v.resize(len, fill);
        Cow::Owned(v)
    }
}

/// `v / |v|`, computed without overflow or underflow of `|v|²` for any finite
/// `v` (it divides by the largest component first); `None` for zero or
/// non-finite input. In `Vec3A` (one SIMD division instead of three scalar
/// ones; the same correctly rounded operations, so the same bits as in
/// `Vec3`), like [`gram_schmidt`].
#[inline(always)]
fn unit(v: Vec3A) -> Option<Vec3A> {
    // Where `|v|²` can neither overflow nor lose bits to underflow, divide
    // by `|v|` directly; else scale by the largest component first.
    let l2 = v.length_squared();
    if (1e-30..=1e30).contains(&l2) {
        return Some(v / l2.sqrt());
    }
    let m = v.abs().max_element();
    if !(m > 0.0 && m.is_finite()) {
        return None;
    }
    let s = v / m;
    Some(s / s.length())
}

/// `|v|` without overflow for finite `v`; `inf` or NaN stays non-finite.
fn robust_length(v: Vec3) -> f32 {
    let m = v.abs().max_element();
    if m > 0.0 && m.is_finite() {
        m * (v / m).length()
    } else {
        m
    }
}

/// `tangent` made unit and perpendicular to the unit `n`, or `None` when it
/// is zero, not finite, or within [`GRAM_SCHMIDT_EPS`] of `±n`.
///
/// One projection when it keeps more than `1/√2` of the tangent's length
/// (Kahan–Parlett: then `|n·t|` is already at rounding level) and `|t|²` is
/// safe from overflow and underflow: one square root and one division, the
/// common case. Otherwise the tangent is normalised first and projected
/// twice ("twice is enough"), so `|n·t|` ends at rounding level even when
/// the first projection cancelled most of the vector.
#[inline(always)]
fn gram_schmidt(n: Vec3A, tangent: Vec3A) -> Option<Vec3A> {
    let l2 = tangent.length_squared();
    if (1e-30..=1e30).contains(&l2) {
        let p = tangent - n * n.dot(tangent);
        let p2 = p.length_squared();
        if p2 > 0.5 * l2 {
            return Some(p / p2.sqrt());
        }
    }
    let t = unit(tangent)?;
    let p = t - n * n.dot(t);
    let len = p.length();
    // `>` is false for NaN, so a non-finite projection also gives `None`.
    if len > GRAM_SCHMIDT_EPS {
        let p = p / len;
        unit(p - n * n.dot(p))
    } else {
        None
    }
}

/// `+1.0` or `-1.0`: the sign of `x`, with `fallback` when `x` is zero or NaN.
#[inline(always)]
fn sign_or(x: f32, fallback: f32) -> f32 {
    if x > 0.0 {
        1.0
    } else if x < 0.0 {
        -1.0
    } else {
        fallback
    }
}

/// The tangent of a vertex that has nothing better: any unit vector
/// perpendicular to `n`.
fn fallback(n: Vec3, w: f32) -> Vec4 {
    n.any_orthonormal_pair().0.extend(w)
}

/// Unit vertex normals: the input normalised, or where that is zero or not
/// finite, the normalised sum of the unit face normals of the incident
/// triangles (`+Z` if that is zero too).
fn vertex_normals(positions: &[Vec3], normals: &[Vec3], triangles: &[[u32; 3]]) -> Vec<Vec3> {
    let mut out: Vec<Option<Vec3>> = normals
        .iter()
        .map(|&n| unit(n.into()).map(Vec3::from))
        .collect();
    if out.iter().any(Option::is_none) {
        let mut sum = vec![Vec3::ZERO; positions.len()];
        for tri in triangles {
            let [a, b, c] = tri.map(|i| positions[i as usize]);
            if let Some(face) = unit((b - a).cross(c - a).into()).map(Vec3::from) {
                for &i in tri {
                    sum[i as usize] += face;
                }
            }
        }
        for (n, s) in out.iter_mut().zip(&sum) {
            if n.is_none() {
                *n = Some(unit((*s).into()).map_or(Vec3::Z, Vec3::from));
            }
        }
    }
    out.into_iter().map(|n| n.unwrap_or(Vec3::Z)).collect()
}

/// How a triangle can contribute.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum TriangleKind {
    /// Zero 3D area: contributes nothing.
    Degenerate,
    /// Zero UV area: no Lengyel solution, no handedness; its edges still
    /// carry UV differences.
    UvDegenerate,
    /// Positive UV determinant (UV orientation agrees with the winding).
    Positive,
    /// Negative UV determinant (mirrored relative to the winding).
    Negative,
}

impl TriangleKind {
    fn classify(p: [Vec3; 3], uv: [Vec2; 3]) -> Self {
        let (ab, ac) = (p[1] - p[0], p[2] - p[0]);
        // Scale by the largest edge component so |ab|²|ac|² cannot overflow.
        let m = ab.abs().max_element().max(ac.abs().max_element());
        if !(m > 0.0 && m.is_finite()) {
            return Self::Degenerate;
        }
        let (ab, ac) = (ab / m, ac / m);
        let area2 = ab.cross(ac).length_squared();
        let eps2 = AREA_REL_EPS * AREA_REL_EPS;
        // Written so that NaN lands on the degenerate side.
        let has_area = area2 > eps2 * ab.length_squared() * ac.length_squared();
        if !has_area {
            return Self::Degenerate;
        }
        let (d1, d2) = (uv[1] - uv[0], uv[2] - uv[0]);
        let (p, q) = (d1.x * d2.y, d1.y * d2.x);
        let det = p - q;
        let has_uv_area = det.abs() > DET_REL_EPS * (p.abs() + q.abs()); // false for NaN
        if !has_uv_area {
            return Self::UvDegenerate;
        }
        if det > 0.0 {
            Self::Positive
        } else {
            Self::Negative
        }
    }

    /// `Some(±1)` for a triangle with a UV orientation, else `None`.
    fn uv_sign(self) -> Option<f32> {
        match self {
            Self::Positive => Some(1.0),
            Self::Negative => Some(-1.0),
            Self::Degenerate | Self::UvDegenerate => None,
        }
    }
}

/// The mesh with each triangle classified and each vertex's dominant UV side.
struct Prepared<'a> {
    positions: &'a [Vec3],
    uvs: &'a [Vec2],
    triangles: &'a [[u32; 3]],
    kinds: Vec<TriangleKind>,
    /// `+1` or `-1` per vertex: the UV side with more incident triangles.
    side: Vec<f32>,
}

impl<'a> Prepared<'a> {
    fn new(positions: &'a [Vec3], uvs: &'a [Vec2], triangles: &'a [[u32; 3]]) -> Self {
        let kinds: Vec<TriangleKind> = triangles
            .iter()
            .map(|tri| {
                let p = tri.map(|i| positions[i as usize]);
                let uv = tri.map(|i| uvs[i as usize]);
                TriangleKind::classify(p, uv)
            })
            .collect();
        let mut balance = vec![0i64; positions.len()];
        for (tri, kind) in triangles.iter().zip(&kinds) {
            let step = match kind {
                TriangleKind::Positive => 1,
                TriangleKind::Negative => -1,
                _ => continue,
            };
            for &i in tri {
                balance[i as usize] += step;
            }
        }
        let side = balance
            .iter()
            .map(|&b| if b < 0 { -1.0 } else { 1.0 })
            .collect();
        Self {
            positions,
            uvs,
            triangles,
            kinds,
            side,
        }
    }

    /// Triangles that can contribute: `(vertex indices, positions, uvs, kind)`.
    fn triangles(
        &self,
    ) -> impl Iterator<Item = ([usize; 3], [Vec3; 3], [Vec2; 3], TriangleKind)> + '_ {
        self.triangles
            .iter()
            .zip(&self.kinds)
            .filter(|(_, &k)| k != TriangleKind::Degenerate)
            .map(|(tri, &k)| {
                let idx = tri.map(|i| i as usize);
                (
                    idx,
                    idx.map(|i| self.positions[i]),
                    idx.map(|i| self.uvs[i]),
                    k,
                )
            })
    }

    /// Whether a triangle of `kind` contributes to vertex `v`: its UV side is
    /// the vertex's dominant side, or it has no side (`allow_unsided`).
    fn contributes(&self, kind: TriangleKind, v: usize, allow_unsided: bool) -> bool {
        match kind.uv_sign() {
            Some(s) => s == self.side[v],
            None => allow_unsided,
        }
    }
}

/// Per-vertex sums of `s` and `t` contributions and of their magnitudes (for
/// the cancellation test).
#[derive(Debug, Clone, Copy, Default)]
struct Accum {
    s: Vec3,
    s_scale: f32,
    t: Vec3,
    t_scale: f32,
}

impl Accum {
    fn add(&mut self, c: &Accum) {
        self.s += c.s;
        self.s_scale += c.s_scale;
        self.t += c.t;
        self.t_scale += c.t_scale;
    }

    /// The final tangent: Gram–Schmidt `s` against `n`, `w` from `t`.
    fn finish(&self, n: Vec3, side: f32) -> Vec4 {
        let significant = |v: Vec3, scale: f32| robust_length(v) > CANCEL_REL_EPS * scale;
        let tangent = if significant(self.s, self.s_scale) {
            gram_schmidt(n.into(), self.s.into()).map(Vec3::from)
        } else {
            None
        };
        let Some(tangent) = tangent else {
            return fallback(n, side);
        };
        let w = if significant(self.t, self.t_scale) {
            sign_or(n.cross(tangent).dot(self.t), side)
        } else {
            side
        };
        tangent.extend(w)
    }
}

/// Sum a per-triangle contribution into the vertices it may contribute to.
fn accumulate(
    mesh: &Prepared,
    allow_unsided: bool,
    per_triangle: impl Fn([Vec3; 3], [Vec2; 3]) -> Option<Accum>,
) -> Vec<Accum> {
    let mut acc = vec![Accum::default(); mesh.positions.len()];
    for (idx, p, uv, kind) in mesh.triangles() {
        if kind == TriangleKind::UvDegenerate && !allow_unsided {
            continue;
        }
        let Some(c) = per_triangle(p, uv) else {
            continue;
        };
        for v in idx {
            if mesh.contributes(kind, v, allow_unsided) {
                acc[v].add(&c);
            }
        }
    }
    acc
}

fn finish_all(mesh: &Prepared, normals: &[Vec3], acc: &[Accum]) -> Vec<Vec4> {
    acc.iter()
        .zip(normals)
        .zip(&mesh.side)
        .map(|((a, &n), &side)| a.finish(n, side))
        .collect()
}

#[cfg(test)]
mod tests;
