//! Mirrored, non-uniformly scaled and sheared instances: the surface record
//! against f64 world geometry (the world triangle from the f64 image of the
//! model-space corners, `common::world_corners`), not against the engine's
//! own normal matrix.
//!
//! - `geometric_normal` is unit, perpendicular to the f64 world triangle, and
//!   points along its world winding normal `cross(w1 − w0, w2 − w0)`;
//! - `front_face == (dot(direction, world winding normal) < 0)`;
//! - `Backfaces::Cull` returns exactly the oracle's closest front-facing hit
//!   (the oracle's `front_face` is the f64 world winding);
//! - the shading frame (a UV sphere with analytic normals and tangents) is
//!   orthonormal, its normal is the f64 inverse transpose of the interpolated
//!   normal, its tangent the f64 image of the interpolated tangent made
//!   orthogonal, its handedness the mesh's `w` times the sign of the
//!   determinant, and its bitangent points along the image of the model-space
//!   bitangent (what a mirror must preserve: the flip of `handedness` is what
//!   keeps `handedness · cross(n, t)` pointing along `∂P/∂t`).

use glam::{Affine3A, DMat3, DVec3, Mat3, Vec3};
use raypick::{Backfaces, Hit, Mesh, Model, Ray, RayCastSettings, Scene, Scoped};
use raypick_eval::meshes::{icosphere, uv_sphere};
use raypick_eval::oracle::{world_corners, WorldTriangles};
use raypick_eval::rng::Rng;

/// The explicit hard cases, then random general transforms (`Rng::transform`:
/// 30 % mirrored, 50 % sheared).
fn transforms(rng: &mut Rng, n: usize) -> Vec<Affine3A> {
    let shear = Mat3::from_cols_array(&[1.0, 0.0, 0.0, 0.8, 1.0, 0.0, -0.5, 0.3, 1.0]);
    let mut v = vec![
        Affine3A::from_scale(Vec3::new(-1.0, 1.0, 1.0)),
        Affine3A::from_scale(Vec3::new(5.0, 0.2, 1.0)),
        Affine3A::from_scale(Vec3::new(-3.0, 0.25, -0.5)) * Affine3A::from_mat3(shear),
        Affine3A::from_mat3_translation(shear, Vec3::new(2.0, -1.0, 3.0)),
        Affine3A::from_scale(Vec3::new(-1.0, -1.0, -1.0)),
    ];
    v.extend((0..n).map(|_| rng.transform(2.0)));
    v
}

/// `κ = ‖M‖_F · ‖M⁻¹‖_F` in f64: an upper bound of the condition number,
/// which bounds how far the engine's f32 inverse (and so its normal matrix)
/// may turn a normal: ≤ a few ε·κ.
fn condition(m: &Affine3A) -> f64 {
    let m = m.matrix3.as_dmat3();
    let f = |m: DMat3| m.to_cols_array().iter().map(|x| x * x).sum::<f64>().sqrt();
    f(m) * f(m.inverse())
}

/// A ray aimed at a random point of a random triangle from a random side.
fn aimed_ray(rng: &mut Rng, scene: &Scene) -> Ray {
    let (_, inst) = scene.instances().next().expect("instance");
    let mesh = scene.model(inst.model).expect("model").mesh();
    let c = mesh.triangle_positions(rng.below(mesh.triangles().len()));
    let (a, b) = (rng.range(0.02, 0.98), rng.range(0.02, 0.98));
    let (a, b) = if a + b > 1.0 {
        (1.0 - a, 1.0 - b)
    } else {
        (a, b)
    };
    let target = inst
        .world_from_local
        .transform_point3(c[0] + (c[1] - c[0]) * a + (c[2] - c[0]) * b);
    let origin = target + rng.unit_vec3() * rng.range(0.5, 6.0);
    Ray::new(origin, (target - origin) * rng.range(0.2, 4.0))
}

fn single(mesh: &Mesh, xf: Affine3A) -> Scene {
    let mut scene = Scene::new();
    let m = scene.add_model(Model::new(mesh.clone()));
    scene.add_instance(m, xf).expect("invertible");
    scene
}

/// The geometric checks of one hit; returns `false` when the ray is too
/// close to grazing (|cos θ| < 1e-5) for the sign of the f64 winding test to
/// be the f32 one (counted, not checked).
fn check_geometry(scene: &Scene, ray: &Ray, hit: &Hit, kappa: f64) -> bool {
    let w = world_corners(scene, hit.instance, hit.triangle);
    let winding = (w[1] - w[0]).cross(w[2] - w[0]).normalize();
    let n = hit.geometric_normal.as_dvec3();
    // Unit: normalised in f64 and rounded to f32 once (≤ 1 ulp per component).
    assert!((n.length() - 1.0).abs() < 1e-6, "|n| = {}", n.length());
    // Perpendicular: the f32 inverse has relative error of a few ε·κ, which
    // turns the normal by as much; 64 ε·κ leaves margin.
    let tol = 64.0 * f32::EPSILON as f64 * kappa;
    for (a, b) in [(0, 1), (1, 2), (2, 0)] {
        let e = (w[b] - w[a]).normalize();
        assert!(
            n.dot(e).abs() <= tol,
            "n·edge = {:e} > {tol:e}: {hit:?}",
            n.dot(e)
        );
    }
    assert!(
        n.dot(winding) > 1.0 - tol,
        "normal not along the world winding: {hit:?}"
    );
    let cos = ray.direction.as_dvec3().normalize().dot(winding);
    if cos.abs() < 1e-5 {
        return false;
    }
    assert_eq!(
        hit.front_face,
        cos < 0.0,
        "front_face vs world winding, cos {cos}: {hit:?}"
    );
    true
}

#[test]
fn normals_front_faces_and_culling_follow_the_world_winding() {
    let mut rng = Rng(31);
    let meshes = [
        icosphere(2, 1.0, Vec3::new(0.2, -0.1, 0.3)),
        uv_sphere(24, 12, 1.0, Vec3::ZERO),
        raypick_eval::meshes::soup(&mut rng, 60),
    ];
    let (mut checked, mut grazing, mut culled, mut mirrored) = (0, 0, 0, 0);
    for xf in transforms(&mut rng, 40) {
        let kappa = condition(&xf);
        mirrored += (xf.matrix3.determinant() < 0.0) as usize;
        for mesh in &meshes {
            let scene = single(mesh, xf);
            let oracle = WorldTriangles::new(&scene);
            for _ in 0..60 {
                let ray = aimed_ray(&mut rng, &scene);
                let include = RayCastSettings::default();
                let cull = include.with_backfaces(Backfaces::Cull);
                let hit = scene.cast_ray(&ray, &include);
                oracle
                    .check_closest(&ray, hit.as_ref(), &oracle.all(&ray, &include, |_| true))
                    .unwrap_or_else(|e| panic!("{xf:?} {ray:?}: {e}"));
                if let Some(h) = &hit {
                    if check_geometry(&scene, &ray, h, kappa) {
                        checked += 1;
                    } else {
                        grazing += 1;
                    }
                }
                let culled_hit = scene.cast_ray(&ray, &cull);
                let expected = oracle.all(&ray, &cull, |_| true);
                oracle
                    .check_closest(&ray, culled_hit.as_ref(), &expected)
                    .unwrap_or_else(|e| panic!("Cull: {xf:?} {ray:?}: {e}"));
                if let Some(c) = &culled_hit {
                    assert!(c.front_face, "Cull returned a back face: {c:?}");
                }
                if hit.is_some_and(|h| !h.front_face) {
                    culled += 1;
                    // The back face was skipped: a farther front face or none.
                    assert!(
                        culled_hit.is_none_or(|c| c.t >= hit.unwrap().t),
                        "{culled_hit:?}"
                    );
                }
                for h in scene.cast_ray_all(&ray, &cull) {
                    assert!(h.front_face, "Cull all-hits returned a back face: {h:?}");
                }
            }
        }
    }
    eprintln!("{checked} hits checked ({grazing} near-grazing skipped), {culled} back faces culled, {mirrored} mirrored transforms");
    assert!(
        checked > 5000 && culled > 1000 && mirrored > 5,
        "{checked} {culled} {mirrored}"
    );
}

#[test]
fn closed_mirrored_sphere_reads_as_back_faces_from_outside() {
    // Oracle by hand: a mirror flips winding, so the outside of a mirrored
    // closed mesh is its back side; Cull then sees the far side from within.
    let mesh = icosphere(3, 1.0, Vec3::ZERO);
    let ray = Ray::new(Vec3::new(0.01, 0.02, 5.0), -Vec3::Z);
    for (xf, outside_front) in [
        (Affine3A::from_scale(Vec3::new(1.0, 2.0, 0.5)), true),
        (Affine3A::from_scale(Vec3::new(-1.0, 2.0, 0.5)), false),
    ] {
        let scene = single(&mesh, xf);
        let near = scene
            .cast_ray(&ray, &RayCastSettings::default())
            .expect("hit");
        assert!((near.t - 4.5).abs() < 1e-3, "{}", near.t);
        assert_eq!(near.front_face, outside_front);
        let cull = RayCastSettings::default().with_backfaces(Backfaces::Cull);
        let c = scene.cast_ray(&ray, &cull).expect("one side faces the ray");
        let expected_t = if outside_front { 4.5 } else { 5.5 };
        assert!((c.t - expected_t).abs() < 1e-3, "{xf:?}: {}", c.t);
        assert!(c.front_face);
    }
}

#[test]
fn shading_frame_is_orthonormal_and_its_handedness_follows_the_determinant() {
    let mut rng = Rng(77);
    let mesh = uv_sphere(32, 16, 1.0, Vec3::ZERO);
    let (normals, tangents) = (mesh.normals().unwrap(), mesh.tangents().unwrap());
    let (mut checked, mut flipped) = (0, 0);
    let mut least_bitangent_agreement = f64::INFINITY;
    for xf in transforms(&mut rng, 40) {
        let kappa = condition(&xf);
        let det = xf.matrix3.determinant();
        let scene = single(&mesh, xf);
        let m = xf.matrix3.as_dmat3();
        let normal_matrix = m.inverse().transpose();
        for _ in 0..80 {
            let ray = aimed_ray(&mut rng, &scene);
            let Some(h) = scene.cast_ray(&ray, &RayCastSettings::default()) else {
                continue;
            };
            let f = h.frame.expect("the mesh has normals and tangents");
            let (n, t, b) = (
                f.normal.as_dvec3(),
                f.tangent.as_dvec3(),
                f.bitangent.as_dvec3(),
            );
            // Orthonormal: normalised and orthogonalised in f32: a few ulps.
            for v in [n, t, b] {
                assert!((v.length() - 1.0).abs() < 1e-5, "{f:?}");
            }
            assert!(
                n.dot(t).abs() < 1e-5 && n.dot(b).abs() < 1e-5 && t.dot(b).abs() < 1e-5,
                "{f:?}"
            );
            assert!(
                (b - n.cross(t) * f.handedness as f64).length() < 1e-5,
                "{f:?}"
            );
            // The f64 oracle of the same interpolation.
            let tri = mesh.triangles()[h.triangle as usize].map(|i| i as usize);
            let wts = [1.0 - h.u as f64 - h.v as f64, h.u as f64, h.v as f64];
            let mix = |a: [DVec3; 3]| a[0] * wts[0] + a[1] * wts[1] + a[2] * wts[2];
            let n_local = mix(tri.map(|i| normals[i].as_dvec3()));
            let t_local = mix(tri.map(|i| tangents[i].truncate().as_dvec3()));
            let w_local = tangents[tri[0]].w as f64; // the same w on every vertex of the sphere
            let n_world = (normal_matrix * n_local).normalize();
            let t_world = m * t_local;
            let t_world = (t_world - n_world * n_world.dot(t_world)).normalize();
            // f32 interpolation and transforms: ≲ κ·few ε, 1e-4 is generous.
            let tol = 1e-4 * kappa.max(1.0);
            assert!(n.dot(n_world) > 1.0 - tol, "normal {n} vs f64 {n_world}");
            assert!(t.dot(t_world) > 1.0 - tol, "tangent {t} vs f64 {t_world}");
            let expected_h = w_local * det.signum() as f64;
            assert_eq!(f.handedness as f64, expected_h, "handedness, det {det}");
            flipped += (det < 0.0) as usize;
            // The world bitangent points along the image of the model-space
            // bitangent w·cross(n, t) (∂P/∂t on this sphere).
            let b_image = (m * (n_local.cross(t_local) * w_local)).normalize();
            let agreement = b.dot(b_image);
            least_bitangent_agreement = least_bitangent_agreement.min(agreement);
            assert!(
                agreement > 0.0,
                "bitangent {b} opposes the image {b_image} of the model bitangent, det {det}"
            );
            checked += 1;
        }
    }
    eprintln!("{checked} frames checked, {flipped} on mirrored instances; least cos(bitangent, image) {least_bitangent_agreement:.3}");
    assert!(checked > 1000 && flipped > 200, "{checked} {flipped}");
}
