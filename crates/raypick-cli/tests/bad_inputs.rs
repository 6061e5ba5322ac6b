//! A battery of bad inputs (flags, files, rays) run against the built
//! command, independent of the tests of each fix: every case ends, within
//! a time limit and under a 4 GiB address-space limit, in a result (exit 0)
//! or in one line on standard error and a non-zero exit; never a panic, an
//! abort, a hang, or a NaN or infinity in the output.

use std::io::{Read, Write};
use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

/// Longest a case may take.
const TIME_LIMIT: Duration = Duration::from_secs(30);
/// Address space a case may use, KiB (`ulimit -v`): 4 GiB.
const MEMORY_LIMIT_KIB: u64 = 4 * 1024 * 1024;

/// How a case ended.
struct Ended {
    code: Option<i32>,
    stdout: String,
    stderr: String,
}

/// Runs `raypick args` with `stdin` under the limits; `None` when it did
/// not end in time (it is killed).
fn run(args: &[String], stdin: &[u8], cwd: &Path) -> Option<Ended> {
    let mut child = Command::new("sh")
        .arg("-c")
        .arg(format!(
            "ulimit -v {MEMORY_LIMIT_KIB} && exec \"$0\" \"$@\""
        ))
        .arg(env!("CARGO_BIN_EXE_raypick"))
        .args(args)
        .current_dir(cwd)
        .stdin(Stdio::piped())
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .expect("runs");
    let mut input = child.stdin.take().expect("stdin");
    let stdin = stdin.to_vec();
    let feeder = std::thread::spawn(move || {
        let _ = input.write_all(&stdin);
    });
    let mut out = child.stdout.take().expect("stdout");
    let mut err = child.stderr.take().expect("stderr");
    let reader = std::thread::spawn(move || {
        let mut s = Vec::new();
        let _ = out.read_to_end(&mut s);
        s
    });
    let err_reader = std::thread::spawn(move || {
        let mut s = Vec::new();
        let _ = err.read_to_end(&mut s);
        s
    });
    let start = Instant::now();
    let status = loop {
        if let Some(status) = child.try_wait().expect("waits") {
            break Some(status);
        }
        if start.elapsed() > TIME_LIMIT {
            let _ = child.kill();
            let _ = child.wait();
            break None;
        }
        std::thread::sleep(Duration::from_millis(20));
    };
    let _ = feeder.join();
    let stdout = String::from_utf8_lossy(&reader.join().unwrap()).into_owned();
    let stderr = String::from_utf8_lossy(&err_reader.join().unwrap()).into_owned();
    status.map(|s| Ended {
        code: s.code(),
        stdout,
        stderr,
    })
}

/// What is wrong with how a case ended, if anything.
fn judge(ended: &Ended) -> Option<String> {
    if ended.stderr.contains("panicked") || ended.stderr.contains("RUST_BACKTRACE") {
        return Some(format!("panicked: {}", ended.stderr));
    }
    let Some(code) = ended.code else {
        return Some(format!("killed by a signal (abort?): {}", ended.stderr));
    };
    let non_finite = ended
        .stdout
        .split(|c: char| !(c.is_ascii_alphanumeric() || c == '.'))
        .find(|w| matches!(*w, "NaN" | "nan" | "inf" | "Infinity" | "infinity"));
    if let Some(w) = non_finite {
        return Some(format!("`{w}` in the output: {}", ended.stdout));
    }
    if code != 0 {
        let lines = ended.stderr.trim_end().lines().count();
        if lines != 1 || !ended.stderr.starts_with("raypick: ") {
            return Some(format!(
                "exit {code} without one `raypick: ` line: {}",
                ended.stderr
            ));
        }
    }
    None
}

/// The files of the battery, written to `dir`.
fn files(dir: &Path) -> Vec<PathBuf> {
    let mut longest = String::from("v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2");
    longest.push_str(&" 3".repeat(2000));
    longest.push('\n');
    let cases: Vec<(&str, Vec<u8>)> = vec![
        ("empty.obj", Vec::new()),
        ("garbage.obj", b"\x00\x01\x02 this is not an obj \xff\xfe\n".to_vec()),
        ("index_out_of_range.obj", b"v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 9\n".to_vec()),
        ("index_zero.obj", b"v 0 0 0\nv 1 0 0\nv 0 1 0\nf 0 1 2\n".to_vec()),
        ("negative_index.obj", b"v 0 0 0\nv 1 0 0\nv 0 1 0\nf -1 -2 -3\n".to_vec()),
        ("nan_vertex.obj", b"v nan 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n".to_vec()),
        ("inf_vertex.obj", b"v inf 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n".to_vec()),
        ("huge.obj", b"v 1e38 0 0\nv -1e38 1e38 0\nv 0 -1e38 1e38\nf 1 2 3\n".to_vec()),
        ("tiny.obj", b"v 0 0 0\nv 1e-38 0 0\nv 0 1e-38 0\nf 1 2 3\n".to_vec()),
        ("degenerate.obj", b"v 0 0 0\nv 0 0 0\nv 0 0 0\nf 1 2 3\n".to_vec()),
        ("no_faces.obj", b"v 0 0 0\nv 1 0 0\n".to_vec()),
        ("missing_mtl.obj", b"mtllib nowhere.mtl\nv 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n".to_vec()),
        ("long_polygon.obj", longest.into_bytes()),
        ("crlf.obj", b"v 0 0 0\r\nv 1 0 0\r\nv 0 1 0\r\nf 1 2 3\r\n".to_vec()),
        ("empty.gltf", Vec::new()),
        ("braces.gltf", b"{}".to_vec()),
        ("not_json.gltf", b"{\"asset\": ".to_vec()),
        ("version1.gltf", br#"{"asset":{"version":"1.0"},"meshes":{}}"#.to_vec()),
        (
            "bad_accessor.gltf",
            br#"{"asset":{"version":"2.0"},"accessors":[{"componentType":5126,"count":1000000000,"type":"VEC3"}],"meshes":[{"primitives":[{"attributes":{"POSITION":0}}]}],"nodes":[{"mesh":0}],"scenes":[{"nodes":[0]}]}"#.to_vec(),
        ),
        (
            "short_buffer.gltf",
            br#"{"asset":{"version":"2.0"},"buffers":[{"byteLength":36,"uri":"data:application/octet-stream;base64,AAAA"}],"bufferViews":[{"buffer":0,"byteLength":36}],"accessors":[{"bufferView":0,"componentType":5126,"count":3,"type":"VEC3"}],"meshes":[{"primitives":[{"attributes":{"POSITION":0}}]}],"nodes":[{"mesh":0}],"scenes":[{"nodes":[0]}]}"#.to_vec(),
        ),
        (
            "node_cycle.gltf",
            br#"{"asset":{"version":"2.0"},"nodes":[{"children":[1]},{"children":[0]}],"scenes":[{"nodes":[0]}]}"#.to_vec(),
        ),
        ("junk.glb", b"glTF\x02\x00\x00\x00\xff\xff\xff\xff".to_vec()),
        ("truncated.glb", b"glT".to_vec()),
        ("unknown.ply", b"ply\n".to_vec()),
        ("line_out_of_range.obj", b"v 0 0 0\nv 1 0 0\nl 1 9\n".to_vec()),
        ("point_index_zero.obj", b"v 0 0 0\np 0\n".to_vec()),
        ("nan_line.obj", b"v nan 0 0\nv 1 0 0\nl 1 2\n".to_vec()),
        ("lines_only.obj", b"v 0 0 0\nv 1 0 0\nv 0 1 0\nl 1 2 3 1\np 2\n".to_vec()),
        (
            "huge_points.gltf",
            br#"{"asset":{"version":"2.0"},"accessors":[{"componentType":5126,"count":1000000000,"type":"VEC3"}],"meshes":[{"primitives":[{"attributes":{"POSITION":0},"mode":0}]}],"nodes":[{"mesh":0}],"scenes":[{"nodes":[0]}]}"#.to_vec(),
        ),
    ];
    let mut paths = Vec::new();
    for (name, bytes) in cases {
        let path = dir.join(name);
        std::fs::write(&path, bytes).unwrap();
        paths.push(path);
    }
    let folder = dir.join("folder.obj");
    std::fs::create_dir_all(&folder).unwrap();
    paths.push(folder);
    paths.push(dir.join("does_not_exist.obj"));
    paths
}

fn strings(args: &[&str]) -> Vec<String> {
    args.iter().map(|s| s.to_string()).collect()
}

/// The flag cases: (arguments, standard input).
fn flag_cases() -> Vec<(Vec<String>, Vec<u8>)> {
    let mut cases = Vec::new();
    for pixel in [
        "",
        "1",
        "1,2,3",
        "a,b",
        "nan,1",
        "1,inf",
        "1e39,1",
        "-1e-45,0",
        "0,0",
        "800,600",
        "800.0001,1",
        " 400 , 300 ",
        "400;300",
        "0x10,5",
    ] {
        cases.push(strings(&["pick", "--pixel", pixel, "--json"]));
    }
    for camera in [
        &["--eye", "1e38,1e38,1e38", "--target", "0,0,0"][..],
        &["--eye", "0,0,1e-38", "--target", "0,0,0"],
        &["--eye", "0,0,3e38", "--target", "0,0,-3e38"],
        &["--eye", "0,5,0", "--target", "0,0,0"],
        &["--eye", "1,1,1", "--target", "1,1,1.0000001"],
        &["--up", "1e-38,1e-38,0"],
        &["--up", "3e38,3e38,3e38"],
        &["--fov", "179.99999"],
        &["--fov", "1e-30"],
        &["--fov", "0x1p3"],
        &["--size", "1,1"],
        &["--size", "16384,2048"],
        &["--size", "4294967296,1"],
        &["--size", "0,0"],
        &["--size", "1,1,1"],
        &["--eye", "1,2,3"],
        &["--target", "1,2,3"],
        &["--kernel", "mt"],
        &["--method", "id-buffer", "--size", "16384,2048"],
        &["--method", "id-buffer", "--no-barycentrics"],
        &["--lines-radius", "-1"],
        &["--lines-radius", "nan"],
        &["--lines-radius", "1e39"],
        &["--lines-radius", "1e30"],
        &["--lines-radius", "0"],
        &["--lines-radius", "8", "--cycle", "1"],
        &["--lines-radius", "8", "--method", "id-buffer"],
    ] {
        let pixel = if camera.contains(&"--size") {
            "0.5,0.5"
        } else {
            "400,300"
        };
        cases.push(
            [
                strings(&["pick", "--json", "--pixel", pixel]),
                strings(camera),
            ]
            .concat(),
        );
    }
    for to in [
        "nan,1",
        "1e30,1e30",
        "-1e30,0",
        "400,300",
        "400.0000001,300",
    ] {
        cases.push(strings(&[
            "drag", "--pixel", "400,300", "--to", to, "--json",
        ]));
        cases.push(strings(&["drag", "--pixel", "400,300", "--to", to]));
    }
    for args in [
        &["render", "--size", "1,1", "--out", "one.png"][..],
        &["render", "--size", "16384,1", "--out", "wide.png"],
        &["render", "--figure4", "--size", "1,1", "--out", "fig.png"],
        &["render", "--size", "8,8", "--out", ".png"],
        &["render", "--size", "8,8", "--out", "x.PNG"],
        &["render", "--size", "8,8", "--out", ""],
        &["idbuffer", "--size", "1,1", "--out", "ids.png"],
        &[
            "idbuffer", "--size", "8,8", "--near", "1e38", "--out", "ids.png",
        ],
        &[
            "idbuffer", "--size", "8,8", "--near", "nan", "--out", "ids.png",
        ],
        &["idbuffer", "--quick"],
        &["bench", "--out-dir", ""],
        &["accuracy", "--out-dir", "/dev/null"],
        &["crosscheck", "--rays", "0"],
        &["crosscheck", "--rays", "99999999999999999999"],
        &["frobnicate"],
        &["pick", "--pixel=1,1", "--pixel=2,2"],
        &["pick", "--pixel", "1,1", "--json", "--json"],
        &["cast", "--rays"],
        &["--help"],
        &["--version"],
        &["pick", "--help"],
    ] {
        cases.push(strings(args));
    }
    let mut with_stdin: Vec<(Vec<String>, Vec<u8>)> =
        cases.into_iter().map(|a| (a, Vec::new())).collect();
    // Rays.
    for rays in [
        "0 0 0 0 0 0",
        "nan nan nan nan nan nan",
        "1e38 1e38 1e38 -1 -1 -1",
        "3e38 0.7 0 -3e38 0 0",
        "0 0.7 10 0 0 -1 -inf inf",
        "0 0.7 10 0 0 -1 5 1",
        "0 0.7 10 0 0 -1 nan nan",
        "0 0.7 10 0 0 -1 -1e38 1e38",
        "0 0.7 10 1e-45 0 -1e-45",
        "0 0.7 10 0 0 -1e38",
        "0 0.7 10 0 0 -1 extra",
        "0 0.7 10 0 0 -1 1 2 3",
        "0 0.7 10 0 0 -1\r",
        "+0 -0 10 -0 +0 -1",
        "0,0.7,10,0,0,-1",
        "\u{feff}0 0.7 10 0 0 -1",
        "inf -inf inf 1 1 1",
        "0 0.7 1e39 0 0 -1",
    ] {
        for mode in [&["--json"][..], &[], &["--json", "--all"], &["--all"]] {
            let args = [strings(&["cast", "--rays", "-"]), strings(mode)].concat();
            with_stdin.push((args, format!("{rays}\n").into_bytes()));
        }
    }
    with_stdin.push((strings(&["cast", "--rays", "-"]), vec![0xff, 0xfe, b'\n']));
    with_stdin.push((strings(&["cast", "--rays", "-"]), vec![b'1'; 100_000]));
    with_stdin.push((strings(&["cast", "--rays", "/dev/zero"]), Vec::new()));
    with_stdin.push((strings(&["cast", "--rays", "."]), Vec::new()));
    with_stdin
}

#[test]
fn every_bad_input_ends_in_a_result_or_one_line() {
    let dir = std::env::temp_dir().join(format!("raypick-bad-inputs-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    let mut cases = flag_cases();
    for file in files(&dir) {
        let f = file.to_str().unwrap().to_string();
        for args in [
            vec!["scene", &f],
            vec!["scene", &f, "--json"],
            vec!["pick", &f, "--pixel", "400,300", "--json"],
            vec!["pick", &f, "--pixel", "400,300", "--lines-radius", "50"],
            vec![
                "render",
                &f,
                "--size",
                "16,12",
                "--bump",
                "procedural",
                "--out",
                "file.png",
            ],
        ] {
            cases.push((strings(&args), Vec::new()));
        }
        cases.push((
            strings(&["cast", &f, "--rays", "-", "--json", "--all"]),
            b"0 0.3 5 0 0 -1\n0.2 0.2 -5 0 0 1\n".to_vec(),
        ));
    }
    // Files that name /dev/zero: each is read once (reading to the memory
    // limit takes seconds).
    let zero_gltf = |uri: &str| {
        format!(
            r#"{{"asset":{{"version":"2.0"}},"buffers":[{{"byteLength":36,"uri":"{uri}"}}],"bufferViews":[{{"buffer":0,"byteLength":36}}],"accessors":[{{"bufferView":0,"componentType":5126,"count":3,"type":"VEC3","min":[0,0,0],"max":[1,1,0]}}],"meshes":[{{"primitives":[{{"attributes":{{"POSITION":0}}}}]}}],"nodes":[{{"mesh":0}}],"scenes":[{{"nodes":[0]}}]}}"#
        )
    };
    for (name, text) in [
        ("zero_uri.gltf", zero_gltf("/dev/zero")),
        ("file_zero_uri.gltf", zero_gltf("file:///dev/zero")),
        (
            "zero_mtl.obj",
            "mtllib /dev/zero\nv 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n".to_string(),
        ),
    ] {
        let path = dir.join(name);
        std::fs::write(&path, text).unwrap();
        cases.push((strings(&["scene", path.to_str().unwrap()]), Vec::new()));
    }
    // A material library that is a FIFO no one writes to: opening it would
    // block for ever.
    let fifo = dir.join("pipe.mtl");
    let made = std::process::Command::new("mkfifo")
        .arg(&fifo)
        .status()
        .expect("mkfifo runs");
    assert!(made.success(), "mkfifo {}", fifo.display());
    let fifo_obj = dir.join("fifo_mtl.obj");
    std::fs::write(
        &fifo_obj,
        "mtllib pipe.mtl\nv 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n",
    )
    .unwrap();
    cases.push((strings(&["scene", fifo_obj.to_str().unwrap()]), Vec::new()));
    let mut failures = Vec::new();
    for (args, stdin) in &cases {
        match run(args, stdin, &dir) {
            None => failures.push(format!("{args:?}: not done in {TIME_LIMIT:?}")),
            Some(ended) => {
                if let Some(wrong) = judge(&ended) {
                    failures.push(format!("{args:?}: {wrong}"));
                }
            }
        }
    }
    assert!(cases.len() > 200, "{} cases", cases.len());
    assert!(
        failures.is_empty(),
        "{} of {} cases:\n{}",
        failures.len(),
        cases.len(),
        failures.join("\n")
    );
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn the_judge_refuses_what_the_battery_must_catch() {
    let ended = |code: Option<i32>, stdout: &str, stderr: &str| Ended {
        code,
        stdout: stdout.into(),
        stderr: stderr.into(),
    };
    assert!(judge(&ended(Some(0), "{\"t\":1.5}\n", "")).is_none());
    assert!(judge(&ended(Some(1), "", "raypick: --fov: no\n")).is_none());
    for bad in [
        ended(Some(0), "bounds [NaN, 0.0, 1.0]", ""),
        ended(Some(0), "t = inf", ""),
        ended(
            Some(101),
            "",
            "thread 'main' panicked at src/main.rs:1:1:\nboom\n",
        ),
        ended(None, "", "memory allocation of 30000000000 bytes failed\n"),
        ended(Some(1), "", "raypick: one\ntwo\n"),
        ended(Some(2), "", "error: unexpected argument '-3' found\n"),
    ] {
        assert!(judge(&bad).is_some(), "{} / {}", bad.stdout, bad.stderr);
    }
}
