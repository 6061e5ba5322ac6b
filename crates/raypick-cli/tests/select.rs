//! `raypick select`, `raypick snap` and `pick --cycle`: the JSON the issue
//! specifies, checked against the library's queries on the same camera
//! (`select` and `snap`) and against `cast_ray_all` deduplicated by hand
//! (`--cycle`), and bad input as one line with a non-zero exit.

use std::process::Output;

use glam::{Vec2, Vec3};
use raypick::select::{Feature, SnapSettings};
use raypick::{
    default_scene, Camera, Projection, RayCastSettings, Region, SelectMode, SelectSettings,
};

mod support;

use support::json_of as json;

fn raypick(args: &[&str]) -> Output {
    support::raypick(args, "")
}

const CAMERA: [&str; 6] = [
    "--eye", "10,1,0.5", "--target", "0,0.6,0", "--size", "640,480",
];

fn camera() -> Camera {
    // The command's --fov default: 45 degrees.
    Camera::look_at(
        Vec3::new(10.0, 1.0, 0.5),
        Vec3::new(0.0, 0.6, 0.0),
        Vec3::Y,
        Projection::Perspective {
            fov_y: 45f32.to_radians(),
        },
    )
    .unwrap()
}

#[test]
fn select_prints_the_mode_and_the_ids_the_library_selects() {
    let scene = default_scene();
    let cases: [(&str, &str, Region); 2] = [
        (
            "--rect",
            "200,150,440,330",
            Region::rect(Vec2::new(200.0, 150.0), Vec2::new(440.0, 330.0)).unwrap(),
        ),
        (
            "--lasso",
            "100,100;540,100;320,240;540,380;100,380",
            Region::lasso(&[
                Vec2::new(100.0, 100.0),
                Vec2::new(540.0, 100.0),
                Vec2::new(320.0, 240.0),
                Vec2::new(540.0, 380.0),
                Vec2::new(100.0, 380.0),
            ])
            .unwrap(),
        ),
    ];
    for (flag, value, region) in &cases {
        for mode in [
            SelectMode::Touching,
            SelectMode::Enclosed,
            SelectMode::Visible,
        ] {
            let v = json(&raypick(
                &[
                    &["select", flag, value, "--mode", mode.name(), "--json"][..],
                    &CAMERA,
                ]
                .concat(),
            ));
            let want: Vec<u32> = scene
                .select(
                    &camera(),
                    640,
                    480,
                    region,
                    &SelectSettings::default().with_mode(mode),
                )
                .iter()
                .map(|i| i.0)
                .collect();
            assert_eq!(v["mode"], mode.name());
            assert_eq!(
                v["instances"],
                serde_json::json!(want),
                "{flag} {}",
                mode.name()
            );
        }
    }
}

#[test]
fn pick_cycle_k_is_the_kth_distinct_instance_along_the_ray() {
    let scene = default_scene();
    let ray = camera().ray_through_pixel(320.0, 240.0, 640, 480);
    let mut order: Vec<(f32, u32)> = Vec::new();
    for h in scene.cast_ray_all(&ray, &RayCastSettings::default()) {
        match order.iter_mut().find(|(_, id)| *id == h.instance.0) {
            Some(e) => e.0 = e.0.min(h.t),
            None => order.push((h.t, h.instance.0)),
        }
    }
    order.sort_by(|a, b| a.0.total_cmp(&b.0).then(a.1.cmp(&b.1)));
    assert!(
        order.len() >= 2,
        "the camera looks along the row of teapots"
    );
    for k in 0..order.len() + 1 {
        let k_text = k.to_string();
        let v = json(&raypick(
            &[
                &["pick", "--pixel", "320,240", "--cycle", &k_text, "--json"][..],
                &CAMERA,
            ]
            .concat(),
        ));
        assert_eq!(v["instance"], order[k % order.len()].1, "k = {k}");
        assert_eq!(v["hit"], true);
    }
}

#[test]
fn snap_prints_the_feature_the_library_finds_or_no_hit() {
    let scene = default_scene();
    for (to, key) in [("vertex", "vertex"), ("edge", "edge"), ("face", "triangle")] {
        let v = json(&raypick(
            &[
                &[
                    "snap", "--pixel", "330,250", "--radius", "12", "--to", to, "--json",
                ][..],
                &CAMERA,
            ]
            .concat(),
        ));
        let snap = raypick::select::Snap::Vertex;
        let s = SnapSettings::default().with_radius(12.0).with_to(match to {
            "vertex" => snap,
            "edge" => raypick::select::Snap::Edge,
            _ => raypick::select::Snap::Face,
        });
        let want = scene
            .snap(&camera(), 330.0, 250.0, 640, 480, &s)
            .expect("a feature near the centre");
        assert_eq!(v["hit"], true);
        assert_eq!(v["kind"], to);
        assert_eq!(v["instance"], want.instance.0);
        let feature = match want.feature {
            Feature::Vertex(i) | Feature::Face(i) => serde_json::json!(i),
            Feature::Edge(e) => serde_json::json!(e),
        };
        assert_eq!(v[key], feature);
        assert_eq!(v["point"].as_array().unwrap().len(), 3);
        assert!(v["pixel_distance"].as_f64().unwrap() <= 12.0);
    }
    let none = json(&raypick(
        &[
            &["snap", "--pixel", "2,2", "--radius", "1", "--json"][..],
            &CAMERA,
        ]
        .concat(),
    ));
    assert_eq!(none, serde_json::json!({ "hit": false }));
}

#[test]
fn bad_regions_and_radii_give_one_line_and_a_non_zero_exit() {
    for args in [
        &["select", "--rect", "1,2,3"][..],
        &["select", "--lasso", "1,x"],
        &["select", "--lasso", ";"],
        &["select"],
        &["select", "--rect", "0,0,1,1", "--lasso", "1,1"],
        &["snap", "--pixel", "1,1", "--radius", "nan"],
        &["snap", "--pixel", "1,1", "--radius", "-3"],
        &[
            "pick",
            "--pixel",
            "1,1",
            "--cycle",
            "0",
            "--method",
            "id-buffer",
        ],
    ] {
        let out = raypick(args);
        assert!(!out.status.success(), "{args:?}");
        let err = String::from_utf8_lossy(&out.stderr);
        assert_eq!(err.lines().count(), 1, "{args:?}: {err}");
        assert!(err.starts_with("raypick: "), "{err}");
    }
}
