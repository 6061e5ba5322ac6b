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

use glam::Vec3;
use proptest::prelude::*;
use raypick::select::{Feature, Occlusion, Snap, SnapSettings};
use raypick::{Projection, Scene};
use raypick_eval::rng::Rng;
use raypick_eval::select_oracle::random_scene;
use select_support::check_snap;

const W: u32 = 64;
const H: u32 = 48;
const NEAR: f64 = 0.05;

fn case(seed: u64, camera_kind: usize, edge: bool, through: bool) -> Result<bool, TestCaseError> {
    let mut rng = Rng::new(seed);
    let n = 3 + rng.below(6);
    let scene = random_scene(&mut rng, n, 3.0);
    let want = check_snap(
        &mut rng,
        &scene,
        seed,
        camera_kind,
        edge,
        through,
        (W, H, NEAR),
    )?;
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
    let m = scene.add_model(raypick::Model::new(raypick_eval::meshes::icosphere(
        2,
        1.0,
        Vec3::ZERO,
    )));
    let far = scene
        .add_instance(
            m,
            glam::Affine3A::from_translation(Vec3::new(0.0, 0.0, -6.0)),
        )
        .unwrap();
    let near = scene.add_instance(m, glam::Affine3A::IDENTITY).unwrap();
    let camera = raypick::Camera::look_at(
        Vec3::new(0.0, 0.0, 5.0),
        Vec3::ZERO,
        Vec3::Y,
        Projection::Perspective { fov_y: 0.8 },
    )
    .unwrap();
    let s = SnapSettings::default().with_radius(30.0);
    let visible = scene.snap(&camera, 320.0, 240.0, 640, 480, &s).unwrap();
    assert_eq!(visible.instance, near);
    // The icosphere has a vertex on the +z axis: the near sphere's, at
    // (0, 0, 1), exactly under the centre.
    assert!(
        visible.point.distance(Vec3::new(0.0, 0.0, 1.0)) < 1e-6 && visible.pixel_distance < 1e-3,
        "{visible:?}"
    );
    let through = scene
        .snap(
            &camera,
            320.0,
            240.0,
            640,
            480,
            &s.with_occlusion(Occlusion::Through),
        )
        .unwrap();
    // Both +z vertices lie under the centre: a tie in pixels, broken by id.
    assert_eq!(through.instance, far);
    // Edges: the point is on the cursor's ray when the edge crosses it.
    let e = scene
        .snap(&camera, 330.0, 250.0, 640, 480, &s.with_to(Snap::Edge))
        .unwrap();
    assert!(matches!(e.feature, Feature::Edge(_)) && e.instance == near);
    assert!(scene.snap(&camera, f32::NAN, 0.0, 640, 480, &s).is_none());
    assert!(scene
        .snap(&camera, 320.0, 240.0, 640, 480, &s.with_radius(-1.0))
        .is_none());
}
