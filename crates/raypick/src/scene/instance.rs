//! One placement of a model: its transform, the inverse and normal matrix
//! cached with it, its mask and where it came from.

use glam::{Affine3A, Mat3A, Vec3A};

use super::{ModelId, SceneError, Source};
use crate::bounds::{BoundingSphere, COORDINATE_LIMIT};
use crate::model::Model;

/// One placement of a model. Tens of bytes: never a copy of geometry.
#[derive(Clone, Debug)]
pub struct Instance {
    /// The model placed.
    pub model: ModelId,
    /// Model-to-world, `T_w · R_w · S_w` in general form (shear and mirroring
    /// allowed).
    pub world_from_local: Affine3A,
    /// The cached inverse of `world_from_local`.
    pub local_from_world: Affine3A,
    /// The cached normal matrix `(L⁻¹)ᵀ` of the linear part `L`: takes a
    /// model-space normal to a (not unit) world normal of the same surface.
    /// Multiply by the sign of `det L` for the world winding's side
    /// ([`Instance::is_mirrored`]).
    pub normal_matrix: Mat3A,
    /// Only rays whose settings' mask shares a bit with this are tested.
    pub mask: u32,
    /// Where the instance came from.
    pub source: Source,
    /// World-space bounding sphere (the model's, transformed and padded).
    pub(crate) world_sphere: BoundingSphere,
    /// `det L < 0`, cached with the transform.
    mirrored: bool,
}

impl Instance {
    /// `true` when the transform mirrors (negative determinant): winding and
    /// tangent handedness flip in world space.
    pub fn is_mirrored(&self) -> bool {
        self.mirrored
    }

    /// The world ray `origin + t·direction` in model space: `L⁻¹·(o − T)`
    /// (subtract first, so large translations cancel before anything is
    /// rounded) and `L⁻¹·d` (never re-normalised, so `t` is shared).
    #[inline(always)]
    pub(crate) fn local_ray(&self, origin: Vec3A, direction: Vec3A) -> (Vec3A, Vec3A) {
        let inverse = self.local_from_world.matrix3;
        (
            inverse * (origin - self.world_from_local.translation),
            inverse * direction,
        )
    }

    /// An instance of `model` (whose id is `id`) with everything cached
    /// from its transform; a non-finite or singular transform is refused.
    pub(super) fn new(
        id: ModelId,
        world_from_local: Affine3A,
        mask: u32,
        source: Source,
        model: &Model,
    ) -> Result<Self, SceneError> {
        if !world_from_local.is_finite() {
            return Err(SceneError::NonFiniteTransform);
        }
        // Bounds first: a transform that overflows them also overflows its
        // determinant, and "beyond the limit" is the clearer answer.
        let world_box = model.aabb().transformed(&world_from_local);
        let extent = world_box.min.abs().max(world_box.max.abs()).max_element();
        // The box is padded by 8 ε of its magnitude (plus rounding): a mesh
        // at the limit placed with the identity stays within 16 ε of it.
        let within = extent <= COORDINATE_LIMIT * (1.0 + 16.0 * f32::EPSILON);
        // NaN is not within.
        if !within {
            return Err(SceneError::WorldBoundsOutOfRange {
                extent,
                limit: COORDINATE_LIMIT,
            });
        }
        let det = world_from_local.matrix3.determinant();
        let local_from_world = world_from_local.inverse();
        if det == 0.0 || !local_from_world.is_finite() {
            return Err(SceneError::SingularTransform(det));
        }
        Ok(Self {
            model: id,
            world_from_local,
            local_from_world,
            normal_matrix: local_from_world.matrix3.transpose(),
            mask,
            source,
            world_sphere: model.bounding_sphere().transformed(&world_from_local),
            mirrored: det < 0.0,
        })
    }
}
