//! Test meshes with known structure: a closed icosphere (every edge shared
//! by two triangles), a UV sphere with analytic normals, UVs and tangents,
//! and a random soup with slivers and degenerate triangles.

use glam::{DVec3, Vec3};
use raypick::Mesh;

use crate::rng::Rng;

/// Subdivided icosahedron of `radius` around `center`: closed, every edge
/// shared by two triangles (the library's unit icosphere, scaled and moved
/// in f64, rounded once).
pub fn icosphere(subdivisions: u32, radius: f32, center: Vec3) -> Mesh {
    let unit = crate::accuracy::unit_icosphere(subdivisions);
    let positions = unit
        .positions()
        .iter()
        .map(|p| (p.as_dvec3() * radius as f64 + center.as_dvec3()).as_vec3())
        .collect();
    Mesh::new(positions, unit.triangles().to_vec()).expect("icosphere is valid")
}

/// A random triangle soup in [-1, 1]^3 (some slivers, some degenerate).
pub fn soup(rng: &mut Rng, n: usize) -> Mesh {
    let mut positions = Vec::new();
    let mut tris = Vec::new();
    for i in 0..n {
        let c = rng.vec3(-1.0, 1.0);
        let size = rng.range(0.05, 0.6);
        for _ in 0..3 {
            positions.push(c + rng.vec3(-size, size));
        }
        if i % 17 == 0 {
            positions[3 * i + 2] = positions[3 * i]; // degenerate
        }
        tris.push([3 * i as u32, 3 * i as u32 + 1, 3 * i as u32 + 2]);
    }
    Mesh::new(positions, tris).expect("soup is valid")
}

/// A UV sphere of `segments` × `rings` quads (poles as triangle fans), of
/// `radius` about `center`, counter-clockwise from outside, with analytic
/// normals, UVs `s = φ / 2π`, `t = θ / π` (θ from the +z pole) and tangents
/// `∂P/∂s` (unit; at the poles the limit along the vertex's meridian
/// direction) with `w` chosen so that `w · cross(n, tangent)` points along
/// `∂P/∂t` (glTF convention). The seam is duplicated (s = 0 and s = 1), so
/// the mesh is closed in position but not in index: use [`icosphere`] for
/// watertightness. Triangles: `2 · segments · (rings − 1)`.
pub fn uv_sphere(segments: u32, rings: u32, radius: f32, center: Vec3) -> Mesh {
    use std::f64::consts::{PI, TAU};
    let (mut positions, mut normals, mut uvs, mut tangents) = (vec![], vec![], vec![], vec![]);
    for r in 0..=rings {
        let theta = PI * r as f64 / rings as f64;
        for s in 0..=segments {
            let phi = TAU * s as f64 / segments as f64;
            let n = DVec3::new(
                theta.sin() * phi.cos(),
                theta.sin() * phi.sin(),
                theta.cos(),
            );
            positions.push((n * radius as f64 + center.as_dvec3()).as_vec3());
            normals.push(n.as_vec3());
            uvs.push(glam::Vec2::new(
                s as f32 / segments as f32,
                r as f32 / rings as f32,
            ));
            // ∂P/∂φ ∝ (−sin φ, cos φ, 0); ∂P/∂θ ∝ (cos θ cos φ, cos θ sin φ, −sin θ).
            let ds = DVec3::new(-phi.sin(), phi.cos(), 0.0);
            let dt = DVec3::new(
                theta.cos() * phi.cos(),
                theta.cos() * phi.sin(),
                -theta.sin(),
            );
            let w = if n.cross(ds).dot(dt) >= 0.0 {
                1.0
            } else {
                -1.0
            };
            tangents.push(ds.as_vec3().extend(w));
        }
    }
    let row = segments + 1;
    let mut tris = Vec::new();
    for r in 0..rings {
        for s in 0..segments {
            let (a, b) = (r * row + s, r * row + s + 1);
            let (c, d) = (a + row, b + row);
            // Outward winding: from the +z pole downward with φ increasing,
            // (a, c, d) turns counter-clockwise seen from outside.
            if r != 0 {
                tris.push([a, c, b]);
            }
            if r != rings - 1 {
                tris.push([b, c, d]);
            }
        }
    }
    Mesh::new(positions, tris)
        .and_then(|m| m.with_normals(normals))
        .and_then(|m| m.with_uvs(uvs))
        .and_then(|m| m.with_tangents(tangents))
        .expect("uv sphere is valid")
}
