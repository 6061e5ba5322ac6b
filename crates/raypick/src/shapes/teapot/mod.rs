//! The Utah teapot, the model of the built-in default scene: Martin Newell's
//! 32 bicubic Bezier patches (1975), tessellated into a triangle mesh that
//! keeps its exact (s, t) parameterisation.
//!
//! Because it comes from analytic patches, every vertex carries the exact
//! surface derivatives `dP/ds` and `dP/dt`, which makes it an oracle for
//! tangent generation and for the shading frame of a pick; [`eval_patch`]
//! evaluates the same surface anywhere, not only at vertices. The data,
//! spaces and conventions are documented on [`TeapotMesh`].

mod tables;

use glam::{DVec3, Vec2, Vec3};

use tables::{NEWELL_PATCHES, NEWELL_VERTICES};

/// Number of Bezier patches in Newell's teapot.
const PATCH_COUNT: usize = 32;

/// Uniform scale from Newell's units to model units (makes the teapot about
/// 3.2 units wide and 1.575 tall).
const MODEL_SCALE: f64 = 0.5;

/// Largest accepted `n`: keeps `32 · (n + 1)²` vertex indices within `u32`
/// (`32 · 11585² = 4 294 791 200 < 2³²`). Far beyond any useful size.
const MAX_SUBDIVISIONS: usize = 11_584;

/// A triangle is dropped as degenerate when `|cross(e1, e2)|` (twice its area,
/// computed in `f32` as the engine will) is at most this fraction of its
/// longest edge squared. The true degenerates here (two vertices on a
/// collapsed patch edge) have exactly zero cross product; the relative margin
/// of a few `f32` ulps also catches a triangle whose vertices are distinct but
/// collinear to `f32` precision, whose cross product is rounding noise of
/// about `f32::EPSILON · |e|²`. Legitimate thin triangles next to a collapsed
/// edge have a ratio of about `1 / (2n)`, far above this for any allowed `n`.
const DEGENERATE_RELATIVE_AREA: f32 = 1e-6;

/// The Utah teapot (Newell's 32 bicubic Bezier patches), tessellated on an
/// (s, t) grid per patch.
///
/// Built by [`tessellate_teapot`]. Every per-vertex `Vec` has the same length,
/// `32 · (n + 1)²`: each patch has its own `(n + 1) × (n + 1)` grid of
/// vertices, so vertices along patch borders are duplicated (the copies have
/// equal positions, and equal normals where the surface is smooth across the
/// border, but their own `uvs` and derivatives). Patch `p`'s vertex at grid
/// column `j` (along `s`) and row `i` (along `t`) is vertex
/// `p · (n + 1)² + i · (n + 1) + j`, at `s = j / n`, `t = i / n`.
///
/// All vectors are in model space: y up, right-handed, scale 0.5 of Newell's
/// units (see "Model space" below).
///
/// # Data
///
/// The control net is the public 306-vertex / 32-patch table of Newell's
/// teapot as distributed in the "teaset" archive (0-based indices), cross-checked
/// against the 10-patch-plus-symmetry form used by GLUT/freeglut. Patches, in
/// order:
///
/// | patches | part |
/// |---------|------|
/// | 0–3     | rim (the lip curl at the top of the body) |
/// | 4–7     | upper body |
/// | 8–11    | lower body |
/// | 12–15   | handle (12, 13 upper half; 14, 15 lower half) |
/// | 16–19   | spout (16, 17 lower part; 18, 19 tip) |
/// | 20–23   | lid knob |
/// | 24–27   | lid |
/// | 28–31   | bottom |
///
/// This set **includes the bottom** (patches 28–31), but the surface is still
/// **not closed**: the lid rests inside the rim with a gap (the lid's outer
/// edge is a circle of radius 0.65 at `y = 1.2`, the rim's inner edge a circle
/// of radius 0.7 at the same height), and the ends of the handle and the
/// spout are open tubes that simply pierce the body (the patches are not
/// trimmed, so those ends lie inside the body). Rays through the lid gap see
/// the inside of the body; inside/outside by ray parity is not meaningful.
///
/// # Model space
///
/// Newell's data is z-up. Model space here is **y up**, right-handed:
/// `model = 0.5 · (x, z, −y)` for a Newell point `(x, y, z)` (a proper
/// rotation of −90° about x, then a uniform scale of 0.5). The teapot rests on
/// `y = 0` (the bottom's centre is exactly the origin), the knob's top is at
/// `y = 1.575`, the body's widest radius is 1.0, the handle reaches
/// `x = −1.5` and the spout tip about `x = +1.72`: about 3.2 units wide.
/// The spout points along `+x`, the handle along `−x`; the teapot is
/// mirror-symmetric in the plane `z = 0`.
///
/// # Parameterisation
///
/// A patch's control point `k` (0..16) of the table sits at row `i = k / 4`,
/// column `j = k % 4`; the patch is `P(s, t) = Σ_i Σ_j B_i(t) B_j(s) C[i][j]`
/// with cubic Bernstein polynomials `B`. So `s` runs along a row of the table
/// and `t` across the rows. On the surfaces of revolution (rim, body, knob,
/// lid, bottom) `s` runs around the y axis over a quarter turn and `t` runs
/// along the profile: top to bottom on rim and body, from the axis outward on
/// knob, lid and bottom. Seen from above, `s` turns clockwise (from `+x`
/// towards `+z` on patches 0, 4, 8, 20, 24) except on the bottom, where it
/// turns the other way (from `+x` towards `−z` on patch 28), as the outward
/// orientation requires. On the handle and the spout `t` runs along the tube
/// (handle: upper attachment to lower; spout: body to tip) and `s` around half
/// of its cross-section.
///
/// # Orientation
///
/// With this convention `cross(dP/ds, dP/dt)` points out of the teapot on all
/// 32 patches of this data set: the mirrored copies in the table (quadrants
/// 1–3 of each ring, the `−z` halves 13, 15, 17, 19 of handle and spout)
/// already list their columns in reverse, which undoes the reflection. "Out"
/// means away from the material of a thin shell: on the inner face of the
/// rim's curl and of the spout's lip it points into the pot's opening or the
/// spout's bore, and the inside of the body, seen through the lid gap, is a
/// back face. No patch needs flipping; the tests check the orientation of
/// every patch against geometric facts about the shape, not against this
/// code. (Other versions of the data, or
/// the other choice of which index is `s`, are reversed on some or all
/// patches.)
///
/// # Collapsed edges
///
/// Eight patches have one edge collapsed to a point: the `t = 0` row of the
/// knob patches (20–23) is the knob's apex and the `t = 0` row of the bottom
/// patches (28–31) is the bottom's centre. There `dP/ds` is exactly zero and
/// `cross(dP/ds, dP/dt)` vanishes. The mesh uses the analytic limit instead:
/// near `t = 0`, `dP/ds ≈ t · ∂²P/∂s∂t`, so the normal is
/// `normalize(cross(∂²P/∂s∂t, dP/dt))` (straight up at the apex, straight
/// down at the bottom centre, for every `s`), and `tangents_exact` stores
/// `∂²P/∂s∂t`, the limit *direction* of `dP/ds` (see
/// [`TeapotMesh::tangents_exact`]). The triangle of each quad that has two
/// vertices on the collapsed edge has zero area and is dropped.
///
/// All evaluation is done in `f64` and rounded to `f32` once at the end.
#[derive(Clone, Debug, PartialEq)]
pub struct TeapotMesh {
    /// Vertex positions in model space (y up; the teapot rests on `y = 0`,
    /// its bottom centre at the origin; about 3.2 units wide in x, 1.575
    /// tall, body radius 1.0).
    pub positions: Vec<Vec3>,
    /// Unit outward surface normals, `normalize(cross(dP/ds, dP/dt))` of the
    /// patch at the vertex. At a collapsed patch edge (the knob's apex, the
    /// bottom's centre), where that cross product vanishes, the analytic
    /// limit `normalize(cross(∂²P/∂s∂t, dP/dt))` is used: never NaN, never
    /// zero.
    pub normals: Vec<Vec3>,
    /// The patch parameterisation itself: `uv = (s, t)` of the vertex's own
    /// patch, so each patch is its own `[0, 1]²` chart (the charts of
    /// different patches overlap in uv space). Across the borders inside a
    /// ring (rim, body, knob, lid, bottom) `s` continues from 1 to 0, and
    /// across rim → upper body → lower body and knob → lid `t` continues from
    /// 1 to 0, so a texture that tiles with period 1 is continuous over those
    /// parts (not across body → bottom, where both sides have `t = 1`).
    pub uvs: Vec<Vec2>,
    /// Exact `dP/du = dP/ds` at the vertex, in model space, not normalised
    /// (`u = s`, so no rescaling). At the vertices on a collapsed patch edge
    /// (`t = 0` on the knob patches 20–23 and the bottom patches 28–31) the
    /// true derivative is the zero vector; there this field holds
    /// `∂²P/∂s∂t` instead, which is the **limit direction** of `dP/ds` as the
    /// edge is approached from inside the patch (tangent to the ring of
    /// vertices around the apex), so a tangent frame built from it is
    /// defined everywhere. [`eval_patch`] returns the true (zero) value.
    pub tangents_exact: Vec<Vec3>,
    /// Exact `dP/dv = dP/dt` at the vertex, in model space, not normalised.
    /// It never vanishes on this data set (if it did, it would hold the limit
    /// direction, as for [`TeapotMesh::tangents_exact`]). For every vertex
    /// `cross(tangents_exact, bitangents_exact)` points along `normals`: the
    /// frame is right-handed (glTF handedness `w = +1`) everywhere.
    pub bitangents_exact: Vec<Vec3>,
    /// Triangles as vertex indices, counter-clockwise seen from outside:
    /// `cross(v1 − v0, v2 − v0)` points along the outward normal. Each grid
    /// quad `a = (i, j)`, `b = (i, j + 1)`, `c = (i + 1, j + 1)`,
    /// `d = (i + 1, j)` gives `[a, b, c]` and `[a, c, d]`, quads in row-major
    /// order, patches in order. Zero-area triangles are left out: the
    /// `[a, b, c]` of each quad in the first row (`i = 0`) of the knob and
    /// bottom patches, whose `a` and `b` are both on the collapsed edge. So
    /// there are `64 n² − 8 n` triangles for `n ≥ 2` (see
    /// [`tessellate_teapot`] for `n = 1`).
    pub triangles: Vec<[u32; 3]>,
    /// The patch (0..32) each vertex came from; see the table above for which
    /// part of the teapot each patch is.
    pub patch_of_vertex: Vec<u16>,
}

/// Tessellates the teapot with `n × n` quads (two triangles each) per patch.
///
/// `n = 0` is treated as 1, and `n` is capped at 11 584 so that vertex indices
/// fit in `u32` (that cap is far beyond available memory). The result has
/// `32 · (n + 1)²` vertices and, for `n ≥ 2`, `64 n² − 8 n` triangles (the
/// `8 n` zero-area triangles along the collapsed edges are dropped); see
/// [`TeapotMesh`] for the layout. Cost is linear in the vertex count.
///
/// # Coarse tessellations
///
/// Every kept triangle faces the same way as its vertex normals
/// (`dot(cross(v1 − v0, v2 − v0), n0 + n1 + n2) > 0`) for `n ≥ 3`; the tests
/// check `n` = 3..=12, 16, 24, 48. Below that the mesh is too coarse to follow
/// the surface:
///
/// - `n = 2`: a few triangles on the spout's lip (patches 18, 19, which curl
///   through about 180° along `t`) face away from their vertex normals.
/// - `n = 1`: each half of the handle and spout is two triangles lying flat in
///   the symmetry plane `z = 0`, edge-on to the surface; the rim is one flat
///   horizontal quad; and the spout-tip patches' four corners are collinear,
///   so their triangles have zero area and are dropped too (52 triangles in
///   all, not 56).
///
/// Use `n ≥ 4` for anything that is looked at.
///
/// ```
/// let mesh = raypick::shapes::tessellate_teapot(8);
/// assert_eq!(mesh.positions.len(), 32 * 9 * 9);
/// assert_eq!(mesh.triangles.len(), 64 * 8 * 8 - 8 * 8);
/// ```
pub fn tessellate_teapot(n: usize) -> TeapotMesh {
    let n = n.clamp(1, MAX_SUBDIVISIONS);
    let side = n + 1;
    let per_patch = side * side;
    let vertex_count = PATCH_COUNT * per_patch;
    let mut mesh = TeapotMesh {
        positions: Vec::with_capacity(vertex_count),
        normals: Vec::with_capacity(vertex_count),
        uvs: Vec::with_capacity(vertex_count),
        tangents_exact: Vec::with_capacity(vertex_count),
        bitangents_exact: Vec::with_capacity(vertex_count),
        triangles: Vec::with_capacity(PATCH_COUNT * 2 * n * n),
        patch_of_vertex: Vec::with_capacity(vertex_count),
    };

    for patch in 0..PATCH_COUNT {
        let net = control_net(patch);
        let collapsed = CollapsedEdges::of(&net);
        let base = mesh.positions.len();
        for i in 0..side {
            // Grid parameters are exact at the ends (0/n = 0, n/n = 1), which the
            // collapsed-edge test below relies on.
            let t = i as f64 / n as f64;
            for j in 0..side {
                let s = j as f64 / n as f64;
                let frame = vertex_frame(&net, collapsed, s, t);
                mesh.positions.push(frame.position.as_vec3());
                mesh.normals.push(frame.normal.as_vec3());
                mesh.uvs.push(Vec2::new(s as f32, t as f32));
                mesh.tangents_exact.push(frame.tangent.as_vec3());
                mesh.bitangents_exact.push(frame.bitangent.as_vec3());
                // PATCH_COUNT = 32 fits in u16.
                mesh.patch_of_vertex.push(patch as u16);
            }
        }
        for i in 0..n {
            for j in 0..n {
                // Indices fit in u32 because n <= MAX_SUBDIVISIONS.
                let a = (base + i * side + j) as u32;
                let b = a + 1;
                let d = a + side as u32;
                let c = d + 1;
                for tri in [[a, b, c], [a, c, d]] {
                    if !is_degenerate(&mesh.positions, tri) {
                        mesh.triangles.push(tri);
                    }
                }
            }
        }
    }
    mesh
}

/// Evaluates patch `patch` (0..32) of the teapot at `(s, t)`: returns
/// `(P, dP/ds, dP/dt)`, all in the same model space as [`TeapotMesh`]
/// (y up, scale 0.5 of Newell's units) and with the same `(s, t)` as its
/// `uvs`.
///
/// The derivatives are exact (of the cubic polynomial, evaluated in `f64` and
/// rounded to `f32`), not normalised. On a collapsed patch edge (`t = 0` on
/// patches 20–23 and 28–31) `dP/ds` is the zero vector; unlike the mesh, no
/// limit is substituted. `(s, t)` outside `[0, 1]²` extrapolates the
/// polynomial.
///
/// # Panics
///
/// If `patch >= 32`.
pub fn eval_patch(patch: usize, s: f32, t: f32) -> (Vec3, Vec3, Vec3) {
    assert!(
        patch < PATCH_COUNT,
        "teapot patch index {patch} out of range 0..{PATCH_COUNT}"
    );
    let e = eval_net(&control_net(patch), f64::from(s), f64::from(t));
    (e.position.as_vec3(), e.ds.as_vec3(), e.dt.as_vec3())
}

/// A patch's control points in model space: `net[i][j]` is row `i` (along
/// `t`), column `j` (along `s`).
type ControlNet = [[DVec3; 4]; 4];

/// Newell's z-up point to model space: rotate −90° about x (so z becomes y,
/// and y becomes −z; a proper rotation, orientation is kept) and scale.
fn newell_to_model([x, y, z]: [f64; 3]) -> DVec3 {
    DVec3::new(x, z, -y) * MODEL_SCALE
}

fn control_net(patch: usize) -> ControlNet {
    let indices = &NEWELL_PATCHES[patch];
    std::array::from_fn(|i| {
        std::array::from_fn(|j| newell_to_model(NEWELL_VERTICES[usize::from(indices[4 * i + j])]))
    })
}

/// Which of the four patch edges are collapsed to a single point (all four
/// control points of that boundary row or column equal). Decided from the
/// control net exactly, without a tolerance.
#[derive(Clone, Copy, Debug)]
struct CollapsedEdges {
    t0: bool,
    t1: bool,
    s0: bool,
    s1: bool,
}

impl CollapsedEdges {
    fn of(net: &ControlNet) -> Self {
        let all_equal = |p: [DVec3; 4]| p.iter().all(|&q| q == p[0]);
        let column = |j: usize| std::array::from_fn(|i| net[i][j]);
        Self {
            t0: all_equal(net[0]),
            t1: all_equal(net[3]),
            s0: all_equal(column(0)),
            s1: all_equal(column(3)),
        }
    }
}

/// Position and partial derivatives of a bicubic patch at one `(s, t)`.
struct PatchEval {
    position: DVec3,
    ds: DVec3,
    dt: DVec3,
    /// The mixed partial `∂²P/∂s∂t`.
    dsdt: DVec3,
}

/// `a + (b − a)·x`, rearranged for `x > 0.5` so that `x = 0` gives exactly `a`,
/// `x = 1` exactly `b`, and `a == b` exactly `a` for any `x`. The exact ends
/// make patch corners and borders reproduce their control points bit for bit
/// (neighbouring patches then agree), and the exact `a == b` case makes a
/// collapsed edge evaluate to one single point.
fn lerp_exact(a: DVec3, b: DVec3, x: f64) -> DVec3 {
    if x <= 0.5 {
        a + (b - a) * x
    } else {
        b - (b - a) * (1.0 - x)
    }
}

/// De Casteljau on a cubic down to the last two points `(q0, q1)`: the curve
/// point is `lerp(q0, q1, x)` and its derivative `3 (q1 − q0)`.
fn de_casteljau_pair(p: [DVec3; 4], x: f64) -> (DVec3, DVec3) {
    let a = lerp_exact(p[0], p[1], x);
    let b = lerp_exact(p[1], p[2], x);
    let c = lerp_exact(p[2], p[3], x);
    (lerp_exact(a, b, x), lerp_exact(b, c, x))
}

/// Evaluates a bicubic patch: first each row along `s` (giving the points
/// `R_i(s)` and derivatives `R_i'(s)` of the row curves), then those along `t`.
fn eval_net(net: &ControlNet, s: f64, t: f64) -> PatchEval {
    let mut rows = [DVec3::ZERO; 4];
    let mut row_ds = [DVec3::ZERO; 4];
    for i in 0..4 {
        let (q0, q1) = de_casteljau_pair(net[i], s);
        rows[i] = lerp_exact(q0, q1, s);
        row_ds[i] = 3.0 * (q1 - q0);
    }
    let (p0, p1) = de_casteljau_pair(rows, t);
    let (d0, d1) = de_casteljau_pair(row_ds, t);
    PatchEval {
        position: lerp_exact(p0, p1, t),
        ds: lerp_exact(d0, d1, t),
        dt: 3.0 * (p1 - p0),
        dsdt: 3.0 * (d1 - d0),
    }
}

/// Everything the mesh stores per vertex, in `f64`.
struct VertexFrame {
    position: DVec3,
    normal: DVec3,
    tangent: DVec3,
    bitangent: DVec3,
}

/// Position, unit normal and (limit-corrected) derivatives at `(s, t)`.
///
/// On a collapsed edge the vanishing partial is replaced by the mixed partial
/// with the sign of the one-sided limit: near `t = 0`, `dP/ds ≈ t·∂²P/∂s∂t`;
/// near `t = 1`, `dP/ds ≈ −(1 − t)·∂²P/∂s∂t` (likewise for `dP/dt` at `s = 0`
/// and `s = 1`). Dividing out the positive factor leaves the direction of the
/// normal unchanged, so `cross` of the substituted pair is the limit normal.
fn vertex_frame(net: &ControlNet, collapsed: CollapsedEdges, s: f64, t: f64) -> VertexFrame {
    let e = eval_net(net, s, t);
    let mut tangent = e.ds;
    let mut bitangent = e.dt;
    if t == 0.0 && collapsed.t0 {
        tangent = e.dsdt;
    } else if t == 1.0 && collapsed.t1 {
        tangent = -e.dsdt;
    }
    if s == 0.0 && collapsed.s0 {
        bitangent = e.dsdt;
    } else if s == 1.0 && collapsed.s1 {
        bitangent = -e.dsdt;
    }
    let normal = unit_normal(tangent, bitangent).unwrap_or_else(|| nudged_normal(net, s, t));
    VertexFrame {
        position: e.position,
        normal,
        tangent,
        bitangent,
    }
}

/// `normalize(cross(a, b))`, or `None` when the cross product is zero or
/// lost in rounding: its length is at most `1e-12 · |a| · |b|`, i.e. `a` and
/// `b` are parallel to within 1e-12 rad (f64 has ~1e-16 relative precision,
/// so anything above is a real direction). Also `None` if `a` or `b` is zero.
fn unit_normal(a: DVec3, b: DVec3) -> Option<DVec3> {
    let c = a.cross(b);
    let len = c.length();
    (len.is_finite() && len > 1e-12 * a.length() * b.length()).then(|| c / len)
}

/// Fallback for a singular point not covered by the collapsed-edge limits
/// (none occurs in Newell's data; the tests assert the primary path is taken
/// everywhere): the normal at a point moved towards the patch centre by a
/// small, then larger, parameter step. The last resort is the direction from
/// the patch's control-point centroid to the point, which cannot be NaN.
fn nudged_normal(net: &ControlNet, s: f64, t: f64) -> DVec3 {
    for step in [1e-6, 1e-4, 1e-2] {
        let sn = s + (0.5 - s).signum() * step;
        let tn = t + (0.5 - t).signum() * step;
        let e = eval_net(net, sn, tn);
        if let Some(n) = unit_normal(e.ds, e.dt) {
            return n;
        }
    }
    let centroid = net.iter().flatten().sum::<DVec3>() / 16.0;
    (eval_net(net, s, t).position - centroid).normalize_or(DVec3::Y)
}

/// Whether triangle `tri` of `positions` has (numerically) zero area; see
/// [`DEGENERATE_RELATIVE_AREA`].
fn is_degenerate(positions: &[Vec3], tri: [u32; 3]) -> bool {
    let [p0, p1, p2] = tri.map(|k| positions[k as usize]);
    let (e1, e2, e3) = (p1 - p0, p2 - p0, p2 - p1);
    let longest_sq = e1
        .length_squared()
        .max(e2.length_squared())
        .max(e3.length_squared());
    let twice_area = e1.cross(e2).length();
    twice_area.is_nan() || twice_area <= DEGENERATE_RELATIVE_AREA * longest_sq
}

#[cfg(test)]
mod tests {
    //! Oracles used here, none of them the code under test:
    //! - a direct Bernstein-sum evaluation of the raw table (positions only);
    //! - central finite differences of that evaluation (derivatives);
    //! - geometric facts about the teapot's shape (profiles monotone, lid up,
    //!   bottom down, tubes around an axis, patches meeting along borders);
    //! - counts derived from the patch structure (8 patches with one
    //!   collapsed edge each).

    use super::*;

    const SUBDIVISIONS: [usize; 6] = [2, 3, 4, 7, 8, 16];

    /// Small deterministic generator (xorshift64*) for sample parameters.
    struct Rng(u64);
    impl Rng {
        fn next_f32(&mut self) -> f32 {
            self.0 ^= self.0 >> 12;
            self.0 ^= self.0 << 25;
            self.0 ^= self.0 >> 27;
            let bits = self.0.wrapping_mul(0x2545_f491_4f6c_dd1d) >> 40; // 24 bits
            bits as f32 / (1u64 << 24) as f32
        }
    }

    fn bernstein(x: f64) -> [f64; 4] {
        let y = 1.0 - x;
        [y * y * y, 3.0 * x * y * y, 3.0 * x * x * y, x * x * x]
    }

    /// Independent position oracle: `Σ_k B_{k/4}(t) B_{k%4}(s) V[k]` on the
    /// raw z-up table, then the documented map `0.5 · (x, z, −y)`.
    fn oracle_point(patch: usize, s: f64, t: f64) -> DVec3 {
        let (bs, bt) = (bernstein(s), bernstein(t));
        let mut p = [0.0f64; 3];
        for (k, &index) in NEWELL_PATCHES[patch].iter().enumerate() {
            let w = bt[k / 4] * bs[k % 4];
            let v = NEWELL_VERTICES[index as usize];
            for c in 0..3 {
                p[c] += w * v[c];
            }
        }
        DVec3::new(p[0], p[2], -p[1]) * 0.5
    }

    /// Central differences of the oracle (step `h` in parameter space).
    fn oracle_partials(patch: usize, s: f64, t: f64, h: f64) -> (DVec3, DVec3) {
        let ds = (oracle_point(patch, s + h, t) - oracle_point(patch, s - h, t)) / (2.0 * h);
        let dt = (oracle_point(patch, s, t + h) - oracle_point(patch, s, t - h)) / (2.0 * h);
        (ds, dt)
    }

    fn vertex(n: usize, patch: usize, i: usize, j: usize) -> usize {
        patch * (n + 1) * (n + 1) + i * (n + 1) + j
    }

    fn face_normal(mesh: &TeapotMesh, tri: [u32; 3]) -> Vec3 {
        let [a, b, c] = tri.map(|k| mesh.positions[k as usize]);
        (b - a).cross(c - a)
    }

    fn close(a: Vec3, b: Vec3, tol: f32) -> bool {
        (a - b).length() <= tol
    }

    #[test]
    fn counts_layout_and_uvs() {
        for (n_in, n) in [(0, 1), (1, 1), (2, 2), (3, 3), (4, 4), (8, 8), (16, 16)] {
            let m = tessellate_teapot(n_in);
            let verts = 32 * (n + 1) * (n + 1);
            assert_eq!(m.positions.len(), verts, "n = {n_in}");
            assert_eq!(m.normals.len(), verts);
            assert_eq!(m.uvs.len(), verts);
            assert_eq!(m.tangents_exact.len(), verts);
            assert_eq!(m.bitangents_exact.len(), verts);
            assert_eq!(m.patch_of_vertex.len(), verts);
            // 2 n² per patch, minus one triangle per quad along the 8 collapsed edges;
            // at n = 1 also the 4 triangles of the spout tip (18, 19), whose four
            // corners are collinear (Newell y = 0, z = 2.4).
            let expected = if n == 1 { 52 } else { 64 * n * n - 8 * n };
            assert_eq!(m.triangles.len(), expected, "n = {n_in}");
            for p in 0..32 {
                for i in 0..=n {
                    for j in 0..=n {
                        let v = vertex(n, p, i, j);
                        assert_eq!(m.patch_of_vertex[v] as usize, p);
                        assert_eq!(
                            m.uvs[v],
                            Vec2::new(j as f32 / n as f32, i as f32 / n as f32)
                        );
                    }
                }
            }
            for tri in &m.triangles {
                assert!(tri.iter().all(|&k| (k as usize) < verts));
                let p = m.patch_of_vertex[tri[0] as usize];
                assert!(tri.iter().all(|&k| m.patch_of_vertex[k as usize] == p));
            }
        }
    }

    #[test]
    fn everything_finite_normals_unit() {
        for n in [1, 2, 4, 16] {
            let m = tessellate_teapot(n);
            for v in 0..m.positions.len() {
                assert!(m.positions[v].is_finite());
                assert!(m.tangents_exact[v].is_finite() && m.tangents_exact[v] != Vec3::ZERO);
                assert!(m.bitangents_exact[v].is_finite() && m.bitangents_exact[v] != Vec3::ZERO);
                let nl = m.normals[v].length();
                assert!(
                    m.normals[v].is_finite() && (nl - 1.0).abs() < 1e-6,
                    "n={n} v={v} |n|={nl}"
                );
            }
        }
    }

    /// The table itself: the 32 patches are Newell's 10 distinct patches and
    /// their mirror images (in x and/or y, with the column order reversed so the
    /// copy keeps its orientation). A mistyped control point breaks this.
    #[test]
    fn table_has_the_teapots_symmetry() {
        // (first patch of the group, mirror of each member relative to it as (sx, sy)).
        let quad = [(1.0, 1.0), (-1.0, 1.0), (-1.0, -1.0), (1.0, -1.0)];
        let groups: [(usize, &[(f64, f64)]); 10] = [
            (0, &quad),
            (4, &quad),
            (8, &quad),
            (12, &[(1.0, 1.0), (1.0, -1.0)]),
            (14, &[(1.0, 1.0), (1.0, -1.0)]),
            (16, &[(1.0, 1.0), (1.0, -1.0)]),
            (18, &[(1.0, 1.0), (1.0, -1.0)]),
            (20, &quad),
            (24, &quad),
            (28, &[(1.0, 1.0), (-1.0, 1.0), (-1.0, -1.0), (1.0, -1.0)]),
        ];
        for (first, mirrors) in groups {
            for (m, &(sx, sy)) in mirrors.iter().enumerate() {
                let reverse = m % 2 == 1; // one mirror: columns reversed; two: none
                for k in 0..16 {
                    let (i, j) = (k / 4, k % 4);
                    let jj = if reverse { 3 - j } else { j };
                    let base = NEWELL_VERTICES[NEWELL_PATCHES[first][4 * i + jj] as usize];
                    let got = NEWELL_VERTICES[NEWELL_PATCHES[first + m][k] as usize];
                    let want = [base[0] * sx, base[1] * sy, base[2]];
                    assert!(
                        (0..3).all(|c| (got[c] - want[c]).abs() < 1e-12),
                        "patch {} point {k}: {got:?} vs {want:?}",
                        first + m
                    );
                }
            }
        }
        // Patch corners are control points, so the surface interpolates them.
        for p in 0..32 {
            for (s, t, k) in [(0.0, 0.0, 0), (1.0, 0.0, 3), (0.0, 1.0, 12), (1.0, 1.0, 15)] {
                let v = NEWELL_VERTICES[NEWELL_PATCHES[p][k] as usize];
                let want = Vec3::new(v[0] as f32, v[2] as f32, -v[1] as f32) * 0.5;
                assert_eq!(eval_patch(p, s, t).0, want, "corner of patch {p}");
            }
        }
    }

    #[test]
    fn positions_match_bernstein_oracle() {
        let mut rng = Rng(0x1234_5678_9abc_def1);
        for p in 0..32 {
            for _ in 0..50 {
                let (s, t) = (rng.next_f32(), rng.next_f32());
                let want = oracle_point(p, f64::from(s), f64::from(t)).as_vec3();
                assert!(
                    close(eval_patch(p, s, t).0, want, 2e-6),
                    "patch {p} at ({s}, {t})"
                );
            }
        }
        let n = 4;
        let m = tessellate_teapot(n);
        for p in 0..32 {
            for i in 0..=n {
                for j in 0..=n {
                    let want = oracle_point(p, j as f64 / n as f64, i as f64 / n as f64).as_vec3();
                    assert!(close(m.positions[vertex(n, p, i, j)], want, 2e-6));
                }
            }
        }
    }

    /// Relative comparison with an absolute floor for near-zero derivatives.
    fn derivative_close(got: Vec3, fd: DVec3) -> bool {
        let err = (got.as_dvec3() - fd).length();
        err <= 1e-6 + 1e-5 * fd.length()
    }

    #[test]
    fn derivatives_match_finite_differences() {
        // h = 1e-5 in f64: truncation ~h²·|P'''| ~ 1e-9, rounding ~1e-16/h ~ 1e-11.
        let h = 1e-5;
        let mut rng = Rng(0xdead_beef_cafe_f00d);
        for p in 0..32 {
            for _ in 0..100 {
                let s = 0.005 + 0.99 * rng.next_f32();
                let t = 0.005 + 0.99 * rng.next_f32();
                let (_, ds, dt) = eval_patch(p, s, t);
                let (fds, fdt) = oracle_partials(p, f64::from(s), f64::from(t), h);
                assert!(
                    derivative_close(ds, fds),
                    "dP/ds patch {p} ({s},{t}): {ds} vs {fds}"
                );
                assert!(
                    derivative_close(dt, fdt),
                    "dP/dt patch {p} ({s},{t}): {dt} vs {fdt}"
                );
            }
        }
        // The mesh's stored derivatives at every vertex (the polynomial extends past
        // [0,1], so central differences also work on the patch borders).
        let n = 8;
        let m = tessellate_teapot(n);
        for p in 0..32 {
            for i in 0..=n {
                for j in 0..=n {
                    let v = vertex(n, p, i, j);
                    let (s, t) = (j as f64 / n as f64, i as f64 / n as f64);
                    let (fds, fdt) = oracle_partials(p, s, t, h);
                    assert!(
                        derivative_close(m.bitangents_exact[v], fdt),
                        "patch {p} v {v}"
                    );
                    let collapsed = i == 0 && ((20..24).contains(&p) || (28..32).contains(&p));
                    if collapsed {
                        // True derivative is zero; the stored value is its limit direction:
                        // parallel to the finite-difference dP/ds just inside the patch.
                        assert!(fds.length() < 1e-6);
                        let (inside, _) = oracle_partials(p, s, 1e-4, 1e-6);
                        let cos = m.tangents_exact[v]
                            .as_dvec3()
                            .normalize()
                            .dot(inside.normalize());
                        assert!(cos > 1.0 - 1e-6, "limit tangent patch {p} v {v}: cos {cos}");
                        assert_eq!(eval_patch(p, s as f32, 0.0).1, Vec3::ZERO);
                    } else {
                        assert!(
                            derivative_close(m.tangents_exact[v], fds),
                            "patch {p} v {v}"
                        );
                    }
                }
            }
        }
    }

    #[test]
    fn normals_come_from_the_frame_and_frames_are_right_handed() {
        let m = tessellate_teapot(8);
        for v in 0..m.positions.len() {
            let c = m.tangents_exact[v].cross(m.bitangents_exact[v]);
            assert!(c.length() > 0.0, "v {v}");
            // Also proves the fallback of nudged_normal is never taken.
            assert!(close(c.normalize(), m.normals[v], 1e-5), "v {v}");
        }
    }

    #[test]
    fn collapsed_edges_have_the_limit_normal() {
        let n = 8;
        let m = tessellate_teapot(n);
        for (patches, point, up) in [
            (20..24, Vec3::new(0.0, 1.575, 0.0), 1.0),
            (28..32, Vec3::ZERO, -1.0),
        ] {
            for p in patches {
                for j in 0..=n {
                    let v = vertex(n, p, 0, j);
                    assert!(close(m.positions[v], point, 1e-6));
                    assert!(
                        close(m.normals[v], Vec3::new(0.0, up, 0.0), 1e-6),
                        "p {p} j {j}: {}",
                        m.normals[v]
                    );
                    // Agrees with the oracle's normal a little inside the patch.
                    let s = j as f64 / n as f64;
                    let (fds, fdt) = oracle_partials(p, s, 1e-4, 1e-6);
                    let inside = fds.cross(fdt).normalize().as_vec3();
                    assert!(m.normals[v].dot(inside) > 0.9999, "p {p} j {j}");
                }
            }
        }
    }

    /// Holds for n >= 3 (see `tessellate_teapot`); n = 2 fails on the spout's lip.
    #[test]
    fn winding_agrees_with_vertex_normals() {
        for n in (3..=12).chain([16, 24, 48]) {
            let m = tessellate_teapot(n);
            for tri in &m.triangles {
                let f = face_normal(&m, *tri);
                let avg: Vec3 = tri.iter().map(|&k| m.normals[k as usize]).sum();
                assert!(f.dot(avg) > 0.0, "n {n} triangle {tri:?}");
            }
        }
    }

    #[test]
    fn no_degenerate_triangles_and_exactly_the_collapsed_ones_dropped() {
        for n in SUBDIVISIONS {
            let m = tessellate_teapot(n);
            for tri in &m.triangles {
                let [a, b, c] = tri.map(|k| m.positions[k as usize].as_dvec3());
                assert!(a != b && b != c && a != c, "n {n} {tri:?}");
                let longest = (b - a).length().max((c - a).length()).max((c - b).length());
                let twice_area = (b - a).cross(c - a).length();
                assert!(
                    twice_area > 1e-4 / n as f64 * longest * longest,
                    "n {n} {tri:?}"
                );
            }
            // The dropped ones are exactly [a, b, c] of the first quad row (both a, b
            // on the apex) of the eight patches with a collapsed t = 0 edge.
            let kept: std::collections::HashSet<[u32; 3]> = m.triangles.iter().copied().collect();
            for p in (20..24).chain(28..32) {
                for j in 0..n {
                    let a = vertex(n, p, 0, j) as u32;
                    let c = vertex(n, p, 1, j + 1) as u32;
                    assert!(!kept.contains(&[a, a + 1, c]));
                    assert!(kept.contains(&[a, c, c - 1]));
                }
            }
        }
    }

    /// Orientation, part by part, against facts about the shape:
    /// - body (4–11): the profile height strictly decreases along t (control
    ///   z rows 2.4 > 1.875 > 1.35 > 0.9 > 0.45 > 0.225 > 0.15), so the outward
    ///   normal has a positive component away from the axis;
    /// - lid (24–27): radius strictly increases along t, so faces look up;
    /// - bottom (28–31): likewise, faces look down;
    /// - handle (12–15) and spout body (16, 17): tubes; the normal points away
    ///   from the midpoint of the cross-section's two ends;
    /// - rim, knob and spout tip follow through `borders_coincide_and_normals_agree`.
    #[test]
    fn every_patch_faces_outward() {
        for n in SUBDIVISIONS {
            let m = tessellate_teapot(n);
            for v in 0..m.positions.len() {
                let p = m.patch_of_vertex[v] as usize;
                let (pos, nrm) = (m.positions[v], m.normals[v]);
                if (4..12).contains(&p) {
                    assert!(
                        nrm.dot(Vec3::new(pos.x, 0.0, pos.z)) > 0.0,
                        "body n {n} v {v}"
                    );
                }
                if (12..18).contains(&p) {
                    let i = (v % ((n + 1) * (n + 1))) / (n + 1);
                    let mid =
                        (m.positions[vertex(n, p, i, 0)] + m.positions[vertex(n, p, i, n)]) / 2.0;
                    assert!(nrm.dot(pos - mid) > 0.0, "tube patch {p} n {n} v {v}");
                }
            }
            for tri in &m.triangles {
                let p = m.patch_of_vertex[tri[0] as usize] as usize;
                let f = face_normal(&m, *tri);
                let c: Vec3 = tri.iter().map(|&k| m.positions[k as usize]).sum::<Vec3>() / 3.0;
                match p {
                    4..=11 => assert!(f.dot(Vec3::new(c.x, 0.0, c.z)) > 0.0),
                    24..=27 => assert!(f.y > 0.0, "lid n {n} {tri:?}"),
                    28..=31 => assert!(f.y < 0.0, "bottom n {n} {tri:?}"),
                    _ => {}
                }
            }
        }
    }

    #[derive(Clone, Copy, Debug)]
    enum Edge {
        T0,
        T1,
        S0,
        S1,
    }

    fn edge_vertices(n: usize, p: usize, edge: Edge) -> Vec<usize> {
        (0..=n)
            .map(|k| match edge {
                Edge::T0 => vertex(n, p, 0, k),
                Edge::T1 => vertex(n, p, n, k),
                Edge::S0 => vertex(n, p, k, 0),
                Edge::S1 => vertex(n, p, k, n),
            })
            .collect()
    }

    /// The borders patches share in Newell's data (each checked, not assumed:
    /// the test fails if a listed pair does not coincide).
    fn shared_borders() -> Vec<(usize, Edge, usize, Edge)> {
        let mut b = Vec::new();
        for ring in [0, 4, 8, 20, 24, 28] {
            for k in 0..4 {
                b.push((ring + k, Edge::S1, ring + (k + 1) % 4, Edge::S0));
            }
        }
        for k in 0..4 {
            b.push((k, Edge::T1, 4 + k, Edge::T0)); // rim / upper body
            b.push((4 + k, Edge::T1, 8 + k, Edge::T0)); // upper / lower body
            b.push((8 + k, Edge::T1, 31 - k, Edge::T1)); // lower body / bottom
            b.push((20 + k, Edge::T1, 24 + k, Edge::T0)); // knob / lid
        }
        for tube in [12, 16] {
            for half in [tube, tube + 2] {
                b.push((half, Edge::S0, half + 1, Edge::S1));
                b.push((half, Edge::S1, half + 1, Edge::S0));
            }
            b.push((tube, Edge::T1, tube + 2, Edge::T0));
            b.push((tube + 1, Edge::T1, tube + 3, Edge::T0));
        }
        b
    }

    #[test]
    fn borders_coincide_and_normals_agree() {
        for n in SUBDIVISIONS {
            let m = tessellate_teapot(n);
            for (pa, ea, pb, eb) in shared_borders() {
                let (va, vb) = (edge_vertices(n, pa, ea), edge_vertices(n, pb, eb));
                for (x, y) in [(&va, &vb), (&vb, &va)] {
                    for &u in x {
                        // Nearest vertex of the other patch's edge.
                        let w = *y
                            .iter()
                            .min_by(|&&a, &&b| {
                                let da = m.positions[a].distance(m.positions[u]);
                                let db = m.positions[b].distance(m.positions[u]);
                                da.total_cmp(&db)
                            })
                            .unwrap();
                        let d = m.positions[w].distance(m.positions[u]);
                        assert!(d <= 1e-5, "n {n}: patch {pa} {ea:?} / {pb} {eb:?}: gap {d}");
                        // Every shared border of the teapot is a smooth (G1) join.
                        let cos = m.normals[u].dot(m.normals[w]);
                        assert!(
                            cos > 0.999,
                            "n {n}: patch {pa} {ea:?} / {pb} {eb:?}: cos {cos}"
                        );
                    }
                }
            }
        }
    }

    #[test]
    fn model_space_extents() {
        let m = tessellate_teapot(32);
        let min = m.positions.iter().fold(Vec3::INFINITY, |a, &p| a.min(p));
        let max = m
            .positions
            .iter()
            .fold(Vec3::NEG_INFINITY, |a, &p| a.max(p));
        assert_eq!(min.y, 0.0); // bottom centre, Newell z = 0
        assert!((max.y - 1.575).abs() < 1e-6); // knob apex, Newell z = 3.15
        assert!((min.x + 1.5).abs() < 1e-6); // handle, Newell x = -3
        assert!(max.x > 1.65 && max.x < 1.7625, "spout tip {max}"); // inside the hull
        assert!((max.z - 1.0).abs() < 1e-6 && (min.z + 1.0).abs() < 1e-6); // body radius 2 · 0.5
                                                                           // Documented direction of s: clockwise seen from above (+x towards +z) on
                                                                           // patches 0, 4, 8, 20, 24; the other way on the bottom (28).
        for p in [0, 4, 8, 20, 24, 28] {
            let (start, end) = (eval_patch(p, 0.0, 0.5).0, eval_patch(p, 1.0, 0.5).0);
            assert!(start.x > 0.1 && start.z.abs() < 1e-6, "patch {p}");
            let sign = if p == 28 { -1.0 } else { 1.0 };
            assert!(end.x.abs() < 1e-6 && end.z * sign > 0.1, "patch {p}");
        }
    }

    #[test]
    #[should_panic(expected = "out of range")]
    fn eval_patch_rejects_bad_index() {
        let _ = eval_patch(32, 0.5, 0.5);
    }
}
