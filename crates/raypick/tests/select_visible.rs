//! `Visible` selection against one ray per pixel centre, on the cases its
//! shortcut (each instance casts only the pixels of its world sphere's
//! projected cube, until one ray hits it first) could get wrong: crowds in
//! which most instances are hidden behind others, instances too small to
//! cover a pixel centre or lying between them, instances around and behind
//! the eye (crossing the near plane, their cube reaching behind it),
//! orthographic and matrix cameras, and regions at and beyond the image's
//! border, of zero area (a point or a segment on pixel centres), or lassos.

#[path = "support/projections.rs"]
mod projections;
mod select_support;

use std::collections::BTreeSet;

use glam::{Affine3A, DVec2, Quat, Vec2, Vec3};
use proptest::prelude::*;
use raypick::select::{Region, SelectMode, SelectSettings};
use raypick::{InstanceId, Model, Scene};
use raypick_eval::meshes::{icosphere, soup};
use raypick_eval::rng::Rng;
use raypick_eval::select_oracle::{self, Image};
use select_support::random_camera;

const W: u32 = 48;
const H: u32 = 36;
const NEAR: f32 = 0.05;

/// A crowd of `n` instances within `spread` of the origin, at scales from
/// a hundredth (well under a pixel at these distances) to one.
fn crowd(rng: &mut Rng, n: usize, spread: f32) -> Scene {
    let mut scene = Scene::new();
    let models = [
        scene.add_model(Model::new(icosphere(1, 0.5, Vec3::ZERO))),
        scene.add_model(Model::new(soup(rng, 6))),
    ];
    for _ in 0..n {
        let scale = if rng.f32() < 0.3 {
            rng.range(0.005, 0.05)
        } else {
            rng.range(0.2, 1.0)
        };
        let axis = rng.unit_vec3();
        let t = Affine3A::from_scale_rotation_translation(
            Vec3::splat(scale),
            Quat::from_axis_angle(axis, rng.range(0.0, 6.3)),
            rng.vec3(-spread, spread),
        );
        scene
            .add_instance(models[rng.below(2)], t)
            .expect("invertible");
    }
    scene
}

/// A region of kind `kind`: 0 a rectangle within the image, 1 one across
/// its border, 2 one wholly outside, 3 a point on a pixel centre, 4 a
/// segment along a row of centres, 5 a concave lasso, 6 the whole image
/// and more.
fn region(rng: &mut Rng, kind: usize) -> (Region, Vec<DVec2>) {
    let (w, h) = (W as f32, H as f32);
    let centre = |rng: &mut Rng| {
        Vec2::new(
            rng.below(W as usize) as f32 + 0.5,
            rng.below(H as usize) as f32 + 0.5,
        )
    };
    let rect = |a: Vec2, b: Vec2| {
        let (lo, hi) = (a.min(b).as_dvec2(), a.max(b).as_dvec2());
        let poly = vec![lo, DVec2::new(hi.x, lo.y), hi, DVec2::new(lo.x, hi.y)];
        (Region::rect(a, b).unwrap(), poly)
    };
    match kind % 7 {
        0 => rect(
            Vec2::new(rng.range(0.0, w), rng.range(0.0, h)),
            Vec2::new(rng.range(0.0, w), rng.range(0.0, h)),
        ),
        1 => {
            let corner = Vec2::new([0.0, w][rng.below(2)], [0.0, h][rng.below(2)]);
            let d = Vec2::new(rng.range(3.0, 15.0), rng.range(3.0, 15.0));
            rect(corner - d, corner + d)
        }
        2 => rect(Vec2::new(w + 1.0, -5.0), Vec2::new(w + 9.0, h + 5.0)),
        3 => {
            let c = centre(rng);
            rect(c, c)
        }
        4 => {
            let c = centre(rng);
            rect(c, Vec2::new(c.x + rng.range(0.0, 20.0), c.y))
        }
        5 => {
            let c = Vec2::new(w, h) * 0.5;
            let points: Vec<Vec2> = (0..9)
                .map(|k| {
                    let a = k as f32 / 9.0 * std::f32::consts::TAU;
                    let r = if k % 2 == 0 { 16.0 } else { 4.0 } * rng.range(0.7, 1.3);
                    c + Vec2::new(a.cos(), a.sin()) * r
                })
                .collect();
            let poly = points.iter().map(|p| p.as_dvec2()).collect();
            (Region::lasso(&points).unwrap(), poly)
        }
        _ => rect(Vec2::splat(-3.0), Vec2::new(w + 3.0, h + 3.0)),
    }
}

/// One case; returns (instances touching the region, visible ones).
fn case(
    seed: u64,
    camera_kind: usize,
    region_kind: usize,
) -> Result<(usize, usize), TestCaseError> {
    let mut rng = Rng::new(seed);
    let n = 10 + rng.below(50);
    let scene = crowd(&mut rng, n, 2.5);
    // Some cameras stand inside the crowd, so that instances cross the
    // near plane and reach behind the eye.
    let distance = if rng.f32() < 0.3 {
        rng.range(0.2, 1.5)
    } else {
        rng.range(4.0, 12.0)
    };
    let camera = random_camera(&mut rng, distance, camera_kind);
    let (region, polygon) = region(&mut rng, region_kind);
    let image = Image {
        camera: &camera,
        width: W,
        height: H,
        near: NEAR as f64,
    };
    let settings = SelectSettings::default()
        .with_near(NEAR)
        .with_mode(SelectMode::Visible);
    let inside = |c: DVec2| select_oracle::in_poly(c, &polygon);
    let hits = select_oracle::visible_hits(&scene, &image, inside);
    let want: BTreeSet<u32> = hits.iter().map(|&(i, _)| i).collect();
    let got: BTreeSet<u32> = scene
        .select(&camera, W, H, &region, &settings)
        .into_iter()
        .map(|i| i.0)
        .collect();
    prop_assert_eq!(&got, &want, "seed {}", seed);
    // The triangles of a visible instance and of a hidden one.
    let touching = select_oracle::touching(&scene, &image, &polygon);
    let hidden = touching.difference(&want).next().copied();
    for id in [want.iter().next().copied(), hidden].into_iter().flatten() {
        let expect: Vec<u32> = hits
            .iter()
            .filter(|&&(i, _)| i == id)
            .map(|&(_, t)| t)
            .collect();
        let tris = scene.select_triangles(&camera, W, H, &region, InstanceId(id), &settings);
        prop_assert_eq!(tris, expect, "triangles of {}, seed {}", id, seed);
    }
    Ok((touching.len(), want.len()))
}

#[test]
fn the_cases_have_hidden_and_visible_instances() {
    // Guards the property test against vacuous cases: over a seeded run,
    // many cases see something and many hide some instance that touches
    // the region.
    let (mut seen, mut hiding) = (0, 0);
    for seed in 0..120u64 {
        let (touching, visible) = case(seed, seed as usize % 3, seed as usize % 7).unwrap();
        seen += (visible > 0) as usize;
        hiding += (touching > visible) as usize;
    }
    assert!(seen >= 45 && hiding >= 35, "{seen} {hiding}");
}

#[test]
fn a_sphere_between_pixel_centres_is_not_visible_and_one_on_a_centre_is() {
    // Orthographic, one pixel per unit: pixel (i, j)'s centre ray runs
    // along -z through x = i + 0.5 - W/2, y = H/2 - j - 0.5.
    let camera = raypick::Camera::look_at(
        Vec3::new(0.0, 0.0, 10.0),
        Vec3::ZERO,
        Vec3::Y,
        raypick::Projection::Orthographic { height: H as f32 },
    )
    .unwrap();
    let mut scene = Scene::new();
    let m = scene.add_model(Model::new(icosphere(2, 0.2, Vec3::ZERO)));
    // Centred on a pixel corner: every centre is 0.707 away, beyond 0.2.
    let between = scene
        .add_instance(m, Affine3A::from_translation(Vec3::new(0.0, 0.0, 0.0)))
        .unwrap();
    // Centred on the centre of pixel (30, 10).
    let on = scene
        .add_instance(
            m,
            Affine3A::from_translation(Vec3::new(
                30.5 - W as f32 / 2.0,
                H as f32 / 2.0 - 10.5,
                0.0,
            )),
        )
        .unwrap();
    let all = Region::rect(Vec2::ZERO, Vec2::new(W as f32, H as f32)).unwrap();
    let settings = SelectSettings::default().with_mode(SelectMode::Visible);
    let got = scene.select(&camera, W, H, &all, &settings);
    assert_eq!(got, vec![on]);
    assert!(scene
        .select_triangles(&camera, W, H, &all, between, &settings)
        .is_empty());
    // A point region on that centre sees it; a point beside it does not.
    let point = |x: f32, y: f32| Region::rect(Vec2::new(x, y), Vec2::new(x, y)).unwrap();
    assert_eq!(
        scene.select(&camera, W, H, &point(30.5, 10.5), &settings),
        vec![on]
    );
    assert!(scene
        .select(&camera, W, H, &point(31.5, 10.5), &settings)
        .is_empty());
}

#[test]
fn an_instance_reaching_behind_the_eye_is_found_outside_its_front_corners() {
    // The eye inside a sphere A whose cube reaches behind it; a small
    // sphere B just in front of the eye hides A in the middle of the image,
    // where A's cube's front corners project, so A shows only around B.
    let camera = raypick::Camera::look_at(
        Vec3::ZERO,
        Vec3::new(0.0, 0.0, -1.0),
        Vec3::Y,
        raypick::Projection::Perspective { fov_y: 1.4 },
    )
    .unwrap();
    let mut scene = Scene::new();
    let m = scene.add_model(Model::new(icosphere(3, 1.0, Vec3::ZERO)));
    let place = |s: f32, z: f32| {
        Affine3A::from_scale_rotation_translation(
            Vec3::splat(s),
            Quat::IDENTITY,
            Vec3::new(0.0, 0.0, z),
        )
    };
    let a = scene.add_instance(m, place(0.5, -0.3)).unwrap();
    let b = scene.add_instance(m, place(0.055, -0.07)).unwrap();
    let all = Region::rect(Vec2::ZERO, Vec2::new(W as f32, H as f32)).unwrap();
    let settings = SelectSettings::default().with_mode(SelectMode::Visible);
    let image = Image {
        camera: &camera,
        width: W,
        height: H,
        near: settings.near as f64,
    };
    let want = select_oracle::visible(&scene, &image, |_| true);
    assert_eq!(want, BTreeSet::from([a.0, b.0]), "the oracle sees both");
    assert_eq!(scene.select(&camera, W, H, &all, &settings), vec![a, b]);
    // A's rays at the image's centre all hit B.
    let middle = Region::rect(Vec2::new(20.0, 14.0), Vec2::new(28.0, 22.0)).unwrap();
    assert_eq!(scene.select(&camera, W, H, &middle, &settings), vec![b]);
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(200))]
    #[test]
    fn visible_agrees_with_one_ray_per_pixel_centre(
        seed in any::<u64>(), camera in 0usize..3, region in 0usize..7,
    ) {
        case(seed, camera, region)?;
    }
}
