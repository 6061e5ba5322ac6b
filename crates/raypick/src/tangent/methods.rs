//! The tangent generators behind [`TangentMethod`](super::TangentMethod).

use bevy_mikktspace::{Geometry, TangentSpace};
use glam::{Vec2, Vec3, Vec4};

use super::*;

pub(super) fn cross_axis(n: Vec3) -> Vec4 {
    let s = Vec3::X.cross(n);
    let s = if s.length_squared() >= CROSS_AXIS_MIN_SIN2 {
        s
    } else {
        // n is within 0.057° of ±x̂, so |ŷ × n| ≥ 0.99998.
        Vec3::Y.cross(n)
    };
    s.normalize().extend(1.0)
}

/// Lengyel's solve for one triangle of nonzero UV area: `(∂P/∂s, ∂P/∂t)`, or
/// `None` if the solution overflowed.
pub(super) fn lengyel_triangle(p: [Vec3; 3], uv: [Vec2; 3]) -> Option<Accum> {
    let (ab, ac) = (p[1] - p[0], p[2] - p[0]);
    let (ds1, dt1) = (uv[1].x - uv[0].x, uv[1].y - uv[0].y);
    let (ds2, dt2) = (uv[2].x - uv[0].x, uv[2].y - uv[0].y);
    let r = 1.0 / (ds1 * dt2 - dt1 * ds2);
    let s = (ab * dt2 - ac * dt1) * r;
    let t = (ac * ds1 - ab * ds2) * r;
    (s.is_finite() && t.is_finite()).then(|| Accum {
        s,
        s_scale: robust_length(s),
        t,
        t_scale: robust_length(t),
    })
}

pub(super) fn lengyel(mesh: &Prepared, normals: &[Vec3]) -> Vec<Vec4> {
    let acc = accumulate(mesh, false, lengyel_triangle);
    finish_all(mesh, normals, &acc)
}

/// The edge-sum approximation for one triangle: `Σ_edges (b − a)/|b − a| · (s_b − s_a)`.
fn edge_sum_triangle(p: [Vec3; 3], uv: [Vec2; 3]) -> Option<Accum> {
    let mut c = Accum::default();
    for (a, b) in [(0, 1), (1, 2), (2, 0)] {
        let Some(dir) = unit((p[b] - p[a]).into()).map(Vec3::from) else {
            continue;
        };
        let d = uv[b] - uv[a];
        c.s += dir * d.x;
        c.s_scale += d.x.abs();
        c.t += dir * d.y;
        c.t_scale += d.y.abs();
    }
    let finite =
        c.s.is_finite() && c.t.is_finite() && c.s_scale.is_finite() && c.t_scale.is_finite();
    finite.then_some(c)
}

pub(super) fn edge_sum(mesh: &Prepared, normals: &[Vec3]) -> Vec<Vec4> {
    let acc = accumulate(mesh, true, edge_sum_triangle);
    finish_all(mesh, normals, &acc)
}

/// Normal equations of the per-vertex fit `g·x ≈ Δ` over projected edges `x`.
#[derive(Debug, Clone, Copy, Default)]
struct GradientFit {
    a11: f32,
    a12: f32,
    a22: f32,
    b_s: Vec2,
    b_t: Vec2,
}

pub(super) fn edge_least_squares(mesh: &Prepared, normals: &[Vec3]) -> Vec<Vec4> {
    // Tangent-plane basis per vertex, right-handed: e1 × e2 = n.
    let basis: Vec<(Vec3, Vec3)> = normals
        .iter()
        .map(|&n| {
            let e1 = n.any_orthonormal_pair().0;
            (e1, n.cross(e1))
        })
        .collect();
    let mut fits = vec![GradientFit::default(); mesh.positions.len()];
    for (idx, p, uv, kind) in mesh.triangles() {
        for corner in 0..3 {
            let v = idx[corner];
            if !mesh.contributes(kind, v, true) {
                continue;
            }
            let (e1, e2) = basis[v];
            for other in [(corner + 1) % 3, (corner + 2) % 3] {
                let d = p[other] - p[corner];
                let x = Vec2::new(d.dot(e1), d.dot(e2));
                let delta = uv[other] - uv[corner];
                if !(x.is_finite() && delta.is_finite()) {
                    continue;
                }
                let f = &mut fits[v];
                f.a11 += x.x * x.x;
                f.a12 += x.x * x.y;
                f.a22 += x.y * x.y;
                f.b_s += x * delta.x;
                f.b_t += x * delta.y;
            }
        }
    }
    fits.iter()
        .zip(&basis)
        .zip(normals.iter().zip(&mesh.side))
        .map(|((fit, &(e1, e2)), (&n, &side))| solve_fit(fit, n, e1, e2, side))
        .collect()
}

fn solve_fit(f: &GradientFit, n: Vec3, e1: Vec3, e2: Vec3, side: f32) -> Vec4 {
    let det_a = f.a11 * f.a22 - f.a12 * f.a12;
    let trace = f.a11 + f.a22;
    let well_conditioned = det_a > FIT_COND_EPS * trace * trace; // false for NaN
    if !well_conditioned {
        return fallback(n, side);
    }
    // ∇s and ∇t in (e1, e2) coordinates: A⁻¹·b.
    let solve = |b: Vec2| Vec2::new(f.a22 * b.x - f.a12 * b.y, f.a11 * b.y - f.a12 * b.x) / det_a;
    let (gs, gt) = (solve(f.b_s), solve(f.b_t));
    let to_3d = |d: Vec2| e1 * d.x + e2 * d.y;
    // J = [∇s; ∇t] maps a tangent-plane displacement to (Δs, Δt); ∂P/∂s is
    // the first column of J⁻¹ = (1/det J)·[[gt.y, −gs.y], [−gt.x, gs.x]], and
    // w = sign(det J⁻¹) = sign(det J) because e1 × e2 = n.
    let (p, q) = (gs.x * gt.y, gs.y * gt.x);
    let det_j = p - q;
    if det_j.abs() > DET_REL_EPS * (p.abs() + q.abs()) {
        let dpds = Vec2::new(gt.y, -gt.x) / det_j;
        if let Some(t) = gram_schmidt(n.into(), to_3d(dpds).into()) {
            return t.extend(sign_or(det_j, side));
        }
    }
    // No usable ∇t (UVs collapsed to a line here): follow ∇s.
    match gram_schmidt(n.into(), to_3d(gs).into()) {
        Some(t) => t.extend(side),
        None => fallback(n, side),
    }
}

/// `bevy_mikktspace`'s view of our slices; collects one result per corner.
struct MikkGeometry<'a> {
    mesh: &'a Prepared<'a>,
    normals: &'a [Vec3],
    corners: Vec<Option<Vec4>>,
}

impl MikkGeometry<'_> {
    fn vertex(&self, face: usize, vert: usize) -> usize {
        self.mesh.triangles[face][vert] as usize
    }
}

impl Geometry for MikkGeometry<'_> {
    fn num_faces(&self) -> usize {
        self.mesh.triangles.len()
    }

    fn num_vertices_of_face(&self, _face: usize) -> usize {
        3
    }

    fn position(&self, face: usize, vert: usize) -> [f32; 3] {
        self.mesh.positions[self.vertex(face, vert)].to_array()
    }

    fn normal(&self, face: usize, vert: usize) -> [f32; 3] {
        self.normals[self.vertex(face, vert)].to_array()
    }

    fn tex_coord(&self, face: usize, vert: usize) -> [f32; 2] {
        // MikkTSpace welds and sorts by these values; keep NaN out of it.
        let uv = self.mesh.uvs[self.vertex(face, vert)];
        if uv.is_finite() {
            uv.to_array()
        } else {
            [0.0, 0.0]
        }
    }

    fn set_tangent(&mut self, tangent_space: Option<TangentSpace>, face: usize, vert: usize) {
        if let Some(slot) = self.corners.get_mut(face * 3 + vert) {
            *slot = tangent_space.map(|ts| Vec4::from_array(ts.tangent_encoded()));
        }
    }
}

pub(super) fn mikktspace(mesh: &Prepared, normals: &[Vec3]) -> Vec<Vec4> {
    let mut geometry = MikkGeometry {
        mesh,
        normals,
        corners: vec![None; mesh.triangles.len() * 3],
    };
    if bevy_mikktspace::generate_tangents(&mut geometry).is_err() {
        // bevy_mikktspace 1.0 defines no error; if a later one does, every
        // vertex takes the Lengyel tangent below.
        geometry.corners.fill(None);
    }
    // Per vertex and sign: (sum of corner tangents, corner count).
    let mut groups = vec![[(Vec3::ZERO, 0u32); 2]; mesh.positions.len()];
    for (tri, corners) in mesh.triangles.iter().zip(geometry.corners.chunks_exact(3)) {
        for (&v, corner) in tri.iter().zip(corners) {
            if let Some(t) = corner.filter(|t| t.is_finite()) {
                let g = &mut groups[v as usize][usize::from(t.w < 0.0)];
                g.0 += t.truncate();
                g.1 += 1;
            }
        }
    }
    let mut lengyel_fallback: Option<Vec<Vec4>> = None;
    let mut out = Vec::with_capacity(mesh.positions.len());
    for (v, [pos, neg]) in groups.iter().enumerate() {
        let (n, side) = (normals[v], mesh.side[v]);
        let (sum, w) = if pos.1 > neg.1 || (pos.1 == neg.1 && side > 0.0) {
            (pos.0, 1.0)
        } else {
            (neg.0, -1.0)
        };
        let tangent = if pos.1 + neg.1 > 0 {
            gram_schmidt(n.into(), sum.into()).map(|t| t.extend(w))
        } else {
            None
        };
        out.push(
            tangent.unwrap_or_else(|| {
                lengyel_fallback.get_or_insert_with(|| lengyel(mesh, normals))[v]
            }),
        );
    }
    out
}
