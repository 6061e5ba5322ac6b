//! The command's JSON against docs/json.md: every subcommand's lines are the
//! objects the page defines (keys in its order, none unknown, types as it
//! says), the page's examples are such objects, and a hit is the same
//! object, to the digit, wherever it is printed.

mod support;

use std::collections::BTreeSet;
use std::path::PathBuf;

use raypick_eval::accuracy::{AccuracyRow, Method};
use raypick_eval::bench::Row;
use raypick_eval::idbuffer_bench::{Differences, IdBenchRow};
use raypick_eval::preset_bench::PresetRow;
use support::schema::Schema;
use support::{raypick, stderr, stdout};

/// A fresh folder under the system's temporary folder.
fn temp_dir(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("raypick-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

/// The lines of a successful run.
fn lines(args: &[&str], stdin: &str) -> Vec<String> {
    let out = raypick(args, stdin);
    assert!(out.status.success(), "{args:?}: {}", stderr(&out));
    stdout(&out).lines().map(String::from).collect()
}

/// One triangle, (0,0,0) (1,0,0) (0,1,0), in a glTF file with its buffer
/// inline.
const TRIANGLE_GLTF: &str = r#"{"asset":{"version":"2.0"},"buffers":[{"byteLength":36,"uri":"data:application/octet-stream;base64,AAAAAAAAAAAAAAAAAACAPwAAAAAAAAAAAAAAAAAAgD8AAAAA"}],"bufferViews":[{"buffer":0,"byteLength":36}],"accessors":[{"bufferView":0,"componentType":5126,"count":3,"type":"VEC3","min":[0,0,0],"max":[1,1,0]}],"meshes":[{"primitives":[{"attributes":{"POSITION":0}}]}],"nodes":[{"mesh":0}],"scenes":[{"nodes":[0]}],"scene":0}"#;

const CAMERA: [&str; 4] = ["--eye", "1,2,12", "--target", "0,0.7,0"];

#[test]
fn every_example_on_the_page_is_an_object_it_defines() {
    let schema = Schema::from_doc();
    let names = schema.names();
    assert!(names.len() >= 14, "{names:?}");
    for name in &names {
        let examples = schema.examples(name);
        assert!(!examples.is_empty(), "`{name}` has no example");
        for line in examples {
            schema.check_line(name, line);
        }
    }
}

#[test]
fn every_subcommand_prints_the_objects_of_the_page() {
    let schema = Schema::from_doc();
    let mut seen = BTreeSet::new();
    let mut check = |name: &str, line: &str| seen.extend(schema.check_line(name, line));

    // pick: a hit, a miss, an ID-buffer pick without barycentrics.
    for extra in [
        &["--pixel", "330,250"][..],
        &["--pixel", "1,1"],
        &[
            "--pixel",
            "330,250",
            "--method",
            "id-buffer",
            "--no-barycentrics",
        ],
    ] {
        let args = [&["pick", "--json"][..], &CAMERA, extra].concat();
        for line in lines(&args, "") {
            check("ray-line", &line);
        }
    }
    // pick --lines-radius: a segment, a point, a triangle and a miss on a
    // triangle with a segment in front of it and a point at its apex.
    let dir = temp_dir("json-schema-lines");
    let obj = dir.join("lines.obj");
    std::fs::write(
        &obj,
        "v -1 -1 0\nv 1 -1 0\nv 0 1 0\nf 1 2 3\nv -2 0 1\nv 2 0 1\nl 4 5\np 3\n",
    )
    .unwrap();
    let mut kinds = Vec::new();
    for pixel in ["400,302", "400,160", "400,340", "1,1"] {
        let args = [
            "pick",
            obj.to_str().unwrap(),
            "--json",
            "--eye",
            "0,0,5",
            "--target",
            "0,0,0",
            "--lines-radius",
            "8",
            "--pixel",
            pixel,
        ];
        for line in lines(&args, "") {
            check("primitive-line", &line);
            kinds.push(support::json(&line)["kind"].clone());
            // The keys after `kind` are the kind's own object.
            for (kind, name) in [("line", "line-hit"), ("point", "point-hit")] {
                let head = format!(r#"{{"ray":0,"hit":true,"kind":"{kind}","#);
                if let Some(rest) = line.strip_prefix(&head) {
                    check(name, &format!("{{{rest}"));
                }
            }
        }
    }
    assert_eq!(
        kinds,
        [
            serde_json::json!("line"),
            serde_json::json!("point"),
            serde_json::json!("triangle"),
            serde_json::Value::Null
        ]
    );
    // The same pixel without the flag: the `ray-line` it always was.
    let plain = lines(
        &[
            "pick",
            obj.to_str().unwrap(),
            "--json",
            "--eye",
            "0,0,5",
            "--target",
            "0,0,0",
            "--pixel",
            "400,302",
        ],
        "",
    );
    check("ray-line", &plain[0]);
    assert!(!plain[0].contains("kind"), "{}", plain[0]);
    // snap: a triangle's vertex, a segment as an edge, a lone point, a face
    // and a miss, on the triangle with a segment in front and a point
    // beside it.
    let snap_obj = dir.join("snap.obj");
    std::fs::write(
        &snap_obj,
        "v -1 -1 0\nv 1 -1 0\nv 0 1 0\nf 1 2 3\nv -2 0 1\nv 2 0 1\nl 4 5\nv 1.5 1.5 0\np 6\n",
    )
    .unwrap();
    let mut printed = Vec::new();
    for (pixel, to) in [
        ("400,157", "vertex"),
        ("400,302", "edge"),
        ("622,82", "vertex"),
        ("400,330", "face"),
        ("1,599", "vertex"),
    ] {
        let args = [
            "snap",
            snap_obj.to_str().unwrap(),
            "--json",
            "--eye",
            "0,0,5",
            "--target",
            "0,0,0",
            "--pixel",
            pixel,
            "--to",
            to,
        ];
        for line in lines(&args, "") {
            check("snap-line", &line);
            let v = support::json(&line);
            printed.push((
                v["kind"].clone(),
                v.get("segment").is_some(),
                v.get("point_index").is_some(),
            ));
        }
    }
    let j = |s: &str| serde_json::json!(s);
    assert_eq!(
        printed,
        [
            (j("vertex"), false, false),
            (j("edge"), true, false),
            (j("vertex"), false, true),
            (j("face"), false, false),
            (serde_json::Value::Null, false, false),
        ]
    );
    std::fs::remove_dir_all(&dir).ok();
    // cast, one hit and every hit: a hit, a miss, a comment.
    let rays = "-10 0.7 0 1 0 0\n# none\n0 100 0 0 1 0\n";
    let cast = lines(&["cast", "--rays", "-", "--json"], rays);
    assert_eq!(cast.len(), 2);
    for line in &cast {
        check("ray-line", line);
    }
    let all = lines(&["cast", "--rays", "-", "--json", "--all"], rays);
    assert_eq!(all.len(), 2);
    for line in &all {
        check("all-hits-line", line);
    }
    // drag: a hit and a miss.
    for pixel in ["400,300", "2,2"] {
        for line in lines(&["drag", "--pixel", pixel, "--to", "430,280", "--json"], "") {
            check("drag-line", &line);
        }
    }
    // scene: the built-in teapots, an OBJ and a glTF file.
    let dir = temp_dir("json-schema");
    let obj = dir.join("two.obj");
    std::fs::write(
        &obj,
        "o a\nv 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\no b\nv 0 0 1\nv 1 0 1\nv 0 1 1\nf 4 5 6\n",
    )
    .unwrap();
    let gltf = dir.join("triangle.gltf");
    std::fs::write(&gltf, TRIANGLE_GLTF).unwrap();
    for file in [None, Some(&obj), Some(&gltf)] {
        let mut args = vec!["scene", "--json"];
        if let Some(file) = file {
            args.push(file.to_str().unwrap());
        }
        let out = lines(&args, "");
        let (summary, instances) = out.split_last().expect("a summary line");
        assert!(!instances.is_empty(), "{file:?}");
        for line in instances {
            check("scene-instance", line);
        }
        check("scene-summary", summary);
    }
    // The glTF source is the same object in scene and in a pick.
    let scene = lines(&["scene", "--json", gltf.to_str().unwrap()], "");
    let pick = lines(
        &[
            "pick",
            gltf.to_str().unwrap(),
            "--json",
            "--eye",
            "0.25,0.25,3",
            "--target",
            "0.25,0.25,0",
            "--pixel",
            "400,300",
        ],
        "",
    );
    let (s, p) = (support::json(&scene[0]), support::json(&pick[0]));
    assert_eq!(p["hit"], true, "{p}");
    assert_eq!(s["source"], serde_json::json!({"node": 0, "primitive": 0}));
    assert_eq!(s["source"], p["source"]);
    // idbuffer.
    let png = dir.join("ids.png");
    for line in lines(
        &[
            "idbuffer",
            "--size",
            "40,30",
            "--json",
            "--out",
            png.to_str().unwrap(),
        ],
        "",
    ) {
        check("idbuffer-summary", &line);
    }
    // accuracy --tangents, run (seconds with --quick).
    let tangents = lines(
        &[
            "accuracy",
            "--tangents",
            "--quick",
            "--json",
            "--out-dir",
            dir.to_str().unwrap(),
        ],
        "",
    );
    assert!(tangents.len() > 10, "{tangents:?}");
    for line in &tangents {
        check("tangent-row", line);
    }
    // bench, accuracy and idbuffer --bench take minutes even reduced: their
    // lines are these rows, printed by serde_json as they are measured.
    let bench = Row {
        scene: "ladder",
        instances: 10,
        triangles: 992,
        method: "raypick-watertight",
        rays: "framing",
        hit_fraction: 0.07,
        median_ns: 812.5,
        p99_ns: 2400.0,
        batch_ns: 640.0,
        build_ms: 3.1,
        bytes_per_triangle: 50.8,
        picks: 3000,
        harness_ns: 21.0,
        profile: "debug",
        isa: "avx2",
    };
    check("bench-row", &serde_json::to_string(&bench).unwrap());
    let preset = PresetRow {
        scene: "ladder-1e5",
        triangles: 102_080,
        engine: "raypick",
        preset: "VerySlow".into(),
        rays: "incoherent",
        hit_fraction: 0.04,
        batch_ns: 38.5,
        build_ms: 412.0,
        bytes_per_triangle: f64::NAN,
        parallel: false,
        profile: "lto",
        isa: "avx2",
    };
    check("preset-row", &serde_json::to_string(&preset).unwrap());
    let accuracy = AccuracyRow {
        method: Method::all()[0],
        distance: 1e4,
        median_ns: 150.0,
        median_error: f64::NAN,
        p99_error: 1e-3,
        max_error: 2e-3,
        rays: 0,
        misses: 0,
        edge_rays: 1000,
        edge_leaks: 3,
        vertex_rays: 1000,
        vertex_leaks: 1,
    };
    check("accuracy-row", &serde_json::to_string(&accuracy).unwrap());
    for differences in [
        None,
        Some(Differences {
            picks: 300,
            edges: 2,
            depth_ties: 1,
            unexplained: 0,
        }),
    ] {
        let row = IdBenchRow {
            instances: 100,
            triangles: 992,
            method: "id-1x1",
            unit: "pick",
            median_ns: 31000.0,
            p99_ns: 90000.0,
            runs: 4500,
            bytes: 0,
            differences,
        };
        check("idbuffer-bench-row", &serde_json::to_string(&row).unwrap());
    }
    // Every object of the page was printed, but the cross-check's, which
    // needs a build with Embree (its example is checked above).
    let unprinted: Vec<_> = schema.names().difference(&seen).cloned().collect();
    assert_eq!(unprinted, ["crosscheck-row"]);
    std::fs::remove_dir_all(&dir).ok();
}

/// The text of the hit's keys in a `ray-line`: the line without its
/// `{"ray":i,"hit":true,` and its closing brace.
fn hit_text(line: &str) -> &str {
    let start = line.find("\"instance\"").expect("a hit");
    &line[start..line.len() - 1]
}

#[test]
fn cast_all_gives_each_hit_the_cast_line_s_object() {
    // Rays through the three teapots along x, and one down through one.
    let rays = "-10 0.7 0 1 0 0\n0 5 0.3 0 -1 0\n";
    let cast = lines(&["cast", "--rays", "-", "--json"], rays);
    let all = lines(&["cast", "--rays", "-", "--json", "--all"], rays);
    for (one, every) in cast.iter().zip(&all) {
        let hits = &every[every.find("\"hits\":[").unwrap() + 8..];
        let first = format!("{{{}}}", hit_text(one));
        assert!(hits.starts_with(&first), "cast: {one}\ncast --all: {every}");
        // Every hit the same keys in the same order as the nearest.
        let keys = |v: &serde_json::Value| -> Vec<String> {
            v.as_object().unwrap().keys().cloned().collect()
        };
        let v = support::json(every);
        let list = v["hits"].as_array().unwrap();
        assert!(list.len() >= 2, "{every}");
        let nearest = keys(&list[0]);
        assert!(list.iter().all(|h| keys(h) == nearest), "{every}");
    }
}

#[test]
fn a_drag_prints_the_hit_the_pick_prints() {
    let pick = lines(&["pick", "--pixel", "400,300", "--json"], "");
    let drag = lines(
        &["drag", "--pixel", "400,300", "--to", "420,280", "--json"],
        "",
    );
    let hit = hit_text(&pick[0]);
    assert!(
        drag[0].starts_with(&format!("{{\"hit\":true,{hit},\"before\":[")),
        "pick: {}\ndrag: {}",
        pick[0],
        drag[0]
    );
}
