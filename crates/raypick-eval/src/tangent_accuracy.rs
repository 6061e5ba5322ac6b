//! How far generated tangents are from the exact ones on an analytic
//! [`SurfaceMesh`]: the numbers behind `raypick accuracy --tangents`.
//! Pure computation, no printing.

use std::time::{Duration, Instant};

use glam::{Vec2, Vec3, Vec4};

use crate::rng::Rng;
use crate::surfaces::SurfaceMesh;
use raypick::tangent::{generate_tangents, interpolated_tangent, orthonormal_frame};
use raypick::TangentMethod;

/// Angle error statistics of tangents against the exact `∂P/∂u` over one set
/// of samples (vertices or interpolated points).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct TangentErrorStats {
    /// Samples compared (including NaN ones).
    pub count: usize,
    /// Mean angle between generated and exact tangent, degrees (finite
    /// samples only; 0 when there are none).
    pub mean_deg: f64,
    /// 99th percentile of the angle, degrees (nearest rank).
    pub p99_deg: f64,
    /// Largest angle, degrees.
    pub max_deg: f64,
    /// Samples whose `w` differs from the exact handedness.
    pub wrong_handedness: usize,
    /// Samples whose generated tangent is not finite.
    pub nan_count: usize,
}

/// The accuracy of one [`TangentMethod`] on one [`SurfaceMesh`].
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct TangentAccuracy {
    /// At vertices marked `interior`.
    pub interior_vertices: TangentErrorStats,
    /// At the other vertices (poles, seams, mirror lines, collapsed UVs).
    pub boundary_vertices: TangentErrorStats,
    /// At random points inside triangles whose corners are all interior.
    pub interior_points: TangentErrorStats,
    /// At random points inside the other triangles.
    pub boundary_points: TangentErrorStats,
    /// Wall time of [`generate_tangents`] per triangle, nanoseconds (the
    /// fastest of a few runs; depends on the build profile and machine).
    pub ns_per_triangle: f64,
}

/// Generate tangents for `mesh` with `method` and compare them with the
/// exact ones.
///
/// At vertices the generated `(t, w)` is compared with `exact_tangents` and
/// `exact_handedness`. At `points_per_triangle` random barycentric points per
/// triangle (uniform over the triangle, drawn from a splitmix64 stream seeded
/// with `seed`), the generated tangents, normals and `w` are interpolated as
/// a renderer's varyings would be, the tangent is Gram–Schmidt'ed against the
/// interpolated normal ([`orthonormal_frame`], `w` = sign of the interpolated
/// `w`), and compared with the exact `∂P/∂u` at the interpolated *parameter*.
pub fn tangent_accuracy(
    mesh: &SurfaceMesh,
    method: TangentMethod,
    points_per_triangle: usize,
    seed: u64,
) -> TangentAccuracy {
    tangent_accuracy_with(mesh, method, points_per_triangle, seed, |_, param| {
        let exact = mesh.eval(param);
        (exact.tangent, exact.handedness)
    })
}

/// [`tangent_accuracy`] with the exact answer at interpolated points given
/// by `exact(triangle, param)` → (∂P/∂u direction, handedness), for meshes
/// whose surface is not one of [`crate::surfaces::Surface`] (the teapot's
/// Bezier patches: `param` is the patch `(s, t)`).
pub fn tangent_accuracy_with(
    mesh: &SurfaceMesh,
    method: TangentMethod,
    points_per_triangle: usize,
    seed: u64,
    exact: impl Fn(usize, Vec2) -> (Vec3, f32),
) -> TangentAccuracy {
    let (tangents, ns_per_triangle) = timed_generate(mesh, method);
    compare(
        mesh,
        &tangents,
        ns_per_triangle,
        points_per_triangle,
        seed,
        exact,
    )
}

/// [`tangent_accuracy`] of tangents generated elsewhere (one per vertex of
/// `mesh`, glTF layout), untimed: `ns_per_triangle` is NaN.
pub fn tangent_accuracy_of(
    mesh: &SurfaceMesh,
    tangents: &[Vec4],
    points_per_triangle: usize,
    seed: u64,
) -> TangentAccuracy {
    compare(
        mesh,
        tangents,
        f64::NAN,
        points_per_triangle,
        seed,
        |_, param| {
            let exact = mesh.eval(param);
            (exact.tangent, exact.handedness)
        },
    )
}

/// The comparison behind [`tangent_accuracy_with`] and
/// [`tangent_accuracy_of`].
fn compare(
    mesh: &SurfaceMesh,
    tangents: &[Vec4],
    ns_per_triangle: f64,
    points_per_triangle: usize,
    seed: u64,
    exact: impl Fn(usize, Vec2) -> (Vec3, f32),
) -> TangentAccuracy {
    let mut interior = Samples::default();
    let mut boundary = Samples::default();
    for (v, &t) in tangents.iter().enumerate() {
        let set = if mesh.interior[v] {
            &mut interior
        } else {
            &mut boundary
        };
        set.push(t, mesh.exact_tangents[v], mesh.exact_handedness[v]);
    }

    let mut rng = Rng::new(seed);
    let mut interior_pts = Samples::default();
    let mut boundary_pts = Samples::default();
    for (index, (tri, corners)) in mesh.triangles.iter().zip(&mesh.corner_params).enumerate() {
        let idx = tri.map(|i| i as usize);
        let all_interior = idx.iter().all(|&i| mesh.interior[i]);
        let set = if all_interior {
            &mut interior_pts
        } else {
            &mut boundary_pts
        };
        for _ in 0..points_per_triangle {
            let l = random_barycentric(&mut rng);
            let param: Vec2 = (0..3).map(|k| corners[k] * l[k]).sum();
            let n: Vec3 = (0..3).map(|k| mesh.normals[idx[k]] * l[k]).sum();
            let t = interpolated_tangent(
                idx.map(|i| mesh.positions[i]),
                Some(idx.map(|i| mesh.uvs[i])),
                idx.map(|i| tangents[i]),
                n,
                l,
            );
            let (exact_tangent, exact_w) = exact(index, param);
            let generated = if t.is_finite() {
                let (_, frame_t, _) = orthonormal_frame(n, t.truncate(), t.w);
                frame_t.extend(if t.w < 0.0 { -1.0 } else { 1.0 })
            } else {
                t
            };
            set.push(generated, exact_tangent, exact_w);
        }
    }

    TangentAccuracy {
        interior_vertices: interior.stats(),
        boundary_vertices: boundary.stats(),
        interior_points: interior_pts.stats(),
        boundary_points: boundary_pts.stats(),
        ns_per_triangle,
    }
}

/// Run the generator until about 20 ms have passed (at most 50 runs, at least
/// one) and keep the fastest run, to damp timer noise on small meshes.
fn timed_generate(mesh: &SurfaceMesh, method: TangentMethod) -> (Vec<Vec4>, f64) {
    let budget = Duration::from_millis(20);
    let started = Instant::now();
    let mut best = f64::INFINITY;
    let mut result = Vec::new();
    for _ in 0..50 {
        let t0 = Instant::now();
        result = generate_tangents(
            method,
            &mesh.positions,
            &mesh.normals,
            &mesh.uvs,
            &mesh.triangles,
        );
        best = best.min(t0.elapsed().as_secs_f64());
        if started.elapsed() > budget {
            break;
        }
    }
    let per_triangle = best * 1e9 / mesh.triangles.len().max(1) as f64;
    (result, per_triangle)
}

/// Uniform barycentric coordinates `(l0, l1, l2)` over a triangle.
fn random_barycentric(rng: &mut Rng) -> [f32; 3] {
    let (mut a, mut b) = (rng.f32(), rng.f32());
    if a + b > 1.0 {
        (a, b) = (1.0 - a, 1.0 - b);
    }
    [1.0 - a - b, a, b]
}

/// Angle between two vectors in degrees, accurate for small angles
/// (`atan2(|a × b|, a · b)`, in f64).
fn angle_deg(a: Vec3, b: Vec3) -> f64 {
    let (a, b) = (a.as_dvec3(), b.as_dvec3());
    a.cross(b).length().atan2(a.dot(b)).to_degrees()
}

#[derive(Default)]
struct Samples {
    angles: Vec<f64>,
    count: usize,
    wrong_handedness: usize,
    nan_count: usize,
}

impl Samples {
    fn push(&mut self, generated: Vec4, exact: Vec3, exact_w: f32) {
        self.count += 1;
        if !generated.is_finite() {
            self.nan_count += 1;
            return;
        }
        self.angles.push(angle_deg(generated.truncate(), exact));
        if (generated.w < 0.0) != (exact_w < 0.0) {
            self.wrong_handedness += 1;
        }
    }

    fn stats(mut self) -> TangentErrorStats {
        let mut s = TangentErrorStats {
            count: self.count,
            wrong_handedness: self.wrong_handedness,
            nan_count: self.nan_count,
            ..Default::default()
        };
        if self.angles.is_empty() {
            return s;
        }
        self.angles.sort_by(f64::total_cmp);
        let n = self.angles.len();
        s.mean_deg = self.angles.iter().sum::<f64>() / n as f64;
        s.p99_deg = self.angles[(n * 99).div_ceil(100) - 1];
        s.max_deg = self.angles[n - 1];
        s
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::surfaces::torus;

    #[test]
    fn stats_of_known_samples() {
        let mut s = Samples::default();
        for deg in 0..100 {
            let a = (deg as f32).to_radians();
            s.push(
                Vec4::new(a.cos(), a.sin(), 0.0, 1.0),
                Vec3::X,
                if deg == 5 { -1.0 } else { 1.0 },
            );
        }
        s.push(Vec4::NAN, Vec3::X, 1.0);
        let st = s.stats();
        assert_eq!(st.count, 101);
        assert_eq!(st.nan_count, 1);
        assert_eq!(st.wrong_handedness, 1);
        assert!((st.mean_deg - 49.5).abs() < 1e-3, "{}", st.mean_deg);
        assert!((st.p99_deg - 98.0).abs() < 1e-3, "{}", st.p99_deg);
        assert!((st.max_deg - 99.0).abs() < 1e-3, "{}", st.max_deg);
    }

    /// Feed the exact vertex tangents through the interpolation path: what
    /// remains is the interpolation error alone, which is second order.
    fn interpolated_exact(nu: usize, nv: usize) -> TangentErrorStats {
        let mesh = torus(nu, nv, 1.0, 0.4);
        let mut pts = Samples::default();
        let mut rng = Rng::new(3);
        for (tri, corners) in mesh.triangles.iter().zip(&mesh.corner_params) {
            let idx = tri.map(|i| i as usize);
            let l = random_barycentric(&mut rng);
            let param: Vec2 = (0..3).map(|k| corners[k] * l[k]).sum();
            let t: Vec3 = (0..3).map(|k| mesh.exact_tangents[idx[k]] * l[k]).sum();
            let n: Vec3 = (0..3).map(|k| mesh.normals[idx[k]] * l[k]).sum();
            let (_, t, _) = orthonormal_frame(n, t, 1.0);
            let e = mesh.eval(param);
            pts.push(t.extend(1.0), e.tangent, e.handedness);
        }
        pts.stats()
    }

    #[test]
    fn exact_tangents_leave_only_interpolation_error() {
        let coarse = interpolated_exact(32, 16);
        let fine = interpolated_exact(64, 32);
        assert_eq!(fine.wrong_handedness + fine.nan_count, 0);
        // Cells of 0.1 × 0.2 rad: (0.2)²/8 rad ≈ 0.3°.
        assert!(fine.max_deg < 0.35, "{fine:?}");
        assert!(coarse.mean_deg / fine.mean_deg > 3.0, "{coarse:?} {fine:?}");
    }

    #[test]
    fn barycentrics_are_inside() {
        let mut rng = Rng::new(9);
        for _ in 0..1000 {
            let l = random_barycentric(&mut rng);
            assert!(l.iter().all(|&x| (0.0..=1.0).contains(&x)));
            assert!((l.iter().sum::<f32>() - 1.0).abs() < 1e-6);
        }
    }
}

#[cfg(test)]
mod mirror_tests {
    use super::*;
    use crate::surfaces::mirrored_uv_torus;

    /// Regression: vertices on a UV mirror line carry one side's tangent, and
    /// interpolating across them gave 12.6–14.5 % of the points in the
    /// triangles touching the line the wrong handedness.
    /// `interpolated_tangent` now uses the triangle's own frame there.
    #[test]
    fn no_wrong_handedness_at_points_next_to_a_uv_mirror_line() {
        for (nu, nv) in [(16, 8), (32, 16), (64, 32)] {
            let mesh = mirrored_uv_torus(nu, nv);
            let a = tangent_accuracy(&mesh, TangentMethod::default(), 8, 3);
            for (what, s) in [
                ("interior", &a.interior_points),
                ("mirror-line", &a.boundary_points),
            ] {
                assert!(s.count > 0, "{what}");
                assert_eq!(s.wrong_handedness, 0, "{nu}x{nv} {what} points: {s:?}");
                assert_eq!(s.nan_count, 0);
            }
        }
    }
}
