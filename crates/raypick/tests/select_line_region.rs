//! Region selection and snapping of line segments and points against brute
//! force in f64 (`raypick_eval::line_oracle`, `select_oracle`): every
//! triangle, segment and point of every instance clipped at the near plane
//! in view space and projected by the camera's formulas; a segment inside
//! a lasso by parametric cuts against every region edge; snapping over
//! every triangle corner, segment end and point (vertices) and every
//! triangle edge and segment (edges), with an explicit occlusion ray.
//! Random scenes mixing triangles, segments (zero-length ones included)
//! and points; perspective, orthographic and matrix cameras, some inside
//! the scene (segments crossing the near plane and passing behind the
//! eye); rectangles, concave lassos, zero-area and off-screen regions; and
//! hand-made cases worked out by hand.

#[path = "support/projections.rs"]
mod projections;
mod select_support;

use std::collections::BTreeSet;

use glam::{Affine3A, DVec2, Vec2, Vec3};
use proptest::prelude::*;
use raypick::select::{
    Feature, Occlusion, Region, SelectMode, SelectSettings, Snap, SnapPrimitive, SnapSettings,
};
use raypick::{Camera, InstanceId, Mesh, Model, Projection, Scene};
use raypick_eval::line_oracle;
use raypick_eval::rng::Rng;
use raypick_eval::select_oracle::{self, random_region, Image};
use select_support::{check_snap, look, random_camera, segment_through_the_eye, wires};

const W: u32 = 64;
const H: u32 = 48;
const NEAR: f64 = 0.05;

fn ids(v: Vec<InstanceId>) -> BTreeSet<u32> {
    v.into_iter().map(|i| i.0).collect()
}

/// The instances whose model has no triangles.
fn wire_only(scene: &Scene) -> BTreeSet<u32> {
    scene
        .instances()
        .filter(|(_, i)| scene.model(i.model).unwrap().mesh().triangles().is_empty())
        .map(|(id, _)| id.0)
        .collect()
}

/// How often a case's answer depended on lines and points.
#[derive(Default, Debug)]
struct Counts {
    /// A Touching answer with an instance of lines alone.
    touching_wires: usize,
    /// An Enclosed answer with an instance of lines alone.
    enclosed_wires: usize,
    /// A mixed instance Enclosed by its triangles but not by its lines.
    enclosed_changed: usize,
    /// A Touching answer with an instance of lines alone one of whose
    /// segments crosses the near plane.
    touching_crossing: usize,
}

/// The instances of lines alone with a segment crossing the near plane.
fn crossing_near(scene: &Scene, image: &Image) -> BTreeSet<u32> {
    let mut out = BTreeSet::new();
    for (id, inst) in scene.instances() {
        let mesh = scene.model(inst.model).unwrap().mesh();
        if !mesh.triangles().is_empty() {
            continue;
        }
        let depth = |v: u32| {
            let p = inst
                .world_from_local
                .transform_point3(mesh.positions()[v as usize]);
            -image.view(p.as_dvec3()).z
        };
        if mesh
            .lines()
            .iter()
            .any(|&[a, b]| (depth(a) >= image.near) != (depth(b) >= image.near))
        {
            out.insert(id.0);
        }
    }
    out
}

fn region_case(
    seed: u64,
    camera_kind: usize,
    region_kind: usize,
    counts: &mut Counts,
) -> Result<(), TestCaseError> {
    let mut rng = Rng::new(seed);
    let n = 1 + rng.below(4);
    let wires = 2 + rng.below(6);
    let scene = line_oracle::random_line_scene(&mut rng, n, wires, 3.0);
    let distance = if rng.f32() < 0.3 {
        rng.range(0.3, 1.5)
    } else {
        rng.range(4.0, 12.0)
    };
    let camera = random_camera(&mut rng, distance, camera_kind);
    let points = random_region(&mut rng, W, H, region_kind);
    let lasso = region_kind % 6 == 1;
    let (region, polygon) = if lasso {
        let poly = points.iter().map(|p| p.as_dvec2()).collect();
        (Region::lasso(&points).unwrap(), poly)
    } else {
        let (lo, hi) = (
            points[0].min(points[1]).as_dvec2(),
            points[0].max(points[1]).as_dvec2(),
        );
        let poly = vec![lo, DVec2::new(hi.x, lo.y), hi, DVec2::new(lo.x, hi.y)];
        (Region::rect(points[0], points[1]).unwrap(), poly)
    };
    let settings = SelectSettings::default().with_near(NEAR as f32);
    let image = Image {
        camera: &camera,
        width: W,
        height: H,
        near: NEAR,
    };
    let only = wire_only(&scene);
    let got = ids(scene.select(&camera, W, H, &region, &settings));
    let want = line_oracle::touching(&scene, &image, &polygon);
    prop_assert_eq!(&got, &want, "touching, seed {}", seed);
    counts.touching_wires += want.iter().any(|i| only.contains(i)) as usize;
    counts.touching_crossing += !want.is_disjoint(&crossing_near(&scene, &image)) as usize;
    let enclosed = settings.with_mode(SelectMode::Enclosed);
    let got = ids(scene.select(&camera, W, H, &region, &enclosed));
    let want = line_oracle::enclosed(&scene, &image, &polygon);
    prop_assert_eq!(&got, &want, "enclosed, seed {}", seed);
    counts.enclosed_wires += want.iter().any(|i| only.contains(i)) as usize;
    let by_triangles = select_oracle::enclosed(&scene, &image, &polygon);
    counts.enclosed_changed += by_triangles.difference(&want).count();
    // Visible: triangles only; lines neither select nor hide.
    let visible = settings.with_mode(SelectMode::Visible);
    let got = ids(scene.select(&camera, W, H, &region, &visible));
    let want = select_oracle::visible(&scene, &image, |c| select_oracle::in_poly(c, &polygon));
    prop_assert_eq!(&got, &want, "visible, seed {}", seed);
    prop_assert!(got.is_disjoint(&only));
    Ok(())
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(1000))]
    #[test]
    fn region_selection_of_lines_and_points_agrees_with_brute_force(
        seed in any::<u64>(), camera in 0usize..3, region in 0usize..6,
    ) {
        region_case(seed, camera, region, &mut Counts::default())?;
    }
}

#[test]
fn the_random_region_cases_select_lines_and_lines_change_enclosed() {
    // Guards the property test against vacuous cases.
    let mut counts = Counts::default();
    for seed in 0..300u64 {
        region_case(seed, seed as usize % 3, seed as usize % 6, &mut counts).unwrap();
    }
    assert!(
        counts.touching_wires >= 30
            && counts.enclosed_wires >= 10
            && counts.enclosed_changed >= 3
            && counts.touching_crossing >= 5,
        "{counts:?}"
    );
}

/// One random snap case on a random scene of segments, points and
/// triangles: what the oracle found (its primitive), if anything.
fn snap_case(
    seed: u64,
    camera_kind: usize,
    edge: bool,
    through: bool,
) -> Result<Option<SnapPrimitive>, TestCaseError> {
    let mut rng = Rng::new(seed);
    let n = 1 + rng.below(4);
    let wires = 2 + rng.below(6);
    let scene = line_oracle::random_line_scene(&mut rng, n, wires, 3.0);
    let want = check_snap(
        &mut rng,
        &scene,
        seed,
        camera_kind,
        edge,
        through,
        (W, H, NEAR),
    )?;
    Ok(want.map(|w| w.primitive))
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(1000))]
    #[test]
    fn snapping_to_lines_and_points_agrees_with_brute_force(
        seed in any::<u64>(), camera in 0usize..3, edge in any::<bool>(), through in any::<bool>(),
    ) {
        snap_case(seed, camera, edge, through)?;
    }
}

#[test]
fn the_random_snap_cases_find_segment_ends_segments_and_points() {
    // Guards the property test against vacuous cases.
    let (mut ends, mut segments, mut points, mut hidden) = (0, 0, 0, 0);
    for seed in 0..300u64 {
        let edge = seed % 2 == 0;
        let a = snap_case(seed, seed as usize % 3, edge, true).unwrap();
        let b = snap_case(seed, seed as usize % 3, edge, false).unwrap();
        let line = matches!(a, Some(SnapPrimitive::Line(_)));
        ends += (line && !edge) as usize;
        segments += (line && edge) as usize;
        points += matches!(a, Some(SnapPrimitive::Point(_))) as usize;
        hidden += (a.is_some() && b.is_none()) as usize;
    }
    assert!(
        ends >= 15 && segments >= 15 && points >= 10 && hidden >= 3,
        "{ends} segment ends, {segments} segments, {points} points, {hidden} hidden"
    );
}

/// Orthographic, 4 units over 480 px (120 px per unit) from (0, 0, 5):
/// world (x, y, z) is at pixel (320 + 120x, 240 − 120y).
fn ortho() -> Camera {
    look(
        Vec3::new(0.0, 0.0, 5.0),
        Projection::Orthographic { height: 4.0 },
    )
}

fn rect(x0: f32, y0: f32, x1: f32, y1: f32) -> Region {
    Region::rect(Vec2::new(x0, y0), Vec2::new(x1, y1)).unwrap()
}

fn select(scene: &Scene, camera: &Camera, region: &Region, mode: SelectMode) -> Vec<u32> {
    let s = SelectSettings::default().with_mode(mode);
    scene
        .select(camera, 640, 480, region, &s)
        .into_iter()
        .map(|i| i.0)
        .collect()
}

#[test]
fn a_segment_across_a_marquee_touches_it_and_one_inside_is_enclosed() {
    // The segment from x = −1 to 1 on y = 0: pixels (200, 240) to (440, 240).
    let scene = wires(
        vec![Vec3::new(-1.0, 0.0, 0.0), Vec3::new(1.0, 0.0, 0.0)],
        vec![[0, 1]],
        vec![],
    );
    let camera = ortho();
    use SelectMode::*;
    // Across, both ends outside: touching, not enclosed.
    let across = rect(300.0, 230.0, 340.0, 250.0);
    assert_eq!(select(&scene, &camera, &across, Touching), [0]);
    assert!(select(&scene, &camera, &across, Enclosed).is_empty());
    // A marquee holding the whole segment: both.
    let around = rect(190.0, 230.0, 450.0, 250.0);
    assert_eq!(select(&scene, &camera, &around, Enclosed), [0]);
    // Just above it: neither. On its row exactly (zero height): touching.
    assert!(select(&scene, &camera, &rect(300.0, 230.0, 340.0, 239.5), Touching).is_empty());
    assert_eq!(
        select(&scene, &camera, &rect(300.0, 240.0, 340.0, 240.0), Touching),
        [0]
    );
    // Never visible: a line has no area.
    assert!(select(&scene, &camera, &around, Visible).is_empty());
}

#[test]
fn points_are_selected_by_their_projection() {
    // Points at (0.5, 0.25, 0) and (−1, 0, 0): pixels (380, 210), (200, 240).
    let scene = wires(
        vec![Vec3::new(0.5, 0.25, 0.0), Vec3::new(-1.0, 0.0, 0.0)],
        vec![],
        vec![0, 1],
    );
    let camera = ortho();
    use SelectMode::*;
    assert_eq!(
        select(&scene, &camera, &rect(370.0, 200.0, 390.0, 220.0), Touching),
        [0]
    );
    assert!(select(&scene, &camera, &rect(370.0, 200.0, 390.0, 220.0), Enclosed).is_empty());
    assert_eq!(
        select(&scene, &camera, &rect(190.0, 200.0, 390.0, 250.0), Enclosed),
        [0]
    );
    // A zero-area region exactly on a point.
    assert_eq!(
        select(&scene, &camera, &rect(200.0, 240.0, 200.0, 240.0), Touching),
        [0]
    );
    assert!(select(&scene, &camera, &rect(201.0, 240.0, 201.0, 240.0), Touching).is_empty());
}

#[test]
fn a_segment_over_a_lasso_notch_touches_but_is_not_enclosed() {
    // A lasso with a notch open at the top, its top corners at pixels
    // (260, 120) and (380, 120) and its tip at (320, 240); the segment at
    // y = 1 (pixel row 120) from x = −0.5 to 0.5 (pixels 260 to 380) runs
    // along the lasso's top through both notch corners, over the notch's
    // opening: no edge crosses it and both its ends are on the boundary.
    let scene = wires(
        vec![Vec3::new(-0.5, 1.0, 0.0), Vec3::new(0.5, 1.0, 0.0)],
        vec![[0, 1]],
        vec![],
    );
    let camera = ortho();
    let lasso = Region::lasso(&[
        Vec2::new(200.0, 360.0),
        Vec2::new(440.0, 360.0),
        Vec2::new(440.0, 120.0),
        Vec2::new(380.0, 120.0),
        Vec2::new(320.0, 240.0),
        Vec2::new(260.0, 120.0),
        Vec2::new(200.0, 120.0),
    ])
    .unwrap();
    use SelectMode::*;
    assert_eq!(select(&scene, &camera, &lasso, Touching), [0]);
    // Regression guard: the model's box projects to this same segment (a
    // rectangle of no area), which must not count as inside the lasso (the
    // instance is then tested part by part).
    assert!(select(&scene, &camera, &lasso, Enclosed).is_empty());
    // The segment from (−0.75, 0) to (−0.5, 1)... a part of it in the left
    // shoulder only: pixels (230, 240) to (260, 120) is inside.
    let shoulder = wires(
        vec![Vec3::new(-0.75, 0.0, 0.0), Vec3::new(-0.5, 1.0, 0.0)],
        vec![[0, 1]],
        vec![],
    );
    assert_eq!(select(&shoulder, &camera, &lasso, Enclosed), [0]);
}

#[test]
fn a_segment_through_the_eye_selects_by_its_part_in_front() {
    // From (0, −1, 10) behind the eye at z = 5 to (0, 1, −5) in front: only
    // the part beyond the near plane counts. It projects from below the
    // image up to (0, 1, −5)'s pixel; a marquee over the upper part touches
    // it, and a marquee holding all of its part in front (a tall one, far
    // below the image) encloses it although its end behind the eye projects
    // nowhere.
    let (scene, camera) = segment_through_the_eye();
    let near = 0.1;
    let s = SelectSettings::default().with_near(near);
    let image = Image {
        camera: &camera,
        width: 640,
        height: 480,
        near: near as f64,
    };
    let top = image.pixel(image.view(glam::DVec3::new(0.0, 1.0, -5.0)));
    // Where the segment meets the near plane (view depth 0.1, z = 4.9).
    let s_near = (10.0 - 4.9) / 15.0;
    let at_near = glam::DVec3::new(0.0, -1.0 + 2.0 * s_near, 4.9);
    let bottom = image.pixel(image.view(at_near));
    assert!(bottom.y > 480.0, "{bottom}");
    let upper = rect(310.0, top.y as f32 - 5.0, 330.0, 300.0);
    let got = scene.select(&camera, 640, 480, &upper, &s);
    assert_eq!(ids(got), BTreeSet::from([0]));
    let enclosed = s.with_mode(SelectMode::Enclosed);
    assert!(scene
        .select(&camera, 640, 480, &upper, &enclosed)
        .is_empty());
    let tall = rect(300.0, top.y as f32 - 5.0, 340.0, bottom.y as f32 * 1.01);
    assert_eq!(
        ids(scene.select(&camera, 640, 480, &tall, &enclosed)),
        BTreeSet::from([0])
    );
    // Wholly behind the eye: nothing, even over everything.
    let behind = wires(
        vec![Vec3::new(-1.0, 0.0, 6.0), Vec3::new(1.0, 0.0, 9.0)],
        vec![[0, 1]],
        vec![0],
    );
    let all = rect(-1e6, -1e6, 1e6, 1e6);
    assert!(behind.select(&camera, 640, 480, &all, &s).is_empty());
    assert!(behind.select(&camera, 640, 480, &all, &enclosed).is_empty());
}

/// A wall at z = 0 over [−1, 1]² (two triangles) with, in the same mesh, a
/// segment sticking out to x = 3 at z = 0.5 and a point at (0, 0, 0.5).
fn wall_with_lines() -> Scene {
    let mut scene = Scene::new();
    let mesh = Mesh::from_primitives(
        vec![
            Vec3::new(-1.0, -1.0, 0.0),
            Vec3::new(1.0, -1.0, 0.0),
            Vec3::new(1.0, 1.0, 0.0),
            Vec3::new(-1.0, 1.0, 0.0),
            Vec3::new(0.5, 0.5, 0.5),
            Vec3::new(3.0, 0.5, 0.5),
            Vec3::new(0.0, 0.0, 0.5),
        ],
        vec![[0, 1, 2], [0, 2, 3]],
        vec![[4, 5], [1, 2]],
        vec![6],
    )
    .unwrap();
    let m = scene.add_model(Model::new(mesh));
    scene.add_instance(m, Affine3A::IDENTITY).unwrap();
    scene
}

#[test]
fn a_mixed_instance_is_enclosed_only_with_its_lines() {
    // The wall projects to pixels (200..440, 120..360); its segment runs
    // out to x = 3 (pixel 680, beyond the image).
    let scene = wall_with_lines();
    let camera = ortho();
    use SelectMode::*;
    let wall = rect(190.0, 110.0, 450.0, 370.0);
    assert!(select(&scene, &camera, &wall, Enclosed).is_empty());
    assert_eq!(
        select(&scene, &camera, &rect(190.0, 110.0, 700.0, 370.0), Enclosed),
        [0]
    );
    // Touching by the segment alone, beyond the wall.
    assert_eq!(
        select(&scene, &camera, &rect(600.0, 170.0, 610.0, 190.0), Touching),
        [0]
    );
}

#[test]
fn snapping_finds_segment_ends_segments_and_points_and_says_which() {
    let scene = wall_with_lines();
    let camera = ortho();
    let s = SnapSettings::default().with_radius(6.0);
    // 800 × 480: world (x, y) at pixel (400 + 120x, 240 − 120y). The
    // segment's far end (3, 0.5, 0.5) at pixel (760, 180): off the wall, a
    // vertex of segment 0 only.
    let v = scene.snap(&camera, 762.0, 181.0, 800, 480, &s).unwrap();
    assert_eq!(
        (v.feature, v.primitive),
        (Feature::Vertex(5), SnapPrimitive::Line(0))
    );
    assert!(v.point.distance(Vec3::new(3.0, 0.5, 0.5)) < 1e-6);
    // The point (0, 0, 0.5) at pixel (400, 240) (the wall's centre).
    let p = scene.snap(&camera, 401.0, 243.0, 800, 480, &s).unwrap();
    assert_eq!(
        (p.feature, p.primitive),
        (Feature::Vertex(6), SnapPrimitive::Point(0))
    );
    // A vertex shared by the triangles and segment 1: the triangles'.
    let c = scene.snap(&camera, 522.0, 362.0, 800, 480, &s).unwrap();
    assert_eq!(
        (c.feature, c.primitive),
        (Feature::Vertex(1), SnapPrimitive::Triangles)
    );
    // The segment as an edge, its point nearest the cursor's ray: 3 px
    // below pixel (640, 180), at x = 2.
    let e = scene
        .snap(&camera, 640.0, 183.0, 800, 480, &s.with_to(Snap::Edge))
        .unwrap();
    assert_eq!(
        (e.feature, e.primitive),
        (Feature::Edge([4, 5]), SnapPrimitive::Line(0))
    );
    assert!((e.pixel_distance - 3.0).abs() < 1e-3, "{e:?}");
    assert!(e.point.distance(Vec3::new(2.0, 0.5, 0.5)) < 1e-5, "{e:?}");
    // An edge that is both a triangle edge and segment 1: the triangles'.
    let t = scene
        .snap(&camera, 522.0, 300.0, 800, 480, &s.with_to(Snap::Edge))
        .unwrap();
    assert_eq!(
        (t.feature, t.primitive),
        (Feature::Edge([1, 2]), SnapPrimitive::Triangles)
    );
    // Faces: the triangles only.
    let f = scene
        .snap(&camera, 762.0, 181.0, 800, 480, &s.with_to(Snap::Face))
        .is_none();
    assert!(f);
}

#[test]
fn a_segment_behind_a_wall_is_snapped_only_through() {
    // A wall at z = 1 over [−2, 2]² in front of a segment at z = 0.
    let mut scene = wires(
        vec![Vec3::new(-1.0, 0.0, 0.0), Vec3::new(1.0, 0.0, 0.0)],
        vec![[0, 1]],
        vec![],
    );
    let wall = Mesh::new(
        vec![
            Vec3::new(-2.0, -2.0, 1.0),
            Vec3::new(2.0, -2.0, 1.0),
            Vec3::new(2.0, 2.0, 1.0),
            Vec3::new(-2.0, 2.0, 1.0),
        ],
        vec![[0, 1, 2], [0, 2, 3]],
    )
    .unwrap();
    let wall = scene.add_model(Model::new(wall));
    scene.add_instance(wall, Affine3A::IDENTITY).unwrap();
    let camera = ortho();
    let s = SnapSettings::default().with_radius(4.0).with_to(Snap::Edge);
    let visible = scene.snap(&camera, 330.0, 242.0, 640, 480, &s);
    assert!(visible.is_none(), "{visible:?}");
    let through = scene
        .snap(
            &camera,
            330.0,
            242.0,
            640,
            480,
            &s.with_occlusion(Occlusion::Through),
        )
        .unwrap();
    assert_eq!(
        (through.instance.0, through.primitive),
        (0, SnapPrimitive::Line(0))
    );
}
