//! Line and point picking against brute force in f64
//! (`raypick_eval::line_oracle`): every segment and point of every
//! instance projected by the camera's formulas after clipping at the near
//! plane in view space, the nearest within the radius (ties by depth, then
//! instance, then segments before points, then index), and for visible
//! picks an explicit f64 ray against every triangle. Random scenes of
//! triangles, segments (zero-length ones included) and points;
//! perspective, orthographic and matrix cameras, cameras inside the scene
//! (segments crossing the near plane and passing behind the eye); and
//! hand-made cases whose answers are worked out by hand.

#[path = "support/projections.rs"]
mod projections;
mod select_support;

use glam::{Affine3A, DVec2, Vec3};
use proptest::prelude::*;
use raypick::select::{LinePick, Occlusion, PrimitiveHit, SnapSettings};
use raypick::{Mesh, Model, Projection, RayCastSettings, Scene, SelectSettings};
use raypick_eval::line_oracle::{self, LinePickWant, LineWant};
use raypick_eval::rng::Rng;
use raypick_eval::select_oracle::Image;
use select_support::{look, random_camera, segment_through_the_eye, wires};

const W: u32 = 64;
const H: u32 = 48;
const NEAR: f64 = 0.05;
/// How far (barycentric units, and a fraction of the occlusion segment) a
/// feature may lie from an occluder's edge or surface and still be decided
/// either way: the library's occlusion ray is f32, through the feature's
/// projection.
const OCCLUDER_ROUNDING: f64 = 1e-4;

fn settings(radius: f64, through: bool) -> SnapSettings<'static> {
    SnapSettings::default()
        .with_radius(radius as f32)
        .with_occlusion(if through {
            Occlusion::Through
        } else {
            Occlusion::Visible
        })
        .with_select(SelectSettings::default().with_near(NEAR as f32))
}

/// What the oracle found in one case.
#[derive(Clone, Copy, PartialEq)]
enum Found {
    Line { clipped: bool },
    Point,
}

/// One random case; what the oracle found, if anything.
fn case(seed: u64, camera_kind: usize, through: bool) -> Result<Option<Found>, TestCaseError> {
    let mut rng = Rng::new(seed);
    let n = 2 + rng.below(5);
    let wires = 2 + rng.below(5);
    let scene = line_oracle::random_line_scene(&mut rng, n, wires, 3.0);
    let distance = if rng.f32() < 0.3 {
        rng.range(0.3, 1.5)
    } else {
        rng.range(4.0, 10.0)
    };
    let camera = random_camera(&mut rng, distance, camera_kind);
    let cursor = DVec2::new(
        rng.range(0.0, W as f32) as f64,
        rng.range(0.0, H as f32) as f64,
    );
    let radius = rng.range(0.5, 10.0) as f64;
    let image = Image {
        camera: &camera,
        width: W,
        height: H,
        near: NEAR,
    };
    let want = line_oracle::pick_lines(&scene, &image, cursor, radius, through);
    let got = scene.pick_lines(
        &camera,
        cursor.x as f32,
        cursor.y as f32,
        W,
        H,
        &settings(radius, through),
    );
    let key = |g: &LinePick| match g {
        LinePick::Line(h) => (h.instance, LineWant::Line(h.segment, h.param as f64)),
        LinePick::Point(h) => (h.instance, LineWant::Point(h.point_index)),
    };
    let same = |a: LineWant, b: LineWant| match (a, b) {
        (LineWant::Line(i, _), LineWant::Line(j, _)) => i == j,
        (a, b) => a == b,
    };
    let agrees = |w: &LinePickWant| {
        got.as_ref()
            .is_some_and(|g| key(g).0 == w.instance && same(key(g).1, w.what))
    };
    // Features within rounding of an occluder's edge or surface (the
    // library's f32 occlusion ray may see each either way): the answer is
    // right if every candidate before it is hidden with occluders grown by
    // that margin and it is seen with them shrunk.
    let within_rounding = || {
        let candidates = line_oracle::line_candidates(&scene, &image, cursor, radius);
        let at = candidates
            .iter()
            .position(agrees)
            .unwrap_or(candidates.len());
        let hidden = |w: &LinePickWant| {
            !line_oracle::seen_f64_grown(&scene, &image, w.point, OCCLUDER_ROUNDING)
        };
        !through
            && candidates[..at].iter().all(hidden)
            && candidates.get(at).is_none_or(|w| {
                line_oracle::seen_f64_grown(&scene, &image, w.point, -OCCLUDER_ROUNDING)
            })
            && (at < candidates.len() || got.is_none())
    };
    match (&got, &want) {
        (None, None) => {}
        _ if want.as_ref().is_none_or(|w| !agrees(w)) && within_rounding() => {}
        (Some(g), Some(w)) if !(key(g).0 == w.instance && same(key(g).1, w.what)) => {
            // A tie that rounding decides (segments meeting at a shared end
            // nearest the cursor, equal depths): equal distances.
            prop_assert!(
                (g.pixel_distance() as f64 - w.distance).abs() < 1e-5 * (1.0 + w.distance),
                "seed {}: {:?} vs {:?}",
                seed,
                g,
                w
            );
        }
        (Some(g), Some(w)) => {
            prop_assert!(
                (g.pixel_distance() as f64 - w.distance).abs() < 1e-4,
                "seed {}: {:?} vs {:?}",
                seed,
                g,
                w
            );
            prop_assert!(
                g.point().as_dvec3().distance(w.point) < 1e-4 * (1.0 + w.point.length()),
                "seed {}: {:?} vs {:?}",
                seed,
                g,
                w
            );
            if let (LinePick::Line(h), LineWant::Line(_, s)) = (g, w.what) {
                prop_assert!((0.0..=1.0).contains(&h.param));
                prop_assert!(
                    (h.param as f64 - s).abs() < 1e-4,
                    "seed {}: {:?} vs {:?}",
                    seed,
                    g,
                    w
                );
            }
        }
        _ => prop_assert!(false, "seed {}: {:?} vs {:?}", seed, got, want),
    }
    Ok(want.map(|w| match w.what {
        LineWant::Line(..) => Found::Line { clipped: w.clipped },
        LineWant::Point(_) => Found::Point,
    }))
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(1000))]
    #[test]
    fn line_picks_agree_with_brute_force(seed in any::<u64>(), camera in 0usize..3, through in any::<bool>()) {
        case(seed, camera, through)?;
    }
}

#[test]
fn the_random_cases_find_lines_points_and_near_plane_crossings_and_occlusion_matters() {
    // Guards the property test against vacuous cases.
    let (mut lines, mut clipped, mut points, mut hidden) = (0, 0, 0, 0);
    for seed in 0..400u64 {
        let kind = seed as usize % 3;
        let a = case(seed, kind, true).unwrap();
        let b = case(seed, kind, false).unwrap();
        lines += matches!(a, Some(Found::Line { .. })) as usize;
        clipped += (a == Some(Found::Line { clipped: true })) as usize;
        points += (a == Some(Found::Point)) as usize;
        hidden += (a.is_some() && b.is_none()) as usize;
    }
    assert!(
        lines >= 60 && clipped >= 3 && points >= 20 && hidden >= 6,
        "{lines} lines ({clipped} crossing the near plane), {points} points, {hidden} hidden"
    );
}

#[test]
fn a_segment_across_the_view_is_hit_at_its_point_nearest_the_cursor_ray() {
    // The x axis from −2 to 2 seen from (0, 0, 5): it projects onto the
    // image's middle row; the cursor 3 px below the centre is 3 px from it
    // and the point is the origin (param 0.5), for both projections.
    let scene = wires(
        vec![Vec3::new(-2.0, 0.0, 0.0), Vec3::new(2.0, 0.0, 0.0)],
        vec![[0, 1]],
        vec![],
    );
    for projection in [
        Projection::Perspective { fov_y: 0.8 },
        Projection::Orthographic { height: 4.0 },
    ] {
        let camera = look(Vec3::new(0.0, 0.0, 5.0), projection);
        let s = SnapSettings::default();
        let Some(LinePick::Line(h)) = scene.pick_lines(&camera, 320.0, 243.0, 640, 480, &s) else {
            panic!("{projection:?}: no line");
        };
        assert_eq!(h.segment, 0);
        assert!((h.pixel_distance - 3.0).abs() < 1e-3, "{h:?}");
        assert!(
            (h.param - 0.5).abs() < 1e-5 && h.point.length() < 1e-4,
            "{h:?}"
        );
        // Beyond the radius: nothing.
        assert!(scene
            .pick_lines(&camera, 320.0, 250.0, 640, 480, &s.with_radius(9.0))
            .is_none());
    }
}

#[test]
fn a_segment_through_the_eye_is_picked_by_its_part_in_front() {
    // From (0, −1, 10) behind the eye at z = 5 to (0, 1, −5) in front: the
    // part beyond the near plane projects from far below the centre up to
    // the image of (0, 1, −5). The point is on the visible part (z < 5).
    let (scene, camera) = segment_through_the_eye();
    let image = Image {
        camera: &camera,
        width: 640,
        height: 480,
        near: 0.1,
    };
    let s = SnapSettings::default()
        .with_select(SelectSettings::default().with_near(0.1))
        .with_radius(4.0);
    for y in [250.0, 300.0, 470.0] {
        let got = scene.pick_lines(&camera, 321.0, y, 640, 480, &s);
        let want = line_oracle::pick_lines(&scene, &image, DVec2::new(321.0, y as f64), 4.0, false);
        let (Some(LinePick::Line(h)), Some(w)) = (got, want) else {
            panic!("y {y}: {got:?} vs {want:?}");
        };
        assert!(h.point.z < 5.0 - 0.1 + 1e-4, "{h:?}");
        assert!(
            (h.pixel_distance as f64 - w.distance).abs() < 1e-4,
            "{h:?} {w:?}"
        );
        assert!(h.point.as_dvec3().distance(w.point) < 1e-4, "{h:?} {w:?}");
    }
    // Wholly behind the eye: nothing.
    let behind = wires(
        vec![Vec3::new(-1.0, 0.0, 6.0), Vec3::new(1.0, 0.0, 9.0)],
        vec![[0, 1]],
        vec![0],
    );
    for y in (0..480).step_by(40) {
        assert!(behind
            .pick_lines(&camera, 320.0, y as f32, 640, 480, &s.with_radius(1000.0))
            .is_none());
    }
}

#[test]
fn zero_length_segments_and_points_are_picked_like_points() {
    let p = Vec3::new(0.5, 0.25, 0.0);
    let scene = wires(vec![p, p, Vec3::new(-1.0, 0.0, 0.0)], vec![[0, 1]], vec![2]);
    let camera = look(
        Vec3::new(0.0, 0.0, 5.0),
        Projection::Orthographic { height: 4.0 },
    );
    // Orthographic 4 units over 480 px: 120 px per unit; (0.5, 0.25) is at
    // pixel (380, 210).
    let s = SnapSettings::default();
    let Some(LinePick::Line(h)) = scene.pick_lines(&camera, 383.0, 214.0, 640, 480, &s) else {
        panic!("no line");
    };
    assert!(
        (h.pixel_distance - 5.0).abs() < 1e-3 && h.param == 0.0,
        "{h:?}"
    );
    assert!(h.point.distance(p) < 1e-6);
    // The point (−1, 0, 0) is at pixel (200, 240).
    let Some(LinePick::Point(q)) = scene.pick_lines(&camera, 200.0, 236.0, 640, 480, &s) else {
        panic!("no point");
    };
    assert_eq!(q.point_index, 0);
    assert!((q.pixel_distance - 4.0).abs() < 1e-3, "{q:?}");
}

#[test]
fn a_line_behind_a_wall_is_picked_only_through_and_the_triangle_wins_the_primitive_pick() {
    // A wall at z = 0 (two triangles over [−1, 1]²) and, behind it, a
    // segment at z = −1 and a point at z = −1; in front, a point at z = 1
    // off the wall's middle.
    let mut scene = Scene::new();
    let wall = Mesh::new(
        vec![
            Vec3::new(-1.0, -1.0, 0.0),
            Vec3::new(1.0, -1.0, 0.0),
            Vec3::new(1.0, 1.0, 0.0),
            Vec3::new(-1.0, 1.0, 0.0),
        ],
        vec![[0, 1, 2], [0, 2, 3]],
    )
    .unwrap();
    let wall = scene.add_model(Model::new(wall));
    let wall = scene.add_instance(wall, Affine3A::IDENTITY).unwrap();
    let behind = Mesh::from_primitives(
        vec![
            Vec3::new(-0.5, 0.0, -1.0),
            Vec3::new(0.5, 0.0, -1.0),
            Vec3::new(0.6, 0.6, 1.0),
        ],
        Vec::new(),
        vec![[0, 1]],
        vec![2],
    )
    .unwrap();
    let behind = scene.add_model(Model::new(behind));
    let lines = scene.add_instance(behind, Affine3A::IDENTITY).unwrap();
    let camera = look(
        Vec3::new(0.0, 0.0, 5.0),
        Projection::Perspective { fov_y: 0.8 },
    );
    let s = SnapSettings::default();
    assert!(scene
        .pick_lines(&camera, 320.5, 242.0, 640, 480, &s)
        .is_none());
    let through = scene
        .pick_lines(
            &camera,
            320.5,
            242.0,
            640,
            480,
            &s.with_occlusion(Occlusion::Through),
        )
        .unwrap();
    assert!(matches!(through, LinePick::Line(h) if h.instance == lines && h.segment == 0));
    let rays = RayCastSettings::default();
    match scene.pick_primitive(&camera, 320.5, 242.0, 640, 480, &s, &rays) {
        Some(PrimitiveHit::Triangle(h)) => assert_eq!(h.instance, wall),
        other => panic!("{other:?}"),
    }
    // The point in front of the wall, over it: the point wins.
    let image = Image {
        camera: &camera,
        width: 640,
        height: 480,
        near: raypick::select::DEFAULT_NEAR as f64,
    };
    let at = image.pixel(image.view(glam::DVec3::new(0.6, 0.6, 1.0)));
    let got = scene.pick_primitive(&camera, at.x as f32 + 2.0, at.y as f32, 640, 480, &s, &rays);
    assert!(
        matches!(got, Some(PrimitiveHit::Point(p)) if p.instance == lines && p.point_index == 0),
        "{got:?}"
    );
}

#[test]
fn non_finite_input_and_scenes_without_lines_find_nothing() {
    let scene = wires(vec![Vec3::ZERO, Vec3::X], vec![[0, 1]], vec![0]);
    let camera = look(
        Vec3::new(0.0, 0.0, 5.0),
        Projection::Perspective { fov_y: 0.8 },
    );
    let s = SnapSettings::default();
    assert!(scene
        .pick_lines(&camera, f32::NAN, 0.0, 640, 480, &s)
        .is_none());
    assert!(scene
        .pick_lines(&camera, 320.0, 240.0, 640, 480, &s.with_radius(-1.0))
        .is_none());
    assert!(scene
        .pick_lines(
            &camera,
            320.0,
            240.0,
            640,
            480,
            &s.with_radius(f32::INFINITY)
        )
        .is_none());
    assert!(scene
        .pick_lines(&camera, 320.0, 240.0, 0, 480, &s)
        .is_none());
    let triangles = raypick::default_scene();
    assert!(triangles
        .pick_lines(&camera, 320.0, 240.0, 640, 480, &s.with_radius(1000.0))
        .is_none());
    // A ray never hits a line model.
    let ray = camera.ray_through_pixel(320.0, 240.0, 640, 480);
    assert!(scene.cast_ray(&ray, &RayCastSettings::default()).is_none());
}
