//! OBJ text must load or fail with a `LoadError`: never panic.
#![no_main]

use std::path::Path;

use libfuzzer_sys::fuzz_target;
use raypick::{load_scene_from_bytes, Format, LoadOptions};

fuzz_target!(|data: &[u8]| {
    let options = LoadOptions {
        max_vertices: 1 << 16,
        max_triangles: 1 << 16,
        ..LoadOptions::default()
    };
    let _ = load_scene_from_bytes(data, Format::Obj, Path::new("fuzz.obj"), &options);
});
