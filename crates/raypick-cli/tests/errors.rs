//! Every error is one line that names the flag or file at fault and says
//! what is wrong with it.

mod support;

use std::time::{Duration, Instant};

use support::{one_line_error, raypick, stderr};

#[test]
fn a_missing_required_argument_is_named() {
    for (args, name) in [
        (vec!["pick"], "--pixel <X,Y>"),
        (vec!["drag", "--pixel", "1,1"], "--to <X2,Y2>"),
        (
            vec!["pick", "--pixel", "1,1", "--eye", "1,2,3"],
            "--target <x,y,z>",
        ),
        (vec!["cast"], "--rays <FILE|->"),
    ] {
        one_line_error(&raypick(&args, ""), 2, &["not provided", name]);
    }
}

#[test]
fn raypick_alone_prints_the_usage() {
    let out = raypick(&[], "");
    assert_eq!(out.status.code(), Some(2));
    let err = stderr(&out);
    assert!(err.contains("Usage: raypick <COMMAND>"), "{err}");
    for sub in [
        "pick", "cast", "scene", "drag", "render", "bench", "accuracy",
    ] {
        assert!(
            err.contains(&format!("\n  {sub} ")),
            "{sub} not listed: {err}"
        );
    }
}

#[test]
fn a_field_of_view_outside_0_to_180_degrees_names_fov_and_the_range() {
    for fov in [
        "0", "-0", "nan", "inf", "-inf", "1000", "180", "-45", "1e40", "x",
    ] {
        let arg = format!("--fov={fov}");
        one_line_error(
            &raypick(&["pick", "--pixel", "1,1", &arg], ""),
            2,
            &["--fov", "between 0 and 180"],
        );
    }
    // Just inside the range is a camera.
    for fov in ["0.001", "179.9"] {
        let out = raypick(&["pick", "--pixel", "400,300", "--fov", fov], "");
        assert!(out.status.success(), "--fov {fov}: {}", stderr(&out));
    }
}

#[test]
fn a_bad_output_path_is_one_line_naming_it() {
    for (path, what) in [
        ("/nonexistent/x.png", "folder /nonexistent does not exist"),
        ("noext", "ending in .png"),
        ("picture.jpg", "ending in .png"),
        ("/", "ending in .png"),
    ] {
        for cmd in ["render", "idbuffer"] {
            let err = one_line_error(
                &raypick(&[cmd, "--size", "8,8", "--out", path], ""),
                1,
                &[&format!("--out {path}: "), what],
            );
            assert!(!err.contains("Os {") && !err.contains("Error("), "{err}");
        }
    }
}

#[test]
fn an_image_over_the_size_limit_is_refused_before_it_is_drawn() {
    for (args, words) in [
        (
            vec!["render", "--size", "100000,100000"],
            vec!["--size", "from 1 to 16384"],
        ),
        (
            vec!["render", "--size", "16384,16384"],
            vec!["--size", "more than the 33554432"],
        ),
        (
            vec!["idbuffer", "--size", "10000,10000"],
            vec!["--size", "more than the 33554432"],
        ),
    ] {
        let start = Instant::now();
        one_line_error(&raypick(&args, ""), 2, &words);
        assert!(start.elapsed() < Duration::from_secs(5), "{args:?}");
    }
    // Figure 4 puts six panels of --size in a 3×2 grid.
    let png = std::env::temp_dir().join(format!("raypick-too-big-{}.png", std::process::id()));
    let start = Instant::now();
    one_line_error(
        &raypick(
            &[
                "render",
                "--figure4",
                "--size",
                "4000,3000",
                "--out",
                png.to_str().unwrap(),
            ],
            "",
        ),
        1,
        &["--figure4 --size 4000,3000", "more than the 33554432"],
    );
    assert!(start.elapsed() < Duration::from_secs(5));
    assert!(!png.exists(), "{} was created", png.display());
}

#[test]
fn a_degenerate_camera_names_the_flags() {
    one_line_error(
        &raypick(
            &[
                "pick", "--pixel", "1,1", "--eye", "0,0,5", "--target", "0,0,5",
            ],
            "",
        ),
        1,
        &["--eye and --target are the same point 0,0,5"],
    );
    one_line_error(
        &raypick(
            &[
                "pick", "--pixel", "1,1", "--eye", "0,3,0", "--target", "0,0,0",
            ],
            "",
        ),
        1,
        &["--up 0,1,0 is parallel to the view direction 0,-3,0"],
    );
    one_line_error(
        &raypick(&["pick", "--pixel", "1,1", "--up", "0,0,0"], ""),
        2,
        &["--up", "zero vector"],
    );
}

#[test]
fn a_bad_ray_line_names_the_file_and_the_line() {
    one_line_error(
        &raypick(&["cast", "--rays", "-"], "0 0 5 0 0 -1\n\n1 2 3\n"),
        1,
        &["--rays standard input, line 3: expected 6 or 8 numbers"],
    );
    one_line_error(
        &raypick(&["cast", "--rays", "-"], "0 0 5 0 0 x\n"),
        1,
        &["line 1: 'x' is not a number"],
    );
    one_line_error(
        &raypick(&["cast", "--rays", "/nonexistent/rays.txt"], ""),
        1,
        &["--rays /nonexistent/rays.txt: "],
    );
    let start = Instant::now();
    one_line_error(
        &raypick(&["cast", "--rays", "/dev/zero"], ""),
        1,
        &["--rays /dev/zero, line 1: longer than 4096 bytes"],
    );
    assert!(start.elapsed() < Duration::from_secs(5));
}

#[test]
fn a_scene_that_cannot_be_read_is_named() {
    one_line_error(
        &raypick(&["scene", "/nonexistent/scene.glb"], ""),
        1,
        &["/nonexistent/scene.glb: "],
    );
    one_line_error(
        &raypick(&["scene", "/etc/hostname"], ""),
        1,
        &["/etc/hostname: "],
    );
}

#[test]
fn bench_models_required_but_absent_is_an_error_before_any_measurement() {
    let dir = std::env::temp_dir().join(format!("raypick-no-models-{}", std::process::id()));
    for args in [
        ["bench", "--quick", "--models"],
        ["bench", "--quick", "--presets"],
    ] {
        let start = Instant::now();
        let out = std::process::Command::new(env!("CARGO_BIN_EXE_raypick"))
            .args(args)
            .arg("--out-dir")
            .arg(&dir)
            .env("RAYPICK_MODELS", dir.join("absent"))
            .env("RAYPICK_REQUIRE_MODELS", "1")
            .output()
            .expect("runs");
        one_line_error(
            &out,
            1,
            &["absent", "not found", "RAYPICK_REQUIRE_MODELS=1"],
        );
        // Before the ladder (which takes minutes in a debug build).
        assert!(start.elapsed() < Duration::from_secs(20), "{args:?}");
    }
    let _ = std::fs::remove_dir_all(&dir);
}
