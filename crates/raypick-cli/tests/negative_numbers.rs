//! Every numeric flag takes a value with a leading minus (`--eye -3,2,10`,
//! not only `--eye=-3,2,10`): the value reaches its parser, which accepts
//! it or says what is wrong with it, never "unexpected argument '-3'".

mod support;

use support::{json_of, one_line_error, raypick};

fn components(v: &serde_json::Value) -> [f64; 3] {
    let a = v.as_array().unwrap_or_else(|| panic!("not an array: {v}"));
    [0, 1, 2].map(|i| a[i].as_f64().unwrap())
}

#[test]
fn a_negative_eye_is_parsed_as_the_eye() {
    let spaced = json_of(&raypick(
        &[
            "pick",
            "--eye",
            "-3,2,10",
            "--target",
            "-0.5,0.7,-0",
            "--pixel",
            "400,300",
            "--json",
        ],
        "",
    ));
    let joined = json_of(&raypick(
        &[
            "pick",
            "--eye=-3,2,10",
            "--target=-0.5,0.7,-0",
            "--pixel=400,300",
            "--json",
        ],
        "",
    ));
    assert_eq!(spaced, joined);
    assert_eq!(spaced["hit"], true, "{spaced}");
    // The ray starts at the eye: the hit point is t away from (-3, 2, 10).
    let p = components(&spaced["point"]);
    let d = ((p[0] + 3.0).powi(2) + (p[1] - 2.0).powi(2) + (p[2] - 10.0).powi(2)).sqrt();
    let t = spaced["t"].as_f64().unwrap();
    assert!((d - t).abs() < 1e-4 * t, "|point - eye| = {d}, t = {t}");
}

#[test]
fn a_negative_up_turns_the_picture_upside_down() {
    // With up = -y the image is the +y image turned by 180°: pixel (x, y)
    // shows what pixel (W - x, H - y) showed.
    let camera = [
        "--eye", "0,1,12", "--target", "0,0.7,0", "--size", "800,600",
    ];
    for (x, y) in [
        (400.0, 300.0),
        (380.0, 320.0),
        (200.0, 320.0),
        (600.0, 320.0),
    ] {
        let pick = |up: &str, px: f64, py: f64| {
            let pixel = format!("{px},{py}");
            json_of(&raypick(
                &[
                    &["pick", "--json", "--up", up, "--pixel", &pixel][..],
                    &camera,
                ]
                .concat(),
                "",
            ))
        };
        let up = pick("0,1,0", x, y);
        let down = pick("-0,-1,-0", 800.0 - x, 600.0 - y);
        assert_eq!(up["hit"], true, "({x}, {y}): {up}");
        assert_eq!(
            (&down["instance"], &down["triangle"]),
            (&up["instance"], &up["triangle"]),
            "({x}, {y})"
        );
        let (a, b) = (components(&down["point"]), components(&up["point"]));
        for k in 0..3 {
            assert!((a[k] - b[k]).abs() < 1e-4, "({x}, {y}): {a:?} {b:?}");
        }
    }
}

#[test]
fn a_drag_may_end_at_negative_pixels() {
    let v = json_of(&raypick(
        &["drag", "--pixel", "400,300", "--to", "-40,-25", "--json"],
        "",
    ));
    assert!(v["instance"].is_u64(), "{v}");
    assert_ne!(v["before"], v["after"], "{v}");
}

#[test]
fn negative_values_are_parsed_then_refused_by_name() {
    for (args, code, words) in [
        (
            vec!["pick", "--pixel", "-5,-5"],
            1,
            vec!["--pixel -5,-5", "outside the 800×600 image"],
        ),
        (
            vec!["drag", "--pixel", "-5,3", "--to", "1,1"],
            1,
            vec!["--pixel -5,3", "outside"],
        ),
        (
            vec!["pick", "--pixel", "1,1", "--fov", "-45"],
            2,
            vec!["'-45'", "--fov", "between 0 and 180"],
        ),
        (
            vec!["pick", "--pixel", "1,1", "--size", "-5,10"],
            2,
            vec!["--size", "from 1 to"],
        ),
        (
            vec!["idbuffer", "--near", "-1", "--out", "/nonexistent/x.png"],
            2,
            vec!["--near", "0 or more"],
        ),
        (
            vec!["crosscheck", "--rays", "-3"],
            2,
            vec!["--rays", "whole number"],
        ),
        (
            vec!["crosscheck", "--seed", "-1"],
            2,
            vec!["--seed", "whole number"],
        ),
    ] {
        let err = one_line_error(&raypick(&args, ""), code, &words);
        assert!(!err.contains("unexpected argument"), "{args:?}: {err}");
    }
}
