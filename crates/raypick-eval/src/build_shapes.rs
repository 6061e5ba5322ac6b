//! Meshes whose shape is hard for a BVH build, each of `n` triangles inside
//! about the unit cube, and a random mesh of the same count to compare
//! with: a polygon triangulated as a fan from its first vertex (what an OBJ
//! loader makes of one large face), a fan around a centre vertex, a strip,
//! stacked slivers, one triangle repeated, and long thin needles that
//! cross the whole mesh.

use glam::Vec3;
use raypick::Mesh;

use crate::rng::Rng;

/// A shape that is hard for a BVH build.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum BuildShape {
    /// A convex `n + 2`-gon on the unit circle, triangulated as a fan from
    /// its first vertex: every triangle shares that corner and the long
    /// ones span the whole polygon.
    PolygonFan,
    /// `n` triangles around a centre vertex of a circle.
    CentreFan,
    /// A strip of `n` equal triangles along `x`.
    Strip,
    /// `n` slivers, `1 × 10⁻⁶`, stacked in `z` a millionth apart.
    Slivers,
    /// One triangle `n` times.
    Duplicates,
    /// `n` needles between random points on opposite faces of the cube.
    Needles,
    /// `n` small triangles at random in the cube (the reference).
    Random,
}

impl BuildShape {
    /// Every shape, the reference last.
    pub const ALL: [BuildShape; 7] = [
        Self::PolygonFan,
        Self::CentreFan,
        Self::Strip,
        Self::Slivers,
        Self::Duplicates,
        Self::Needles,
        Self::Random,
    ];

    /// A short name for tables.
    pub fn name(self) -> &'static str {
        match self {
            Self::PolygonFan => "polygon fan",
            Self::CentreFan => "centre fan",
            Self::Strip => "strip",
            Self::Slivers => "slivers",
            Self::Duplicates => "duplicates",
            Self::Needles => "needles",
            Self::Random => "random",
        }
    }

    /// The mesh of `n ≥ 1` triangles.
    pub fn mesh(self, n: usize) -> Mesh {
        let n = n.max(1);
        let circle = |i: usize, m: usize| {
            let a = std::f32::consts::TAU * i as f32 / m as f32;
            Vec3::new(a.cos(), a.sin(), 0.0)
        };
        let (positions, triangles): (Vec<Vec3>, Vec<[u32; 3]>) = match self {
            Self::PolygonFan => (
                (0..n + 2).map(|i| circle(i, n + 2)).collect(),
                (1..=n as u32).map(|i| [0, i, i + 1]).collect(),
            ),
            Self::CentreFan => (
                std::iter::once(Vec3::ZERO)
                    .chain((0..n).map(|i| circle(i, n)))
                    .collect(),
                (0..n as u32)
                    .map(|i| [0, 1 + i, 1 + (i + 1) % n as u32])
                    .collect(),
            ),
            Self::Strip => {
                let step = 2.0 / n as f32;
                (
                    (0..n + 2)
                        .map(|i| Vec3::new(-1.0 + step * (i / 2) as f32 * 2.0, (i % 2) as f32, 0.0))
                        .collect(),
                    (0..n as u32).map(|i| [i, i + 1, i + 2]).collect(),
                )
            }
            Self::Slivers => (
                (0..n)
                    .flat_map(|i| {
                        let z = i as f32 * 1e-6;
                        [
                            Vec3::new(-0.5, 0.0, z),
                            Vec3::new(0.5, 0.0, z),
                            Vec3::new(0.0, 1e-6, z),
                        ]
                    })
                    .collect(),
                (0..n as u32)
                    .map(|i| [3 * i, 3 * i + 1, 3 * i + 2])
                    .collect(),
            ),
            Self::Duplicates => (vec![Vec3::ZERO, Vec3::X, Vec3::Y], vec![[0, 1, 2]; n]),
            Self::Needles | Self::Random => {
                let mut rng = Rng::new(n as u64);
                let positions = (0..n)
                    .flat_map(|_| {
                        if self == Self::Needles {
                            let a = rng.vec3(-1.0, 1.0) * Vec3::new(1.0, 1.0, 0.0) - Vec3::Z;
                            let b = rng.vec3(-1.0, 1.0) * Vec3::new(1.0, 1.0, 0.0) + Vec3::Z;
                            [a, b, b + rng.vec3(-1e-4, 1e-4)]
                        } else {
                            let c = rng.vec3(-1.0, 1.0);
                            let size = 2.0 / (n as f32).cbrt();
                            [c, c + rng.vec3(-size, size), c + rng.vec3(-size, size)]
                        }
                    })
                    .collect();
                (
                    positions,
                    (0..n as u32)
                        .map(|i| [3 * i, 3 * i + 1, 3 * i + 2])
                        .collect(),
                )
            }
        };
        Mesh::new(positions, triangles).expect("build shapes are valid meshes")
    }
}
