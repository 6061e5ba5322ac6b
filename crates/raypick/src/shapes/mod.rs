//! Shapes a user may want for tests and demos: the Utah teapot, tessellated
//! from Newell's Bezier patches with its exact (s, t) parameterisation.

mod teapot;

pub use teapot::{eval_patch, tessellate_teapot, TeapotMesh};

use glam::Vec4;

use crate::mesh::Mesh;

/// Quads per Bezier patch side in the default scene's teapot (32 patches,
/// `64 n² − 8 n` triangles: 6,320 for n = 10).
pub const DEFAULT_TEAPOT_SUBDIVISIONS: usize = 10;

/// The teapot as a [`Mesh`] with positions, normals, the patch `(s, t)` as
/// UVs, and exact tangents: `normalize(∂P/∂s)` with `w = +1` (the patch
/// frame is right-handed everywhere; at the collapsed knob apex and bottom
/// centre the limit direction of `∂P/∂s`).
pub fn teapot_mesh(subdivisions: usize) -> Mesh {
    let t = tessellate_teapot(subdivisions);
    let tangents = t
        .tangents_exact
        .iter()
        .zip(&t.normals)
        .map(|(dpds, n)| {
            let dir = dpds
                .try_normalize()
                .unwrap_or_else(|| n.any_orthonormal_vector());
            Vec4::from((dir, 1.0))
        })
        .collect();
    Mesh::new(t.positions, t.triangles)
        .and_then(|m| m.with_normals(t.normals))
        .and_then(|m| m.with_uvs(t.uvs))
        .and_then(|m| m.with_tangents(tangents))
        .expect("the tessellated teapot is a valid mesh")
}
