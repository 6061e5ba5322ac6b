//! Scene files as untrusted input: what they reference (an OBJ `mtllib`, a
//! glTF buffer `uri`, `file://` included) is read only if it is a regular
//! file inside the scene file's folder (unless `LoadOptions` allows
//! outside) and within the size limit; OBJ line elements are lines, not
//! triangles; errors name the line or what is unsupported.
//!
//! Oracles: the files are written here, so where each reference leads and
//! what it holds is known; an OBJ with only a line has no triangle.
#![cfg(all(feature = "obj", feature = "gltf"))]

use std::path::{Path, PathBuf};
use std::sync::mpsc;
use std::time::Duration;

use raypick::load::ReferenceProblem;
use raypick::{load_scene, load_scene_from_bytes, Format, LoadError, LoadOptions, LoadedScene};

/// A fresh folder `<tmp>/raypick-hostile-<name>-<pid>/scene` (its parent is
/// "outside").
fn folder(name: &str) -> PathBuf {
    let root = std::env::temp_dir().join(format!("raypick-hostile-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&root);
    let dir = root.join("scene");
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

/// Loads with a 10 s limit, so a hang fails the test instead of stalling it.
fn load_within(path: &Path, options: LoadOptions) -> Result<LoadedScene, LoadError> {
    let (tx, rx) = mpsc::channel();
    let path = path.to_owned();
    std::thread::spawn(move || {
        let _ = tx.send(load_scene(&path, &options));
    });
    rx.recv_timeout(Duration::from_secs(10))
        .expect("the load hung (a FIFO or a device read without end)")
}

const TRIANGLE_OBJ: &str = "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n";

fn obj_with_mtllib(dir: &Path, mtllib: &str) -> PathBuf {
    let path = dir.join("scene.obj");
    std::fs::write(&path, format!("mtllib {mtllib}\n{TRIANGLE_OBJ}")).unwrap();
    path
}

/// A one-triangle glTF whose only buffer (36 bytes of positions) is `uri`.
fn gltf_with_uri(dir: &Path, uri: &str) -> PathBuf {
    let path = dir.join("scene.gltf");
    std::fs::write(
        &path,
        format!(
            r#"{{"asset":{{"version":"2.0"}},"scene":0,"scenes":[{{"nodes":[0]}}],
            "nodes":[{{"mesh":0}}],"meshes":[{{"primitives":[{{"attributes":{{"POSITION":0}}}}]}}],
            "buffers":[{{"byteLength":36,"uri":"{uri}"}}],
            "bufferViews":[{{"buffer":0,"byteLength":36}}],
            "accessors":[{{"bufferView":0,"componentType":5126,"count":3,"type":"VEC3",
            "min":[0,0,0],"max":[1,1,0]}}]}}"#
        ),
    )
    .unwrap();
    path
}

fn positions() -> Vec<u8> {
    [0.0f32, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0, 0.0]
        .iter()
        .flat_map(|x| x.to_le_bytes())
        .collect()
}

fn refused(result: Result<LoadedScene, LoadError>, reference: &str) -> ReferenceProblem {
    match result {
        Err(LoadError::Reference {
            reference: r,
            problem,
            ..
        }) => {
            assert_eq!(r, reference);
            problem
        }
        Err(e) => panic!("{reference}: {e}"),
        Ok(_) => panic!("{reference}: loaded"),
    }
}

fn outside_allowed() -> LoadOptions {
    LoadOptions::default().with_outside_folder_allowed(true)
}

#[test]
fn regression_mtllib_dev_zero_is_refused_not_read_until_memory_runs_out() {
    let dir = folder("mtl-zero");
    let obj = obj_with_mtllib(&dir, "/dev/zero");
    let problem = refused(load_within(&obj, LoadOptions::default()), "/dev/zero");
    assert!(
        matches!(problem, ReferenceProblem::OutsideFolder { .. }),
        "{problem}"
    );
    let problem = refused(load_within(&obj, outside_allowed()), "/dev/zero");
    assert!(
        matches!(problem, ReferenceProblem::NotRegularFile { .. }),
        "{problem}"
    );
}

#[test]
fn regression_mtllib_naming_a_fifo_is_refused_without_hanging() {
    let dir = folder("mtl-fifo");
    let status = std::process::Command::new("mkfifo")
        .arg(dir.join("materials.mtl"))
        .status()
        .expect("mkfifo runs");
    assert!(status.success());
    let obj = obj_with_mtllib(&dir, "materials.mtl");
    let problem = refused(load_within(&obj, LoadOptions::default()), "materials.mtl");
    assert!(
        matches!(problem, ReferenceProblem::NotRegularFile { .. }),
        "{problem}"
    );
}

#[test]
fn regression_gltf_buffers_at_dev_zero_and_file_urls_are_refused() {
    let dir = folder("gltf-zero");
    for uri in ["/dev/zero", "file:///dev/zero", "file:/dev/zero"] {
        let gltf = gltf_with_uri(&dir, uri);
        let problem = refused(load_within(&gltf, LoadOptions::default()), uri);
        assert!(
            matches!(problem, ReferenceProblem::OutsideFolder { .. }),
            "{uri}: {problem}"
        );
        let problem = refused(load_within(&gltf, outside_allowed()), uri);
        assert!(
            matches!(problem, ReferenceProblem::NotRegularFile { .. }),
            "{uri}: {problem}"
        );
    }
    // A FIFO inside the folder, named by a file URL relative to it.
    std::process::Command::new("mkfifo")
        .arg(dir.join("pipe.bin"))
        .status()
        .expect("mkfifo runs");
    let gltf = gltf_with_uri(&dir, "pipe.bin");
    let problem = refused(load_within(&gltf, LoadOptions::default()), "pipe.bin");
    assert!(
        matches!(problem, ReferenceProblem::NotRegularFile { .. }),
        "{problem}"
    );
}

#[test]
fn absolute_paths_dot_dot_escapes_and_symlinks_out_of_the_folder_are_refused() {
    let dir = folder("escape");
    let outside = dir.parent().unwrap().join("outside.bin");
    std::fs::write(&outside, positions()).unwrap();
    std::fs::write(dir.join("inside.bin"), positions()).unwrap();
    std::fs::create_dir_all(dir.join("sub")).unwrap();
    #[cfg(unix)]
    std::os::unix::fs::symlink(&outside, dir.join("link.bin")).unwrap();
    let absolute = outside.to_str().unwrap().to_owned();
    let mut escapes = vec![
        absolute.clone(),
        "../outside.bin".to_owned(),
        "sub/../../outside.bin".into(),
    ];
    escapes.push(format!("file://{absolute}"));
    if cfg!(unix) {
        escapes.push("link.bin".into());
    }
    for uri in &escapes {
        let gltf = gltf_with_uri(&dir, uri);
        let problem = refused(load_within(&gltf, LoadOptions::default()), uri);
        assert!(
            matches!(problem, ReferenceProblem::OutsideFolder { .. }),
            "{uri}: {problem}"
        );
        // Allowed by the options, the same file loads.
        let loaded = load_within(&gltf, outside_allowed()).expect(uri);
        assert_eq!(loaded.scene.instances().count(), 1, "{uri}");
    }
    // Inside the folder loads by default, also through "./" and a "sub/..".
    for uri in ["inside.bin", "./inside.bin", "sub/../inside.bin"] {
        let gltf = gltf_with_uri(&dir, uri);
        load_within(&gltf, LoadOptions::default()).expect(uri);
    }
    // An OBJ's mtllib outside is refused the same way.
    std::fs::write(
        dir.parent().unwrap().join("outside.mtl"),
        "newmtl a\nKd 1 0 0\n",
    )
    .unwrap();
    let obj = obj_with_mtllib(&dir, "../outside.mtl");
    let problem = refused(load_within(&obj, LoadOptions::default()), "../outside.mtl");
    assert!(
        matches!(problem, ReferenceProblem::OutsideFolder { .. }),
        "{problem}"
    );
    load_within(&obj, outside_allowed()).expect("allowed outside");
}

#[test]
fn a_referenced_file_over_the_limit_is_refused_and_a_buffer_read_only_to_its_length() {
    let dir = folder("limits");
    // Four times the buffer's byteLength on disk: the load reads 36 bytes.
    std::fs::write(dir.join("big.bin"), positions().repeat(4)).unwrap();
    let gltf = gltf_with_uri(&dir, "big.bin");
    load_within(&gltf, LoadOptions::default()).expect("extra bytes past byteLength are ignored");
    let small = LoadOptions {
        max_reference_bytes: 100,
        ..LoadOptions::default()
    };
    match refused(load_within(&gltf, small), "big.bin") {
        ReferenceProblem::TooLarge { size, limit, .. } => assert_eq!((size, limit), (144, 100)),
        p => panic!("{p}"),
    }
    std::fs::write(dir.join("big.mtl"), "# padding\n".repeat(20)).unwrap();
    let obj = obj_with_mtllib(&dir, "big.mtl");
    let problem = refused(load_within(&obj, small), "big.mtl");
    assert!(
        matches!(problem, ReferenceProblem::TooLarge { size: 200, .. }),
        "{problem}"
    );
    // A missing material library stays a note.
    let obj = obj_with_mtllib(&dir, "missing.mtl");
    let loaded = load_within(&obj, LoadOptions::default()).unwrap();
    assert!(
        loaded.notes.iter().any(|n| n.contains("missing")),
        "{:?}",
        loaded.notes
    );
}

fn load_obj(text: &[u8]) -> Result<LoadedScene, LoadError> {
    load_scene_from_bytes(
        text,
        Format::Obj,
        Path::new("t.obj"),
        &LoadOptions::default(),
    )
}

#[test]
fn regression_obj_line_elements_are_lines_not_triangles() {
    // Only a polyline: one line model of two segments, no triangle.
    let loaded = load_obj(b"v 0 0 0\nv 1 0 0\nv 0 1 0\nl 1 2 3\n").unwrap();
    let models = loaded.scene.models();
    assert_eq!(models.len(), 1);
    assert!(models[0].mesh().triangles().is_empty());
    assert_eq!(models[0].mesh().lines(), &[[0, 1], [1, 2]]);
    // A face and two polylines: the face's model, then one model of the
    // file's segments over the vertices they use (all four), in file order.
    let loaded =
        load_obj(b"v 0 0 0\nv 1 0 0\nv 0 1 0\nv 0 0 1\nl 1 2 3 4\nf 1 2 3\nl 4 1\n").unwrap();
    let models = loaded.scene.models();
    let triangles: Vec<_> = models.iter().map(|m| m.mesh().triangles().len()).collect();
    assert_eq!(triangles, [1, 0]);
    let wires = models[1].mesh();
    assert_eq!(wires.lines(), &[[0, 1], [1, 2], [2, 3], [3, 0]]);
    assert_eq!(wires.positions()[3], raypick::glam::Vec3::Z);
    let sources: Vec<_> = loaded.scene.instances().map(|(_, i)| i.source).collect();
    assert_eq!(
        sources,
        [
            raypick::Source::Model { model: 0 },
            raypick::Source::Model { model: 1 }
        ]
    );
}

#[test]
fn obj_points_and_relative_line_indices_use_only_the_vertices_named() {
    // Vertex 2 (1-based) is never named: the model keeps 1, 3 and 4.
    let loaded = load_obj(b"v 0 0 0\nv 9 9 9\nv 1 0 0\np 1 -1\nv 2 0 0\nl -1/1 -2\n").unwrap();
    let mesh = loaded.scene.models()[0].mesh();
    assert_eq!(
        mesh.positions(),
        &[0.0, 1.0, 2.0].map(|x| raypick::glam::Vec3::new(x, 0.0, 0.0))
    );
    assert_eq!(mesh.points(), &[0, 1]);
    assert_eq!(mesh.lines(), &[[2, 1]]);
}

#[test]
fn hostile_obj_line_and_point_elements_are_errors_naming_the_line() {
    for (text, line) in [
        (&b"v 0 0 0\nv 1 0 0\nl 1 3\n"[..], 3),
        (b"v 0 0 0\nv 1 0 0\nl 0 1\n", 3),
        (b"v 0 0 0\nv 1 0 0\n\nl 1 -3\n", 4),
        (b"v 0 0 0\nv 1 0 0\nl 1 x\n", 3),
        (b"v 0 0 0\np 99999999999999999999\n", 2),
        (b"v 0 0 0\np 18446744073709551615\n", 2),
        (b"v 0 0 0\np -9223372036854775808\n", 2),
        (b"v 0 0 0\nv 1 0 0\np 4294967297\nf 1 2 1\n", 3),
    ] {
        match load_obj(text) {
            Err(LoadError::Obj { line: l, .. }) => {
                assert_eq!(l, Some(line), "{}", String::from_utf8_lossy(text))
            }
            other => panic!("{}: {other:?}", String::from_utf8_lossy(text)),
        }
    }
    // A NaN position used by a line is the mesh's error.
    let err = load_obj(b"v 0 0 0\nv nan 0 0\nl 1 2\n").unwrap_err();
    assert!(matches!(err, LoadError::Mesh { .. }), "{err}");
    // Too many segments for the budget.
    let options = LoadOptions {
        max_triangles: 2,
        ..LoadOptions::default()
    };
    let err = load_scene_from_bytes(
        b"v 0 0 0\nv 1 0 0\nl 1 2 1 2\n",
        Format::Obj,
        Path::new("t.obj"),
        &options,
    )
    .unwrap_err();
    assert!(matches!(err, LoadError::TooLarge { .. }), "{err}");
}

#[test]
fn regression_a_latin1_byte_in_a_comment_or_name_is_tolerated() {
    let text = b"# caf\xe9 au lait\no na\xefve\nv 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n";
    let loaded = load_obj(text).expect("a stray Latin-1 byte in a comment or a name");
    assert_eq!(loaded.scene.instances().count(), 1);
    assert!(
        loaded
            .notes
            .iter()
            .any(|n| n.contains("not UTF-8") && n.contains("line 1")),
        "{:?}",
        loaded.notes
    );
}

#[test]
fn regression_obj_errors_name_the_line() {
    for (text, line) in [
        (&b"v 0 0 0\nv 1 x 0\nv 0 1 0\nf 1 2 3\n"[..], 2),
        (b"v 0 0 0\nv 1 0 0\n# ok\nv 0 1 \xe9\nf 1 2 3\n", 4),
        (b"v 0 0 0\nv 1 0 0\nv 0 1 0\nvn 0 0\nf 1 2 3\n", 4),
        (b"v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\nf 1 2 x\n", 5),
    ] {
        match load_obj(text).unwrap_err() {
            LoadError::Obj { line: l, .. } => {
                assert_eq!(l, Some(line), "{}", String::from_utf8_lossy(text))
            }
            e => panic!("{e}"),
        }
    }
    let err = load_obj(b"v 0 0 0\nv 1 x 0\n").unwrap_err().to_string();
    assert!(err.contains("line 2"), "{err}");
}

#[test]
fn regression_an_empty_usemtl_is_ignored_with_a_note() {
    let loaded = load_obj(b"v 0 0 0\nv 1 0 0\nv 0 1 0\nusemtl\nusemtl   \nf 1 2 3\n").unwrap();
    assert_eq!(loaded.scene.instances().count(), 1);
    assert!(
        loaded
            .notes
            .iter()
            .any(|n| n.contains("2 usemtl without a material name ignored, from line 4")),
        "{:?}",
        loaded.notes
    );
}

#[test]
fn regression_gltf_1_0_is_unsupported_with_its_version() {
    let files = [
        (
            r#"{"asset":{"version":"1.0"},"buffers":{"b":{"uri":"x.bin","byteLength":4}},"meshes":{}}"#,
            "1.0",
        ),
        (
            r#"{"buffers":{"b":{"uri":"x.bin","byteLength":4}},"scene":"s"}"#,
            "1.0",
        ),
        (r#"{"asset":{"version":"3.0"},"buffers":[]}"#, "3.0"),
        (r#"{"asset":{"version":1},"meshes":{}}"#, "1"),
    ];
    for (json, version) in files {
        match load_scene_from_bytes(
            json.as_bytes(),
            Format::Gltf,
            Path::new("old.gltf"),
            &LoadOptions::default(),
        ) {
            Err(LoadError::Unsupported { what, .. }) => assert_eq!(
                what,
                format!("glTF {version} is not supported: version 2.0 required"),
                "{json}"
            ),
            Err(e) => panic!("{json}: {e}"),
            Ok(_) => panic!("{json}: loaded"),
        }
    }
}
