//! The measuring subcommands write to `--out-dir` (by default
//! `./raypick-out/`), try it before they measure, and say what they wrote;
//! progress is drawn on a terminal and nowhere else.

mod support;

use std::path::{Path, PathBuf};
use std::process::Command;
use std::time::{Duration, Instant};

use support::{one_line_error, stderr, stdout};

/// The measuring subcommands, each of which takes minutes at full size.
const MEASURING: [&[&str]; 4] = [
    &["bench"],
    &["accuracy"],
    &["accuracy", "--tangents"],
    &["idbuffer", "--bench"],
];

fn temp_dir(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("raypick-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

/// Runs `raypick args` in the folder `cwd`.
fn raypick_in(cwd: &Path, args: &[&str]) -> std::process::Output {
    Command::new(env!("CARGO_BIN_EXE_raypick"))
        .args(args)
        .current_dir(cwd)
        .output()
        .expect("runs")
}

#[test]
fn an_out_dir_that_cannot_be_written_fails_before_the_measurement() {
    let dir = temp_dir("out-dir-bad");
    let file = dir.join("a-file");
    std::fs::write(&file, "not a folder").unwrap();
    let below_file = file.join("sub");
    for command in MEASURING {
        for (out_dir, what) in [
            (file.to_str().unwrap(), "not a folder"),
            (below_file.to_str().unwrap(), "cannot make the folder"),
        ] {
            let args = [command, &["--out-dir", out_dir]].concat();
            let start = Instant::now();
            one_line_error(
                &raypick_in(&dir, &args),
                1,
                &[&format!("--out-dir {out_dir}: {what}")],
            );
            assert!(
                start.elapsed() < Duration::from_secs(10),
                "{args:?} measured first"
            );
        }
    }
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn the_default_out_dir_is_raypick_out_in_the_current_folder() {
    // A file where the default folder would be: every measuring command
    // names it at once, and none writes a docs/ folder.
    let dir = temp_dir("out-dir-default");
    std::fs::write(dir.join("raypick-out"), "in the way").unwrap();
    for command in MEASURING {
        let start = Instant::now();
        one_line_error(
            &raypick_in(&dir, command),
            1,
            &["--out-dir raypick-out: not a folder"],
        );
        assert!(start.elapsed() < Duration::from_secs(10), "{command:?}");
    }
    assert!(!dir.join("docs").exists());
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn a_measurement_writes_to_its_out_dir_and_says_so() {
    let dir = temp_dir("out-dir-written");
    let out_dir = dir.join("made/for/it");
    let out_dir_text = out_dir.to_str().unwrap();
    let text = raypick_in(
        &dir,
        &[
            "accuracy",
            "--tangents",
            "--quick",
            "--out-dir",
            out_dir_text,
        ],
    );
    assert!(text.status.success(), "{}", stderr(&text));
    let chart = out_dir.join("tangents.svg");
    let last = stdout(&text).lines().last().unwrap_or_default().to_string();
    assert_eq!(last, format!("wrote {}", chart.display()));
    let svg = std::fs::read_to_string(&chart).unwrap();
    assert!(svg.contains("<svg"), "{}", &svg[..svg.len().min(200)]);
    // With --json, standard output is JSON lines only; the note goes to
    // standard error.
    std::fs::remove_file(&chart).unwrap();
    let json = raypick_in(
        &dir,
        &[
            "accuracy",
            "--tangents",
            "--quick",
            "--json",
            "--out-dir",
            out_dir_text,
        ],
    );
    assert!(json.status.success(), "{}", stderr(&json));
    for line in stdout(&json).lines() {
        support::json(line);
    }
    assert_eq!(
        stderr(&json).trim_end(),
        format!("raypick: wrote {}", chart.display())
    );
    assert!(chart.exists());
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn progress_is_drawn_on_a_terminal_and_not_in_a_pipe() {
    let dir = temp_dir("progress");
    let png = dir.join("tall.png");
    let render = format!(
        "{} render --size 64,1200 --out {}",
        env!("CARGO_BIN_EXE_raypick"),
        png.display()
    );
    // Rendering, piped: only the line asked for.
    let piped = Command::new("sh").args(["-c", &render]).output().unwrap();
    assert!(piped.status.success(), "{}", stderr(&piped));
    assert_eq!(stderr(&piped), "");
    assert_eq!(stdout(&piped), format!("wrote {}\n", png.display()));
    // On a terminal (util-linux `script` gives the command one): the bar.
    let tty = Command::new("script")
        .args(["-qec", &render, "/dev/null"])
        .output()
        .expect("util-linux script");
    assert!(tty.status.success(), "{}", stderr(&tty));
    let screen = stdout(&tty);
    assert!(screen.contains("render rows ["), "{screen}");
    assert!(screen.contains("/1200"), "{screen}");
    // A scene file of 16 MB or more loads under a spinner, on a terminal only.
    let big = dir.join("big.obj");
    let mut obj = String::with_capacity(17_000_000);
    for i in 0..560_000 {
        obj.push_str(&format!("v 0.123456 0.654321 {}.11111\n", i % 1000));
    }
    obj.push_str("f 1 2 3\n");
    std::fs::write(&big, obj).unwrap();
    let scene = format!("{} scene {}", env!("CARGO_BIN_EXE_raypick"), big.display());
    let tty = Command::new("script")
        .args(["-qec", &scene, "/dev/null"])
        .output()
        .unwrap();
    assert!(tty.status.success(), "{}", stderr(&tty));
    let loading = format!("loading {} (16 MB)", big.display());
    assert!(stdout(&tty).contains(&loading), "{}", stdout(&tty));
    let piped = Command::new("sh").args(["-c", &scene]).output().unwrap();
    assert!(piped.status.success(), "{}", stderr(&piped));
    assert_eq!(stderr(&piped), "");
    assert!(stdout(&piped).starts_with("1 models, 1 instances"));
    std::fs::remove_dir_all(&dir).ok();
}
