//! `raypick pick --method id-buffer` and `raypick idbuffer`: the same JSON
//! object as a ray pick (fields the method cannot give left out), and the
//! false-colour picture.

use std::process::Output;

mod support;

use support::json_of as json;

fn raypick(args: &[&str]) -> Output {
    support::raypick(args, "")
}

const CAMERA: [&str; 6] = [
    "--eye", "1,2,12", "--target", "0,0.7,0", "--size", "640,480",
];

fn pick(extra: &[&str]) -> serde_json::Value {
    json(&raypick(
        &[
            &["pick", "--pixel", "330.5,250.5", "--json"][..],
            &CAMERA,
            extra,
        ]
        .concat(),
    ))
}

#[test]
fn an_id_buffer_pick_is_the_ray_pick_s_object() {
    // Oracle: the ray method at the same pixel centre. The same keys, the
    // same instance and triangle, the point within f32 rounding.
    let ray = pick(&[]);
    let ids = pick(&["--method", "id-buffer"]);
    let keys = |v: &serde_json::Value| {
        let mut k: Vec<String> = v.as_object().unwrap().keys().cloned().collect();
        k.sort();
        k
    };
    assert_eq!(keys(&ray), keys(&ids));
    for key in [
        "ray",
        "hit",
        "instance",
        "source",
        "triangle",
        "normal",
        "front_face",
    ] {
        assert_eq!(ray[key], ids[key], "{key}");
    }
    for (a, b) in ray["point"]
        .as_array()
        .unwrap()
        .iter()
        .zip(ids["point"].as_array().unwrap())
    {
        assert!(
            (a.as_f64().unwrap() - b.as_f64().unwrap()).abs() < 1e-4,
            "{ray} {ids}"
        );
    }
    // Without barycentrics: no point, nothing built from it.
    let bare = pick(&["--method", "id-buffer", "--no-barycentrics"]);
    for key in [
        "t",
        "u",
        "v",
        "point",
        "uv",
        "shading_normal",
        "tangent",
        "bitangent",
        "handedness",
    ] {
        assert!(bare.get(key).is_none(), "{key} in {bare}");
    }
    for key in ["instance", "source", "triangle", "normal", "front_face"] {
        assert_eq!(bare[key], ray[key], "{key}");
    }
    // A miss is a miss.
    let miss = json(&raypick(&[
        "pick",
        "--pixel",
        "2,2",
        "--method",
        "id-buffer",
        "--json",
    ]));
    assert_eq!(miss, serde_json::json!({"ray": 0, "hit": false}));
}

#[test]
fn idbuffer_writes_a_false_colour_png_and_says_what_it_shows() {
    let dir = std::env::temp_dir().join(format!("raypick-idbuffer-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let png = dir.join("ids.png");
    let v = json(&raypick(&[
        "idbuffer",
        "--size",
        "120,90",
        "--color-by",
        "instance",
        "--json",
        "--out",
        png.to_str().unwrap(),
    ]));
    assert_eq!(
        (v["width"].as_u64(), v["height"].as_u64()),
        (Some(120), Some(90))
    );
    assert_eq!(v["instances"], serde_json::json!([0, 1, 2]));
    assert!(v["covered"].as_u64().unwrap() > 200, "{v}");
    let bytes = std::fs::read(&png).unwrap();
    assert_eq!(&bytes[..8], b"\x89PNG\r\n\x1a\n");
    // Culling and a near plane beyond the scene: nothing shown.
    let far = json(&raypick(&[
        "idbuffer",
        "--size",
        "40,30",
        "--near",
        "1000",
        "--cull",
        "--json",
        "--out",
        png.to_str().unwrap(),
    ]));
    assert_eq!(far["covered"], 0);
    let bad = raypick(&["idbuffer", "--size", "0,10", "--out", png.to_str().unwrap()]);
    assert!(!bad.status.success());
    assert_eq!(
        String::from_utf8_lossy(&bad.stderr).trim().lines().count(),
        1
    );
    std::fs::remove_dir_all(&dir).ok();
}
