//! Helpers shared by the `load_*` tests: base64 and embedding a glTF's
//! external buffers as data URIs so a file can be loaded (and mutated) in
//! memory.
#![allow(dead_code)]

use std::path::Path;

/// Standard base64 with `=` padding.
pub fn base64(bytes: &[u8]) -> String {
    const A: &[u8; 64] = b"ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
    let mut s = String::new();
    for c in bytes.chunks(3) {
        let byte = |i: usize| *c.get(i).unwrap_or(&0) as u32;
        let n = byte(0) << 16 | byte(1) << 8 | byte(2);
        for k in 0..4 {
            if k <= c.len() {
                s.push(A[(n >> (18 - 6 * k) & 63) as usize] as char);
            } else {
                s.push('=');
            }
        }
    }
    s
}

/// The glTF JSON at `path` with every external buffer replaced by a data
/// URI of the file's bytes.
pub fn embed_buffers(path: &Path) -> Vec<u8> {
    let text = std::fs::read(path).expect("read glTF");
    let mut root: gltf::json::Value = gltf::json::deserialize::from_slice(&text).expect("JSON");
    let dir = path.parent().expect("folder");
    for buffer in root["buffers"].as_array_mut().expect("buffers") {
        let Some(uri) = buffer["uri"].as_str() else {
            continue;
        };
        if uri.starts_with("data:") {
            continue;
        }
        let bytes = std::fs::read(dir.join(uri)).expect("read buffer");
        buffer["uri"] = format!("data:application/octet-stream;base64,{}", base64(&bytes)).into();
    }
    gltf::json::serialize::to_vec(&root).expect("serialise")
}
