//! A model: one mesh, its BVH and its bounding sphere, shared by every
//! instance that uses it. All of it is in model (local) space.

use std::ops::ControlFlow;
use std::sync::{Arc, OnceLock};

use glam::{Vec3, Vec3A, Vec4};
use obvhs::triangle::Triangle;

use crate::bounds::{Aabb, BoundingSphere};
use crate::bvh::{self, BoxRay, Bvh4, BvhPreset};
use crate::mesh::Mesh;
use crate::tangent::TangentMethod;
use crate::triangle::{self, ShearedRay, TriangleHit};

/// A mesh ready for queries: the mesh behind an `Arc` (never copied per
/// instance), a 4-wide BVH over its triangles (built by obvhs as a BVH2,
/// then collapsed), the triangle corners laid out in BVH leaf order for the
/// traversal, and a padded bounding sphere.
pub struct Model {
    mesh: Arc<Mesh>,
    bvh: Bvh4,
    /// Mesh triangle of each leaf slot (the BVH2's `primitive_indices`).
    primitive_indices: Vec<u32>,
    /// Triangle corners in leaf order: slot `i` is mesh triangle
    /// `primitive_indices[i]`.
    corners: Vec<[Vec3; 3]>,
    aabb: Aabb,
    sphere: BoundingSphere,
    /// How tangents are generated when the mesh has UVs but none supplied.
    tangent_method: TangentMethod,
    /// Generated on first need (the first hit that asks for a frame).
    generated_tangents: OnceLock<Option<Vec<Vec4>>>,
}

/// A triangle hit inside one model: the cheap kernel record plus the mesh's
/// own triangle index (the BVH's reordering already resolved).
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) struct ModelHit {
    pub triangle: u32,
    pub hit: TriangleHit,
}

/// A ray in model space, prepared for the chosen kernel.
pub(crate) enum LocalRay {
    MollerTrumbore { origin: Vec3A, direction: Vec3A },
    Watertight(ShearedRay),
}

impl LocalRay {
    #[inline(always)]
    fn hit(&self, corners: &[Vec3; 3], t_min: f32, t_max: f32) -> Option<TriangleHit> {
        let c = corners.map(Vec3A::from);
        match self {
            Self::MollerTrumbore { origin, direction } => {
                triangle::moller_trumbore(*origin, *direction, c, t_min, t_max)
            }
            Self::Watertight(ray) => triangle::watertight(ray, c, t_min, t_max),
        }
    }
}

impl std::fmt::Debug for Model {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Model")
            .field("triangles", &self.mesh.triangles().len())
            .field("bvh4_nodes", &self.bvh.len())
            .field("sphere", &self.sphere)
            .finish()
    }
}

impl Model {
    /// Builds the BVH of `mesh` with the default preset.
    pub fn new(mesh: impl Into<Arc<Mesh>>) -> Self {
        Self::with_preset(mesh, BvhPreset::default())
    }

    /// Builds the BVH of `mesh` with `preset`.
    pub fn with_preset(mesh: impl Into<Arc<Mesh>>, preset: BvhPreset) -> Self {
        let mesh = mesh.into();
        let tris: Vec<Triangle> = (0..mesh.triangles().len())
            .map(|i| {
                let [v0, v1, v2] = mesh.triangle_positions(i).map(Vec3A::from);
                Triangle { v0, v1, v2 }
            })
            .collect();
        let bvh2 = bvh::build_triangles(&tris, preset);
        // The BVH2's nodes are dropped after the collapse: only its leaf
        // order (`primitive_indices`) is kept.
        let bvh = Bvh4::collapse(&bvh2);
        let primitive_indices = bvh2.primitive_indices;
        let corners = primitive_indices
            .iter()
            .map(|&i| mesh.triangle_positions(i as usize))
            .collect();
        let aabb = Aabb::from_points(mesh.positions().iter().copied());
        let sphere = BoundingSphere::from_points(mesh.positions());
        Self {
            bvh,
            primitive_indices,
            corners,
            aabb,
            sphere,
            mesh,
            tangent_method: TangentMethod::default(),
            generated_tangents: OnceLock::new(),
        }
    }

    /// Chooses how tangents are generated for a mesh with UVs and no
    /// supplied tangents (default [`TangentMethod::MikkTSpace`], the glTF
    /// recommendation; [`TangentMethod::Lengyel`] is 10–70× cheaper).
    pub fn with_tangent_method(self, method: TangentMethod) -> Self {
        Self {
            tangent_method: method,
            generated_tangents: OnceLock::new(),
            ..self
        }
    }

    /// The tangents hit frames use: the mesh's own, or generated from its UVs
    /// on first call and cached; `None` for a mesh with neither. Call it once
    /// after loading to keep generation off the first pick.
    pub fn tangents(&self) -> Option<&[Vec4]> {
        self.mesh.tangents().or_else(|| {
            self.generated_tangents
                .get_or_init(|| self.mesh.generate_tangents(self.tangent_method))
                .as_deref()
        })
    }

    /// The mesh.
    pub fn mesh(&self) -> &Arc<Mesh> {
        &self.mesh
    }

    /// Model-space bounding box of the vertices.
    pub fn aabb(&self) -> Aabb {
        self.aabb
    }

    /// Model-space bounding sphere (contains every vertex in f32).
    pub fn bounding_sphere(&self) -> BoundingSphere {
        self.sphere
    }

    /// Bytes held by the BVH and the leaf-ordered triangle data (the mesh
    /// itself not counted).
    pub fn bvh_bytes(&self) -> usize {
        use std::mem::size_of_val;
        self.bvh.bytes()
            + size_of_val(self.primitive_indices.as_slice())
            + size_of_val(self.corners.as_slice())
    }

    /// Visits every triangle the local ray meets in `[t_min, t_max]`, leaves
    /// nearest first; `visit` may shrink `t_max` or break.
    #[inline(always)]
    pub(crate) fn for_each_hit(
        &self,
        ray: &LocalRay,
        box_ray: &BoxRay,
        t_min: f32,
        t_max: &mut f32,
        mut visit: impl FnMut(ModelHit, &mut f32) -> ControlFlow<()>,
    ) -> ControlFlow<()> {
        self.bvh.traverse(box_ray, t_min, t_max, |slot, t_max| {
            match ray.hit(&self.corners[slot], t_min, *t_max) {
                Some(hit) => visit(
                    ModelHit {
                        triangle: self.primitive_indices[slot],
                        hit,
                    },
                    t_max,
                ),
                None => ControlFlow::Continue(()),
            }
        })
    }
}
