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
//!   primitive's triangles as the specification numbers them. Points and
//!   lines are skipped with a note.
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

use std::borrow::Cow;
use std::cell::OnceCell;
use std::collections::HashMap;
use std::path::{Path, PathBuf};

use ::gltf::accessor::{DataType, Dimensions};
use ::gltf::json;
use ::gltf::mesh::{Mode, Semantic};
use ::gltf::{Accessor, Document};
use glam::{Affine3A, DAffine3, DMat4, DQuat, DVec3, Vec2, Vec3, Vec4};

use super::{mesh_error, Budget, LoadError, LoadOptions, Parsed, Placement};
use crate::mesh::{Mesh, MeshError};
use crate::scene::Source;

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
    let gltf_error = |source| LoadError::Gltf {
        path: path.to_owned(),
        source,
    };
    let mut root: json::Root = json::deserialize::from_slice(json_bytes)
        .map_err(|e| gltf_error(::gltf::Error::Deserialize(e)))?;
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

/// Splits a GLB into its JSON chunk and optional BIN chunk (glTF 2.0 §4.4).
/// Unknown chunks after the first are ignored, as the specification asks.
fn split_glb(bytes: &[u8]) -> Result<(&[u8], Option<&[u8]>), String> {
    let u32_at = |at: usize| -> Option<u32> {
        let b = bytes.get(at..at.checked_add(4)?)?;
        Some(u32::from_le_bytes([b[0], b[1], b[2], b[3]]))
    };
    let (Some(version), Some(length)) = (u32_at(4), u32_at(8)) else {
        return Err(format!(
            "{} bytes, shorter than the 12-byte header",
            bytes.len()
        ));
    };
    if version != 2 {
        return Err(format!("version {version}, expected 2"));
    }
    let length = length as usize;
    if length > bytes.len() {
        return Err(format!(
            "header says {length} bytes, file has {} (truncated)",
            bytes.len()
        ));
    }
    let bytes = &bytes[..length];
    let mut at = 12;
    let mut json = None;
    let mut bin = None;
    while at < bytes.len() {
        let (Some(len), Some(kind)) = (u32_at(at), u32_at(at + 4)) else {
            return Err(format!("truncated chunk header at byte {at}"));
        };
        let start = at + 8;
        let end = start
            .checked_add(len as usize)
            .filter(|&end| end <= bytes.len())
            .ok_or_else(|| {
                format!(
                    "chunk at byte {at} claims {len} bytes, {} remain",
                    bytes.len() - start.min(bytes.len())
                )
            })?;
        let data = &bytes[start..end];
        match (&kind.to_le_bytes(), json.is_none()) {
            (b"JSON", true) => json = Some(data),
            (_, true) => return Err("first chunk is not JSON".into()),
            (b"BIN\0", false) if bin.is_none() => bin = Some(data),
            _ => {}
        }
        at = end;
    }
    let json = json.ok_or("no JSON chunk")?;
    Ok((json, bin))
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

/// What makes two primitives the same model: mode and accessors.
#[derive(Clone, Copy, PartialEq, Eq, Hash)]
struct Geometry {
    mode: u32,
    positions: usize,
    indices: Option<usize>,
    normals: Option<usize>,
    uvs: Option<usize>,
    tangents: Option<usize>,
}

/// Where elements lie in a buffer view: `count` elements of `size` bytes
/// from byte `offset`, `stride` apart (`None`: tightly packed).
struct Layout {
    offset: usize,
    count: usize,
    size: usize,
    stride: Option<usize>,
}

/// An accessor's elements located in their buffer: element `i` is
/// `bytes[i * stride..][..size]`, all in range (checked on construction).
struct Elements<'b> {
    bytes: &'b [u8],
    stride: usize,
    size: usize,
    count: usize,
}

impl Elements<'_> {
    fn get(&self, i: usize) -> &[u8] {
        &self.bytes[i * self.stride..i * self.stride + self.size]
    }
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

    /// Walks the default scene (or the first) depth first with an explicit
    /// stack (no recursion to overflow), refusing cycles.
    fn walk(&mut self) -> Result<(), LoadError> {
        let document = self.document;
        let Some(scene) = document
            .default_scene()
            .or_else(|| document.scenes().next())
        else {
            self.parsed.notes.push("no scene".into());
            return Ok(());
        };
        enum Step<'d> {
            Enter(::gltf::Node<'d>, DAffine3),
            Leave(usize),
        }
        let mut on_path = vec![false; document.nodes().len()];
        // A node listed as the child of several parents (the specification
        // forbids it, files do it) is visited once per path: bound the walk
        // so repeated references cannot blow up exponentially.
        let max_visits = document
            .nodes()
            .len()
            .saturating_add(self.options.max_instances);
        let mut visits = 0usize;
        let mut stack: Vec<Step> = scene
            .nodes()
            .map(|n| Step::Enter(n, DAffine3::IDENTITY))
            .collect();
        // Popped from the end: reverse so nodes are visited in file order.
        stack.reverse();
        while let Some(step) = stack.pop() {
            let (node, parent) = match step {
                Step::Leave(i) => {
                    on_path[i] = false;
                    continue;
                }
                Step::Enter(node, parent) => (node, parent),
            };
            let i = node.index();
            if on_path[i] {
                return Err(self.node_error(i, "is its own ancestor (cycle in `children`)".into()));
            }
            on_path[i] = true;
            visits += 1;
            if visits > max_visits {
                return Err(LoadError::TooLarge {
                    path: self.path.to_owned(),
                    what: "node visits",
                    count: visits,
                    limit: max_visits,
                });
            }
            let world = parent * local_transform(&node);
            if !world.is_finite() {
                return Err(self.node_error(i, "transform is not finite".into()));
            }
            if let Some(mesh) = node.mesh() {
                self.place_mesh(&node, &mesh, world)?;
            }
            if node.skin().is_some() {
                self.parsed
                    .notes
                    .push(format!("node {i}: skinned mesh loaded in its bind pose"));
            }
            stack.push(Step::Leave(i));
            let first_child = stack.len();
            stack.extend(node.children().map(|c| Step::Enter(c, world)));
            stack[first_child..].reverse();
        }
        Ok(())
    }

    /// One instance per (primitive, EXT_mesh_gpu_instancing entry).
    fn place_mesh(
        &mut self,
        node: &::gltf::Node<'a>,
        mesh: &::gltf::Mesh<'a>,
        world: DAffine3,
    ) -> Result<(), LoadError> {
        let entries = self.gpu_instances(node)?;
        for primitive in mesh.primitives() {
            let key = (mesh.index(), primitive.index());
            let model = match self.models.get(&key) {
                Some(&m) => m,
                None => {
                    let m = self.primitive(mesh, &primitive)?;
                    self.models.insert(key, m);
                    m
                }
            };
            let Some(model) = model else { continue };
            let source = Source::Gltf {
                node: node.index(),
                primitive: primitive.index(),
            };
            let placements: Vec<_> = match &entries {
                None => vec![(world, None)],
                Some(entries) => entries
                    .iter()
                    .enumerate()
                    .map(|(e, local)| (world * *local, Some(e)))
                    .collect(),
            };
            self.budget.instances(placements.len())?;
            for (transform, entry) in placements {
                self.parsed.placements.push(Placement {
                    mesh: model,
                    world_from_local: to_affine(transform),
                    source,
                    entry,
                });
            }
        }
        Ok(())
    }

    /// The node's EXT_mesh_gpu_instancing transforms `T · R · S`, if it has
    /// the extension.
    fn gpu_instances(
        &mut self,
        node: &::gltf::Node<'a>,
    ) -> Result<Option<Vec<DAffine3>>, LoadError> {
        let Some(ext) = node.extension_value("EXT_mesh_gpu_instancing") else {
            return Ok(None);
        };
        let i = node.index();
        let Some(attributes) = ext.get("attributes").and_then(|a| a.as_object()) else {
            return Err(self.node_error(
                i,
                "EXT_mesh_gpu_instancing has no `attributes` object".into(),
            ));
        };
        let accessor = |name: &str| -> Result<Option<Accessor<'a>>, LoadError> {
            let Some(value) = attributes.get(name) else {
                return Ok(None);
            };
            let found = value
                .as_u64()
                .and_then(|a| self.document.accessors().nth(usize::try_from(a).ok()?));
            found.map(Some).ok_or_else(|| {
                self.node_error(
                    i,
                    format!("EXT_mesh_gpu_instancing {name}: no accessor {value}"),
                )
            })
        };
        let (t, r, s) = (
            accessor("TRANSLATION")?,
            accessor("ROTATION")?,
            accessor("SCALE")?,
        );
        let counts: Vec<usize> = [&t, &r, &s]
            .iter()
            .filter_map(|a| a.as_ref().map(Accessor::count))
            .collect();
        let Some(&count) = counts.first() else {
            return Err(self.node_error(
                i,
                "EXT_mesh_gpu_instancing names no TRANSLATION, ROTATION or SCALE".into(),
            ));
        };
        if counts.iter().any(|&c| c != count) {
            return Err(self.node_error(
                i,
                format!("EXT_mesh_gpu_instancing attributes have different counts {counts:?}"),
            ));
        }
        // Checked before decoding: the accessors size the allocation.
        if count > self.options.max_instances {
            return Err(LoadError::TooLarge {
                path: self.path.to_owned(),
                what: "instances",
                count,
                limit: self.options.max_instances,
            });
        }
        let label = |name: &str| format!("node {i} EXT_mesh_gpu_instancing {name}");
        let read3 = |this: &Self, a: &Option<Accessor<'a>>, name: &str| {
            a.as_ref()
                .map(|a| this.read_floats::<3>(a, &label(name)))
                .transpose()
        };
        let translations = read3(self, &t, "TRANSLATION")?;
        let scales = read3(self, &s, "SCALE")?;
        let rotations = r
            .as_ref()
            .map(|a| self.read_floats::<4>(a, &label("ROTATION")))
            .transpose()?;
        let entries = (0..count)
            .map(|e| {
                let t = translations
                    .as_ref()
                    .map_or(DVec3::ZERO, |v| DVec3::from(v[e].map(f64::from)));
                let s = scales
                    .as_ref()
                    .map_or(DVec3::ONE, |v| DVec3::from(v[e].map(f64::from)));
                let r = rotations
                    .as_ref()
                    .map_or(DQuat::IDENTITY, |v| unit_quat(v[e]));
                DAffine3::from_scale_rotation_translation(s, r, t)
            })
            .collect();
        Ok(Some(entries))
    }

    /// Decodes one primitive into a mesh, or `None` (with a note) when it
    /// has no triangles to pick.
    fn primitive(
        &mut self,
        mesh: &::gltf::Mesh<'a>,
        primitive: &::gltf::Primitive<'a>,
    ) -> Result<Option<usize>, LoadError> {
        let label = match mesh.name() {
            Some(name) => format!(
                "mesh {} '{name}' primitive {}",
                mesh.index(),
                primitive.index()
            ),
            None => format!("mesh {} primitive {}", mesh.index(), primitive.index()),
        };
        let mode = primitive.mode();
        if !matches!(
            mode,
            Mode::Triangles | Mode::TriangleStrip | Mode::TriangleFan
        ) {
            self.parsed
                .notes
                .push(format!("{label}: mode {mode:?} skipped"));
            return Ok(None);
        }
        let Some(positions) = primitive.get(&Semantic::Positions) else {
            self.parsed
                .notes
                .push(format!("{label}: no POSITION, skipped"));
            return Ok(None);
        };
        let indices = primitive.indices();
        let n = indices.as_ref().map_or(positions.count(), Accessor::count);
        let triangle_count = match mode {
            Mode::Triangles => n / 3,
            _ => n.saturating_sub(2),
        };
        if triangle_count == 0 {
            self.parsed
                .notes
                .push(format!("{label}: no triangles, skipped"));
            return Ok(None);
        }
        if mode == Mode::Triangles && n % 3 != 0 {
            self.parsed.notes.push(format!(
                "{label}: {n} indices is not a multiple of 3, last {} ignored",
                n % 3
            ));
        }
        // Meshes that differ only in material reuse the same accessors: they
        // share one model too.
        let attribute = |semantic| primitive.get(&semantic).map(|a| a.index());
        let geometry = Geometry {
            mode: mode.as_gl_enum(),
            positions: positions.index(),
            indices: indices.as_ref().map(Accessor::index),
            normals: attribute(Semantic::Normals),
            uvs: attribute(Semantic::TexCoords(self.options.texcoord_set)),
            tangents: attribute(Semantic::Tangents),
        };
        if let Some(&model) = self.geometry.get(&geometry) {
            return Ok(Some(model));
        }
        self.budget.vertices(positions.count())?;
        self.budget.triangles(triangle_count)?;
        let vertices: Vec<Vec3> = self
            .read_floats::<3>(&positions, &format!("{label} POSITION"))?
            .into_iter()
            .map(Vec3::from)
            .collect();
        let index = match &indices {
            Some(a) => self.read_indices(a, &format!("{label} indices"))?,
            None => {
                let n = u32::try_from(n).map_err(|_| LoadError::TooLarge {
                    path: self.path.to_owned(),
                    what: "vertices",
                    count: n,
                    limit: u32::MAX as usize,
                })?;
                (0..n).collect()
            }
        };
        let triangles = triangulate(mode, &index);
        let on_error = mesh_error(self.path, &label);
        let mut out = Mesh::new(vertices, triangles).map_err(&on_error)?;
        let attribute_count = |a: &Accessor| {
            if a.count() == positions.count() {
                Ok(())
            } else {
                Err(MeshError::AttributeLength {
                    attribute: "",
                    expected: positions.count(),
                    found: a.count(),
                })
            }
        };
        let length_error = |name: &'static str| {
            move |e: MeshError| match e {
                MeshError::AttributeLength {
                    expected, found, ..
                } => MeshError::AttributeLength {
                    attribute: name,
                    expected,
                    found,
                },
                e => e,
            }
        };
        if let Some(a) = primitive.get(&Semantic::Normals) {
            attribute_count(&a)
                .map_err(length_error("normals"))
                .map_err(&on_error)?;
            let v = self.read_floats::<3>(&a, &format!("{label} NORMAL"))?;
            out = out
                .with_normals(v.into_iter().map(Vec3::from).collect())
                .map_err(&on_error)?;
        }
        let set = self.options.texcoord_set;
        if let Some(a) = primitive.get(&Semantic::TexCoords(set)) {
            attribute_count(&a)
                .map_err(length_error("uvs"))
                .map_err(&on_error)?;
            let v = self.read_floats::<2>(&a, &format!("{label} TEXCOORD_{set}"))?;
            out = out
                .with_uvs(v.into_iter().map(Vec2::from).collect())
                .map_err(&on_error)?;
        }
        if let Some(a) = primitive.get(&Semantic::Tangents) {
            attribute_count(&a)
                .map_err(length_error("tangents"))
                .map_err(&on_error)?;
            let v = self.read_floats::<4>(&a, &format!("{label} TANGENT"))?;
            // glTF's bitangent `w·cross(N, T)` is the normal texture's +Y, which
            // points *up* the image, i.e. along −∂P/∂v of the UVs as stored (v
            // grows down). raypick's bitangent is along +∂P/∂v (crate::tangent),
            // so `w` is negated here. Measured (tests/tangents_real.rs,
            // docs/tangents.md): the files' w is the negation of MikkTSpace on
            // the stored UVs at 100 % of NormalTangentMirrorTest's and
            // WaterBottle's vertices and 99.5 % of Avocado's (Suzanne alone
            // agrees unnegated).
            out = out
                .with_tangents(
                    v.into_iter()
                        .map(|[x, y, z, w]| Vec4::new(x, y, z, -w))
                        .collect(),
                )
                .map_err(&on_error)?;
        }
        if primitive.morph_targets().next().is_some() {
            self.parsed.notes.push(format!(
                "{label}: morph targets ignored (base geometry loaded)"
            ));
        }
        self.parsed.meshes.push(out);
        let model = self.parsed.meshes.len() - 1;
        self.geometry.insert(geometry, model);
        Ok(Some(model))
    }

    /// The bytes of buffer `index`, resolved on first use (so a file whose
    /// animation lives in a missing `.bin` still loads its geometry).
    fn buffer(&self, index: usize) -> Result<&[u8], LoadError> {
        let cell = self
            .buffers
            .get(index)
            .ok_or_else(|| self.buffer_error(index, "does not exist".into()))?;
        if let Some(data) = cell.get() {
            return Ok(data);
        }
        let buffer = self
            .document
            .buffers()
            .nth(index)
            .ok_or_else(|| self.buffer_error(index, "does not exist".into()))?;
        let data: Cow<'a, [u8]> = match buffer.source() {
            ::gltf::buffer::Source::Bin => Cow::Borrowed(self.blob.ok_or_else(|| {
                self.buffer_error(
                    index,
                    "refers to the GLB BIN chunk, but the file has none".into(),
                )
            })?),
            ::gltf::buffer::Source::Uri(uri) => Cow::Owned(self.read_uri(index, uri)?),
        };
        if data.len() < buffer.length() {
            return Err(self.buffer_error(
                index,
                format!(
                    "has {} bytes, byteLength says {}",
                    data.len(),
                    buffer.length()
                ),
            ));
        }
        Ok(cell.get_or_init(|| data))
    }

    fn read_uri(&self, index: usize, uri: &str) -> Result<Vec<u8>, LoadError> {
        if let Some(rest) = uri.strip_prefix("data:") {
            let Some((_, payload)) = rest.split_once(";base64,") else {
                return Err(self.buffer_error(index, "data URI is not base64".into()));
            };
            return decode_base64(payload)
                .ok_or_else(|| self.buffer_error(index, "data URI has invalid base64".into()));
        }
        let file = uri
            .strip_prefix("file://")
            .or_else(|| uri.strip_prefix("file:"));
        if file.is_none() && uri.contains(':') {
            return Err(LoadError::Unsupported {
                path: self.path.to_owned(),
                what: format!("buffer {index} URI scheme in '{uri}'"),
            });
        }
        let Some(base) = self.base else {
            return Err(LoadError::Unsupported {
                path: self.path.to_owned(),
                what: format!("buffer {index} is an external file '{uri}' (in-memory load)"),
            });
        };
        let relative = percent_decode(file.unwrap_or(uri)).ok_or_else(|| {
            self.buffer_error(
                index,
                format!("URI '{uri}' is not valid UTF-8 once decoded"),
            )
        })?;
        let file: PathBuf = base.join(relative);
        std::fs::read(&file).map_err(|source| LoadError::Io { path: file, source })
    }

    fn accessor_error(&self, accessor: &Accessor, used_by: &str, what: String) -> LoadError {
        LoadError::Accessor {
            path: self.path.to_owned(),
            accessor: accessor.index(),
            used_by: used_by.to_owned(),
            what,
        }
    }

    /// Locates the elements `layout` describes in `view`, checking every
    /// bound (with overflow checks) before any element is read.
    fn elements(
        &self,
        accessor: &Accessor,
        used_by: &str,
        view: ::gltf::buffer::View,
        layout: Layout,
    ) -> Result<Elements<'_>, LoadError> {
        let Layout {
            offset,
            count,
            size,
            stride,
        } = layout;
        let err = |what: String| self.accessor_error(accessor, used_by, what);
        let buffer = self.buffer(view.buffer().index())?;
        let view_bytes = view
            .offset()
            .checked_add(view.length())
            .and_then(|end| buffer.get(view.offset()..end))
            .ok_or_else(|| {
                err(format!(
                    "buffer view {} (bytes {}+{}) lies past the end of buffer {} ({} bytes)",
                    view.index(),
                    view.offset(),
                    view.length(),
                    view.buffer().index(),
                    buffer.len()
                ))
            })?;
        let stride = stride.unwrap_or(size);
        if stride < size {
            return Err(err(format!(
                "byte stride {stride} is smaller than an element ({size} bytes)"
            )));
        }
        let span = match count {
            0 => Some(0),
            _ => stride
                .checked_mul(count - 1)
                .and_then(|s| s.checked_add(size)),
        };
        let bytes = span
            .and_then(|span| Some(offset..offset.checked_add(span)?))
            .and_then(|range| view_bytes.get(range))
            .ok_or_else(|| {
                err(format!(
                    "{count} elements of {size} bytes (stride {stride}) from byte {offset} run past the end of buffer view {} ({} bytes)",
                    view.index(),
                    view_bytes.len()
                ))
            })?;
        Ok(Elements {
            bytes,
            stride,
            size,
            count,
        })
    }

    /// Decodes every element with `decode`, honouring sparse storage; an
    /// accessor without a buffer view is zeros (glTF 2.0 §3.6.2.3).
    fn decode<T: Copy>(
        &self,
        accessor: &Accessor,
        used_by: &str,
        zero: T,
        decode: impl Fn(&[u8]) -> T,
    ) -> Result<Vec<T>, LoadError> {
        let size = accessor.size();
        let count = accessor.count();
        let mut out = match accessor.view() {
            Some(view) => {
                let stride = view.stride();
                let layout = Layout {
                    offset: accessor.offset(),
                    count,
                    size,
                    stride,
                };
                let e = self.elements(accessor, used_by, view, layout)?;
                (0..e.count).map(|i| decode(e.get(i))).collect()
            }
            None => vec![zero; count],
        };
        if let Some(sparse) = accessor.sparse() {
            let n = sparse.count();
            if n > count {
                return Err(self.accessor_error(
                    accessor,
                    used_by,
                    format!("sparse count {n} exceeds count {count}"),
                ));
            }
            let indices = sparse.indices();
            let index_size = indices.index_type().size();
            // Sparse indices and values are tightly packed (no stride).
            let layout = Layout {
                offset: indices.offset(),
                count: n,
                size: index_size,
                stride: None,
            };
            let at = self.elements(accessor, used_by, indices.view(), layout)?;
            let values = sparse.values();
            let layout = Layout {
                offset: values.offset(),
                count: n,
                size,
                stride: None,
            };
            let values = self.elements(accessor, used_by, values.view(), layout)?;
            for j in 0..n {
                let target = unsigned(at.get(j)) as usize;
                let slot = out.get_mut(target).ok_or_else(|| {
                    self.accessor_error(
                        accessor,
                        used_by,
                        format!("sparse index {target} is past count {count}"),
                    )
                })?;
                *slot = decode(values.get(j));
            }
        }
        Ok(out)
    }

    /// Reads a float vector attribute of `N` components, mapping normalized
    /// integers to `[0, 1]` / `[−1, 1]` and other integers to their value.
    fn read_floats<const N: usize>(
        &self,
        accessor: &Accessor,
        used_by: &str,
    ) -> Result<Vec<[f32; N]>, LoadError> {
        let dims = accessor.dimensions();
        if dims.multiplicity() != N
            || matches!(dims, Dimensions::Mat2 | Dimensions::Mat3 | Dimensions::Mat4)
        {
            return Err(self.accessor_error(
                accessor,
                used_by,
                format!("type {dims:?}, expected {N} components"),
            ));
        }
        let ty = accessor.data_type();
        let width = ty.size();
        let normalized = accessor.normalized();
        self.decode(accessor, used_by, [0.0; N], |bytes| {
            std::array::from_fn(|c| component(&bytes[c * width..(c + 1) * width], ty, normalized))
        })
    }

    /// Reads a SCALAR unsigned-integer index accessor.
    fn read_indices(&self, accessor: &Accessor, used_by: &str) -> Result<Vec<u32>, LoadError> {
        let ty = accessor.data_type();
        if accessor.dimensions() != Dimensions::Scalar
            || !matches!(ty, DataType::U8 | DataType::U16 | DataType::U32)
        {
            return Err(self.accessor_error(
                accessor,
                used_by,
                format!(
                    "indices must be unsigned SCALAR, found {:?} {ty:?}",
                    accessor.dimensions()
                ),
            ));
        }
        self.decode(accessor, used_by, 0, unsigned)
    }
}

/// A little-endian unsigned integer of 1, 2 or 4 bytes.
fn unsigned(bytes: &[u8]) -> u32 {
    match *bytes {
        [a] => a as u32,
        [a, b] => u16::from_le_bytes([a, b]) as u32,
        [a, b, c, d, ..] => u32::from_le_bytes([a, b, c, d]),
        _ => 0,
    }
}

/// One component as f32. Normalized integers follow glTF 2.0 §3.11:
/// `max(c / (2^(b−1) − 1), −1)` signed, `c / (2^b − 1)` unsigned.
fn component(bytes: &[u8], ty: DataType, normalized: bool) -> f32 {
    let (value, scale) = match ty {
        DataType::F32 => {
            let b: [u8; 4] = bytes.try_into().unwrap_or_default();
            return f32::from_le_bytes(b);
        }
        DataType::I8 => (bytes[0] as i8 as f32, 127.0),
        DataType::U8 => (bytes[0] as f32, 255.0),
        DataType::I16 => (i16::from_le_bytes([bytes[0], bytes[1]]) as f32, 32767.0),
        DataType::U16 => (unsigned(bytes) as f32, 65535.0),
        DataType::U32 => (unsigned(bytes) as f32, u32::MAX as f32),
    };
    if normalized {
        (value / scale).max(-1.0)
    } else {
        value
    }
}

/// A node's local transform in f64: its matrix, or `T · R · S`.
fn local_transform(node: &::gltf::Node) -> DAffine3 {
    match node.transform() {
        ::gltf::scene::Transform::Matrix { matrix } => {
            DAffine3::from_mat4(DMat4::from_cols_array_2d(&matrix.map(|c| c.map(f64::from))))
        }
        ::gltf::scene::Transform::Decomposed {
            translation,
            rotation,
            scale,
        } => DAffine3::from_scale_rotation_translation(
            DVec3::from(scale.map(f64::from)),
            unit_quat(rotation),
            DVec3::from(translation.map(f64::from)),
        ),
    }
}

/// glTF rotations are unit quaternions `[x, y, z, w]`; normalise what the
/// file rounded. A zero or non-finite one stays non-finite and is refused
/// as a non-finite transform.
fn unit_quat(q: [f32; 4]) -> DQuat {
    let q = DQuat::from_array(q.map(f64::from));
    let len = q.length();
    if len > 0.0 {
        q / len
    } else {
        DQuat::from_xyzw(f64::NAN, 0.0, 0.0, 0.0)
    }
}

fn to_affine(m: DAffine3) -> Affine3A {
    Affine3A {
        matrix3: m.matrix3.as_mat3().into(),
        translation: m.translation.as_vec3().into(),
    }
}

/// Index list → triangles in the specification's order (glTF 2.0 §3.7.2.1).
fn triangulate(mode: Mode, v: &[u32]) -> Vec<[u32; 3]> {
    match mode {
        Mode::TriangleStrip => (0..v.len().saturating_sub(2))
            .map(|i| [v[i], v[i + 1 + i % 2], v[i + 2 - i % 2]])
            .collect(),
        Mode::TriangleFan => (0..v.len().saturating_sub(2))
            .map(|i| [v[i + 1], v[i + 2], v[0]])
            .collect(),
        _ => v.chunks_exact(3).map(|c| [c[0], c[1], c[2]]).collect(),
    }
}

/// Standard (and URL-safe) base64 with optional `=` padding.
fn decode_base64(s: &str) -> Option<Vec<u8>> {
    let s = s.trim_end_matches('=');
    if s.len() % 4 == 1 {
        return None;
    }
    let mut out = Vec::with_capacity(s.len() / 4 * 3 + 2);
    let (mut acc, mut bits) = (0u32, 0u32);
    for c in s.bytes() {
        let v = match c {
            b'A'..=b'Z' => c - b'A',
            b'a'..=b'z' => c - b'a' + 26,
            b'0'..=b'9' => c - b'0' + 52,
            b'+' | b'-' => 62,
            b'/' | b'_' => 63,
            _ => return None,
        };
        acc = (acc << 6 | v as u32) & 0xFFFF;
        bits += 6;
        if bits >= 8 {
            bits -= 8;
            out.push((acc >> bits) as u8);
        }
    }
    Some(out)
}

/// `%XX` escapes → bytes → UTF-8; `None` when the result is not UTF-8.
fn percent_decode(s: &str) -> Option<String> {
    let b = s.as_bytes();
    let mut out = Vec::with_capacity(b.len());
    let mut i = 0;
    while i < b.len() {
        let hex = b
            .get(i + 1..i + 3)
            .and_then(|h| u8::from_str_radix(std::str::from_utf8(h).ok()?, 16).ok());
        match (b[i], hex) {
            (b'%', Some(byte)) => {
                out.push(byte);
                i += 3;
            }
            (c, _) => {
                out.push(c);
                i += 1;
            }
        }
    }
    String::from_utf8(out).ok()
}

#[cfg(test)]
mod tests {
    use super::*;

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
