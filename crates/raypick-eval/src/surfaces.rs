//! Analytic test surfaces with exact tangents, for measuring tangent
//! generators (`tangent_accuracy`, `raypick accuracy --tangents`).
//!
//! Every generator samples a parametric surface `X(s, t)`, `(s, t) ∈ [0, 1]²`,
//! on a grid and stores, per vertex, the exact position, unit normal, UV, unit
//! direction of `∂P/∂u` (the tangent a generator should find) and the exact
//! handedness `w = sign(n · (∂P/∂u × ∂P/∂v))`. The UV `(u, v)` equals `(s, t)`
//! except where a generator says otherwise (shear, mirror, collapse).
//! [`SurfaceMesh::eval`] gives the same quantities at any parameter, so
//! interpolated points can be checked too. Exact values are computed in f64.
//!
//! Triangles are wound so that `cross(b − a, c − a)` points along the outward
//! normal. Seams are duplicated vertices (distinct UVs), as a real mesh has.

use std::f64::consts::{PI, TAU};

use glam::{DVec2, DVec3, Vec2, Vec3};

use crate::rng::Rng;

/// A parametric surface; [`Surface::eval`] gives its exact geometry.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Surface {
    /// Unit sphere: `φ = 2πs`, `θ = πt` from the `+Y` pole,
    /// `X = (sin θ cos φ, cos θ, sin θ sin φ)`; `uv = (s, t)`.
    Sphere,
    /// Torus about `+Y` with tube radius `minor` around a circle of radius
    /// `major`: `φ = 2πs`, `θ = 2πt`,
    /// `X = ((R + r cos θ) cos φ, r sin θ, −(R + r cos θ) sin φ)`;
    /// `uv = (s, t)`.
    Torus {
        /// Radius of the tube's centre circle.
        major: f32,
        /// Radius of the tube.
        minor: f32,
    },
    /// The torus with sheared UVs `uv = (s + k·t, t)`: the UV axes are not
    /// orthogonal on the surface. `∂P/∂u = X_s` still, `∂P/∂v = X_t − k·X_s`.
    ShearedTorus {
        /// Radius of the tube's centre circle.
        major: f32,
        /// Radius of the tube.
        minor: f32,
        /// The shear `k`.
        shear: f32,
    },
    /// The torus with `u` mirrored at `s = 1/2`: `u = 2s` for `s ≤ 1/2`,
    /// `u = 2 − 2s` beyond, `v = t`. The half `s > 1/2` has `w = −1`; the
    /// mirror lines are `s = 0` (≡ 1) and `s = 1/2`, where [`Surface::eval`]
    /// reports the `s ≤ 1/2` side.
    MirroredTorus {
        /// Radius of the tube's centre circle.
        major: f32,
        /// Radius of the tube.
        minor: f32,
    },
    /// A flat strip `X = (s, t/4, 0)` whose UVs collapse: `uv = (s, t)` for
    /// `s ≤ 1/3`, `(s, 0)` (zero UV area, `v` collapsed) up to `2/3`, and the
    /// single point `(1/2, 1/2)` beyond. The nominal tangent is `+X`, `w = +1`,
    /// meaningful only on the first third.
    CollapsedStrip,
}

/// The exact geometry at one parameter `(s, t)`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SurfacePoint {
    /// `X(s, t)`.
    pub position: Vec3,
    /// Unit outward normal.
    pub normal: Vec3,
    /// Texture coordinates stored for this parameter.
    pub uv: Vec2,
    /// Unit direction of `∂P/∂u` (the limit direction at a sphere pole).
    pub tangent: Vec3,
    /// `sign(n · (∂P/∂u × ∂P/∂v))`, `±1`.
    pub handedness: f32,
}

impl Surface {
    /// Exact position, normal, UV, tangent direction and handedness at
    /// parameter `param = (s, t)`.
    pub fn eval(&self, param: Vec2) -> SurfacePoint {
        let p = param.as_dvec2();
        let (s, t) = (p.x, p.y);
        match *self {
            Self::Sphere => {
                let (phi, theta) = (TAU * s, PI * t);
                let position = DVec3::new(
                    theta.sin() * phi.cos(),
                    theta.cos(),
                    theta.sin() * phi.sin(),
                );
                let tangent = DVec3::new(-phi.sin(), 0.0, phi.cos());
                point(position, position, p, tangent, 1.0)
            }
            Self::Torus { major, minor } => {
                let (x, n, xs) = torus_point(major, minor, p);
                point(x, n, p, xs, 1.0)
            }
            Self::ShearedTorus {
                major,
                minor,
                shear,
            } => {
                let (x, n, xs) = torus_point(major, minor, p);
                let uv = DVec2::new(s + f64::from(shear) * t, t);
                point(x, n, uv, xs, 1.0)
            }
            Self::MirroredTorus { major, minor } => {
                let (x, n, xs) = torus_point(major, minor, p);
                let s = s.rem_euclid(1.0);
                if s <= 0.5 {
                    point(x, n, DVec2::new(2.0 * s, t), xs, 1.0)
                } else {
                    point(x, n, DVec2::new(2.0 - 2.0 * s, t), -xs, -1.0)
                }
            }
            Self::CollapsedStrip => {
                let uv = if s <= 1.0 / 3.0 {
                    p
                } else if s <= 2.0 / 3.0 {
                    DVec2::new(s, 0.0)
                } else {
                    DVec2::splat(0.5)
                };
                point(DVec3::new(s, t / 4.0, 0.0), DVec3::Z, uv, DVec3::X, 1.0)
            }
        }
    }
}

fn point(
    position: DVec3,
    normal: DVec3,
    uv: DVec2,
    tangent: DVec3,
    handedness: f32,
) -> SurfacePoint {
    SurfacePoint {
        position: position.as_vec3(),
        normal: normal.normalize().as_vec3(),
        uv: uv.as_vec2(),
        tangent: tangent.normalize().as_vec3(),
        handedness,
    }
}

/// Torus position, unit normal and unit `X_s` (see [`Surface::Torus`]).
fn torus_point(major: f32, minor: f32, p: DVec2) -> (DVec3, DVec3, DVec3) {
    let (big, small) = (f64::from(major), f64::from(minor));
    let (phi, theta) = (TAU * p.x, TAU * p.y);
    let ring = big + small * theta.cos();
    let x = DVec3::new(ring * phi.cos(), small * theta.sin(), -ring * phi.sin());
    let n = DVec3::new(
        theta.cos() * phi.cos(),
        theta.sin(),
        -theta.cos() * phi.sin(),
    );
    let xs = DVec3::new(-phi.sin(), 0.0, -phi.cos());
    (x, n, xs)
}

/// A triangle mesh sampled from a [`Surface`], with exact per-vertex answers.
///
/// All per-vertex vectors have one entry per position.
#[derive(Debug, Clone, PartialEq)]
pub struct SurfaceMesh {
    /// The surface the mesh samples.
    pub surface: Surface,
    /// Vertex positions (exact, rounded to f32).
    pub positions: Vec<Vec3>,
    /// Exact unit normals.
    pub normals: Vec<Vec3>,
    /// Texture coordinates.
    pub uvs: Vec<Vec2>,
    /// Triangles, wound counter-clockwise seen from outside.
    pub triangles: Vec<[u32; 3]>,
    /// Surface parameter `(s, t)` of each vertex.
    pub params: Vec<Vec2>,
    /// Parameter of each triangle corner: equals `params` of the corner's
    /// vertex except across a welded parameter seam (the mirrored torus welds
    /// `s = 1` to `s = 0`), so barycentric interpolation of these is valid.
    pub corner_params: Vec<[Vec2; 3]>,
    /// Unit direction of the exact `∂P/∂u` for the stored UV.
    pub exact_tangents: Vec<Vec3>,
    /// Exact `w` (`±1`).
    pub exact_handedness: Vec<f32>,
    /// `false` at poles, seams, mirror lines and collapsed UVs, where a
    /// per-vertex tangent is one-sided or undefined; report those apart.
    pub interior: Vec<bool>,
}

impl SurfaceMesh {
    /// Exact geometry at parameter `(s, t)`; see [`Surface::eval`].
    pub fn eval(&self, param: Vec2) -> SurfacePoint {
        self.surface.eval(param)
    }

    /// A mesh of `surface` with no vertices or triangles yet, to be filled in.
    pub fn empty(surface: Surface) -> Self {
        Self {
            surface,
            positions: Vec::new(),
            normals: Vec::new(),
            uvs: Vec::new(),
            triangles: Vec::new(),
            params: Vec::new(),
            corner_params: Vec::new(),
            exact_tangents: Vec::new(),
            exact_handedness: Vec::new(),
            interior: Vec::new(),
        }
    }

    fn push_vertex(&mut self, param: Vec2, interior: bool) -> u32 {
        let e = self.surface.eval(param);
        self.positions.push(e.position);
        self.normals.push(e.normal);
        self.uvs.push(e.uv);
        self.params.push(param);
        self.exact_tangents.push(e.tangent);
        self.exact_handedness.push(e.handedness);
        self.interior.push(interior);
        (self.positions.len() - 1) as u32
    }

    fn push_triangle(&mut self, tri: [u32; 3], corner_params: [Vec2; 3]) {
        self.triangles.push(tri);
        self.corner_params.push(corner_params);
    }

    /// Grid of `(nu + 1) × (nv + 1)` vertices (seams duplicated) at
    /// `param(i, j)`, two triangles per cell.
    fn grid(surface: Surface, nu: usize, nv: usize, param: impl Fn(usize, usize) -> Vec2) -> Self {
        let mut mesh = Self::empty(surface);
        for j in 0..=nv {
            for i in 0..=nu {
                let interior = 0 < i && i < nu && 0 < j && j < nv;
                mesh.push_vertex(param(i, j), interior);
            }
        }
        let id = |i: usize, j: usize| (j * (nu + 1) + i) as u32;
        for j in 0..nv {
            for i in 0..nu {
                let [a, b, c, d] = [id(i, j), id(i + 1, j), id(i + 1, j + 1), id(i, j + 1)];
                let pa = |v: u32| mesh.params[v as usize];
                let (qa, qb, qc, qd) = (pa(a), pa(b), pa(c), pa(d));
                mesh.push_triangle([a, b, c], [qa, qb, qc]);
                mesh.push_triangle([a, c, d], [qa, qc, qd]);
            }
        }
        mesh
    }
}

/// Grid parameter `(i/nu, j/nv)`.
fn regular(nu: usize, nv: usize) -> impl Fn(usize, usize) -> Vec2 {
    move |i, j| Vec2::new(i as f32 / nu as f32, j as f32 / nv as f32)
}

/// UV sphere with `nu` columns and `nv` rows (`nu ≥ 3`, `nv ≥ 2` are
/// enforced). Rows between the poles have `nu + 1` vertices (the seam `u = 0`,
/// `u = 1` duplicated); each pole is `nu` vertices at the same position with
/// `u = (i + ½)/nu`, one per cap triangle, as exporters write it. Poles and the
/// seam are not `interior`.
pub fn uv_sphere(nu: usize, nv: usize) -> SurfaceMesh {
    let (nu, nv) = (nu.max(3), nv.max(2));
    let mut mesh = SurfaceMesh::empty(Surface::Sphere);
    let (fu, fv) = (nu as f32, nv as f32);
    let north: Vec<u32> = (0..nu)
        .map(|i| mesh.push_vertex(Vec2::new((i as f32 + 0.5) / fu, 0.0), false))
        .collect();
    let ring_start = mesh.positions.len();
    for j in 1..nv {
        for i in 0..=nu {
            let interior = 0 < i && i < nu;
            mesh.push_vertex(Vec2::new(i as f32 / fu, j as f32 / fv), interior);
        }
    }
    let south: Vec<u32> = (0..nu)
        .map(|i| mesh.push_vertex(Vec2::new((i as f32 + 0.5) / fu, 1.0), false))
        .collect();
    let ring = |i: usize, j: usize| (ring_start + (j - 1) * (nu + 1) + i) as u32;
    let q = |m: &SurfaceMesh, v: u32| m.params[v as usize];
    for i in 0..nu {
        // North cap: pole, (i+1, 1), (i, 1).
        let tri = [north[i], ring(i + 1, 1), ring(i, 1)];
        let params = tri.map(|v| q(&mesh, v));
        mesh.push_triangle(tri, params);
        // South cap: (i, nv−1), (i+1, nv−1), pole.
        let tri = [ring(i, nv - 1), ring(i + 1, nv - 1), south[i]];
        let params = tri.map(|v| q(&mesh, v));
        mesh.push_triangle(tri, params);
    }
    for j in 1..nv - 1 {
        for i in 0..nu {
            let [a, b, c, d] = [
                ring(i, j),
                ring(i + 1, j),
                ring(i + 1, j + 1),
                ring(i, j + 1),
            ];
            let (qa, qb, qc, qd) = (q(&mesh, a), q(&mesh, b), q(&mesh, c), q(&mesh, d));
            mesh.push_triangle([a, b, c], [qa, qb, qc]);
            mesh.push_triangle([a, c, d], [qa, qc, qd]);
        }
    }
    mesh
}

/// Torus with `nu × nv` cells (`nu, nv ≥ 3` enforced), tube radius `minor`
/// about a circle of radius `major`; both seams duplicated and not interior.
pub fn torus(nu: usize, nv: usize, major: f32, minor: f32) -> SurfaceMesh {
    let (nu, nv) = (nu.max(3), nv.max(3));
    SurfaceMesh::grid(Surface::Torus { major, minor }, nu, nv, regular(nu, nv))
}

/// [`torus`] with UVs `(s + shear·t, t)`: the UV axes meet at an angle other
/// than 90° on the surface, so methods that assume orthogonal UV axes are
/// biased. The exact `∂P/∂u` is the unsheared `X_s`.
pub fn torus_sheared_uv(nu: usize, nv: usize, major: f32, minor: f32, shear: f32) -> SurfaceMesh {
    let (nu, nv) = (nu.max(3), nv.max(3));
    let surface = Surface::ShearedTorus {
        major,
        minor,
        shear,
    };
    SurfaceMesh::grid(surface, nu, nv, regular(nu, nv))
}

/// Largest parameter jitter of [`jittered_torus`], in cells (below 1/6).
const JITTER: f32 = 0.15;

/// Torus (major radius 1, minor 0.4) whose interior grid vertices are moved
/// to a random parameter within ±0.15 of a cell of their grid position, in
/// each direction (a deterministic splitmix64 stream from `seed`), so the
/// triangulation is irregular but never folds: a cell triangle's UV
/// determinant is at least `(1 − 2a)² − 2a(1 + 2a) = 1 − 6a` cells², positive
/// for every jitter `a < 1/6`. Positions, normals and exact tangents are
/// evaluated at the jittered parameters; seam vertices stay on the grid.
pub fn jittered_torus(nu: usize, nv: usize, seed: u64) -> SurfaceMesh {
    let (nu, nv) = (nu.max(3), nv.max(3));
    let mut rng = Rng::new(seed);
    let jitter: Vec<Vec2> = (0..(nu + 1) * (nv + 1))
        .map(|_| Vec2::new(rng.f32() - 0.5, rng.f32() - 0.5) * (2.0 * JITTER))
        .collect();
    let surface = Surface::Torus {
        major: 1.0,
        minor: 0.4,
    };
    SurfaceMesh::grid(surface, nu, nv, |i, j| {
        let interior = 0 < i && i < nu && 0 < j && j < nv;
        let d = if interior {
            jitter[j * (nu + 1) + i]
        } else {
            Vec2::ZERO
        };
        Vec2::new((i as f32 + d.x) / nu as f32, (j as f32 + d.y) / nv as f32)
    })
}

/// Torus (major radius 1, minor 0.4) with `u` mirrored at `s = ½` (see
/// [`Surface::MirroredTorus`]): half the surface has `w = −1`. `nu` is rounded
/// up to an even number ≥ 4 so both mirror lines fall on vertex columns. The
/// column `s = 1` is welded to `s = 0` (same position and UV), so both mirror
/// lines are single columns of vertices shared by triangles of both
/// handedness; they are not `interior`, nor is the duplicated `v` seam.
pub fn mirrored_uv_torus(nu: usize, nv: usize) -> SurfaceMesh {
    let nu = nu.max(4).next_multiple_of(2);
    let nv = nv.max(3);
    let surface = Surface::MirroredTorus {
        major: 1.0,
        minor: 0.4,
    };
    let mut mesh = SurfaceMesh::empty(surface);
    let param = |i: usize, j: usize| Vec2::new(i as f32 / nu as f32, j as f32 / nv as f32);
    for j in 0..=nv {
        for i in 0..nu {
            let interior = i != 0 && i != nu / 2 && 0 < j && j < nv;
            mesh.push_vertex(param(i, j), interior);
        }
    }
    let id = |i: usize, j: usize| (j * nu + i % nu) as u32;
    for j in 0..nv {
        for i in 0..nu {
            let [a, b, c, d] = [id(i, j), id(i + 1, j), id(i + 1, j + 1), id(i, j + 1)];
            let [qa, qb, qc, qd] = [
                param(i, j),
                param(i + 1, j),
                param(i + 1, j + 1),
                param(i, j + 1),
            ];
            mesh.push_triangle([a, b, c], [qa, qb, qc]);
            mesh.push_triangle([a, c, d], [qa, qc, qd]);
        }
    }
    mesh
}

/// A flat strip of `2·n` triangles (`n ≥ 3` cells, see
/// [`Surface::CollapsedStrip`]): a third with valid UVs, a third with zero UV
/// area (`v` collapsed to 0), a third with every UV at one point. Only
/// vertices all of whose triangles lie wholly in the valid third (so the
/// nominal `+X` is the true `∂P/∂u` there) are `interior`.
pub fn collapsed_uv_strip(n: usize) -> SurfaceMesh {
    let n = n.max(3);
    let mut mesh = SurfaceMesh::grid(Surface::CollapsedStrip, n, 1, regular(n, 1));
    let valid_uv: Vec<bool> = mesh
        .uvs
        .iter()
        .zip(&mesh.params)
        .map(|(uv, p)| uv == p)
        .collect();
    let mut interior = vec![true; mesh.positions.len()];
    for tri in &mesh.triangles {
        if !tri.iter().all(|&i| valid_uv[i as usize]) {
            for &i in tri {
                interior[i as usize] = false;
            }
        }
    }
    mesh.interior = interior;
    mesh
}

#[cfg(test)]
mod tests {
    use super::*;

    fn check_mesh(mesh: &SurfaceMesh) {
        let n = mesh.positions.len();
        for v in [
            mesh.normals.len(),
            mesh.uvs.len(),
            mesh.params.len(),
            mesh.exact_tangents.len(),
            mesh.exact_handedness.len(),
            mesh.interior.len(),
        ] {
            assert_eq!(v, n);
        }
        assert_eq!(mesh.corner_params.len(), mesh.triangles.len());
        for (i, tri) in mesh.triangles.iter().enumerate() {
            assert!(tri.iter().all(|&v| (v as usize) < n));
            let [a, b, c] = tri.map(|v| mesh.positions[v as usize]);
            let face = (b - a).cross(c - a);
            let centre_normal: Vec3 = tri.iter().map(|&v| mesh.normals[v as usize]).sum();
            assert!(face.dot(centre_normal) > 0.0, "triangle {i} wound inward");
            for (k, &v) in tri.iter().enumerate() {
                let p = mesh.eval(mesh.corner_params[i][k]).position;
                assert!(
                    (p - mesh.positions[v as usize]).length() < 1e-5,
                    "corner param of triangle {i}"
                );
            }
        }
        for v in 0..n {
            assert!((mesh.exact_tangents[v].length() - 1.0).abs() < 1e-5);
            assert!(mesh.exact_tangents[v].dot(mesh.normals[v]).abs() < 1e-5);
        }
    }

    /// The exact tangent and handedness agree with finite differences of the
    /// surface in UV space.
    fn check_derivatives(mesh: &SurfaceMesh, param: Vec2, du_ds: f32, dv_ds: f32) {
        // Move along the parameter direction that keeps v fixed: for all our
        // surfaces that is s (v = t), with du = du_ds·ds.
        let h = 1e-3;
        let e = mesh.eval(param);
        let e1 = mesh.eval(param + Vec2::new(h, 0.0));
        assert!((e1.uv.y - e.uv.y).abs() < 1e-6 + dv_ds.abs() * h);
        let dp = (e1.position - e.position) / (h * du_ds);
        assert!(
            dp.normalize().dot(e.tangent) > 0.999,
            "{param}: {dp} vs {}",
            e.tangent
        );
    }

    #[test]
    fn generators_are_consistent() {
        for mesh in [
            uv_sphere(8, 5),
            torus(8, 5, 1.0, 0.4),
            torus_sheared_uv(8, 5, 1.0, 0.4, 0.5),
            jittered_torus(8, 5, 7),
            mirrored_uv_torus(8, 5),
            collapsed_uv_strip(9),
        ] {
            check_mesh(&mesh);
        }
    }

    #[test]
    fn exact_tangents_match_finite_differences() {
        let param = Vec2::new(0.3, 0.35);
        check_derivatives(&uv_sphere(4, 4), param, 1.0, 0.0);
        check_derivatives(&torus(4, 4, 1.0, 0.4), param, 1.0, 0.0);
        check_derivatives(&torus_sheared_uv(4, 4, 1.0, 0.4, 0.5), param, 1.0, 0.0);
        check_derivatives(&mirrored_uv_torus(4, 4), param, 2.0, 0.0);
        check_derivatives(&mirrored_uv_torus(4, 4), Vec2::new(0.7, 0.35), -2.0, 0.0);
    }

    #[test]
    fn handedness_matches_uv_orientation() {
        // w = sign(n · (P_u × P_v)) equals the sign of the UV determinant of a
        // small triangle wound like the mesh (outward).
        for mesh in [
            torus_sheared_uv(4, 4, 1.0, 0.4, 0.5),
            mirrored_uv_torus(4, 4),
        ] {
            for s in [0.1f32, 0.3, 0.6, 0.9] {
                let p = Vec2::new(s, 0.3);
                let h = 1e-3;
                let [a, b, c] =
                    [p, p + Vec2::new(h, 0.0), p + Vec2::new(h, h)].map(|q| mesh.eval(q).uv);
                let det = (b - a).perp_dot(c - a);
                assert_eq!(det.signum(), mesh.eval(p).handedness, "s = {s}");
            }
        }
    }

    #[test]
    fn jittered_torus_never_folds() {
        let mesh = jittered_torus(32, 16, 11);
        let moved = mesh
            .params
            .iter()
            .zip(&torus(32, 16, 1.0, 0.4).params)
            .filter(|(a, b)| a != b)
            .count();
        assert!(moved > 400, "{moved}");
        for tri in &mesh.triangles {
            let [a, b, c] = tri.map(|i| mesh.uvs[i as usize]);
            let det = (b - a).perp_dot(c - a) * (32.0 * 16.0);
            assert!(det > 0.09, "{det}");
        }
    }

    #[test]
    fn collapsed_strip_has_zero_uv_area_triangles() {
        let mesh = collapsed_uv_strip(9);
        let zero = mesh
            .triangles
            .iter()
            .filter(|tri| {
                let [a, b, c] = tri.map(|i| mesh.uvs[i as usize]);
                (b - a).perp_dot(c - a) == 0.0
            })
            .count();
        assert!(zero >= 12, "{zero}");
        assert!(mesh.interior.iter().any(|&i| i));
        assert!(mesh.interior.iter().any(|&i| !i));
    }
}
