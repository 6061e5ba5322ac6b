//! Snapping against brute force in f64: every vertex and every edge of
//! every instance, clipped at the near plane in view space and projected
//! by the camera's formulas, the nearest within the radius (ties by
//! instance, then vertex indices), and for visible snapping an explicit
//! occlusion ray from the camera to the feature's point. Random scenes,
//! perspective, orthographic and matrix cameras, cameras inside the
//! scene.

#[path = "support/projections.rs"]
mod projections;
mod select_support;

use glam::{DVec2, DVec3, Vec3};
use proptest::prelude::*;
use raypick::select::{Feature, Occlusion, Snap, SnapSettings};
use raypick::{InstanceId, Projection, Ray, RayCastSettings, Scene};
use raypick_eval::rng::Rng;
use select_support::{random_camera, random_scene, Image};

const W: u32 = 64;
const H: u32 = 48;
const NEAR: f64 = 0.05;

struct Want {
    instance: InstanceId,
    feature: Feature,
    point: DVec3,
    distance: f64,
}

/// Whether the camera sees `p`: nothing on the segment from the camera to
/// it, short of it by 1e-4 of its distance, beyond the near plane.
fn seen(scene: &Scene, image: &Image, p: DVec3) -> bool {
    let pose = image.camera.world_from_view();
    let forward = -pose.matrix3.z_axis;
    let (origin, dir) = match image.camera.projection() {
        Projection::Orthographic { .. } => {
            let depth = forward.dot(p - pose.translation);
            (p - forward * depth, forward)
        }
        _ => (pose.translation, (p - pose.translation).normalize()),
    };
    let t = (p - origin).length();
    let t_min = NEAR / dir.dot(forward);
    let ray = Ray::new(origin.as_vec3(), dir.as_vec3());
    let s = RayCastSettings::default().with_t_min(t_min as f32).with_t_max((t * (1.0 - 1e-4)) as f32);
    t * (1.0 - 1e-4) <= t_min || !scene.intersects(&ray, &s)
}

fn closest_on_segment(p: DVec2, a: DVec2, b: DVec2) -> DVec2 {
    let ab = b - a;
    if ab == DVec2::ZERO {
        return a;
    }
    a + ab * ((p - a).dot(ab) / ab.dot(ab)).clamp(0.0, 1.0)
}

fn oracle(scene: &Scene, image: &Image, cursor: DVec2, radius: f64, to: Snap, through: bool) -> Option<Want> {
    let ray = image.camera.ray_through_pixel(cursor.x as f32, cursor.y as f32, W, H);
    let (o, d) = (ray.origin.as_dvec3(), ray.direction.as_dvec3());
    let mut all = Vec::new();
    for (id, inst) in scene.instances() {
        let mesh = scene.model(inst.model).unwrap().mesh();
        let m = inst.world_from_local.matrix3.as_dmat3();
        let tr = Vec3::from(inst.world_from_local.translation).as_dvec3();
        let world = |v: u32| m * mesh.positions()[v as usize].as_dvec3() + tr;
        for tri in mesh.triangles() {
            match to {
                Snap::Vertex => {
                    for &v in tri {
                        let p = world(v);
                        let view = image.view(p);
                        if -view.z >= NEAR {
                            let dist = image.pixel(view).distance(cursor);
                            all.push(Want { instance: id, feature: Feature::Vertex(v), point: p, distance: dist });
                        }
                    }
                }
                _ => {
                    for i in 0..3 {
                        let (a, b) = (tri[i], tri[(i + 1) % 3]);
                        let clipped = image.clip(&[image.view(world(a)), image.view(world(b))]);
                        if clipped.len() < 2 {
                            continue;
                        }
                        let q = closest_on_segment(cursor, image.pixel(clipped[0]), image.pixel(clipped[1]));
                        // The point of the 3D edge nearest the cursor's ray.
                        let (pa, pb) = (world(a), world(b));
                        let u = pb - pa;
                        let w = pa - o;
                        let den = u.dot(u) * d.dot(d) - u.dot(d).powi(2);
                        let s = if den > 0.0 { ((u.dot(d) * d.dot(w) - d.dot(d) * u.dot(w)) / den).clamp(0.0, 1.0) } else { 0.0 };
                        all.push(Want {
                            instance: id,
                            feature: Feature::Edge([a.min(b), a.max(b)]),
                            point: pa + u * s,
                            distance: q.distance(cursor),
                        });
                    }
                }
            }
        }
    }
    all.retain(|w| w.distance <= radius);
    all.sort_by(|a, b| a.distance.total_cmp(&b.distance).then((a.instance, a.feature).cmp(&(b.instance, b.feature))));
    all.into_iter().find(|w| through || seen(scene, image, w.point))
}

fn case(seed: u64, camera_kind: usize, edge: bool, through: bool) -> Result<bool, TestCaseError> {
    let mut rng = Rng::new(seed);
    let n = 3 + rng.below(6);
    let scene = random_scene(&mut rng, n, 3.0);
    let distance = if rng.f32() < 0.3 { rng.range(0.3, 1.5) } else { rng.range(4.0, 10.0) };
    let camera = random_camera(&mut rng, distance, camera_kind);
    let cursor = DVec2::new(rng.range(0.0, W as f32) as f64, rng.range(0.0, H as f32) as f64);
    let radius = rng.range(0.5, 12.0) as f64;
    let to = if edge { Snap::Edge } else { Snap::Vertex };
    let image = Image { camera: &camera, width: W, height: H, near: NEAR };
    let want = oracle(&scene, &image, cursor, radius, to, through);
    let settings = SnapSettings::default()
        .with_to(to)
        .with_radius(radius as f32)
        .with_occlusion(if through { Occlusion::Through } else { Occlusion::Visible })
        .with_select(raypick::SelectSettings::default().with_near(NEAR as f32));
    let got = scene.snap(&camera, cursor.x as f32, cursor.y as f32, W, H, &settings);
    match (&got, &want) {
        (None, None) => {}
        (Some(g), Some(w)) => {
            prop_assert_eq!((g.instance, g.feature), (w.instance, w.feature), "seed {}", seed);
            prop_assert!((g.pixel_distance as f64 - w.distance).abs() < 1e-4, "seed {}: {} vs {}", seed, g.pixel_distance, w.distance);
            prop_assert!(g.point.as_dvec3().distance(w.point) < 1e-4 * (1.0 + w.point.length()), "seed {}: {} vs {}", seed, g.point, w.point);
        }
        _ => prop_assert!(false, "seed {}: {:?} vs {:?}", seed, got, want.map(|w| (w.instance, w.feature))),
    }
    Ok(want.is_some())
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(160))]
    #[test]
    fn snapping_agrees_with_brute_force(seed in any::<u64>(), camera in 0usize..3, edge in any::<bool>(), through in any::<bool>()) {
        case(seed, camera, edge, through)?;
    }
}

#[test]
fn the_random_cases_snap_in_many_cases_and_occlusion_matters() {
    // Guards the property test against vacuous cases.
    let mut hits = 0;
    let mut hidden = 0;
    for seed in 0..150u64 {
        let a = case(seed, seed as usize % 3, seed % 2 == 0, true).unwrap();
        let b = case(seed, seed as usize % 3, seed % 2 == 0, false).unwrap();
        hits += a as usize;
        hidden += (a && !b) as usize;
    }
    assert!(hits >= 40 && hidden >= 3, "{hits} snaps, {hidden} hidden");
}

#[test]
fn a_hidden_vertex_is_snapped_only_through() {
    // Two unit spheres on the view axis: the far one's nearest vertex to
    // the centre of the image is behind the near one.
    let mut scene = Scene::new();
    let m = scene.add_model(raypick::Model::new(raypick_eval::meshes::icosphere(2, 1.0, Vec3::ZERO)));
    let far = scene.add_instance(m, glam::Affine3A::from_translation(Vec3::new(0.0, 0.0, -6.0))).unwrap();
    let near = scene.add_instance(m, glam::Affine3A::IDENTITY).unwrap();
    let camera = raypick::Camera::look_at(Vec3::new(0.0, 0.0, 5.0), Vec3::ZERO, Vec3::Y,
        Projection::Perspective { fov_y: 0.8 }).unwrap();
    let s = SnapSettings::default().with_radius(30.0);
    let visible = scene.snap(&camera, 320.0, 240.0, 640, 480, &s).unwrap();
    assert_eq!(visible.instance, near);
    // The icosphere has a vertex on the +z axis: the near sphere's, at
    // (0, 0, 1), exactly under the centre.
    assert!(visible.point.distance(Vec3::new(0.0, 0.0, 1.0)) < 1e-6 && visible.pixel_distance < 1e-3, "{visible:?}");
    let through = scene.snap(&camera, 320.0, 240.0, 640, 480, &s.with_occlusion(Occlusion::Through)).unwrap();
    // Both +z vertices lie under the centre: a tie in pixels, broken by id.
    assert_eq!(through.instance, far);
    // Edges: the point is on the cursor's ray when the edge crosses it.
    let e = scene.snap(&camera, 330.0, 250.0, 640, 480, &s.with_to(Snap::Edge)).unwrap();
    assert!(matches!(e.feature, Feature::Edge(_)) && e.instance == near);
    assert!(scene.snap(&camera, f32::NAN, 0.0, 640, 480, &s).is_none());
    assert!(scene.snap(&camera, 320.0, 240.0, 640, 480, &s.with_radius(-1.0)).is_none());
}
