//! Meshes in model (local) space, validated once where data enters:
//! triangles, and line segments and points over the same positions.

use glam::{Vec2, Vec3, Vec4};
use thiserror::Error;

use crate::bounds::{within_limit, COORDINATE_LIMIT};
use crate::tangent::{generate_tangents, TangentMethod};

/// A triangle mesh in its own model space.
///
/// Positions are model-space points. Triangles index `positions` and are
/// counter-clockwise seen from the front: the front face is the side that
/// `cross(v1 − v0, v2 − v0)` points to (right-handed).
/// Optional per-vertex attributes, each as long as `positions`:
/// - `normals`: model-space shading normals (need not be unit; they are
///   normalised after interpolation);
/// - `uvs`: texture coordinates `(s, t)`;
/// - `tangents`: glTF convention `(t.xyz, w)`, bitangent `= w · cross(n, t)`.
///
/// Degenerate (zero-area) triangles are allowed: the kernels never report a
/// hit on them.
///
/// A mesh may also hold line segments and points (glTF `LINES`,
/// `LINE_STRIP`, `LINE_LOOP`, `POINTS`; OBJ `l`, `p`), indexing the same
/// `positions`: a segment `[a, b]` runs from `positions[a]` (parameter 0)
/// to `positions[b]` (parameter 1), a point is one position. Rays never hit
/// them (they have no area) and they occlude nothing; they are found
/// within a pixel tolerance by
/// [`Scene::pick_lines`](crate::Scene::pick_lines). A mesh of lines or
/// points alone, without triangles, is valid
/// ([`Mesh::from_primitives`]). The model's box and sphere hold every
/// position, so culling by them keeps lines and points.
#[derive(Clone, Debug, PartialEq)]
pub struct Mesh {
    positions: Vec<Vec3>,
    triangles: Vec<[u32; 3]>,
    lines: Vec<[u32; 2]>,
    points: Vec<u32>,
    normals: Option<Vec<Vec3>>,
    uvs: Option<Vec<Vec2>>,
    tangents: Option<Vec<Vec4>>,
}

/// Why a mesh was refused.
#[derive(Debug, Error, Clone, PartialEq)]
#[non_exhaustive]
pub enum MeshError {
    /// The mesh has no triangles (or no positions); from
    /// [`Mesh::from_primitives`]: no triangles, lines or points.
    #[error("mesh is empty: {positions} positions, {triangles} triangles")]
    Empty {
        /// Number of positions given.
        positions: usize,
        /// Number of triangles given.
        triangles: usize,
    },
    /// A flat index list whose length is not a multiple of three.
    #[error("index count {0} is not a multiple of 3")]
    NotTriangles(usize),
    /// A triangle refers to a vertex that does not exist.
    #[error("triangle {triangle} uses vertex {index}, but there are only {vertex_count} vertices")]
    IndexOutOfRange {
        /// Triangle number in the given list.
        triangle: usize,
        /// The offending vertex index.
        index: u32,
        /// How many vertices the mesh has.
        vertex_count: usize,
    },
    /// A line segment refers to a vertex that does not exist.
    #[error("line {line} uses vertex {index}, but there are only {vertex_count} vertices")]
    LineIndexOutOfRange {
        /// Segment number in the given list.
        line: usize,
        /// The offending vertex index.
        index: u32,
        /// How many vertices the mesh has.
        vertex_count: usize,
    },
    /// A point refers to a vertex that does not exist.
    #[error("point {point} is vertex {index}, but there are only {vertex_count} vertices")]
    PointIndexOutOfRange {
        /// Point number in the given list.
        point: usize,
        /// The offending vertex index.
        index: u32,
        /// How many vertices the mesh has.
        vertex_count: usize,
    },
    /// A position has a NaN or infinite coordinate.
    #[error("position {vertex} is not finite")]
    NonFinitePosition {
        /// Vertex number.
        vertex: usize,
    },
    /// A position has a coordinate beyond [`COORDINATE_LIMIT`](crate::COORDINATE_LIMIT),
    /// where the bounds and products derived from it would overflow f32.
    #[error(
        "position {vertex} has a coordinate of magnitude {value:e}, beyond the limit ±{limit:e} \
         (2^40) within which bounds and intersection products stay finite in f32"
    )]
    CoordinateOutOfRange {
        /// Vertex number.
        vertex: usize,
        /// The position's largest coordinate magnitude.
        value: f32,
        /// [`COORDINATE_LIMIT`](crate::COORDINATE_LIMIT).
        limit: f32,
    },
    /// An attribute's length differs from the number of positions.
    #[error("{attribute} has {found} entries, expected {expected} (one per position)")]
    AttributeLength {
        /// Attribute name (`normals`, `uvs`, `tangents`).
        attribute: &'static str,
        /// Number of positions.
        expected: usize,
        /// Number given.
        found: usize,
    },
    /// An operation needs an attribute the mesh does not have.
    #[error("mesh has no {0}")]
    MissingAttribute(&'static str),
    /// An attribute value has a NaN or infinite component.
    #[error("{attribute}[{vertex}] is not finite")]
    NonFiniteAttribute {
        /// Attribute name.
        attribute: &'static str,
        /// Vertex number.
        vertex: usize,
    },
}

impl Mesh {
    /// A mesh from model-space positions and counter-clockwise triangles.
    ///
    /// Errors: [`MeshError::Empty`], [`MeshError::IndexOutOfRange`],
    /// [`MeshError::NonFinitePosition`], [`MeshError::CoordinateOutOfRange`].
    pub fn new(positions: Vec<Vec3>, triangles: Vec<[u32; 3]>) -> Result<Self, MeshError> {
        if triangles.is_empty() {
            return Err(MeshError::Empty {
                positions: positions.len(),
                triangles: 0,
            });
        }
        Self::from_primitives(positions, triangles, Vec::new(), Vec::new())
    }

    /// A mesh of triangles, line segments and points over `positions`, any
    /// of the three lists empty but not all (see [`Mesh`] for the
    /// conventions).
    ///
    /// Errors: [`MeshError::Empty`] (no positions, or no primitive at all),
    /// [`MeshError::IndexOutOfRange`], [`MeshError::LineIndexOutOfRange`],
    /// [`MeshError::PointIndexOutOfRange`],
    /// [`MeshError::NonFinitePosition`], [`MeshError::CoordinateOutOfRange`].
    pub fn from_primitives(
        positions: Vec<Vec3>,
        triangles: Vec<[u32; 3]>,
        lines: Vec<[u32; 2]>,
        points: Vec<u32>,
    ) -> Result<Self, MeshError> {
        if positions.is_empty() || (triangles.is_empty() && lines.is_empty() && points.is_empty()) {
            return Err(MeshError::Empty {
                positions: positions.len(),
                triangles: triangles.len(),
            });
        }
        if let Some(vertex) = positions.iter().position(|p| !p.is_finite()) {
            return Err(MeshError::NonFinitePosition { vertex });
        }
        if let Some(vertex) = positions.iter().position(|&p| !within_limit(p)) {
            let value = positions[vertex].abs().max_element();
            return Err(MeshError::CoordinateOutOfRange {
                vertex,
                value,
                limit: COORDINATE_LIMIT,
            });
        }
        let vertex_count = positions.len();
        for (triangle, tri) in triangles.iter().enumerate() {
            if let Some(&index) = tri.iter().find(|&&i| i as usize >= vertex_count) {
                return Err(MeshError::IndexOutOfRange {
                    triangle,
                    index,
                    vertex_count,
                });
            }
        }
        check_lines(&lines, vertex_count)?;
        check_points(&points, vertex_count)?;
        Ok(Self {
            positions,
            triangles,
            lines,
            points,
            normals: None,
            uvs: None,
            tangents: None,
        })
    }

    /// A mesh from a flat index list (three indices per triangle).
    pub fn from_indices(positions: Vec<Vec3>, indices: &[u32]) -> Result<Self, MeshError> {
        if indices.len() % 3 != 0 {
            return Err(MeshError::NotTriangles(indices.len()));
        }
        let triangles = indices
            .chunks_exact(3)
            .map(|c| [c[0], c[1], c[2]])
            .collect();
        Self::new(positions, triangles)
    }

    /// Adds line segments `[a, b]` over the positions (replacing any).
    /// Error: [`MeshError::LineIndexOutOfRange`].
    pub fn with_lines(mut self, lines: Vec<[u32; 2]>) -> Result<Self, MeshError> {
        check_lines(&lines, self.positions.len())?;
        self.lines = lines;
        Ok(self)
    }

    /// Adds points (vertex indices, replacing any).
    /// Error: [`MeshError::PointIndexOutOfRange`].
    pub fn with_points(mut self, points: Vec<u32>) -> Result<Self, MeshError> {
        check_points(&points, self.positions.len())?;
        self.points = points;
        Ok(self)
    }

    /// Adds model-space vertex normals (one per position, finite).
    pub fn with_normals(mut self, normals: Vec<Vec3>) -> Result<Self, MeshError> {
        self.check_attribute(
            "normals",
            normals.len(),
            normals.iter().map(|n| n.is_finite()),
        )?;
        self.normals = Some(normals);
        Ok(self)
    }

    /// Adds texture coordinates `(s, t)` (one per position, finite).
    pub fn with_uvs(mut self, uvs: Vec<Vec2>) -> Result<Self, MeshError> {
        self.check_attribute("uvs", uvs.len(), uvs.iter().map(|n| n.is_finite()))?;
        self.uvs = Some(uvs);
        Ok(self)
    }

    /// Adds tangents in glTF convention `(t.xyz, w)` with `w = ±1` the
    /// handedness (one per position, finite).
    pub fn with_tangents(mut self, tangents: Vec<Vec4>) -> Result<Self, MeshError> {
        self.check_attribute(
            "tangents",
            tangents.len(),
            tangents.iter().map(|n| n.is_finite()),
        )?;
        self.tangents = Some(tangents);
        Ok(self)
    }

    fn check_attribute(
        &self,
        attribute: &'static str,
        found: usize,
        mut finite: impl Iterator<Item = bool>,
    ) -> Result<(), MeshError> {
        let expected = self.positions.len();
        if found != expected {
            return Err(MeshError::AttributeLength {
                attribute,
                expected,
                found,
            });
        }
        match finite.position(|ok| !ok) {
            Some(vertex) => Err(MeshError::NonFiniteAttribute { attribute, vertex }),
            None => Ok(()),
        }
    }

    /// Fills the tangents from the UVs with `method` (glTF convention
    /// `(t.xyz, w)`, bitangent `w·cross(n, t)` along `+∂P/∂v` of the UVs as
    /// stored). Uses the vertex normals, or area-weighted face normals when the
    /// mesh has none. Error: [`MeshError::MissingAttribute`] without UVs.
    pub fn with_generated_tangents(self, method: TangentMethod) -> Result<Self, MeshError> {
        let tangents = self
            .generate_tangents(method)
            .ok_or(MeshError::MissingAttribute("uvs"))?;
        self.with_tangents(tangents)
    }

    /// Tangents generated from the UVs with `method` (see
    /// [`Mesh::with_generated_tangents`]); `None` without UVs.
    pub fn generate_tangents(&self, method: TangentMethod) -> Option<Vec<Vec4>> {
        let uvs = self.uvs.as_deref()?;
        let computed;
        let normals = match self.normals.as_deref() {
            Some(n) => n,
            None => {
                computed = self.area_weighted_normals();
                &computed
            }
        };
        Some(generate_tangents(
            method,
            &self.positions,
            normals,
            uvs,
            &self.triangles,
        ))
    }

    /// Vertex normals as the sum of the incident faces' `cross(v1 − v0,
    /// v2 − v0)` (area-weighted), normalised; zero where no face has area.
    pub fn area_weighted_normals(&self) -> Vec<Vec3> {
        let mut sum = vec![Vec3::ZERO; self.positions.len()];
        for (i, tri) in self.triangles.iter().enumerate() {
            let [a, b, c] = self.triangle_positions(i);
            let n = (b - a).cross(c - a);
            for &v in tri {
                sum[v as usize] += n;
            }
        }
        sum.into_iter().map(Vec3::normalize_or_zero).collect()
    }

    /// Model-space positions.
    pub fn positions(&self) -> &[Vec3] {
        &self.positions
    }

    /// Triangles as vertex index triples, counter-clockwise from the front.
    pub fn triangles(&self) -> &[[u32; 3]] {
        &self.triangles
    }

    /// Line segments `[a, b]` as vertex index pairs: parameter 0 at `a`, 1
    /// at `b`.
    pub fn lines(&self) -> &[[u32; 2]] {
        &self.lines
    }

    /// Points as vertex indices.
    pub fn points(&self) -> &[u32] {
        &self.points
    }

    /// The two model-space ends of segment `index`.
    ///
    /// # Panics
    /// If `index` is out of range.
    pub fn line_positions(&self, index: usize) -> [Vec3; 2] {
        self.lines[index].map(|i| self.positions[i as usize])
    }

    /// Model-space vertex normals, if the mesh has them.
    pub fn normals(&self) -> Option<&[Vec3]> {
        self.normals.as_deref()
    }

    /// Texture coordinates, if the mesh has them.
    pub fn uvs(&self) -> Option<&[Vec2]> {
        self.uvs.as_deref()
    }

    /// Tangents `(t.xyz, w)`, if the mesh has them.
    pub fn tangents(&self) -> Option<&[Vec4]> {
        self.tangents.as_deref()
    }

    /// The three model-space corners of triangle `index`.
    ///
    /// # Panics
    /// If `index` is out of range.
    pub fn triangle_positions(&self, index: usize) -> [Vec3; 3] {
        self.triangles[index].map(|i| self.positions[i as usize])
    }
}

/// The first segment with an end past `vertex_count`, as an error.
fn check_lines(lines: &[[u32; 2]], vertex_count: usize) -> Result<(), MeshError> {
    for (line, ends) in lines.iter().enumerate() {
        if let Some(&index) = ends.iter().find(|&&i| i as usize >= vertex_count) {
            return Err(MeshError::LineIndexOutOfRange {
                line,
                index,
                vertex_count,
            });
        }
    }
    Ok(())
}

/// The first point past `vertex_count`, as an error.
fn check_points(points: &[u32], vertex_count: usize) -> Result<(), MeshError> {
    match points.iter().position(|&i| i as usize >= vertex_count) {
        Some(point) => Err(MeshError::PointIndexOutOfRange {
            point,
            index: points[point],
            vertex_count,
        }),
        None => Ok(()),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn tri() -> (Vec<Vec3>, Vec<[u32; 3]>) {
        (vec![Vec3::ZERO, Vec3::X, Vec3::Y], vec![[0, 1, 2]])
    }

    #[test]
    fn rejects_each_bad_input_with_its_own_error() {
        let (p, t) = tri();
        assert!(matches!(
            Mesh::new(vec![], t.clone()),
            Err(MeshError::Empty { .. })
        ));
        assert!(matches!(
            Mesh::new(p.clone(), vec![]),
            Err(MeshError::Empty { .. })
        ));
        assert_eq!(
            Mesh::new(p.clone(), vec![[0, 1, 3]]),
            Err(MeshError::IndexOutOfRange {
                triangle: 0,
                index: 3,
                vertex_count: 3
            })
        );
        let mut nan = p.clone();
        nan[1].y = f32::NAN;
        assert_eq!(
            Mesh::new(nan, t.clone()),
            Err(MeshError::NonFinitePosition { vertex: 1 })
        );
        assert_eq!(
            Mesh::from_indices(p.clone(), &[0, 1]),
            Err(MeshError::NotTriangles(2))
        );
        let mesh = Mesh::new(p, t).unwrap();
        assert!(matches!(
            mesh.clone().with_normals(vec![Vec3::Z; 2]),
            Err(MeshError::AttributeLength {
                attribute: "normals",
                expected: 3,
                found: 2
            })
        ));
        assert!(matches!(
            mesh.clone()
                .with_uvs(vec![Vec2::ZERO, Vec2::NAN, Vec2::ONE]),
            Err(MeshError::NonFiniteAttribute {
                attribute: "uvs",
                vertex: 1
            })
        ));
        assert!(mesh.with_tangents(vec![Vec4::X; 3]).is_ok());
    }

    #[test]
    fn lines_and_points_alone_make_a_mesh_and_are_range_checked() {
        let p = vec![Vec3::ZERO, Vec3::X, Vec3::Y];
        let m = Mesh::from_primitives(p.clone(), vec![], vec![[0, 1], [1, 1]], vec![2]).unwrap();
        assert_eq!(m.triangles().len(), 0);
        assert_eq!(m.line_positions(0), [Vec3::ZERO, Vec3::X]);
        assert_eq!(m.points(), &[2]);
        assert!(matches!(
            Mesh::from_primitives(p.clone(), vec![], vec![], vec![]),
            Err(MeshError::Empty { .. })
        ));
        assert!(matches!(
            Mesh::from_primitives(vec![], vec![], vec![[0, 0]], vec![]),
            Err(MeshError::Empty { .. })
        ));
        assert_eq!(
            Mesh::from_primitives(p.clone(), vec![], vec![[0, 1], [2, 3]], vec![]),
            Err(MeshError::LineIndexOutOfRange {
                line: 1,
                index: 3,
                vertex_count: 3
            })
        );
        assert_eq!(
            Mesh::from_primitives(p.clone(), vec![], vec![], vec![0, u32::MAX]),
            Err(MeshError::PointIndexOutOfRange {
                point: 1,
                index: u32::MAX,
                vertex_count: 3
            })
        );
        let mut nan = p;
        nan[2].z = f32::NAN;
        assert_eq!(
            Mesh::from_primitives(nan, vec![], vec![], vec![0]),
            Err(MeshError::NonFinitePosition { vertex: 2 })
        );
    }
}
