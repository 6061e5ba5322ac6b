//! Files into scenes: OBJ (feature `obj`, through `tobj`) and glTF 2.0 /
//! GLB (feature `gltf`, through the `gltf` crate's JSON model with our own
//! buffer and accessor decoding).
//!
//! Every loader returns a *new* [`Scene`]: a load that fails leaves any scene
//! the caller already holds untouched, by construction. Parsing builds plain
//! [`Mesh`]es and a list of placements first; only then are the models' BVHs
//! built and the instances added, so [`LoadTimings`] can report the two
//! phases apart.
//!
//! Bad input never panics and never allocates without bound: every count
//! that sizes an allocation is checked first, against the bytes that back it
//! (glTF accessors against their buffer) or against the limits in
//! [`LoadOptions`] (totals over the whole file).

use std::path::{Path, PathBuf};
use std::time::{Duration, Instant};

use glam::Affine3A;
use thiserror::Error;

use crate::bvh::BvhPreset;
use crate::mesh::{Mesh, MeshError};
use crate::model::Model;
use crate::scene::{Scene, SceneError, Source};

#[cfg(feature = "gltf")]
mod gltf;
#[cfg(feature = "obj")]
mod obj;
mod reference;

pub use reference::ReferenceProblem;

/// How to load a scene file.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct LoadOptions {
    /// Which glTF `TEXCOORD_n` set becomes the meshes' UVs (default 0).
    /// Ignored for OBJ, which has one set.
    pub texcoord_set: u32,
    /// BVH build preset for every model.
    pub preset: BvhPreset,
    /// Most vertices (summed over all models) a file may produce before the
    /// load fails with [`LoadError::TooLarge`]; checked before decoding.
    pub max_vertices: usize,
    /// Most triangles (summed over all models, each counted once however
    /// many instances share it); line segments and points count against
    /// the same limit.
    pub max_triangles: usize,
    /// Most instances (after glTF node references and
    /// EXT_mesh_gpu_instancing are expanded).
    pub max_instances: usize,
    /// Most bytes a referenced file (an OBJ `.mtl`, a glTF buffer) may
    /// have; a glTF buffer is read only up to its `byteLength`.
    pub max_reference_bytes: u64,
    /// Whether referenced files may lie outside the scene file's folder
    /// (absolute paths, `..`, symbolic links out). Off by default: a
    /// scene file from elsewhere must not make the loader read any file on
    /// the machine.
    pub allow_outside_folder: bool,
}

impl Default for LoadOptions {
    /// `TEXCOORD_0`, the default preset, and limits far above real editor
    /// scenes (10^7 triangles, 10^5 instances) yet small enough that a
    /// hostile file cannot exhaust memory: 2^25 vertices, 2^25 triangles
    /// (about 3 GB with BVHs), 2^22 instances, 2^31 bytes (2 GiB) per
    /// referenced file, references inside the scene file's folder only.
    fn default() -> Self {
        Self {
            texcoord_set: 0,
            preset: BvhPreset::default(),
            max_vertices: 1 << 25,
            max_triangles: 1 << 25,
            max_instances: 1 << 22,
            max_reference_bytes: 1 << 31,
            allow_outside_folder: false,
        }
    }
}

impl LoadOptions {
    /// Sets [`LoadOptions::texcoord_set`].
    pub fn with_texcoord_set(self, texcoord_set: u32) -> Self {
        Self {
            texcoord_set,
            ..self
        }
    }

    /// Sets [`LoadOptions::preset`].
    pub fn with_preset(self, preset: BvhPreset) -> Self {
        Self { preset, ..self }
    }

    /// Sets [`LoadOptions::allow_outside_folder`].
    pub fn with_outside_folder_allowed(self, allow_outside_folder: bool) -> Self {
        Self {
            allow_outside_folder,
            ..self
        }
    }
}

/// A file format the loaders understand.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
#[non_exhaustive]
pub enum Format {
    /// Wavefront OBJ text.
    Obj,
    /// glTF 2.0: JSON, or GLB when the bytes start with the `glTF` magic.
    Gltf,
    /// Binary glTF: the bytes must start with the `glTF` magic.
    Glb,
}

impl Format {
    /// The format named by a file extension (`obj`, `gltf`, `glb`, any
    /// case), or `None`.
    pub fn from_path(path: &Path) -> Option<Self> {
        let ext = path.extension()?.to_str()?.to_ascii_lowercase();
        match ext.as_str() {
            "obj" => Some(Self::Obj),
            "gltf" => Some(Self::Gltf),
            "glb" => Some(Self::Glb),
            _ => None,
        }
    }
}

/// Wall-clock time of the two phases of a load.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct LoadTimings {
    /// Reading and decoding the file into meshes and placements.
    pub parse: Duration,
    /// Making the models (their boxes and spheres) and adding the
    /// instances. No BVH is built: the first query builds the top level
    /// and the models its ray reaches, and [`Scene::commit`] builds them
    /// all.
    pub build: Duration,
}

/// A loaded scene and what the loader wants the user to know.
#[derive(Debug)]
pub struct LoadedScene {
    /// The scene. OBJ: model `k` is the k-th model tobj returns (empty ones
    /// skipped), instanced once with the identity and
    /// [`Source::Model`]`{ model: k }`; the file's line and point elements,
    /// if any, are one more model after them (`k` = the number of tobj's
    /// models). glTF: one model per mesh primitive
    /// reached from the scene, shared by every instance of it; one instance
    /// per (node, primitive) and per EXT_mesh_gpu_instancing entry, with
    /// [`Source::Gltf`]. Instance ids follow the file: glTF nodes depth
    /// first from the scene's roots in listed order, then primitives, then
    /// instancing entries.
    pub scene: Scene,
    /// Things skipped or changed, one line each (e.g. `mesh 1 primitive 0:
    /// no POSITION, skipped`, `CornellBox.mtl: missing`).
    pub notes: Vec<String>,
    /// Time spent parsing vs building BVHs.
    pub timings: LoadTimings,
}

/// A parser's own error, kept as the [`LoadError`]'s source without making
/// the parser's type part of raypick's API.
pub type ParserError = Box<dyn std::error::Error + Send + Sync + 'static>;

/// Why a file did not load. Every variant names the file; those that apply
/// to part of it name the mesh, node, accessor or buffer.
#[derive(Debug, Error)]
#[non_exhaustive]
pub enum LoadError {
    /// The file, or a file it references (a glTF `.bin` buffer), could not
    /// be read.
    #[error("{}: {source}", path.display())]
    Io {
        /// The file that could not be read.
        path: PathBuf,
        /// The I/O error.
        #[source]
        source: std::io::Error,
    },
    /// A format or feature raypick does not load (unknown extension,
    /// compressed geometry, a URI scheme other than data: or a file, an
    /// external buffer in an in-memory load, a disabled cargo feature).
    #[error("{}: unsupported: {what}", path.display())]
    Unsupported {
        /// The file.
        path: PathBuf,
        /// What is not supported.
        what: String,
    },
    /// The OBJ parser (tobj) refused the file.
    #[error("{}{}: {source}", path.display(), line.map(|l| format!(" line {l}")).unwrap_or_default())]
    Obj {
        /// The OBJ file.
        path: PathBuf,
        /// 1-based line, where known.
        line: Option<usize>,
        /// The parser's error (its type is the parser's, not part of this
        /// API).
        #[source]
        source: ParserError,
    },
    /// The glTF JSON did not parse or failed the glTF crate's validation.
    #[error("{}: {source}", path.display())]
    Gltf {
        /// The glTF or GLB file.
        path: PathBuf,
        /// The parser's error (its type is the parser's, not part of this
        /// API).
        #[source]
        source: ParserError,
    },
    /// The GLB container is malformed: wrong magic, version, truncated or
    /// inconsistent chunk lengths.
    #[error("{}: GLB container: {what}", path.display())]
    Container {
        /// The GLB file.
        path: PathBuf,
        /// What is wrong.
        what: String,
    },
    /// A glTF buffer's data is missing, too short or undecodable.
    #[error("{}: buffer {buffer}: {what}", path.display())]
    Buffer {
        /// The glTF file.
        path: PathBuf,
        /// Buffer index.
        buffer: usize,
        /// What is wrong.
        what: String,
    },
    /// A glTF accessor is unusable: past the end of its buffer view or
    /// buffer, a type the attribute cannot have, a bad stride, a sparse index
    /// out of range.
    #[error("{}: accessor {accessor} ({used_by}): {what}", path.display())]
    Accessor {
        /// The glTF file.
        path: PathBuf,
        /// Accessor index.
        accessor: usize,
        /// Who reads it, e.g. `mesh 0 'Cube' primitive 0 POSITION`.
        used_by: String,
        /// What is wrong.
        what: String,
    },
    /// A mesh's data was refused by [`Mesh::new`] or its attribute setters
    /// (vertex index out of range, NaN or infinite position, attribute count
    /// or value).
    #[error("{}: {mesh}: {source}", path.display())]
    Mesh {
        /// The file.
        path: PathBuf,
        /// Which mesh: `mesh 2 'Wheels' primitive 0` (glTF) or `model 3
        /// 'name'` (OBJ).
        mesh: String,
        /// The validation error.
        #[source]
        source: MeshError,
    },
    /// A glTF node is unusable: a cycle in the node tree, a non-finite
    /// transform, malformed EXT_mesh_gpu_instancing data.
    #[error("{}: node {node}: {what}", path.display())]
    Node {
        /// The glTF file.
        path: PathBuf,
        /// Node index.
        node: usize,
        /// What is wrong.
        what: String,
    },
    /// A count exceeds the limits in [`LoadOptions`] (checked before the
    /// memory is allocated).
    #[error("{}: too many {what}: {count} (limit {limit})", path.display())]
    TooLarge {
        /// The file.
        path: PathBuf,
        /// `vertices`, `triangles`, `instances` or `node visits` (glTF nodes
        /// referenced from several parents, bounded by node count plus
        /// [`LoadOptions::max_instances`]).
        what: &'static str,
        /// The count the file asks for (at least).
        count: usize,
        /// The limit it exceeds.
        limit: usize,
    },
    /// A file the scene file references (`mtllib`, a buffer `uri`) was
    /// refused before it was read.
    #[error("{}: referenced file '{reference}': {problem}", path.display())]
    Reference {
        /// The scene file.
        path: PathBuf,
        /// The reference as the scene file wrote it.
        reference: String,
        /// Why it was refused.
        #[source]
        problem: ReferenceProblem,
    },
    /// The file holds no triangle, line segment or point that could be
    /// placed in a scene (empty, or every instance skipped).
    #[error("{}: no triangles, lines or points to load", path.display())]
    NoGeometry {
        /// The file.
        path: PathBuf,
    },
}

/// Loads an OBJ, glTF or GLB file into a new scene, choosing the loader by
/// extension (`.obj`, `.gltf`, `.glb`; a file with another extension that
/// starts with the GLB magic loads as GLB). References (`.mtl`, `.bin`) are
/// resolved relative to the file's folder.
///
/// On error the caller's state is untouched: the scene is only returned on
/// success.
pub fn load_scene(path: &Path, options: &LoadOptions) -> Result<LoadedScene, LoadError> {
    let start = Instant::now();
    let bytes = std::fs::read(path).map_err(|source| LoadError::Io {
        path: path.to_owned(),
        source,
    })?;
    let format = match Format::from_path(path) {
        Some(format) => format,
        None if bytes.starts_with(b"glTF") => Format::Glb,
        None => {
            return Err(LoadError::Unsupported {
                path: path.to_owned(),
                what: "unknown file extension (expected .obj, .gltf or .glb)".into(),
            })
        }
    };
    let base = path.parent();
    let parsed = parse(
        &bytes,
        format,
        Some(base.unwrap_or(Path::new("."))),
        path,
        options,
    )?;
    parsed.build(path, options, start)
}

/// Loads a scene from bytes in memory. `name` labels errors and notes (it is
/// not opened). External references cannot be resolved: an OBJ `mtllib`
/// becomes a note, a glTF buffer stored in another file an
/// [`LoadError::Unsupported`] error (data URIs and GLB chunks work).
pub fn load_scene_from_bytes(
    bytes: &[u8],
    format: Format,
    name: &Path,
    options: &LoadOptions,
) -> Result<LoadedScene, LoadError> {
    let start = Instant::now();
    parse(bytes, format, None, name, options)?.build(name, options, start)
}

#[allow(unused_variables)]
fn parse(
    bytes: &[u8],
    format: Format,
    base: Option<&Path>,
    path: &Path,
    options: &LoadOptions,
) -> Result<Parsed, LoadError> {
    let unsupported = |feature: &str| LoadError::Unsupported {
        path: path.to_owned(),
        what: format!("raypick was built without the `{feature}` feature"),
    };
    match format {
        #[cfg(feature = "obj")]
        Format::Obj => obj::parse(bytes, base, path, options),
        #[cfg(not(feature = "obj"))]
        Format::Obj => Err(unsupported("obj")),
        #[cfg(feature = "gltf")]
        Format::Gltf | Format::Glb => {
            gltf::parse(bytes, format == Format::Glb, base, path, options)
        }
        #[cfg(not(feature = "gltf"))]
        Format::Gltf | Format::Glb => Err(unsupported("gltf")),
    }
}

/// One placement waiting for its model to be built.
struct Placement {
    /// Index into [`Parsed::meshes`].
    mesh: usize,
    world_from_local: Affine3A,
    source: Source,
    /// EXT_mesh_gpu_instancing entry, for notes.
    entry: Option<usize>,
}

/// A file decoded into meshes and placements, before any BVH is built.
#[derive(Default)]
struct Parsed {
    meshes: Vec<Mesh>,
    placements: Vec<Placement>,
    notes: Vec<String>,
}

impl Parsed {
    /// Builds the models and the instances into a new scene.
    fn build(
        self,
        path: &Path,
        options: &LoadOptions,
        start: Instant,
    ) -> Result<LoadedScene, LoadError> {
        let parsed_at = Instant::now();
        let Parsed {
            meshes,
            placements,
            mut notes,
        } = self;
        let mut scene = Scene::new();
        let ids: Vec<_> = meshes
            .into_iter()
            .map(|mesh| scene.add_model(Model::with_preset(mesh, options.preset)))
            .collect();
        for p in placements {
            let result =
                scene.add_instance_with(ids[p.mesh], p.world_from_local, u32::MAX, p.source);
            match (result, p.source) {
                (Ok(_), _) => {}
                (Err(SceneError::SingularTransform(det)), _) => notes.push(format!(
                    "{}: singular transform (determinant {det:e}), instance skipped",
                    describe(p.source, p.entry)
                )),
                (Err(e), Source::Gltf { node, .. }) => {
                    return Err(LoadError::Node {
                        path: path.to_owned(),
                        node,
                        what: e.to_string(),
                    })
                }
                // OBJ placements are identities and glTF ones carry their
                // node, so no other error can arise; report it plainly.
                (Err(e), source) => {
                    return Err(LoadError::Unsupported {
                        path: path.to_owned(),
                        what: format!("{}: {e}", describe(source, p.entry)),
                    })
                }
            }
        }
        if scene.instances().next().is_none() {
            return Err(LoadError::NoGeometry {
                path: path.to_owned(),
            });
        }
        let timings = LoadTimings {
            parse: parsed_at - start,
            build: parsed_at.elapsed(),
        };
        Ok(LoadedScene {
            scene,
            notes,
            timings,
        })
    }
}

fn describe(source: Source, entry: Option<usize>) -> String {
    let base = match source {
        Source::Code => "instance".to_owned(),
        Source::Model { model } => format!("model {model}"),
        Source::Gltf { node, primitive } => format!("node {node} primitive {primitive}"),
    };
    match entry {
        Some(e) => format!("{base} (EXT_mesh_gpu_instancing entry {e})"),
        None => base,
    }
}

#[cfg_attr(not(any(feature = "obj", feature = "gltf")), allow(dead_code))]
/// Running totals checked against the [`LoadOptions`] limits before memory
/// is committed.
struct Budget<'a> {
    path: &'a Path,
    options: &'a LoadOptions,
    vertices: usize,
    triangles: usize,
    instances: usize,
}

#[cfg_attr(not(any(feature = "obj", feature = "gltf")), allow(dead_code))]
impl<'a> Budget<'a> {
    fn new(path: &'a Path, options: &'a LoadOptions) -> Self {
        Self {
            path,
            options,
            vertices: 0,
            triangles: 0,
            instances: 0,
        }
    }

    fn take(
        total: &mut usize,
        n: usize,
        limit: usize,
        what: &'static str,
        path: &Path,
    ) -> Result<(), LoadError> {
        match total.checked_add(n) {
            Some(t) if t <= limit => {
                *total = t;
                Ok(())
            }
            _ => Err(LoadError::TooLarge {
                path: path.to_owned(),
                what,
                count: total.saturating_add(n),
                limit,
            }),
        }
    }

    fn vertices(&mut self, n: usize) -> Result<(), LoadError> {
        let limit = self.options.max_vertices;
        Self::take(&mut self.vertices, n, limit, "vertices", self.path)
    }

    fn triangles(&mut self, n: usize) -> Result<(), LoadError> {
        let limit = self.options.max_triangles;
        Self::take(&mut self.triangles, n, limit, "triangles", self.path)
    }

    /// Line segments and points, against the triangles' limit.
    fn wires(&mut self, n: usize) -> Result<(), LoadError> {
        let limit = self.options.max_triangles;
        let what = "triangles, line segments and points";
        Self::take(&mut self.triangles, n, limit, what, self.path)
    }

    fn instances(&mut self, n: usize) -> Result<(), LoadError> {
        let limit = self.options.max_instances;
        Self::take(&mut self.instances, n, limit, "instances", self.path)
    }
}

#[cfg_attr(not(any(feature = "obj", feature = "gltf")), allow(dead_code))]
fn mesh_error<'p>(path: &'p Path, mesh: &str) -> impl Fn(MeshError) -> LoadError + 'p {
    let mesh = mesh.to_owned();
    move |source| LoadError::Mesh {
        path: path.to_owned(),
        mesh: mesh.clone(),
        source,
    }
}
