//! Small hand-written files, good and bad: each bad one gives its own
//! `LoadError` variant naming the part at fault; each feature the loaders
//! claim (sparse accessors, normalized attributes, index widths, data URIs,
//! extensionsRequired, singular nodes) is exercised on bytes whose answer is
//! worked out by hand.
//!
//! A failed load cannot touch a caller's scene: loaders return a new
//! `Scene` only on success, so there is nothing to test there.
#![cfg(all(feature = "obj", feature = "gltf"))]

mod load_support;

use std::path::{Path, PathBuf};

use glam::{Vec2, Vec3};
use load_support::base64;
use raypick::{
    load_scene, load_scene_from_bytes, Format, LoadError, LoadOptions, LoadedScene, MeshError,
};

/// A one-triangle glTF: positions (0,0,0), (1,0,0), (0,1,0) then u16
/// indices 0, 1, 2 in one buffer; every part replaceable.
struct Doc {
    nodes: String,
    primitive: String,
    accessors: String,
    buffer_views: String,
    extra: String,
    bin: Vec<u8>,
}

fn f32s(v: &[f32]) -> Vec<u8> {
    v.iter().flat_map(|x| x.to_le_bytes()).collect()
}

impl Doc {
    fn triangle() -> Self {
        let mut bin = f32s(&[0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0, 0.0]);
        bin.extend([0u16, 1, 2].iter().flat_map(|i| i.to_le_bytes()));
        bin.extend([0, 0]);
        Self {
            nodes: r#"[{"mesh":0}]"#.into(),
            primitive: r#"{"attributes":{"POSITION":0},"indices":1}"#.into(),
            accessors: r#"[{"bufferView":0,"componentType":5126,"count":3,"type":"VEC3","min":[0,0,0],"max":[1,1,0]},
                {"bufferView":0,"byteOffset":36,"componentType":5123,"count":3,"type":"SCALAR"}]"#
                .into(),
            buffer_views: r#"[{"buffer":0,"byteLength":44}]"#.into(),
            extra: String::new(),
            bin,
        }
    }

    fn json(&self, buffer: &str) -> String {
        format!(
            r#"{{"asset":{{"version":"2.0"}},"scene":0,"scenes":[{{"nodes":[0]}}],"nodes":{},
            "meshes":[{{"name":"tri","primitives":[{}]}}],"buffers":[{buffer}],"bufferViews":{},"accessors":{}{}}}"#,
            self.nodes, self.primitive, self.buffer_views, self.accessors, self.extra
        )
    }

    fn glb(&self) -> Vec<u8> {
        let mut json = self
            .json(&format!(r#"{{"byteLength":{}}}"#, self.bin.len()))
            .into_bytes();
        while json.len() % 4 != 0 {
            json.push(b' ');
        }
        let mut bin = self.bin.clone();
        while bin.len() % 4 != 0 {
            bin.push(0);
        }
        let total = 12 + 8 + json.len() + 8 + bin.len();
        let mut out = Vec::new();
        out.extend(b"glTF");
        out.extend(2u32.to_le_bytes());
        out.extend((total as u32).to_le_bytes());
        out.extend((json.len() as u32).to_le_bytes());
        out.extend(b"JSON");
        out.extend(json);
        out.extend((bin.len() as u32).to_le_bytes());
        out.extend(b"BIN\0");
        out.extend(bin);
        out
    }

    /// The same document with the buffer as a base64 data URI.
    fn embedded(&self) -> Vec<u8> {
        let uri = format!("data:application/octet-stream;base64,{}", base64(&self.bin));
        self.json(&format!(
            r#"{{"byteLength":{},"uri":"{uri}"}}"#,
            self.bin.len()
        ))
        .into_bytes()
    }

    fn load(&self) -> Result<LoadedScene, LoadError> {
        load_glb(&self.glb())
    }
}

fn load_glb(bytes: &[u8]) -> Result<LoadedScene, LoadError> {
    load_scene_from_bytes(
        bytes,
        Format::Glb,
        Path::new("test.glb"),
        &LoadOptions::default(),
    )
}

fn load_gltf(bytes: &[u8]) -> Result<LoadedScene, LoadError> {
    load_scene_from_bytes(
        bytes,
        Format::Gltf,
        Path::new("test.gltf"),
        &LoadOptions::default(),
    )
}

fn load_obj(text: &str) -> Result<LoadedScene, LoadError> {
    load_scene_from_bytes(
        text.as_bytes(),
        Format::Obj,
        Path::new("test.obj"),
        &LoadOptions::default(),
    )
}

fn only_mesh(loaded: &LoadedScene) -> &raypick::Mesh {
    assert_eq!(loaded.scene.models().len(), 1);
    loaded.scene.models()[0].mesh()
}

/// A fresh empty folder under the system temp dir.
fn temp_dir(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("raypick-load-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

#[test]
fn the_template_loads_as_glb_and_as_embedded_gltf() {
    for loaded in [
        Doc::triangle().load().unwrap(),
        load_gltf(&Doc::triangle().embedded()).unwrap(),
    ] {
        let mesh = only_mesh(&loaded);
        assert_eq!(mesh.triangles(), &[[0, 1, 2]]);
        assert_eq!(mesh.positions()[1], Vec3::X);
        assert!(loaded.notes.is_empty(), "{:?}", loaded.notes);
    }
}

#[test]
fn bad_json_is_a_gltf_error() {
    let err = load_gltf(br#"{"asset": {"version": "2.0"}, "nodes": [ "#).unwrap_err();
    assert!(matches!(err, LoadError::Gltf { .. }), "{err}");
    assert!(err.to_string().starts_with("test.gltf: "), "{err}");
}

#[test]
fn wrong_magic_and_truncated_glb_are_container_errors() {
    let mut glb = Doc::triangle().glb();
    let truncated = glb[..glb.len() / 2].to_vec();
    glb[3] = b'X';
    for bytes in [glb, truncated, b"glTF".to_vec()] {
        let err = load_glb(&bytes).unwrap_err();
        assert!(matches!(err, LoadError::Container { .. }), "{err}");
    }
}

#[test]
fn index_out_of_range_is_a_mesh_error_naming_the_mesh() {
    let mut doc = Doc::triangle();
    doc.bin[40] = 7; // third index: 2 → 7, with 3 vertices
    let err = doc.load().unwrap_err();
    match err {
        LoadError::Mesh {
            mesh,
            source: MeshError::IndexOutOfRange { index: 7, .. },
            ..
        } => {
            assert_eq!(mesh, "mesh 0 'tri' primitive 0")
        }
        e => panic!("{e}"),
    }
}

#[test]
fn nan_and_infinite_positions_are_mesh_errors() {
    for bad in [f32::NAN, f32::INFINITY] {
        let mut doc = Doc::triangle();
        doc.bin[12..16].copy_from_slice(&bad.to_le_bytes());
        let err = doc.load().unwrap_err();
        assert!(
            matches!(
                err,
                LoadError::Mesh {
                    source: MeshError::NonFinitePosition { vertex: 1 },
                    ..
                }
            ),
            "{err}"
        );
    }
}

#[test]
fn accessor_past_the_buffer_end_is_an_accessor_error() {
    let mut doc = Doc::triangle();
    // 4 × 12 bytes of positions do not fit the 44-byte view.
    doc.accessors = doc
        .accessors
        .replace(r#""count":3,"type":"VEC3""#, r#""count":4,"type":"VEC3""#);
    let err = doc.load().unwrap_err();
    assert!(
        matches!(err, LoadError::Accessor { accessor: 0, .. }),
        "{err}"
    );
    // A buffer view past its buffer.
    let mut doc = Doc::triangle();
    doc.buffer_views = r#"[{"buffer":0,"byteOffset":8,"byteLength":44}]"#.into();
    let err = doc.load().unwrap_err();
    assert!(matches!(err, LoadError::Accessor { .. }), "{err}");
}

#[test]
fn stride_smaller_than_an_element_is_an_accessor_error() {
    let mut doc = Doc::triangle();
    doc.buffer_views = r#"[{"buffer":0,"byteLength":44,"byteStride":4}]"#.into();
    let err = doc.load().unwrap_err();
    assert!(matches!(err, LoadError::Accessor { .. }), "{err}");
}

#[test]
fn absurd_counts_are_refused_before_allocation() {
    let mut doc = Doc::triangle();
    // A sparse accessor without a buffer view: zeros, sized by `count` alone.
    doc.accessors = doc.accessors.replace(
        r#"{"bufferView":0,"componentType":5126,"count":3,"type":"VEC3","#,
        r#"{"componentType":5126,"count":1000000000000,"type":"VEC3",
            "sparse":{"count":1,"indices":{"bufferView":0,"byteOffset":36,"componentType":5123},"values":{"bufferView":0}},"#,
    );
    let err = doc.load().unwrap_err();
    assert!(
        matches!(
            err,
            LoadError::TooLarge {
                what: "vertices",
                ..
            }
        ),
        "{err}"
    );
    // Counts that overflow `stride × count`.
    let mut doc = Doc::triangle();
    doc.accessors = doc.accessors.replace(
        r#""count":3,"type":"SCALAR""#,
        r#""count":18446744073709551615,"type":"SCALAR""#,
    );
    let err = doc.load().unwrap_err();
    assert!(
        matches!(err, LoadError::TooLarge { .. } | LoadError::Gltf { .. }),
        "{err}"
    );
}

#[test]
fn missing_position_accessor_is_an_error_not_a_panic() {
    let mut doc = Doc::triangle();
    doc.primitive = r#"{"attributes":{"POSITION":99},"indices":1}"#.into();
    let err = doc.load().unwrap_err();
    assert!(
        matches!(err, LoadError::Accessor { accessor: 99, .. }),
        "{err}"
    );
}

#[test]
fn node_cycles_are_node_errors() {
    let mut doc = Doc::triangle();
    doc.nodes = r#"[{"mesh":0,"children":[1]},{"children":[0]}]"#.into();
    let err = doc.load().unwrap_err();
    assert!(matches!(err, LoadError::Node { node: 0, .. }), "{err}");
}

#[test]
fn singular_node_is_skipped_with_a_note() {
    let mut doc = Doc::triangle();
    doc.nodes =
        r#"[{"children":[1,2]},{"mesh":0,"scale":[1,0,1]},{"mesh":0,"translation":[5,0,0]}]"#
            .into();
    let loaded = doc.load().unwrap();
    assert_eq!(loaded.scene.instances().count(), 1);
    assert!(
        loaded
            .notes
            .iter()
            .any(|n| n.contains("node 1 primitive 0: singular")),
        "{:?}",
        loaded.notes
    );
    // Only a singular node: nothing left to load.
    doc.nodes = r#"[{"mesh":0,"scale":[0,0,0]}]"#.into();
    assert!(matches!(
        doc.load().unwrap_err(),
        LoadError::NoGeometry { .. }
    ));
}

#[test]
fn node_transforms_compose_down_the_hierarchy() {
    let mut doc = Doc::triangle();
    // Parent: translate (10, 0, 0) then rotate 90° about z; child: scale 2.
    // World vertex (1, 0, 0) → child (2, 0, 0) → rotated (0, 2, 0) →
    // translated (10, 2, 0).
    doc.nodes = r#"[{"translation":[10,0,0],"rotation":[0,0,0.70710678,0.70710678],"children":[1]},
        {"mesh":0,"scale":[2,2,2]}]"#
        .into();
    let loaded = doc.load().unwrap();
    let (_, inst) = loaded.scene.instances().next().unwrap();
    let p = inst.world_from_local.transform_point3(Vec3::X);
    assert!((p - Vec3::new(10.0, 2.0, 0.0)).length() < 1e-5, "{p}");
    // The same as a column-major matrix.
    doc.nodes = r#"[{"matrix":[0,1,0,0, -1,0,0,0, 0,0,1,0, 10,0,0,1],"children":[1]},{"mesh":0,"scale":[2,2,2]}]"#.into();
    let loaded = doc.load().unwrap();
    let (_, inst) = loaded.scene.instances().next().unwrap();
    assert!(
        (inst.world_from_local.transform_point3(Vec3::X) - Vec3::new(10.0, 2.0, 0.0)).length()
            < 1e-5
    );
}

#[test]
fn gpu_instancing_places_one_instance_per_entry() {
    let mut doc = Doc::triangle();
    // Three translations after the 44 bytes of the template.
    doc.bin
        .extend(f32s(&[1.0, 0.0, 0.0, 2.0, 0.0, 0.0, 3.0, 0.0, 0.0]));
    doc.buffer_views =
        r#"[{"buffer":0,"byteLength":44},{"buffer":0,"byteOffset":44,"byteLength":36}]"#.into();
    doc.accessors = doc.accessors.replace(
        "\"SCALAR\"}]",
        r#""SCALAR"},{"bufferView":1,"componentType":5126,"count":3,"type":"VEC3"}]"#,
    );
    doc.nodes = r#"[{"mesh":0,"translation":[0,10,0],"extensions":{"EXT_mesh_gpu_instancing":{"attributes":{"TRANSLATION":2}}}}]"#.into();
    doc.extra = r#","extensionsUsed":["EXT_mesh_gpu_instancing"],"extensionsRequired":["EXT_mesh_gpu_instancing"]"#.into();
    let loaded = doc.load().unwrap();
    let origins: Vec<Vec3> = loaded
        .scene
        .instances()
        .map(|(_, i)| i.world_from_local.transform_point3(Vec3::ZERO))
        .collect();
    assert_eq!(
        origins,
        vec![
            Vec3::new(1.0, 10.0, 0.0),
            Vec3::new(2.0, 10.0, 0.0),
            Vec3::new(3.0, 10.0, 0.0)
        ]
    );
    assert!(loaded.notes.is_empty(), "{:?}", loaded.notes);
    // Over the instance limit.
    let options = LoadOptions {
        max_instances: 2,
        ..LoadOptions::default()
    };
    let err =
        load_scene_from_bytes(&doc.glb(), Format::Glb, Path::new("i.glb"), &options).unwrap_err();
    assert!(
        matches!(
            err,
            LoadError::TooLarge {
                what: "instances",
                count: 3,
                limit: 2,
                ..
            }
        ),
        "{err}"
    );
    // Attributes with different counts.
    doc.nodes = r#"[{"mesh":0,"extensions":{"EXT_mesh_gpu_instancing":{"attributes":{"TRANSLATION":2,"SCALE":0}}}}]"#.into();
    doc.accessors = doc.accessors.replace(
        r#""count":3,"type":"VEC3","min""#,
        r#""count":2,"type":"VEC3","min""#,
    );
    let err = doc.load().unwrap_err();
    assert!(matches!(err, LoadError::Node { node: 0, .. }), "{err}");
}

#[test]
fn sparse_accessors_override_their_base() {
    let mut doc = Doc::triangle();
    // Sparse: vertex 1 becomes (4, 0, 0). Index u8 at 44, value at 48.
    doc.bin.extend([1, 0, 0, 0]);
    doc.bin.extend(f32s(&[4.0, 0.0, 0.0]));
    doc.buffer_views = r#"[{"buffer":0,"byteLength":44},{"buffer":0,"byteOffset":44,"byteLength":4},{"buffer":0,"byteOffset":48,"byteLength":12}]"#.into();
    doc.accessors = doc.accessors.replace(
        r#""max":[1,1,0]}"#,
        r#""max":[4,1,0],"sparse":{"count":1,"indices":{"bufferView":1,"componentType":5121},"values":{"bufferView":2}}}"#,
    );
    let loaded = doc.load().unwrap();
    assert_eq!(
        only_mesh(&loaded).positions(),
        &[Vec3::ZERO, Vec3::new(4.0, 0.0, 0.0), Vec3::Y]
    );
    // A sparse index past the accessor's count.
    doc.bin[44] = 3;
    let err = doc.load().unwrap_err();
    assert!(
        matches!(err, LoadError::Accessor { accessor: 0, .. }),
        "{err}"
    );
}

#[test]
fn normalized_uvs_u8_u32_and_missing_indices() {
    let mut doc = Doc::triangle();
    // TEXCOORD_1 as normalized u8 pairs (stride 4) at 44; u32 indices at 56.
    doc.bin.extend([255, 0, 0, 0, 0, 51, 0, 0, 255, 255, 0, 0]);
    doc.bin
        .extend([0u32, 2, 1].iter().flat_map(|i| i.to_le_bytes()));
    doc.buffer_views = r#"[{"buffer":0,"byteLength":44},{"buffer":0,"byteOffset":44,"byteLength":12,"byteStride":4},{"buffer":0,"byteOffset":56,"byteLength":12}]"#.into();
    doc.accessors = doc.accessors.replace(
        "\"SCALAR\"}]",
        r#""SCALAR"},{"bufferView":1,"componentType":5121,"normalized":true,"count":3,"type":"VEC2"},
           {"bufferView":2,"componentType":5125,"count":3,"type":"SCALAR"}]"#,
    );
    doc.primitive = r#"{"attributes":{"POSITION":0,"TEXCOORD_1":2},"indices":3}"#.into();
    let options = LoadOptions::default().with_texcoord_set(1);
    let loaded =
        load_scene_from_bytes(&doc.glb(), Format::Glb, Path::new("uv.glb"), &options).unwrap();
    let mesh = only_mesh(&loaded);
    assert_eq!(mesh.triangles(), &[[0, 2, 1]]);
    assert_eq!(
        mesh.uvs().unwrap(),
        &[Vec2::new(1.0, 0.0), Vec2::new(0.0, 0.2), Vec2::ONE]
    );
    // TEXCOORD_0 asked for and absent: no UVs, still loads.
    assert!(only_mesh(&doc.load().unwrap()).uvs().is_none());
    // u8 indices, then no indices at all.
    let mut doc = Doc::triangle();
    doc.bin[36..40].copy_from_slice(&[2, 1, 0, 0]);
    doc.accessors = doc
        .accessors
        .replace(r#""componentType":5123"#, r#""componentType":5121"#);
    assert_eq!(only_mesh(&doc.load().unwrap()).triangles(), &[[2, 1, 0]]);
    doc.primitive = r#"{"attributes":{"POSITION":0}}"#.into();
    assert_eq!(only_mesh(&doc.load().unwrap()).triangles(), &[[0, 1, 2]]);
}

#[test]
fn required_extensions_load_unless_they_compress_geometry() {
    let mut doc = Doc::triangle();
    doc.extra = r#","extensionsUsed":["KHR_texture_transform","KHR_materials_unlit"],"extensionsRequired":["KHR_texture_transform","KHR_materials_unlit"]"#.into();
    let loaded = doc.load().unwrap();
    assert_eq!(loaded.notes.len(), 1, "{:?}", loaded.notes);
    assert!(loaded.notes[0].contains("KHR_materials_unlit"));
    doc.extra = r#","extensionsUsed":["KHR_draco_mesh_compression"],"extensionsRequired":["KHR_draco_mesh_compression"]"#.into();
    assert!(matches!(
        doc.load().unwrap_err(),
        LoadError::Unsupported { .. }
    ));
}

#[test]
fn bad_data_uri_is_a_buffer_error_and_external_buffers_need_a_folder() {
    let doc = Doc::triangle();
    let json = String::from_utf8(doc.embedded())
        .unwrap()
        .replace(";base64,", ";base64,!!");
    assert!(matches!(
        load_gltf(json.as_bytes()).unwrap_err(),
        LoadError::Buffer { buffer: 0, .. }
    ));
    let external = doc.json(r#"{"byteLength":44,"uri":"tri.bin"}"#);
    assert!(matches!(
        load_gltf(external.as_bytes()).unwrap_err(),
        LoadError::Unsupported { .. }
    ));
    // On disk: missing .bin is an Io error naming it; a short one a Buffer error.
    let dir = temp_dir("external");
    let gltf = dir.join("tri.gltf");
    std::fs::write(&gltf, &external).unwrap();
    match load_scene(&gltf, &LoadOptions::default()).unwrap_err() {
        LoadError::Io { path, .. } => assert_eq!(path, dir.join("tri.bin")),
        e => panic!("{e}"),
    }
    std::fs::write(dir.join("tri.bin"), &doc.bin[..40]).unwrap();
    assert!(matches!(
        load_scene(&gltf, &LoadOptions::default()).unwrap_err(),
        LoadError::Buffer { .. }
    ));
    std::fs::write(dir.join("tri.bin"), &doc.bin).unwrap();
    assert_eq!(
        only_mesh(&load_scene(&gltf, &LoadOptions::default()).unwrap())
            .triangles()
            .len(),
        1
    );
    // Percent-escapes that are not UTF-8: an error, not a panic.
    let escaped = doc.json(r#"{"byteLength":44,"uri":"%FF.bin"}"#);
    std::fs::write(&gltf, escaped).unwrap();
    assert!(matches!(
        load_scene(&gltf, &LoadOptions::default()).unwrap_err(),
        LoadError::Buffer { .. }
    ));
    std::fs::remove_dir_all(dir).unwrap();
}

#[test]
fn missing_files_are_io_errors() {
    let path = Path::new("/nonexistent/raypick/scene.glb");
    match load_scene(path, &LoadOptions::default()).unwrap_err() {
        LoadError::Io { path: p, .. } => assert_eq!(p, path),
        e => panic!("{e}"),
    }
}

#[test]
fn unknown_extensions_are_unsupported_unless_they_carry_the_glb_magic() {
    let dir = temp_dir("ext");
    let txt = dir.join("scene.txt");
    std::fs::write(&txt, "v 0 0 0").unwrap();
    assert!(matches!(
        load_scene(&txt, &LoadOptions::default()).unwrap_err(),
        LoadError::Unsupported { .. }
    ));
    let bin = dir.join("scene.bin");
    std::fs::write(&bin, Doc::triangle().glb()).unwrap();
    assert!(load_scene(&bin, &LoadOptions::default()).is_ok());
    std::fs::remove_dir_all(dir).unwrap();
}

#[test]
fn obj_missing_mtl_is_a_note_and_bad_indices_are_obj_errors() {
    let dir = temp_dir("obj");
    let obj = dir.join("quad.obj");
    std::fs::write(
        &obj,
        "mtllib nowhere.mtl\nv 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\nusemtl red\nf 1 2 3 4\n",
    )
    .unwrap();
    let loaded = load_scene(&obj, &LoadOptions::default()).unwrap();
    assert_eq!(only_mesh(&loaded).triangles().len(), 2);
    assert!(
        loaded
            .notes
            .iter()
            .any(|n| n.contains("nowhere.mtl") && n.contains("missing")),
        "{:?}",
        loaded.notes
    );
    // A .mtl tobj would panic on (a colour with two numbers): a note.
    std::fs::write(dir.join("nowhere.mtl"), "newmtl red\nKd 1 0\n").unwrap();
    let loaded = load_scene(&obj, &LoadOptions::default()).unwrap();
    assert!(
        loaded.notes.iter().any(|n| n.contains("fewer than 3")),
        "{:?}",
        loaded.notes
    );
    std::fs::remove_dir_all(dir).unwrap();

    let err = load_obj("v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 9\n").unwrap_err();
    assert!(matches!(err, LoadError::Obj { .. }), "{err}");
    // The parser's error is kept as the source (its type is not raypick's).
    let source = std::error::Error::source(&err).map(|s| s.to_string());
    assert!(
        source
            .as_deref()
            .is_some_and(|s| s.contains("out of bounds")),
        "{err}: {source:?}"
    );
    let err = load_obj("v 0 0 0\nv 1 0 x\n").unwrap_err();
    assert!(matches!(err, LoadError::Obj { .. }), "{err}");
    assert!(matches!(
        load_obj("# nothing\n").unwrap_err(),
        LoadError::NoGeometry { .. }
    ));
    // A lone vertex of a polyline is no segment.
    assert!(matches!(
        load_obj("v 0 0 0\nv 1 0 0\nl 1\n").unwrap_err(),
        LoadError::NoGeometry { .. }
    ));
}

#[test]
fn nodes_shared_by_many_parents_cannot_explode_the_walk() {
    let mut doc = Doc::triangle();
    // Node 0 holds the mesh; below it each level lists the next 8 times:
    // 8^10 ≈ 10^9 paths without a single instance, unless the walk is bounded.
    let mut nodes = vec![r#"{"mesh":0,"children":[1,1,1,1,1,1,1,1]}"#.to_string()];
    nodes.extend((2..=10).map(|next| {
        format!(
            r#"{{"children":[{}]}}"#,
            vec![next.to_string(); 8].join(",")
        )
    }));
    nodes.push("{}".into());
    doc.nodes = format!("[{}]", nodes.join(","));
    let err = doc.load().unwrap_err();
    assert!(
        matches!(
            err,
            LoadError::TooLarge {
                what: "node visits",
                ..
            }
        ),
        "{err}"
    );
    // Shared twice: two instances, both placed.
    doc.nodes = r#"[{"children":[1,1]},{"mesh":0}]"#.into();
    assert_eq!(doc.load().unwrap().scene.instances().count(), 2);
}

/// The template with `mode` on its primitive (indices 0, 1, 2).
fn with_mode(mode: u32) -> Doc {
    let mut doc = Doc::triangle();
    doc.primitive = format!(r#"{{"attributes":{{"POSITION":0}},"indices":1,"mode":{mode}}}"#);
    doc
}

#[test]
fn line_and_point_modes_load_in_specification_order() {
    // Indices 0, 1, 2: by the specification (glTF 2.0 §3.7.2.1), POINTS are
    // v_i, LINES pairs (v_0, v_1) (v_2 left over), LINE_STRIP (v_i, v_{i+1}),
    // LINE_LOOP the strip and (v_2, v_0).
    type Case = (u32, &'static [[u32; 2]], &'static [u32]);
    let cases: [Case; 4] = [
        (0, &[], &[0, 1, 2]),
        (1, &[[0, 1]], &[]),
        (2, &[[0, 1], [1, 2], [2, 0]], &[]),
        (3, &[[0, 1], [1, 2]], &[]),
    ];
    for (mode, lines, points) in cases {
        for bytes in [with_mode(mode).glb(), with_mode(mode).embedded()] {
            let format_loaded = if bytes.starts_with(b"glTF") {
                load_glb(&bytes)
            } else {
                load_gltf(&bytes)
            };
            let loaded = format_loaded.unwrap_or_else(|e| panic!("mode {mode}: {e}"));
            let mesh = only_mesh(&loaded);
            assert!(mesh.triangles().is_empty(), "mode {mode}");
            assert_eq!(mesh.lines(), lines, "mode {mode}");
            assert_eq!(mesh.points(), points, "mode {mode}");
            assert_eq!(loaded.scene.instances().count(), 1);
        }
    }
    let loaded = with_mode(1).load().unwrap();
    assert!(
        loaded
            .notes
            .iter()
            .any(|n| n.contains("3 indices is not a multiple of 2")),
        "{:?}",
        loaded.notes
    );
    // Without indices: the positions in order.
    let mut doc = with_mode(3);
    doc.primitive = r#"{"attributes":{"POSITION":0},"mode":3}"#.into();
    assert_eq!(only_mesh(&doc.load().unwrap()).lines(), &[[0, 1], [1, 2]]);
}

#[test]
fn hostile_line_and_point_primitives_are_typed_errors() {
    // An index past the vertices: the line's or the point's own error.
    for (mode, want_line) in [(0, false), (1, true), (2, true), (3, true)] {
        let mut doc = with_mode(mode);
        doc.bin[38] = 9; // second index: 1 → 9, with 3 vertices
        match doc.load().unwrap_err() {
            LoadError::Mesh {
                source: MeshError::LineIndexOutOfRange { index: 9, .. },
                ..
            } if want_line => {}
            LoadError::Mesh {
                source:
                    MeshError::PointIndexOutOfRange {
                        point: 1, index: 9, ..
                    },
                ..
            } if !want_line => {}
            e => panic!("mode {mode}: {e}"),
        }
    }
    // NaN positions.
    let mut doc = with_mode(2);
    doc.bin[0..4].copy_from_slice(&f32::NAN.to_le_bytes());
    assert!(matches!(
        doc.load().unwrap_err(),
        LoadError::Mesh {
            source: MeshError::NonFinitePosition { vertex: 0 },
            ..
        }
    ));
    // A count beyond the budget, refused before the indices are read.
    let mut doc = with_mode(0);
    doc.accessors = doc.accessors.replace(
        r#""count":3,"type":"SCALAR""#,
        r#""count":4000000000,"type":"SCALAR""#,
    );
    let err = doc.load().unwrap_err();
    assert!(
        matches!(err, LoadError::TooLarge { what, .. } if what.contains("points")),
        "{err}"
    );
    // One index of a LINE_LOOP: no segment, so nothing to load.
    let mut doc = with_mode(2);
    doc.accessors = doc.accessors.replace(
        r#""count":3,"type":"SCALAR""#,
        r#""count":1,"type":"SCALAR""#,
    );
    assert!(matches!(
        doc.load().unwrap_err(),
        LoadError::NoGeometry { .. }
    ));
}
