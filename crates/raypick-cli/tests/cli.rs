//! The command line contract (README, "The command"): field names, one-line errors,
//! `pick --json` equal to a line of `cast --json` for the same ray.

use std::io::Write;
use std::process::{Command, Output, Stdio};

fn raypick(args: &[&str], stdin: &str) -> Output {
    let mut child = Command::new(env!("CARGO_BIN_EXE_raypick"))
        .args(args)
        .stdin(Stdio::piped())
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .expect("runs");
    child
        .stdin
        .take()
        .expect("stdin")
        .write_all(stdin.as_bytes())
        .expect("write");
    child.wait_with_output().expect("waits")
}

fn json(line: &str) -> serde_json::Value {
    serde_json::from_str(line).unwrap_or_else(|e| panic!("{e}: {line}"))
}

#[test]
fn pick_json_is_a_cast_line_for_the_same_ray() {
    let camera = [
        "--eye", "1,2,12", "--target", "0,0.7,0", "--size", "640,480",
    ];
    let pick = raypick(
        &[&["pick", "--pixel", "330,250", "--json"][..], &camera].concat(),
        "",
    );
    assert!(
        pick.status.success(),
        "{}",
        String::from_utf8_lossy(&pick.stderr)
    );
    let p = json(String::from_utf8_lossy(&pick.stdout).trim());
    for key in [
        "ray",
        "hit",
        "instance",
        "source",
        "triangle",
        "t",
        "u",
        "v",
        "point",
        "normal",
        "front_face",
        "uv",
        "tangent",
        "bitangent",
        "handedness",
    ] {
        assert!(p.get(key).is_some(), "missing {key}: {p}");
    }
    assert_eq!(p["source"], serde_json::json!({"model": 0}));
    // Rebuild the same ray with the library's camera and cast it through the CLI.
    let cam = raypick::Camera::look_at(
        glam::Vec3::new(1.0, 2.0, 12.0),
        glam::Vec3::new(0.0, 0.7, 0.0),
        glam::Vec3::Y,
        raypick::Projection::Perspective {
            fov_y: 45f32.to_radians(),
        },
    )
    .unwrap();
    let r = cam.ray_through_pixel(330.0, 250.0, 640, 480);
    let line = format!(
        "{:e} {:e} {:e} {:e} {:e} {:e}\n0 100 0 0 1 0\n",
        r.origin.x, r.origin.y, r.origin.z, r.direction.x, r.direction.y, r.direction.z
    );
    let cast = raypick(&["cast", "--rays", "-", "--json"], &line);
    assert!(
        cast.status.success(),
        "{}",
        String::from_utf8_lossy(&cast.stderr)
    );
    let out = String::from_utf8_lossy(&cast.stdout);
    let lines: Vec<_> = out.lines().collect();
    assert_eq!(lines.len(), 2);
    assert_eq!(json(lines[0]), p);
    assert_eq!(json(lines[1]), serde_json::json!({"ray": 1, "hit": false}));
}

#[test]
fn all_hits_are_sorted_along_the_ray() {
    // Through all three teapots along x.
    let out = raypick(
        &["cast", "--rays", "-", "--json", "--all"],
        "-10 0.7 0 1 0 0\n",
    );
    let v = json(String::from_utf8_lossy(&out.stdout).trim());
    let hits = v["hits"].as_array().expect("hits");
    assert!(hits.len() >= 6, "{v}");
    let ts: Vec<f64> = hits.iter().map(|h| h["t"].as_f64().unwrap()).collect();
    assert!(ts.windows(2).all(|w| w[0] <= w[1]), "{ts:?}");
}

#[test]
fn bad_input_gives_one_line_and_a_non_zero_exit() {
    for (args, stdin) in [
        (vec!["pick", "--pixel", "4x3"], ""),
        (vec!["pick"], ""),
        (vec!["pick", "--pixel", "1,1", "--size", "0,10"], ""),
        (
            vec![
                "pick", "--pixel", "1,1", "--eye", "0,0,5", "--target", "0,0,5",
            ],
            "",
        ),
        (vec!["cast", "--rays", "-"], "1 2 3\n"),
        (vec!["cast", "--rays", "-"], "a b c d e f\n"),
        (vec!["cast", "--rays", "/nonexistent/rays.txt"], ""),
        (vec!["scene", "/nonexistent/scene.glb"], ""),
        (vec!["frobnicate"], ""),
    ] {
        let out = raypick(&args, stdin);
        let err = String::from_utf8_lossy(&out.stderr);
        assert!(!out.status.success(), "{args:?} succeeded");
        assert_eq!(err.trim().lines().count(), 1, "{args:?}: {err}");
        assert!(err.starts_with("raypick: "), "{args:?}: {err}");
        assert!(!err.contains("panicked"), "{args:?}: {err}");
    }
}

#[test]
fn nan_and_zero_rays_miss_without_failing() {
    let out = raypick(
        &["cast", "--rays", "-", "--json"],
        "0 0 10 0 0 0\nNaN 0 0 1 0 0\n0 1 10 0 0 -1 5 4\n",
    );
    assert!(out.status.success());
    for line in String::from_utf8_lossy(&out.stdout).lines() {
        assert_eq!(json(line)["hit"], false, "{line}");
    }
}

#[test]
fn drag_turns_the_picked_instance_in_place() {
    let out = raypick(
        &["drag", "--pixel", "400,300", "--to", "430,280", "--json"],
        "",
    );
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let v = json(String::from_utf8_lossy(&out.stdout).trim());
    let before: Vec<f64> = v["before"]
        .as_array()
        .unwrap()
        .iter()
        .map(|x| x.as_f64().unwrap())
        .collect();
    let after: Vec<f64> = v["after"]
        .as_array()
        .unwrap()
        .iter()
        .map(|x| x.as_f64().unwrap())
        .collect();
    assert_eq!((before.len(), after.len()), (12, 12));
    assert_eq!(before[9..], after[9..], "translation untouched");
    assert_ne!(before[..9], after[..9], "rotation changed");
    let miss = raypick(&["drag", "--pixel", "2,2", "--to", "30,30", "--json"], "");
    assert!(miss.status.success());
    assert_eq!(
        json(String::from_utf8_lossy(&miss.stdout).trim())["hit"],
        false
    );
}
