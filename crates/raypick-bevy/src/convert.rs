//! A Bevy [`Mesh`](bevy_mesh::Mesh) as a raypick [`Mesh`]: positions,
//! triangles in index order, and the normals, UVs and tangents when the
//! asset has them in the formats Bevy's renderer uses.

use bevy_mesh::{
    Indices, Mesh as BevyMesh, MeshAccessError, MeshVertexAttribute, PrimitiveTopology,
    VertexAttributeValues,
};
use raypick::glam::{Vec2, Vec3, Vec4};
use raypick::{Mesh, MeshError};
use thiserror::Error;

/// Why a Bevy mesh asset has no raypick model (it is then not pickable, as
/// with Bevy's own backend, which skips such meshes too).
#[derive(Debug, Error)]
#[non_exhaustive]
pub enum ConvertError {
    /// Only [`PrimitiveTopology::TriangleList`] meshes are picked.
    #[error("topology {0:?} is not a triangle list")]
    Topology(PrimitiveTopology),
    /// The vertex data lives only in the render world
    /// (`RenderAssetUsages::RENDER_WORLD` without `MAIN_WORLD`), or a
    /// required attribute is missing.
    #[error("vertex data cannot be read")]
    Access(#[source] MeshAccessError),
    /// The positions are not `Float32x3`.
    #[error("positions are not Float32x3")]
    PositionFormat,
    /// raypick refused the geometry (an index out of range, an index count
    /// that is not a multiple of three, a non-finite position).
    #[error("the geometry is refused")]
    Mesh(#[source] MeshError),
}

/// The raypick mesh of `mesh`: triangle `i` is the `i`-th triple of its
/// index list (or of its vertices when it has none), as Bevy's
/// `triangle_index` counts them. Normals (`Float32x3`), first UVs
/// (`Float32x2`) and tangents (`Float32x4`, glTF `w`) come along when
/// present with one value per vertex (in another format or count they are
/// left out); a non-finite value among them refuses the mesh, as a
/// non-finite position does.
pub fn to_raypick_mesh(mesh: &BevyMesh) -> Result<Mesh, ConvertError> {
    let topology = mesh.primitive_topology();
    if topology != PrimitiveTopology::TriangleList {
        return Err(ConvertError::Topology(topology));
    }
    let positions: Vec<Vec3> = mesh
        .try_attribute(BevyMesh::ATTRIBUTE_POSITION)
        .map_err(ConvertError::Access)?
        .as_float3()
        .ok_or(ConvertError::PositionFormat)?
        .iter()
        .map(|&p| Vec3::from(p))
        .collect();
    let vertices = positions.len();
    let indices: Vec<u32> = match mesh.try_indices_option().map_err(ConvertError::Access)? {
        Some(Indices::U16(i)) => i.iter().map(|&i| u32::from(i)).collect(),
        Some(Indices::U32(i)) => i.clone(),
        // Unindexed: each three vertices are a triangle; a vertex count
        // beyond u32 is refused by the index check as out of range.
        None => (0..vertices).map(|i| i as u32).collect(),
    };
    let mut out = Mesh::from_indices(positions, &indices).map_err(ConvertError::Mesh)?;

    let attribute = |a: MeshVertexAttribute| mesh.try_attribute_option(a).ok().flatten();
    if let Some(VertexAttributeValues::Float32x3(n)) = attribute(BevyMesh::ATTRIBUTE_NORMAL) {
        if n.len() == vertices {
            out = out
                .with_normals(n.iter().map(|&n| Vec3::from(n)).collect())
                .map_err(ConvertError::Mesh)?;
        }
    }
    if let Some(VertexAttributeValues::Float32x2(uv)) = attribute(BevyMesh::ATTRIBUTE_UV_0) {
        if uv.len() == vertices {
            out = out
                .with_uvs(uv.iter().map(|&uv| Vec2::from(uv)).collect())
                .map_err(ConvertError::Mesh)?;
        }
    }
    if let Some(VertexAttributeValues::Float32x4(t)) = attribute(BevyMesh::ATTRIBUTE_TANGENT) {
        if t.len() == vertices {
            out = out
                .with_tangents(t.iter().map(|&t| Vec4::from(t)).collect())
                .map_err(ConvertError::Mesh)?;
        }
    }
    Ok(out)
}
