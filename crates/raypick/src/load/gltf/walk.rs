//! The scene walk: nodes from the default scene's roots with transforms
//! composed in f64, GPU instancing, and each primitive triangulated into a
//! model shared by every node that uses it.

use ::gltf::mesh::{Mode, Semantic};
use ::gltf::Accessor;
use glam::{Affine3A, DAffine3, DMat4, DQuat, DVec3, Vec2, Vec3, Vec4};

use super::Loader;
use crate::load::{mesh_error, LoadError, Placement};
use crate::mesh::{Mesh, MeshError};
use crate::scene::Source;

/// What makes two primitives the same model: mode and accessors.
#[derive(Clone, Copy, PartialEq, Eq, Hash)]
pub(super) struct Geometry {
    mode: u32,
    positions: usize,
    indices: Option<usize>,
    normals: Option<usize>,
    uvs: Option<usize>,
    tangents: Option<usize>,
}

impl<'a> Loader<'a> {
    /// Walks the default scene (or the first) depth first with an explicit
    /// stack (no recursion to overflow), refusing cycles.
    pub(super) fn walk(&mut self) -> Result<(), LoadError> {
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
    pub(super) fn place_mesh(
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
    pub(super) fn gpu_instances(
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
    /// has nothing to pick: triangles (`TRIANGLES`, `TRIANGLE_STRIP`,
    /// `TRIANGLE_FAN`), line segments (`LINES`, `LINE_STRIP`, `LINE_LOOP`,
    /// see [`segments`]) or points (`POINTS`).
    pub(super) fn primitive(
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
        let Some(positions) = primitive.get(&Semantic::Positions) else {
            self.parsed
                .notes
                .push(format!("{label}: no POSITION, skipped"));
            return Ok(None);
        };
        let indices = primitive.indices();
        let n = indices.as_ref().map_or(positions.count(), Accessor::count);
        let (count, what, group) = match mode {
            Mode::Triangles => (n / 3, "triangles", 3),
            Mode::TriangleStrip | Mode::TriangleFan => (n.saturating_sub(2), "triangles", 1),
            Mode::Lines => (n / 2, "line segments", 2),
            Mode::LineStrip => (n.saturating_sub(1), "line segments", 1),
            Mode::LineLoop if n >= 2 => (n, "line segments", 1),
            Mode::LineLoop => (0, "line segments", 1),
            Mode::Points => (n, "points", 1),
        };
        if count == 0 {
            self.parsed
                .notes
                .push(format!("{label}: no {what}, skipped"));
            return Ok(None);
        }
        if n % group != 0 {
            self.parsed.notes.push(format!(
                "{label}: {n} indices is not a multiple of {group}, last {} ignored",
                n % group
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
        if what == "triangles" {
            self.budget.triangles(count)?;
        } else {
            self.budget.wires(count)?;
        }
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
        let on_error = mesh_error(self.path, &label);
        let mut out = match mode {
            Mode::Lines | Mode::LineStrip | Mode::LineLoop => {
                Mesh::from_primitives(vertices, Vec::new(), segments(mode, &index), Vec::new())
            }
            Mode::Points => Mesh::from_primitives(vertices, Vec::new(), Vec::new(), index),
            _ => Mesh::new(vertices, triangulate(mode, &index)),
        }
        .map_err(&on_error)?;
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
}

/// A node's local transform in f64: its matrix, or `T · R · S`.
pub(super) fn local_transform(node: &::gltf::Node) -> DAffine3 {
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
pub(super) fn unit_quat(q: [f32; 4]) -> DQuat {
    let q = DQuat::from_array(q.map(f64::from));
    let len = q.length();
    if len > 0.0 {
        q / len
    } else {
        DQuat::from_xyzw(f64::NAN, 0.0, 0.0, 0.0)
    }
}

pub(super) fn to_affine(m: DAffine3) -> Affine3A {
    Affine3A {
        matrix3: m.matrix3.as_mat3().into(),
        translation: m.translation.as_vec3().into(),
    }
}

/// Index list → triangles in the specification's order (glTF 2.0 §3.7.2.1).
pub(super) fn triangulate(mode: Mode, v: &[u32]) -> Vec<[u32; 3]> {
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

/// Index list → line segments in the specification's order (glTF 2.0
/// §3.7.2.1): `LINES` pairs `(v_{2i}, v_{2i+1})`, `LINE_STRIP` segment `i` =
/// `(v_i, v_{i+1})`, `LINE_LOOP` the strip and then `(v_{n−1}, v_0)`.
pub(super) fn segments(mode: Mode, v: &[u32]) -> Vec<[u32; 2]> {
    let strip = || v.windows(2).map(|w| [w[0], w[1]]);
    match mode {
        Mode::LineStrip => strip().collect(),
        Mode::LineLoop => match (v.first(), v.last()) {
            (Some(&first), Some(&last)) if v.len() >= 2 => {
                strip().chain(std::iter::once([last, first])).collect()
            }
            _ => Vec::new(),
        },
        _ => v.chunks_exact(2).map(|c| [c[0], c[1]]).collect(),
    }
}
