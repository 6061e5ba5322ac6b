//! Tests of the tangent generators. Oracles: the analytic surfaces of
//! `surfaces` (exact `∂P/∂u` evaluated in f64), hand-built meshes with known
//! answers, and the geometric invariants (unit, ⟂ n, w = ±1).

use super::*;
use proptest::prelude::*;
use raypick_eval::surfaces::{
    collapsed_uv_strip, jittered_torus, mirrored_uv_torus, torus, torus_sheared_uv, uv_sphere,
    Surface, SurfaceMesh,
};
use raypick_eval::tangent_accuracy::{tangent_accuracy_of, TangentAccuracy};

const RESOLUTIONS: [(usize, usize); 4] = [(16, 8), (32, 16), (64, 32), (128, 64)];

fn generate(method: TangentMethod, mesh: &SurfaceMesh) -> Vec<Vec4> {
    generate_tangents(
        method,
        &mesh.positions,
        &mesh.normals,
        &mesh.uvs,
        &mesh.triangles,
    )
}

fn angle_deg(a: Vec3, b: Vec3) -> f32 {
    a.cross(b).length().atan2(a.dot(b)).to_degrees()
}

/// The invariants every method promises: finite, unit, ⟂ the (sanitised)
/// normal, w = ±1. Returns a description of the first violation.
fn check_invariants(tangents: &[Vec4], normals: &[Vec3]) -> Result<(), String> {
    if tangents.len() != normals.len() {
        return Err(format!(
            "{} tangents for {} vertices",
            tangents.len(),
            normals.len()
        ));
    }
    for (v, (t, n)) in tangents.iter().zip(normals).enumerate() {
        let xyz = t.truncate();
        if !t.is_finite() {
            return Err(format!("vertex {v}: non-finite {t}"));
        }
        if (xyz.length() - 1.0).abs() > 1e-5 {
            return Err(format!("vertex {v}: |t| = {}", xyz.length()));
        }
        if xyz.dot(*n).abs() >= 1e-4 {
            return Err(format!(
                "vertex {v}: t·n = {} (t {xyz}, n {n})",
                xyz.dot(*n)
            ));
        }
        if t.w != 1.0 && t.w != -1.0 {
            return Err(format!("vertex {v}: w = {}", t.w));
        }
    }
    Ok(())
}

fn assert_invariants(method: TangentMethod, mesh: &SurfaceMesh, tangents: &[Vec4]) {
    let normals = vertex_normals(&mesh.positions, &mesh.normals, &mesh.triangles);
    if let Err(e) = check_invariants(tangents, &normals) {
        panic!("{method:?}: {e}");
    }
}

fn mean_interior_error(method: TangentMethod, mesh: &SurfaceMesh) -> f64 {
    tangent_accuracy_of(mesh, &generate(method, mesh), 0, 0)
        .interior_vertices
        .mean_deg
}

/// Mean interior-vertex error over [`RESOLUTIONS`], printed as a row.
fn convergence(
    method: TangentMethod,
    name: &str,
    make: impl Fn(usize, usize) -> SurfaceMesh,
) -> Vec<f64> {
    let errors: Vec<f64> = RESOLUTIONS
        .iter()
        .map(|&(nu, nv)| mean_interior_error(method, &make(nu, nv)))
        .collect();
    let cells: Vec<String> = errors.iter().map(|e| format!("{e:9.4}")).collect();
    eprintln!("{name:<18} {method:<17?} mean° {}", cells.join(" "));
    errors
}

fn ratios(errors: &[f64]) -> Vec<f64> {
    errors.windows(2).map(|w| w[0] / w[1]).collect()
}

#[test]
fn lengyel_converges_on_the_torus() {
    let e = convergence(TangentMethod::Lengyel, "torus", |nu, nv| {
        torus(nu, nv, 1.0, 0.4)
    });
    for r in ratios(&e) {
        assert!(
            r >= 3.0,
            "Lengyel on the torus: error ratio {r} per halving, {e:?}"
        );
    }
}

#[test]
fn lengyel_converges_on_the_uv_sphere_away_from_poles() {
    // Measured: 1.318°, 0.477°, 0.157°, 0.049° (ratios 2.77, 3.04, 3.21):
    // the coarsest step is pre-asymptotic, the rate approaches second order.
    let e = convergence(TangentMethod::Lengyel, "uv sphere", uv_sphere);
    let r = ratios(&e);
    assert!(
        r.iter().all(|&r| r >= 2.5),
        "Lengyel on the sphere: ratios {r:?}, {e:?}"
    );
    assert!(
        r[1..].iter().all(|&r| r >= 3.0),
        "Lengyel on the sphere: ratios {r:?}, {e:?}"
    );
}

#[test]
fn edge_least_squares_converges() {
    let e = convergence(TangentMethod::EdgeLeastSquares, "torus", |nu, nv| {
        torus(nu, nv, 1.0, 0.4)
    });
    for r in ratios(&e) {
        assert!(r >= 3.0, "EdgeLeastSquares on the torus: ratio {r}, {e:?}");
    }
    let e = convergence(
        TangentMethod::EdgeLeastSquares,
        "sheared torus",
        |nu, nv| torus_sheared_uv(nu, nv, 1.0, 0.4, 0.5),
    );
    for r in ratios(&e) {
        assert!(
            r >= 3.0,
            "EdgeLeastSquares on the sheared torus: ratio {r}, {e:?}"
        );
    }
    // Irregular triangulation: first order only, but still converging.
    let e = convergence(
        TangentMethod::EdgeLeastSquares,
        "jittered torus",
        |nu, nv| jittered_torus(nu, nv, 11),
    );
    for r in ratios(&e) {
        assert!(
            r >= 1.6,
            "EdgeLeastSquares on the jittered torus: ratio {r}, {e:?}"
        );
    }
}

/// The edge-sum error is expected at 20–40° whatever the resolution. Measured
/// here (mean over interior vertices, 16×8 → 128×64): see the eprintln rows.
#[test]
fn edge_sum_bias_does_not_shrink() {
    let sphere = convergence(TangentMethod::EdgeSum, "uv sphere", uv_sphere);
    let jittered = convergence(TangentMethod::EdgeSum, "jittered torus", |nu, nv| {
        jittered_torus(nu, nv, 11)
    });
    let sheared = convergence(TangentMethod::EdgeSum, "sheared torus", |nu, nv| {
        torus_sheared_uv(nu, nv, 1.0, 0.4, 0.5)
    });
    let regular = convergence(TangentMethod::EdgeSum, "torus", |nu, nv| {
        torus(nu, nv, 1.0, 0.4)
    });
    for (name, e) in [
        ("sphere", &sphere),
        ("jittered", &jittered),
        ("sheared", &sheared),
    ] {
        let finest = e[e.len() - 1];
        assert!(
            finest > 10.0,
            "{name}: EdgeSum error at the finest level {finest}°"
        );
        assert!(finest > 0.7 * e[0], "{name}: EdgeSum error shrank: {e:?}");
    }
    // The bias is a property of the UV metric and the edge directions: on
    // the regular torus with UV cells of the same aspect everywhere it is
    // smaller but still does not vanish.
    let finest = regular[regular.len() - 1];
    assert!(
        finest > 0.5 * regular[0],
        "regular torus: EdgeSum error shrank: {regular:?}"
    );
}

#[test]
fn mikktspace_agrees_with_lengyel_on_a_smooth_torus() {
    for (nu, nv) in [(32, 16), (64, 32)] {
        let mesh = torus(nu, nv, 1.0, 0.4);
        let mikk = generate(TangentMethod::MikkTSpace, &mesh);
        let lengyel = generate(TangentMethod::Lengyel, &mesh);
        let mut worst = 0.0f32;
        for (v, (a, b)) in mikk.iter().zip(&lengyel).enumerate() {
            if mesh.interior[v] {
                worst = worst.max(angle_deg(a.truncate(), b.truncate()));
                assert_eq!(a.w, b.w, "vertex {v}");
            }
        }
        eprintln!("torus {nu}×{nv}: MikkTSpace vs Lengyel, max angle {worst:.4}°");
        assert!(worst < 2.0, "{nu}×{nv}: {worst}°");
    }
}

#[test]
fn collapsed_uv_strip_is_finite_unit_and_perpendicular_for_every_method() {
    let mesh = collapsed_uv_strip(30);
    for method in TangentMethod::ALL {
        let tangents = generate(method, &mesh);
        assert_invariants(method, &mesh, &tangents);
        if matches!(method, TangentMethod::CrossAxis | TangentMethod::EdgeSum) {
            continue; // biased even on a plane (see edge_sum_is_biased_on_a_plane)
        }
        // Where every incident triangle has valid UVs, the answer is exact.
        for (v, t) in tangents.iter().enumerate() {
            if mesh.interior[v] {
                let err = angle_deg(t.truncate(), mesh.exact_tangents[v]);
                assert!(err < 1e-3, "{method:?} vertex {v}: {err}°");
                assert_eq!(t.w, 1.0);
            }
        }
    }
}

#[test]
fn mirrored_uvs_get_the_exact_handedness_away_from_the_mirror_line() {
    let mesh = mirrored_uv_torus(32, 16);
    let on_line: Vec<bool> = mesh
        .params
        .iter()
        .map(|p| p.x == 0.0 || p.x == 0.5)
        .collect();
    // The same mesh with only the mirror lines marked non-interior, so the
    // "boundary" statistics below are exactly the mirror-line vertices and
    // the triangles touching them.
    let mut by_line = mesh.clone();
    by_line.interior = on_line.iter().map(|&l| !l).collect();
    let line_count = on_line.iter().filter(|&&l| l).count();
    for method in [
        TangentMethod::Lengyel,
        TangentMethod::MikkTSpace,
        TangentMethod::EdgeLeastSquares,
        TangentMethod::EdgeSum,
    ] {
        let tangents = generate(method, &mesh);
        assert_invariants(method, &mesh, &tangents);
        let acc = tangent_accuracy_of(&mesh, &generate(method, &mesh), 8, 5);
        let line = tangent_accuracy_of(&by_line, &generate(method, &by_line), 8, 5);
        let mixed = mesh
            .triangles
            .iter()
            .filter(|tri| {
                let w = tri.map(|i| tangents[i as usize].w);
                w[0] != w[1] || w[1] != w[2]
            })
            .count();
        eprintln!(
            "mirrored torus 32×16 {method:?}: interior vertices wrong w {}/{}, mean {:.3}° max {:.3}°; \
             mirror-line vertices {line_count}, w differs from the s ≤ ½ side at {}; \
             triangles touching the line {} ({mixed} with mixed w), their points: wrong w {}/{}, \
             mean {:.2}° p99 {:.2}° max {:.2}°",
            acc.interior_vertices.wrong_handedness,
            acc.interior_vertices.count,
            acc.interior_vertices.mean_deg,
            acc.interior_vertices.max_deg,
            line.boundary_vertices.wrong_handedness,
            line.boundary_points.count / 8,
            line.boundary_points.wrong_handedness,
            line.boundary_points.count,
            line.boundary_points.mean_deg,
            line.boundary_points.p99_deg,
            line.boundary_points.max_deg,
        );
        assert_eq!(line.boundary_vertices.count, line_count);
        assert_eq!(
            acc.interior_vertices.nan_count + acc.boundary_vertices.nan_count,
            0
        );
        assert_eq!(
            acc.interior_points.nan_count + acc.boundary_points.nan_count,
            0
        );
        if method == TangentMethod::EdgeSum {
            continue; // biased; its handedness is still right
        }
        assert_eq!(acc.interior_vertices.wrong_handedness, 0, "{method:?}");
        assert!(
            acc.interior_vertices.max_deg < 5.0,
            "{method:?}: {:?}",
            acc.interior_vertices
        );
        assert_eq!(acc.interior_points.wrong_handedness, 0, "{method:?}");
        // Mirror-line vertices take one side's frame: the tangent is along
        // ±X_s either way, never a NaN or a cancelled sum.
        for (v, _) in on_line.iter().enumerate().filter(|(_, &l)| l) {
            let along = tangents[v].truncate().dot(mesh.exact_tangents[v]).abs();
            assert!(along > 0.99, "{method:?} vertex {v}: |t·X_s| = {along}");
        }
    }
}

/// A UV sphere as some exporters write it: every cell split in two, so each
/// pole is `nu + 1` vertices with zero-area "sliver" triangles between them;
/// here the pole vertices are also pushed apart by 1e-17 (far below f32's
/// resolution at 1.0, but representable as an offset from 0).
fn sliver_sphere(nu: usize, nv: usize) -> SurfaceMesh {
    let mut mesh = SurfaceMesh::empty(Surface::Sphere);
    for j in 0..=nv {
        for i in 0..=nu {
            let param = Vec2::new(i as f32 / nu as f32, j as f32 / nv as f32);
            let e = Surface::Sphere.eval(param);
            let mut p = e.position;
            if j == 0 || j == nv {
                let phi = std::f32::consts::TAU * param.x;
                p = Vec3::new(1e-17 * phi.cos(), p.y, 1e-17 * phi.sin());
            }
            mesh.positions.push(p);
            mesh.normals.push(e.normal);
            mesh.uvs.push(e.uv);
            mesh.params.push(param);
            mesh.exact_tangents.push(e.tangent);
            mesh.exact_handedness.push(e.handedness);
            mesh.interior.push(0 < i && i < nu && 0 < j && j < nv);
        }
    }
    let id = |i: usize, j: usize| (j * (nu + 1) + i) as u32;
    for j in 0..nv {
        for i in 0..nu {
            let [a, b, c, d] = [id(i, j), id(i + 1, j), id(i + 1, j + 1), id(i, j + 1)];
            let q = |v: u32| mesh.params[v as usize];
            let (qa, qb, qc, qd) = (q(a), q(b), q(c), q(d));
            mesh.triangles.push([a, b, c]);
            mesh.corner_params.push([qa, qb, qc]);
            mesh.triangles.push([a, c, d]);
            mesh.corner_params.push([qa, qc, qd]);
        }
    }
    mesh
}

#[test]
fn pole_slivers_and_duplicated_seams_give_no_nan() {
    for (nu, nv) in [(8, 4), (64, 32)] {
        let mesh = sliver_sphere(nu, nv);
        assert!(
            mesh.positions[0] != mesh.positions[1],
            "pole vertices must differ"
        );
        for method in TangentMethod::ALL {
            let tangents = generate(method, &mesh);
            assert_invariants(method, &mesh, &tangents);
            if method == TangentMethod::CrossAxis {
                continue;
            }
            let acc = tangent_accuracy_of(&mesh, &generate(method, &mesh), 4, 1);
            eprintln!(
                "sliver sphere {nu}×{nv} {method:?}: interior mean {:.3}° max {:.3}°, poles/seam mean {:.2}° max {:.2}°",
                acc.interior_vertices.mean_deg,
                acc.interior_vertices.max_deg,
                acc.boundary_vertices.mean_deg,
                acc.boundary_vertices.max_deg
            );
            assert_eq!(
                acc.interior_points.nan_count + acc.boundary_points.nan_count,
                0
            );
            if method != TangentMethod::EdgeSum {
                // The slivers must not spoil the rings next to the poles.
                assert!(
                    acc.interior_vertices.max_deg < 10.0,
                    "{method:?}: {:?}",
                    acc.interior_vertices
                );
            }
        }
    }
}

#[test]
fn cross_axis_at_plus_and_minus_x() {
    for n in [
        Vec3::X,
        -Vec3::X,
        Vec3::new(1.0, 1e-4, 0.0).normalize(),
        Vec3::Y,
        Vec3::Z,
        -Vec3::Z,
    ] {
        let t = cross_axis(n);
        assert!(t.is_finite(), "{n}");
        let (s, b) = (t.truncate(), n.cross(t.truncate()) * t.w);
        assert!((s.length() - 1.0).abs() < 1e-6, "{n}");
        assert!(
            s.dot(n).abs() < 1e-6 && b.dot(n).abs() < 1e-6 && s.dot(b).abs() < 1e-6,
            "{n}"
        );
        assert_eq!(t.w, 1.0);
    }
    // The seed's formula away from ±x̂: s = x̂ × n.
    let t = cross_axis(Vec3::Z);
    assert!((t.truncate() - Vec3::X.cross(Vec3::Z)).length() < 1e-7);
    // Through the public entry point, normals at ±x̂ on a real triangle.
    let positions = [Vec3::ZERO, Vec3::Y, Vec3::Z];
    let normals = [Vec3::X, -Vec3::X, Vec3::X];
    let uvs = [Vec2::ZERO, Vec2::X, Vec2::Y];
    let out = generate_tangents(
        TangentMethod::CrossAxis,
        &positions,
        &normals,
        &uvs,
        &[[0, 1, 2]],
    );
    check_invariants(&out, &normals).unwrap();
}

/// Two triangles of the unit square in the z = 0 plane, `uv = (x, y)`, plus
/// whatever the test adds.
fn square() -> (Vec<Vec3>, Vec<Vec3>, Vec<Vec2>, Vec<[u32; 3]>) {
    let positions = vec![Vec3::ZERO, Vec3::X, Vec3::new(1.0, 1.0, 0.0), Vec3::Y];
    let uvs = positions.iter().map(|p| p.truncate()).collect();
    (positions, vec![Vec3::Z; 4], uvs, vec![[0, 1, 2], [0, 2, 3]])
}

#[test]
fn lengyel_skips_zero_uv_area_and_zero_length_edges() {
    let (mut positions, mut normals, mut uvs, mut triangles) = square();
    let reference = generate_tangents(
        TangentMethod::Lengyel,
        &positions,
        &normals,
        &uvs,
        &triangles,
    );
    // A triangle off vertex 2 whose UVs are collinear (zero determinant),
    // one with a zero-length edge, and one with a repeated vertex: none may
    // change anything.
    positions.extend([Vec3::new(2.0, 1.0, 0.0), Vec3::new(2.0, 2.0, 0.0)]);
    normals.extend([Vec3::Z; 2]);
    uvs.extend([Vec2::new(2.0, 2.0), Vec2::new(3.0, 3.0)]);
    triangles.push([2, 4, 5]); // uv (1,1), (2,2), (3,3): collinear
    triangles.push([2, 2, 4]); // zero-length edge
    triangles.push([1, 2, 1]); // repeated vertex
    let out = generate_tangents(
        TangentMethod::Lengyel,
        &positions,
        &normals,
        &uvs,
        &triangles,
    );
    for v in 0..4 {
        assert_eq!(out[v], reference[v], "vertex {v}");
        assert!((out[v] - Vec4::new(1.0, 0.0, 0.0, 1.0)).length() < 1e-6);
    }
    // Vertices 4 and 5 touch only the collinear triangle: no contribution,
    // so an orthonormal fallback, never NaN.
    for v in [4, 5] {
        assert!(out[v].is_finite());
        assert!(out[v].truncate().dot(Vec3::Z).abs() < 1e-6);
        assert!((out[v].truncate().length() - 1.0).abs() < 1e-6);
    }
    check_invariants(&out, &normals).unwrap();
}

#[test]
fn unreferenced_vertex_gets_an_orthonormal_fallback() {
    let (mut positions, mut normals, mut uvs, triangles) = square();
    positions.push(Vec3::splat(5.0));
    normals.push(Vec3::new(0.0, -1.0, 0.0));
    uvs.push(Vec2::splat(f32::NAN));
    for method in TangentMethod::ALL {
        let out = generate_tangents(method, &positions, &normals, &uvs, &triangles);
        check_invariants(&out, &normals).unwrap_or_else(|e| panic!("{method:?}: {e}"));
    }
}

#[test]
fn cancelling_sums_fall_back_instead_of_normalising_noise() {
    // Vertex 0 is shared by a triangle with s = +x̂ and a folded-over one
    // with s = −x̂, both with positive UV determinant: Σs = 0 exactly.
    let positions = [Vec3::ZERO, Vec3::X, Vec3::Y, -Vec3::X];
    let normals = [Vec3::Z; 4];
    let uvs = [Vec2::ZERO, Vec2::X, Vec2::Y, Vec2::X];
    let triangles = [[0, 1, 2], [0, 3, 2]];
    let out = generate_tangents(
        TangentMethod::Lengyel,
        &positions,
        &normals,
        &uvs,
        &triangles,
    );
    check_invariants(&out, &normals).unwrap();
    let (fallback_t, _) = Vec3::Z.any_orthonormal_pair();
    assert_eq!(out[0].truncate(), fallback_t);
    assert!((out[1].truncate() - Vec3::X).length() < 1e-6);
    assert!((out[3].truncate() + Vec3::X).length() < 1e-6);
}

#[test]
fn non_finite_and_zero_normals_use_the_face_normal() {
    let (positions, _, uvs, triangles) = square();
    let normals = vec![
        Vec3::NAN,
        Vec3::ZERO,
        Vec3::new(0.0, 0.0, 1e-30),
        Vec3::INFINITY,
    ];
    let sanitized = vertex_normals(&positions, &normals, &triangles);
    for n in &sanitized {
        assert!((*n - Vec3::Z).length() < 1e-6, "{n}");
    }
    for method in TangentMethod::ALL {
        let out = generate_tangents(method, &positions, &normals, &uvs, &triangles);
        check_invariants(&out, &sanitized).unwrap_or_else(|e| panic!("{method:?}: {e}"));
        if !matches!(method, TangentMethod::CrossAxis | TangentMethod::EdgeSum) {
            for t in &out {
                assert!((t.truncate() - Vec3::X).length() < 1e-5, "{method:?}: {t}");
                assert_eq!(t.w, 1.0);
            }
        }
    }
}

#[test]
fn handedness_follows_mirrored_uvs_on_a_quad() {
    // u mirrored: uv = (1 − x, y) ⇒ ∂P/∂u = −x̂, bitangent +ŷ ⇒ w = −1.
    let (positions, normals, uvs, triangles) = square();
    let mirrored: Vec<Vec2> = uvs.iter().map(|uv| Vec2::new(1.0 - uv.x, uv.y)).collect();
    for method in [
        TangentMethod::Lengyel,
        TangentMethod::EdgeSum,
        TangentMethod::EdgeLeastSquares,
        TangentMethod::MikkTSpace,
    ] {
        for (uvs, tangent, w) in [(&uvs, Vec3::X, 1.0), (&mirrored, -Vec3::X, -1.0)] {
            let out = generate_tangents(method, &positions, &normals, uvs, &triangles);
            for t in &out {
                assert_eq!(t.w, w, "{method:?}");
                // glTF: bitangent = w·cross(n, t) points along +∂P/∂v = +ŷ.
                let b = Vec3::Z.cross(t.truncate()) * t.w;
                assert!(b.dot(Vec3::Y) > 0.9, "{method:?}: {b}");
                if method != TangentMethod::EdgeSum {
                    assert!((t.truncate() - tangent).length() < 1e-5, "{method:?}: {t}");
                }
            }
        }
    }
}

/// The seed's approximate method is biased even on a flat square with
/// `uv = (x, y)`: in triangle (0,0)-(1,0)-(1,1) the edges give
/// `x̂·1 + ŷ·0 + (x̂ + ŷ)/√2·1`, 22.5° from `x̂`. It weights `∇s` by the
/// edge structure tensor, which is isotropic only for symmetric fans.
#[test]
fn edge_sum_is_biased_on_a_plane() {
    let (positions, normals, uvs, _) = square();
    let out = generate_tangents(
        TangentMethod::EdgeSum,
        &positions,
        &normals,
        &uvs,
        &[[0, 1, 2]],
    );
    for t in &out[..3] {
        assert!(
            (angle_deg(t.truncate(), Vec3::X) - 22.5).abs() < 1e-3,
            "{t}"
        );
    }
}

#[test]
fn orthonormal_frame_is_total() {
    let cases = [
        (Vec3::Z, Vec3::X, 1.0),
        (Vec3::new(0.0, 0.0, 3.0), Vec3::new(2.0, 0.0, 1.0), -1.0),
        (Vec3::Z, Vec3::Z, 1.0),
        (Vec3::Z, Vec3::ZERO, f32::NAN),
        (Vec3::NAN, Vec3::X, 1.0),
        (Vec3::ZERO, Vec3::ZERO, -0.0),
        (Vec3::Y, Vec3::splat(f32::INFINITY), 1.0),
        (Vec3::splat(1e30), Vec3::new(3e38, -3e38, 0.0), -2.0),
        (Vec3::splat(1e-30), Vec3::new(1e-35, 0.0, 0.0), 1.0),
    ];
    for (normal, tangent, w) in cases {
        let (n, t, b) = orthonormal_frame(normal, tangent, w);
        for v in [n, t, b] {
            assert!(
                v.is_finite() && (v.length() - 1.0).abs() < 1e-5,
                "{normal} {tangent}: {v}"
            );
        }
        assert!(n.dot(t).abs() < 1e-6 && n.dot(b).abs() < 1e-6 && t.dot(b).abs() < 1e-6);
        let expected_w = if w < 0.0 { -1.0 } else { 1.0 };
        assert!(
            (n.cross(t).dot(b) - expected_w).abs() < 1e-5,
            "{normal} {tangent} {w}"
        );
    }
    let (n, t, b) = orthonormal_frame(Vec3::new(0.0, 0.0, 2.0), Vec3::new(1.0, 0.0, 5.0), -1.0);
    assert_eq!((n, t, b), (Vec3::Z, Vec3::X, -Vec3::Y));
}

#[test]
fn tangent_from_frame_has_the_frame_as_rows() {
    let q = glam::Quat::from_euler(glam::EulerRot::XYZ, 0.3, -1.1, 2.0);
    let (t, b, n) = (q * Vec3::X, q * Vec3::Y, q * Vec3::Z);
    let m = tangent_from_frame(t, b, n);
    assert!((m * t - Vec3::X).length() < 1e-6);
    assert!((m * b - Vec3::Y).length() < 1e-6);
    assert!((m * n - Vec3::Z).length() < 1e-6);
    let l = Vec3::new(0.3, -0.2, 0.9);
    assert!((m * l - Vec3::new(l.dot(t), l.dot(b), l.dot(n))).length() < 1e-6);
    assert!((m.transpose() * (m * l) - l).length() < 1e-6);
    // Mirrored frame: still the rows, its transpose still inverts it.
    let m = tangent_from_frame(t, -b, n);
    assert!((m.transpose() * (m * l) - l).length() < 1e-6);
    assert!(m.determinant() < 0.0);
}

/// Prints the method × mesh × resolution table (visible with --nocapture)
/// and checks the invariants on every mesh. Timings are only meaningful in a
/// release build: `cargo test --release --lib accuracy_table -- --nocapture`.
#[test]
fn accuracy_table() {
    type Make = fn(usize, usize) -> SurfaceMesh;
    let meshes: [(&str, Make); 6] = [
        ("uv sphere", uv_sphere),
        ("torus", |nu, nv| torus(nu, nv, 1.0, 0.4)),
        ("jittered torus", |nu, nv| jittered_torus(nu, nv, 11)),
        ("sheared torus", |nu, nv| {
            torus_sheared_uv(nu, nv, 1.0, 0.4, 0.5)
        }),
        ("mirrored torus", mirrored_uv_torus),
        ("collapsed strip", |nu, _| collapsed_uv_strip(nu)),
    ];
    eprintln!(
        "{:<16} {:<17} {:>7} | {:>8} {:>8} {:>8} {:>4} {:>4} | {:>8} {:>8} | {:>8} {:>8} {:>4} | {:>8}",
        "mesh", "method", "res", "mean°", "p99°", "max°", "NaN", "-w", "bnd mean", "bnd max", "pts mean", "pts max",
        "pt-w", "ns/tri"
    );
    for (name, make) in meshes {
        for &(nu, nv) in &RESOLUTIONS {
            let mesh = make(nu, nv);
            for method in TangentMethod::ALL {
                let a: TangentAccuracy =
                    tangent_accuracy_of(&mesh, &generate(method, &mesh), 4, 17);
                let (iv, bv, ip) = (a.interior_vertices, a.boundary_vertices, a.interior_points);
                eprintln!(
                    "{name:<16} {method:<17?} {:>7} | {:8.4} {:8.4} {:8.4} {:>4} {:>4} | {:8.3} {:8.3} | {:8.4} {:8.4} {:>4} | {:8.1}",
                    format!("{nu}×{nv}"),
                    iv.mean_deg,
                    iv.p99_deg,
                    iv.max_deg,
                    iv.nan_count + bv.nan_count,
                    iv.wrong_handedness,
                    bv.mean_deg,
                    bv.max_deg,
                    ip.mean_deg,
                    ip.max_deg,
                    ip.wrong_handedness,
                    a.ns_per_triangle
                );
                assert_eq!(iv.nan_count + bv.nan_count, 0, "{name} {method:?}");
                assert_eq!(a.interior_points.nan_count + a.boundary_points.nan_count, 0);
            }
        }
    }
}

// ---------------------------------------------------------------------------
// Property test: arbitrary small meshes, including degenerate geometry and UVs.

fn coordinate() -> impl Strategy<Value = f32> {
    prop_oneof![
        6 => -1.0f32..1.0,
        1 => Just(0.0f32),
        1 => Just(1.0f32),
        1 => Just(1e-17f32),
        1 => Just(-3e4f32),
    ]
}

fn uv_coordinate() -> impl Strategy<Value = f32> {
    prop_oneof![
        6 => 0.0f32..1.0,
        2 => Just(0.0f32),
        2 => Just(0.5f32),
        1 => Just(1.0 + f32::EPSILON),
        1 => Just(f32::NAN),
    ]
}

fn normal() -> impl Strategy<Value = Vec3> {
    prop_oneof![
        8 => (-1.0f32..1.0, -1.0f32..1.0, -1.0f32..1.0).prop_map(|(x, y, z)| Vec3::new(x, y, z)),
        1 => Just(Vec3::ZERO),
        1 => Just(Vec3::NAN),
        1 => Just(Vec3::X),
        1 => Just(Vec3::new(1e-30, 0.0, 0.0)),
    ]
}

type RandomMesh = (Vec<Vec3>, Vec<Vec3>, Vec<Vec2>, Vec<[u32; 3]>);

fn random_mesh() -> impl Strategy<Value = RandomMesh> {
    (3usize..10).prop_flat_map(|n| {
        let index = 0..n as u32;
        (
            prop::collection::vec((coordinate(), coordinate(), coordinate()), n)
                .prop_map(|v| v.into_iter().map(|(x, y, z)| Vec3::new(x, y, z)).collect()),
            prop::collection::vec(normal(), n),
            prop::collection::vec((uv_coordinate(), uv_coordinate()), n)
                .prop_map(|v| v.into_iter().map(|(x, y)| Vec2::new(x, y)).collect()),
            prop::collection::vec([index.clone(), index.clone(), index], 1..16),
        )
    })
}

proptest! {
    #[test]
    fn every_method_gives_unit_finite_perpendicular_tangents(mesh in random_mesh()) {
        let (positions, normals, uvs, triangles) = mesh;
        let sanitized = vertex_normals(&positions, &normals, &triangles);
        for method in TangentMethod::ALL {
            let out = generate_tangents(method, &positions, &normals, &uvs, &triangles);
            if let Err(e) = check_invariants(&out, &sanitized) {
                return Err(TestCaseError::fail(format!("{method:?}: {e}")));
            }
        }
    }
}

#[test]
fn gram_schmidt_is_orthonormal_on_both_paths_against_f64() {
    // Oracle: the projection in f64. Tangents from 89.99° to 0.06° off the
    // normal, lengths 1e-20..1e20: the one-projection path (more than 1/√2
    // kept) and the normalise-and-project-twice path must both leave
    // `|n·t|` at rounding level and agree with f64 in direction.
    let mut rng = raypick_eval::rng::Rng::new(23);
    let mut dir = || {
        let v = Vec3::new(rng.f32(), rng.f32(), rng.f32()) * 2.0 - 1.0;
        v.normalize_or(Vec3::X)
    };
    let (mut one, mut twice) = (0, 0);
    for case in 0..20_000 {
        let n = dir();
        let off = dir()
            .reject_from(n)
            .normalize_or(n.any_orthonormal_pair().0);
        let angle: f32 = [1.5, 1.2, 0.785, 0.7, 0.3, 1e-2, 2e-3][case % 7];
        let scale = [1e-20f32, 1e-3, 1.0, 7.0, 1e20][case % 5];
        let tangent = (off * angle.sin() + n * angle.cos()) * scale;
        let Some(t) = gram_schmidt(n.into(), tangent.into()).map(Vec3::from) else {
            panic!("case {case}: {n} {tangent}");
        };
        let (nd, td) = (n.as_dvec3(), tangent.as_dvec3());
        let expected = (td - nd * nd.dot(td)).normalize();
        let l2 = tangent.length_squared();
        if (1e-30..=1e30).contains(&l2)
            && (tangent - n * n.dot(tangent)).length_squared() > 0.5 * l2
        {
            one += 1;
        } else {
            twice += 1;
        }
        assert!(
            (t.length() - 1.0).abs() < 1e-6,
            "case {case}: |t| = {}",
            t.length()
        );
        assert!(n.dot(t).abs() < 1e-6, "case {case}: n·t = {}", n.dot(t));
        assert!(
            t.as_dvec3().angle_between(expected) < 1e-3,
            "case {case}: {t} against {expected}"
        );
    }
    assert!(one > 3_000 && twice > 3_000, "{one} {twice}");
}
