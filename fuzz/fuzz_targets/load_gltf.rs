//! glTF JSON or GLB bytes (sniffed by the `glTF` magic) must load or fail
//! with a `LoadError`: never panic, never allocate without bound.
#![no_main]

use std::path::Path;

use libfuzzer_sys::fuzz_target;
use raypick::{load_scene_from_bytes, Format, LoadOptions};

fuzz_target!(|data: &[u8]| {
    // Small limits keep each run fast; the checks they exercise are the same.
    let options = LoadOptions {
        max_vertices: 1 << 16,
        max_triangles: 1 << 16,
        max_instances: 1 << 12,
        ..LoadOptions::default()
    };
    let _ = load_scene_from_bytes(data, Format::Gltf, Path::new("fuzz.gltf"), &options);
});
