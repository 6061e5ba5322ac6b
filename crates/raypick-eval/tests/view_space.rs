//! The view-space baseline against the engine and the f64 oracle, on random
//! scenes near the origin (general transforms: shear, non-uniform scale,
//! mirroring).

use glam::{Affine3A, Vec3};
use raypick::{Camera, Hit, Kernel, Model, Projection, Ray, RayCastSettings, Scene};
use raypick_eval::meshes::{icosphere, soup};
use raypick_eval::oracle::{agrees, oracle_all};
use raypick_eval::rng::Rng;
use raypick_eval::view_space::{pick_view_space, ViewSpaceFlavour};

fn random_scene(rng: &mut Rng) -> Scene {
    let mut scene = Scene::new();
    let sphere = scene.add_model(Model::new(icosphere(2, 1.0, Vec3::ZERO)));
    let junk = scene.add_model(Model::new(soup(rng, 60)));
    for _ in 0..6 {
        let model = if rng.f32() < 0.5 { sphere } else { junk };
        scene
            .add_instance(model, rng.transform(4.0))
            .expect("valid transform");
    }
    scene
}

fn random_camera(rng: &mut Rng) -> Camera {
    let eye = rng.unit_vec3() * rng.range(9.0, 14.0);
    let fov_y = rng.range(0.6, 1.2);
    Camera::look_at(
        eye,
        rng.vec3(-1.0, 1.0),
        Vec3::Y,
        Projection::Perspective { fov_y },
    )
    .expect("valid camera")
}

/// Camera rays through random pixels, and rays from the eye aimed at random
/// points inside random triangles of random instances (these mostly hit).
fn rays(rng: &mut Rng, scene: &Scene, camera: &Camera, n: usize) -> Vec<Ray> {
    let instances: Vec<_> = scene.instances().map(|(_, inst)| inst.clone()).collect();
    (0..n)
        .map(|i| {
            if i % 2 == 0 {
                camera.ray_through_pixel(rng.range(0.0, 640.0), rng.range(0.0, 480.0), 640, 480)
            } else {
                let inst = &instances[rng.below(instances.len())];
                let mesh = scene.model(inst.model).expect("model").mesh();
                let [a, b, c] = mesh.triangle_positions(rng.below(mesh.triangles().len()));
                // Barycentrics at least 0.02 from every edge: the aimed
                // triangle is hit in f64 too, not grazed.
                let (u, v) = (rng.range(0.02, 0.49), rng.range(0.02, 0.49));
                let local = a * (1.0 - u - v) + b * u + c * v;
                let target = inst.world_from_local.transform_point3(local);
                let eye = camera.eye();
                Ray::new(eye, target - eye)
            }
        })
        .collect()
}

/// `t` is ill-conditioned at grazing incidence (its rounding error grows as
/// 1 / cos θ): skip rays whose oracle hit is within 3° of the plane, where a
/// 1e-5 relative `t` agreement cannot be asked of any f32 method.
fn grazing(scene: &Scene, ray: &Ray, oracle: &[raypick_eval::oracle::OracleHit]) -> bool {
    oracle.first().is_some_and(|h| {
        let c = raypick_eval::oracle::world_corners(scene, h.instance, h.triangle);
        let n = (c[1] - c[0]).cross(c[2] - c[0]).normalize_or_zero();
        n.dot(ray.direction.as_dvec3().normalize()).abs() < 0.05
    })
}

fn key(hit: &Option<Hit>) -> Option<(raypick::InstanceId, u32, f32)> {
    hit.map(|h| (h.instance, h.triangle, h.t))
}

#[test]
fn both_flavours_agree_with_the_f64_oracle_and_the_engine_near_the_origin() {
    let mut rng = Rng(0x5eed_0005);
    let mt = RayCastSettings::default().with_kernel(Kernel::MollerTrumbore);
    let (mut same_triangle, mut hits, mut total) = (0, 0, 0);
    for _ in 0..12 {
        let scene = random_scene(&mut rng);
        let camera = random_camera(&mut rng);
        for ray in rays(&mut rng, &scene, &camera, 150) {
            let oracle = oracle_all(&scene, &ray, &RayCastSettings::default(), |_| true);
            if grazing(&scene, &ray, &oracle) {
                continue;
            }
            let engine = scene.cast_ray(&ray, &mt);
            for flavour in ViewSpaceFlavour::ALL {
                total += 1;
                let view = pick_view_space(&scene, &camera, &ray, flavour);
                if let Err(e) = agrees(key(&view), &oracle) {
                    panic!("{flavour:?} vs oracle on {ray:?}: {e}");
                }
                let (Some(v), Some(e)) = (view, engine) else {
                    continue;
                };
                hits += 1;
                if (v.instance, v.triangle) != (e.instance, e.triangle) {
                    continue;
                }
                same_triangle += 1;
                // The same triangle from two different transforms of the
                // same f32 data: agreement to f32 rounding of unit-size
                // coordinates (scenes are within 20 units of the origin).
                assert!((v.t - e.t).abs() <= 1e-5 * e.t, "{v:?} {e:?}");
                // Compared as points: u, v of a sliver (the soup has some)
                // are ill-conditioned, the point they give is not.
                assert!(v.local_point.distance(e.local_point) < 1e-4, "{v:?} {e:?}");
                assert!(v.point.distance(e.point) < 1e-4, "{v:?} {e:?}");
                assert_eq!(v.geometric_normal, e.geometric_normal);
                assert_eq!(v.front_face, e.front_face, "{v:?} {e:?}");
                assert_eq!(v.model, e.model);
                let o = oracle.first().expect("oracle hit when both hit");
                if (o.instance, o.triangle) == (v.instance, v.triangle) {
                    // Oracle's front face is the world winding, f64.
                    assert_eq!(v.front_face, o.front_face, "{v:?} {o:?}");
                }
            }
        }
    }
    // The test must exercise hits, not only misses.
    assert!(hits > total / 3, "{hits} hits of {total}");
    assert!(
        same_triangle * 100 >= hits * 95,
        "{same_triangle} of {hits}"
    );
}

#[test]
fn a_mirrored_instance_reports_the_world_winding() {
    // Oracle by hand: a triangle in the z = 0 plane wound counter-clockwise
    // seen from +z; mirrored in x it is clockwise seen from +z, so a ray
    // coming down from +z meets its back.
    let mesh =
        raypick::Mesh::new(vec![Vec3::ZERO, Vec3::X, Vec3::Y], vec![[0, 1, 2]]).expect("valid");
    let camera = Camera::look_at(
        Vec3::new(0.0, 0.0, 5.0),
        Vec3::ZERO,
        Vec3::Y,
        Projection::Perspective { fov_y: 1.0 },
    )
    .expect("camera");
    for (scale_x, front) in [(1.0, true), (-1.0, false)] {
        let mut scene = Scene::new();
        let m = scene.add_model(Model::new(mesh.clone()));
        scene
            .add_instance(m, Affine3A::from_scale(Vec3::new(scale_x, 1.0, 1.0)))
            .expect("valid");
        let ray = Ray::new(Vec3::new(0.2 * scale_x, 0.2, 5.0), Vec3::NEG_Z);
        for flavour in ViewSpaceFlavour::ALL {
            let hit = pick_view_space(&scene, &camera, &ray, flavour).expect("hit");
            assert_eq!(hit.front_face, front, "{flavour:?} scale {scale_x}");
            assert!((hit.t - 5.0).abs() < 1e-6);
            assert!((hit.u - 0.2).abs() < 1e-6 && (hit.v - 0.2).abs() < 1e-6);
            assert_eq!(
                hit.geometric_normal,
                Vec3::Z * if front { 1.0 } else { -1.0 }
            );
        }
    }
}

#[test]
fn invalid_rays_and_empty_scenes_miss() {
    let mut rng = Rng(11);
    let scene = random_scene(&mut rng);
    let camera = random_camera(&mut rng);
    let bad = [
        Ray::new(Vec3::ZERO, Vec3::ZERO),
        Ray::new(Vec3::NAN, Vec3::X),
        Ray::new(Vec3::ZERO, Vec3::new(f32::INFINITY, 0.0, 0.0)),
    ];
    for flavour in ViewSpaceFlavour::ALL {
        for ray in &bad {
            assert!(pick_view_space(&scene, &camera, ray, flavour).is_none());
        }
        let towards = Ray::new(camera.eye(), -camera.eye());
        assert!(pick_view_space(&Scene::new(), &camera, &towards, flavour).is_none());
    }
}
