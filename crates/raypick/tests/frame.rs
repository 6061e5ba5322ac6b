//! The tangent frame at a hit, for meshes with UVs and no supplied tangents:
//! generated on first need, interpolated, moved to world space. Oracle: the
//! analytic ∂P/∂u of the torus at the hit's own surface parameter, moved to
//! world space in f64 independently of the engine.

use glam::{DMat3, Vec2, Vec3};
use raypick::normal_map::{HeightMap, NormalMapConvention};
use raypick::{Mesh, Model, Ray, RayCastSettings, Scene, TangentMethod};
use raypick_eval::rng::Rng;
use raypick_eval::surfaces::torus;

fn frame_errors(method: TangentMethod, mirrored: bool, seed: u64) -> (f64, f64, usize) {
    let surface = torus(64, 32, 1.0, 0.35);
    let mesh = Mesh::new(surface.positions.clone(), surface.triangles.clone())
        .and_then(|m| m.with_normals(surface.normals.clone()))
        .and_then(|m| m.with_uvs(surface.uvs.clone()))
        .expect("valid torus");
    let mut rng = Rng(seed);
    let mut scene = Scene::new();
    let model = scene.add_model(Model::new(mesh).with_tangent_method(method));
    let mut transform = rng.transform(3.0);
    if mirrored != (transform.matrix3.determinant() < 0.0) {
        transform.matrix3.x_axis = -transform.matrix3.x_axis;
    }
    let id = scene.add_instance(model, transform).expect("invertible");
    let linear = transform.matrix3.as_dmat3();
    let normal_matrix: DMat3 = linear.inverse().transpose();
    let det_sign = linear.determinant().signum();
    let (mut sum, mut worst, mut wrong_w, mut n) = (0.0, 0.0f64, 0, 0);
    for _ in 0..500 {
        let tri = rng.below(surface.triangles.len());
        let (mut a, mut b) = (rng.f32(), rng.f32());
        if a + b > 1.0 {
            (a, b) = (1.0 - a, 1.0 - b);
        }
        let corners = surface.triangles[tri].map(|i| surface.positions[i as usize]);
        let local = corners[0] * (1.0 - a - b) + corners[1] * a + corners[2] * b;
        let target = transform.transform_point3(local);
        let origin = target + rng.unit_vec3() * 10.0;
        let Some(hit) = scene.cast_ray(
            &Ray::new(origin, target - origin),
            &RayCastSettings::default(),
        ) else {
            continue;
        };
        assert_eq!(hit.instance, id);
        let frame = hit.frame.expect("a mesh with UVs has a frame");
        let p = surface.corner_params[hit.triangle as usize];
        let param: Vec2 = p[0] * (1.0 - hit.u - hit.v) + p[1] * hit.u + p[2] * hit.v;
        let exact = surface.eval(param);
        let n_world = (normal_matrix * exact.normal.as_dvec3()).normalize();
        let t_world = linear * exact.tangent.as_dvec3();
        let t_world = (t_world - n_world * n_world.dot(t_world)).normalize();
        let angle = frame
            .tangent
            .as_dvec3()
            .dot(t_world)
            .clamp(-1.0, 1.0)
            .acos()
            .to_degrees();
        sum += angle;
        worst = worst.max(angle);
        wrong_w += (frame.handedness != (exact.handedness as f64 * det_sign) as f32) as usize;
        n += 1;
        let f = frame;
        for v in [f.normal, f.tangent, f.bitangent] {
            assert!((v.length() - 1.0).abs() < 1e-5, "{v}");
        }
        assert!(f.normal.dot(f.tangent).abs() < 1e-5 && f.bitangent.dot(f.tangent).abs() < 1e-5);
        let b = f.handedness * f.normal.cross(f.tangent);
        assert!((b - f.bitangent).length() < 1e-5);
    }
    assert!(n > 400, "{n} hits");
    (sum / n as f64, worst, wrong_w)
}

#[test]
fn generated_frames_follow_the_analytic_tangent_under_any_transform() {
    for method in [TangentMethod::MikkTSpace, TangentMethod::Lengyel] {
        for mirrored in [false, true] {
            let (mean, max, wrong_w) = frame_errors(method, mirrored, 7 + mirrored as u64);
            eprintln!(
                "{method:?} mirrored={mirrored}: mean {mean:.3}° max {max:.3}° wrong w {wrong_w}"
            );
            assert!(mean < 0.5 && max < 3.0, "{method:?}: mean {mean} max {max}");
            assert_eq!(wrong_w, 0, "{method:?} mirrored={mirrored}");
        }
    }
}

#[test]
fn a_mesh_without_uvs_has_no_frame_no_perturbed_normal_and_generation_is_refused() {
    let mesh = Mesh::new(vec![Vec3::ZERO, Vec3::X, Vec3::Y], vec![[0, 1, 2]]).unwrap();
    assert!(matches!(
        mesh.clone().with_generated_tangents(TangentMethod::Lengyel),
        Err(raypick::MeshError::MissingAttribute("uvs"))
    ));
    let mut scene = Scene::new();
    let m = scene.add_model(Model::new(mesh));
    scene.add_instance(m, glam::Affine3A::IDENTITY).unwrap();
    let hit = scene
        .cast_ray(
            &Ray::new(Vec3::new(0.2, 0.2, 1.0), -Vec3::Z),
            &RayCastSettings::default(),
        )
        .unwrap();
    assert!(hit.frame.is_none() && hit.uv.is_none());
    let map = HeightMap::new(1, 1, vec![0.0])
        .unwrap()
        .to_normal_map(1.0, NormalMapConvention::GreenUp);
    assert_eq!(hit.perturbed_normal(&map), None);
}
