//! glTF 2.0 and GLB. The `gltf` crate parses and validates the JSON; the
//! GLB container, the buffers (GLB chunk, `data:` URIs, external files) and
//! every accessor are decoded here, each size checked against the bytes
//! that back it before anything is allocated. (The crate's own readers
//! panic on some malformed files: `count − 1` underflow, byte strides
//! smaller than an element, undecodable percent-escapes in URIs.)
//!
//! - The default scene (or the first) is walked from its roots; node
//!   transforms (TRS or matrix) are composed in f64 down the hierarchy.
//! - Each mesh primitive reached becomes one model, built once and shared
//!   by every node that references its mesh; each (node, primitive) is one
//!   instance with [`Source::Gltf`]. EXT_mesh_gpu_instancing expands a node
//!   into one instance per entry, `node_world · T · R · S`.
//! - Modes TRIANGLES, TRIANGLE_STRIP (triangle i = `(v_i, v_{i+1+i%2},
//!   v_{i+2−i%2})`) and TRIANGLE_FAN (triangle i = `(v_{i+1}, v_{i+2}, v_0)`)
//!   are triangulated in that order, so `Hit::triangle` indexes the
//!   primitive's triangles as the specification numbers them. LINES
//!   (segment i = `(v_{2i}, v_{2i+1})`), LINE_STRIP (`(v_i, v_{i+1})`) and
//!   LINE_LOOP (the strip, then `(v_{n−1}, v_0)`) become the model's
//!   [`Mesh::lines`](crate::Mesh::lines) in that order, POINTS its
//!   [`Mesh::points`](crate::Mesh::points) (point i = `v_i`).
//! - POSITION, NORMAL, TEXCOORD_n, TANGENT in any component type glTF or
//!   KHR_mesh_quantization allows (normalized integers as the specification
//!   maps them), sparse or not; u8/u16/u32 indices or none. TANGENT's `w` is
//!   negated on load: glTF's bitangent points up the image (−∂P/∂v), raypick's
//!   along +∂P/∂v (see the TANGENT read and docs/tangents.md).
//! - UVs are the file's `TEXCOORD_n` as stored: KHR_texture_transform
//!   belongs to a material's texture reference, not to the mesh, and is not
//!   applied.
//! - `extensionsRequired` that do not change geometry (materials, textures,
//!   lights, KHR_texture_transform) are accepted; compressed geometry
//!   (Draco, meshopt) is [`LoadError::Unsupported`].

mod accessors;
mod container;
mod walk;

use std::borrow::Cow;
use std::cell::OnceCell;
use std::collections::HashMap;
use std::path::Path;

use ::gltf::json;
use ::gltf::mesh::Semantic;
use ::gltf::Document;

use super::{Budget, LoadError, LoadOptions, Parsed};
use container::split_glb;
use walk::Geometry;

/// Extensions that change how geometry is stored and that raypick cannot
/// decode.
const UNSUPPORTED_GEOMETRY: [&str; 3] = [
    "KHR_draco_mesh_compression",
    "EXT_meshopt_compression",
    "KHR_meshopt_compression",
];

/// Extensions raypick reads itself (no note when a file requires them).
const HANDLED: [&str; 3] = [
    "EXT_mesh_gpu_instancing",
    "KHR_mesh_quantization",
    "KHR_texture_transform",
];

/// Parses glTF JSON or GLB. `require_glb`: the bytes must carry the GLB
/// magic (the file was named `.glb`). `base`: folder for external buffers,
/// `None` for an in-memory load.
pub(super) fn parse(
    bytes: &[u8],
    require_glb: bool,
    base: Option<&Path>,
    path: &Path,
    options: &LoadOptions,
) -> Result<Parsed, LoadError> {
    let (json_bytes, blob) = if bytes.starts_with(b"glTF") {
        split_glb(bytes).map_err(|what| LoadError::Container {
            path: path.to_owned(),
            what,
        })?
    } else if require_glb {
        let found = &bytes[..bytes.len().min(4)];
        return Err(LoadError::Container {
            path: path.to_owned(),
            what: format!("wrong magic {found:?}, expected \"glTF\""),
        });
    } else {
        (bytes, None)
    };
    let gltf_error = |source: ::gltf::Error| LoadError::Gltf {
        path: path.to_owned(),
        source: Box::new(source),
    };
    let unsupported_version = |version: String| LoadError::Unsupported {
        path: path.to_owned(),
        what: format!("glTF {version} is not supported: version 2.0 required"),
    };
    let mut root: json::Root = json::deserialize::from_slice(json_bytes).map_err(|e| {
        older_version(json_bytes).map_or_else(
            || gltf_error(::gltf::Error::Deserialize(e)),
            unsupported_version,
        )
    })?;
    if !root.asset.version.starts_with("2.") {
        return Err(unsupported_version(root.asset.version.clone()));
    }
    let mut notes = Vec::new();
    for ext in std::mem::take(&mut root.extensions_required) {
        if UNSUPPORTED_GEOMETRY.contains(&ext.as_str()) {
            return Err(LoadError::Unsupported {
                path: path.to_owned(),
                what: format!("required extension {ext} (compressed geometry)"),
            });
        }
        if !HANDLED.contains(&ext.as_str()) {
            notes.push(format!(
                "required extension {ext} ignored (it does not change geometry)"
            ));
        }
    }
    check_position_indices(&root, path)?;
    let document = Document::from_json(root).map_err(gltf_error)?;
    let mut loader = Loader {
        document: &document,
        buffers: (0..document.buffers().len())
            .map(|_| OnceCell::new())
            .collect(),
        blob,
        base,
        path,
        options,
        budget: Budget::new(path, options),
        models: HashMap::new(),
        geometry: HashMap::new(),
        parsed: Parsed {
            notes,
            ..Parsed::default()
        },
    };
    loader.walk()?;
    Ok(loader.parsed)
}

/// The version of a glTF JSON that did not deserialize as glTF 2.0, when it
/// says it is another one: `asset.version` other than `2.x`, or, with no
/// version, the named maps where 2.0 has arrays (`"buffers": {"name":
/// …}`, glTF 1.0). `None` for anything else (then the parser's own error
/// stands).
fn older_version(json_bytes: &[u8]) -> Option<String> {
    let value: json::Value = json::deserialize::from_slice(json_bytes).ok()?;
    match value.get("asset").and_then(|a| a.get("version")) {
        Some(json::Value::String(v)) if !v.starts_with("2.") => return Some(v.clone()),
        Some(json::Value::Number(n)) => return Some(n.to_string()),
        Some(_) => return None,
        None => {}
    }
    let maps = ["accessors", "buffers", "bufferViews", "meshes", "nodes"]
        .iter()
        .any(|k| value.get(k).is_some_and(json::Value::is_object));
    maps.then(|| "1.0".to_owned())
}

/// The gltf crate's validation indexes `accessors[POSITION]` before checking
/// that the index exists (a panic); check it first.
fn check_position_indices(root: &json::Root, path: &Path) -> Result<(), LoadError> {
    for (m, mesh) in root.meshes.iter().enumerate() {
        for (p, primitive) in mesh.primitives.iter().enumerate() {
            let position = json::validation::Checked::Valid(Semantic::Positions);
            if let Some(index) = primitive.attributes.get(&position) {
                if index.value() >= root.accessors.len() {
                    return Err(LoadError::Accessor {
                        path: path.to_owned(),
                        accessor: index.value(),
                        used_by: format!("mesh {m} primitive {p} POSITION"),
                        what: format!("does not exist ({} accessors)", root.accessors.len()),
                    });
                }
            }
        }
    }
    Ok(())
}

struct Loader<'a> {
    document: &'a Document,
    buffers: Vec<OnceCell<Cow<'a, [u8]>>>,
    blob: Option<&'a [u8]>,
    base: Option<&'a Path>,
    path: &'a Path,
    options: &'a LoadOptions,
    budget: Budget<'a>,
    /// (mesh, primitive) → index into `parsed.meshes`, or `None` when the
    /// primitive was skipped (built once, noted once).
    models: HashMap<(usize, usize), Option<usize>>,
    /// Accessors of each built model → its index in `parsed.meshes`.
    geometry: HashMap<Geometry, usize>,
    parsed: Parsed,
}

impl<'a> Loader<'a> {
    fn node_error(&self, node: usize, what: String) -> LoadError {
        LoadError::Node {
            path: self.path.to_owned(),
            node,
            what,
        }
    }

    fn buffer_error(&self, buffer: usize, what: String) -> LoadError {
        LoadError::Buffer {
            path: self.path.to_owned(),
            buffer,
            what,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::accessors::component;
    use super::container::{decode_base64, percent_decode};
    use super::walk::triangulate;
    use ::gltf::accessor::DataType;
    use ::gltf::mesh::Mode;

    #[test]
    fn strips_and_fans_follow_the_specification_order() {
        let v = [10, 11, 12, 13, 14];
        assert_eq!(
            triangulate(Mode::TriangleStrip, &v),
            vec![[10, 11, 12], [11, 13, 12], [12, 13, 14]]
        );
        assert_eq!(
            triangulate(Mode::TriangleFan, &v),
            vec![[11, 12, 10], [12, 13, 10], [13, 14, 10]]
        );
        assert_eq!(triangulate(Mode::Triangles, &v), vec![[10, 11, 12]]);
    }

    #[test]
    fn base64_round_trips_known_vectors() {
        for (plain, enc) in [
            ("", ""),
            ("f", "Zg=="),
            ("fo", "Zm8="),
            ("foo", "Zm9v"),
            ("foob", "Zm9vYg=="),
            ("fooba", "Zm9vYmE="),
            ("foobar", "Zm9vYmFy"),
        ] {
            assert_eq!(
                decode_base64(enc).as_deref(),
                Some(plain.as_bytes()),
                "{enc}"
            );
        }
        assert_eq!(decode_base64("Zm9v!"), None);
        assert_eq!(decode_base64("Z"), None);
    }

    #[test]
    fn percent_decoding_rejects_non_utf8() {
        assert_eq!(percent_decode("a%20b.bin").as_deref(), Some("a b.bin"));
        assert_eq!(percent_decode("100%").as_deref(), Some("100%"));
        assert_eq!(percent_decode("%FF.bin"), None);
    }

    #[test]
    fn normalized_components_follow_the_specification() {
        assert_eq!(component(&[0x81], DataType::I8, true), -1.0);
        assert_eq!(component(&[0x80], DataType::I8, true), -1.0);
        assert_eq!(component(&[127], DataType::I8, true), 1.0);
        assert_eq!(component(&[255], DataType::U8, true), 1.0);
        assert_eq!(component(&[0xFF, 0x7F], DataType::I16, true), 1.0);
        assert_eq!(component(&[0xFF, 0xFF], DataType::U16, true), 1.0);
        assert_eq!(component(&[7, 0], DataType::U16, false), 7.0);
    }
}
