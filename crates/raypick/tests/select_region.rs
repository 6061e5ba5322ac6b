//! Marquee and lasso selection against brute force: `Touching` and
//! `Enclosed` against every triangle of every instance clipped at the near
//! plane in view space and projected in f64 (`select_support`), `Visible`
//! against one ray per pixel centre of the region. Random scenes (soups
//! with slivers and degenerate triangles, icospheres, under affine
//! transforms with shear and mirroring), perspective, orthographic and
//! matrix cameras, some placed inside the scene so that triangles cross
//! the near plane; rectangles, concave lassos, zero-area and off-screen
//! regions.

#[path = "support/projections.rs"]
mod projections;
mod select_support;

use glam::{DVec2, Vec2, Vec3};
use proptest::prelude::*;
use raypick::select::{Region, SelectMode, SelectSettings};
use raypick::{Camera, Projection, Scene};
use raypick_eval::rng::Rng;
use raypick_eval::select_oracle::{
    self, enclosed, random_region, random_scene, touching, visible, Image,
};
use select_support::random_camera;

const W: u32 = 64;
const H: u32 = 48;

fn ids(v: Vec<raypick::InstanceId>) -> std::collections::BTreeSet<u32> {
    v.into_iter().map(|i| i.0).collect()
}

fn case(seed: u64, camera_kind: usize, region_kind: usize) -> Result<[usize; 3], TestCaseError> {
    let mut rng = Rng::new(seed);
    let n = 3 + rng.below(8);
    let scene = random_scene(&mut rng, n, 3.0);
    let distance = if rng.f32() < 0.3 {
        rng.range(0.3, 1.5)
    } else {
        rng.range(4.0, 14.0)
    };
    let camera = random_camera(&mut rng, distance, camera_kind);
    let points = random_region(&mut rng, W, H, region_kind);
    let lasso = region_kind % 6 == 1;
    let region = if lasso {
        Region::lasso(&points).unwrap()
    } else {
        Region::rect(points[0], points[1]).unwrap()
    };
    let polygon: Vec<DVec2> = if lasso {
        points.iter().map(|p| p.as_dvec2()).collect()
    } else {
        let (lo, hi) = (
            points[0].min(points[1]).as_dvec2(),
            points[0].max(points[1]).as_dvec2(),
        );
        vec![lo, DVec2::new(hi.x, lo.y), hi, DVec2::new(lo.x, hi.y)]
    };
    let settings = SelectSettings::default().with_near(0.05);
    let image = Image {
        camera: &camera,
        width: W,
        height: H,
        near: 0.05,
    };
    let got = ids(scene.select(&camera, W, H, &region, &settings));
    let want = touching(&scene, &image, &polygon);
    prop_assert_eq!(&got, &want, "touching, seed {}", seed);
    let sizes0 = want.len();
    let got = ids(scene.select(
        &camera,
        W,
        H,
        &region,
        &settings.with_mode(SelectMode::Enclosed),
    ));
    let want = enclosed(&scene, &image, &polygon);
    prop_assert_eq!(&got, &want, "enclosed, seed {}", seed);
    let sizes1 = want.len();
    let got = ids(scene.select(
        &camera,
        W,
        H,
        &region,
        &settings.with_mode(SelectMode::Visible),
    ));
    let want = visible(&scene, &image, |c| select_oracle::in_poly(c, &polygon));
    prop_assert_eq!(&got, &want, "visible, seed {}", seed);
    // The triangles of one instance: the same oracles, per triangle.
    if let Some(&first) = want.iter().next() {
        let id = raypick::InstanceId(first);
        let mut touched = Vec::new();
        let mut inside = Vec::new();
        select_oracle::for_each_world_triangle(&scene, |i, k, t| {
            let p = image.projected(t);
            if i == id && select_oracle::overlap(&p, &polygon) {
                touched.push(k);
            }
            if i == id && !p.is_empty() && select_oracle::inside(&polygon, &p) {
                inside.push(k);
            }
        });
        let seen: Vec<u32> =
            select_oracle::visible_hits(&scene, &image, |c| select_oracle::in_poly(c, &polygon))
                .into_iter()
                .filter(|&(i, _)| i == id.0)
                .map(|(_, t)| t)
                .collect();
        for (mode, expect) in [
            (SelectMode::Touching, touched),
            (SelectMode::Enclosed, inside),
            (SelectMode::Visible, seen),
        ] {
            let s = settings.with_mode(mode);
            let tris = scene.select_triangles(&camera, W, H, &region, id, &s);
            prop_assert_eq!(tris, expect, "{:?} triangles, seed {}", mode, seed);
        }
    }
    Ok([sizes0, sizes1, want.len()])
}

#[test]
fn the_random_cases_select_something_in_every_mode() {
    // Guards the property test against vacuous cases: over a seeded run,
    // each mode selects something in many cases and nothing in some.
    let mut nonempty = [0; 3];
    let mut empty = [0; 3];
    for seed in 0..200u64 {
        let sizes = case(seed, seed as usize % 3, seed as usize % 6).unwrap();
        for k in 0..3 {
            if sizes[k] > 0 {
                nonempty[k] += 1
            } else {
                empty[k] += 1
            }
        }
    }
    assert!(
        nonempty.iter().all(|&n| n >= 8) && empty.iter().all(|&n| n >= 3),
        "{nonempty:?} {empty:?}"
    );
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(160))]
    #[test]
    fn every_mode_agrees_with_brute_force(seed in any::<u64>(), camera in 0usize..3, region in 0usize..6) {
        case(seed, camera, region)?;
    }
}

fn teapots_camera() -> Camera {
    Camera::look_at(
        Vec3::new(0.0, 2.0, 12.0),
        Vec3::new(0.0, 0.7, 0.0),
        Vec3::Y,
        Projection::Perspective { fov_y: 0.8 },
    )
    .unwrap()
}

#[test]
fn a_marquee_over_the_middle_teapot_touches_and_encloses_it_alone() {
    let scene = raypick::default_scene();
    let camera = teapots_camera();
    let at = |i: u32| {
        let b = scene.instance_bounds(raypick::InstanceId(i)).unwrap();
        camera.project(b.center(), 800, 600).unwrap()
    };
    // Oracle: the teapots' own projected centres.
    let middle = at(1);
    let small = Region::rect(middle - 2.0, middle + 2.0).unwrap();
    let s = SelectSettings::default();
    assert_eq!(ids(scene.select(&camera, 800, 600, &small, &s)), [1].into());
    assert!(scene
        .select(
            &camera,
            800,
            600,
            &small,
            &s.with_mode(SelectMode::Enclosed)
        )
        .is_empty());
    let all = Region::rect(Vec2::new(-1e4, -1e4), Vec2::new(1e4, 1e4)).unwrap();
    assert_eq!(
        ids(scene.select(&camera, 800, 600, &all, &s.with_mode(SelectMode::Enclosed))),
        [0, 1, 2].into()
    );
}

#[test]
fn bad_regions_are_typed_errors() {
    assert!(Region::rect(Vec2::NAN, Vec2::ONE).is_err());
    assert!(Region::lasso(&[]).is_err());
    assert!(Region::lasso(&[Vec2::ZERO, Vec2::new(f32::INFINITY, 0.0)]).is_err());
}

#[test]
fn an_empty_scene_and_a_camera_behind_everything_select_nothing() {
    let camera = teapots_camera();
    let all = Region::rect(Vec2::ZERO, Vec2::new(800.0, 600.0)).unwrap();
    for mode in [
        SelectMode::Touching,
        SelectMode::Enclosed,
        SelectMode::Visible,
    ] {
        let s = SelectSettings::default().with_mode(mode);
        assert!(Scene::new().select(&camera, 800, 600, &all, &s).is_empty());
        let away = Camera::look_at(
            Vec3::new(0.0, 0.0, 50.0),
            Vec3::new(0.0, 0.0, 100.0),
            Vec3::Y,
            Projection::Perspective { fov_y: 0.8 },
        )
        .unwrap();
        assert!(
            raypick::default_scene()
                .select(&away, 800, 600, &all, &s)
                .is_empty(),
            "{mode:?}"
        );
    }
}
