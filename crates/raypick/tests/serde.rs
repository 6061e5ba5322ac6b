//! The `serde` feature: hits, frames, rays, ids and sources round-trip
//! through JSON unchanged, and read as the command's JSON does (a `Hit`'s
//! short record flattened into it, `Source` as `null`, `{"model": k}` or
//! `{"node": n, "primitive": p}`).
#![cfg(feature = "serde")]

use raypick::glam::Vec3;
use raypick::{default_scene, Hit, Ray, RayCastSettings, RayHit, Source};

#[test]
fn hits_round_trip_through_json_bit_for_bit() {
    let scene = default_scene();
    let settings = RayCastSettings::default();
    let mut hits = 0;
    for i in 0..200 {
        let x = -6.0 + 0.06 * i as f32;
        let ray = Ray::new(Vec3::new(x, 0.8, 10.0), Vec3::new(0.01, -0.02, -1.0));
        let ray_back: Ray = serde_json::from_str(&serde_json::to_string(&ray).unwrap()).unwrap();
        assert_eq!(ray_back, ray);
        let Some(hit) = scene.cast_ray(&ray, &settings) else {
            continue;
        };
        hits += 1;
        let json = serde_json::to_string(&hit).unwrap();
        let back: Hit = serde_json::from_str(&json).unwrap();
        // serde_json writes the shortest string that reads back to the same
        // f32, so equality is exact.
        assert_eq!(back, hit, "{json}");
        let bare = scene.cast_ray_bare(&ray, &settings).unwrap();
        let back: RayHit = serde_json::from_str(&serde_json::to_string(&bare).unwrap()).unwrap();
        assert_eq!(back, bare);
        // The short record is flattened into the hit's object.
        let value: serde_json::Value = serde_json::from_str(&json).unwrap();
        for key in [
            "instance",
            "triangle",
            "t",
            "u",
            "v",
            "geometric_normal",
            "point",
            "frame",
        ] {
            assert!(value.get(key).is_some(), "{key} missing from {json}");
        }
        assert!(value.get("ray_hit").is_none(), "{json}");
    }
    assert!(hits > 50, "{hits} hits");
}

#[test]
fn sources_read_as_the_command_writes_them() {
    let cases = [
        (Source::Code, "null"),
        (Source::Model { model: 3 }, r#"{"model":3}"#),
        (
            Source::Gltf {
                node: 5,
                primitive: 1,
            },
            r#"{"node":5,"primitive":1}"#,
        ),
    ];
    for (source, json) in cases {
        assert_eq!(serde_json::to_string(&source).unwrap(), json);
        assert_eq!(serde_json::from_str::<Source>(json).unwrap(), source);
    }
}
