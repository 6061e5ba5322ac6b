//! The baseline: picking in view coordinates, the seed's first method
//! (section 1.3.1, "Ray-casting in view coordinates").
//!
//! Every pick transforms every vertex of every instance to view space and
//! tests every triangle with Möller–Trumbore: no bounding volume, no BVH.
//! The cost is O(vertices + triangles) of the whole scene per pick, where
//! [`Scene::cast_ray`] costs O(log) of it: this module exists to measure that
//! difference and to cross-check the engine with a second, independent
//! method, not to be used for picking.
//!
//! Two flavours differ only in how `view_from_local` is composed:
//! - [`ViewSpaceFlavour::Naive`] multiplies the f32 matrices, as a renderer
//!   holding `V` and `M` as `Mat4` would: `V · M` in f32. The translations
//!   (`−R_v·c` and `R_v·T_w`, both of the size of the distance from the
//!   origin) cancel only after rounding, so the error grows with the
//!   distance (README, "Speed against accuracy").
//! - [`ViewSpaceFlavour::CameraRelative`] composes `R_v · (T_w − c)` and
//!   `R_v · M_w` in f64 (`c` the eye position), so the large translations
//!   cancel before anything is rounded; only then is the result rounded to
//!   f32 and applied to the vertices in f32.

use glam::{Affine3A, DMat4, Vec3A};
use raypick::kernel::moller_trumbore;
use raypick::{Camera, Hit, InstanceId, Ray, RayHit, Scene};

/// How `view_from_local` is composed for [`pick_view_space`].
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum ViewSpaceFlavour {
    /// `view_from_world · world_from_local` multiplied as f32 `Mat4`s, the
    /// world ray moved by the f32 `view_from_world`.
    Naive,
    /// `R_v · (T_w − c)` and `R_v · M_w` composed in f64 (`c` the eye), then
    /// rounded once; the world ray moved as `R_v · (o − c)`, `R_v · d`.
    CameraRelative,
}

impl ViewSpaceFlavour {
    /// Both flavours, naive first.
    pub const ALL: [Self; 2] = [Self::Naive, Self::CameraRelative];
}

/// The closest hit of the world ray `ray` in `scene`, found in the view
/// space of `camera` by brute force: every vertex of every live instance is
/// transformed to view space, every triangle tested with
/// [`moller_trumbore`]. Cost O(vertices + triangles) of the whole scene per
/// pick (and a scratch buffer as large as the largest mesh).
///
/// The query is an editor's pick: `t ∈ [0, ∞)`, both faces, every instance
/// whatever its mask. The view transform is rigid, so `t` is in units of
/// `ray.direction` as in [`Scene::cast_ray`], and equal `t` is broken the
/// same way, by the smaller (instance, triangle). The [`Hit`] is built by the
/// same code as the engine's, from the mesh triangle and the `u`, `v` found
/// in view space (world point from the model-space corners, geometric
/// normal, `front_face` of the world winding, UV, shading frame).
///
/// Returns `None` for an invalid ray ([`Ray::is_valid`]).
pub fn pick_view_space(
    scene: &Scene,
    camera: &Camera,
    ray: &Ray,
    flavour: ViewSpaceFlavour,
) -> Option<Hit> {
    if !ray.is_valid() {
        return None;
    }
    let view_from_world = camera.view_from_world();
    let eye = camera.world_from_view().translation;
    // The naive flavour's f32 view matrix, as a renderer stores it.
    let view_from_world_f32 = DMat4::from(view_from_world).as_mat4();
    let rotation = view_from_world.matrix3; // R_v, f64
    let (origin, direction) = match flavour {
        ViewSpaceFlavour::Naive => (
            view_from_world_f32.transform_point3a(Vec3A::from(ray.origin)),
            view_from_world_f32.transform_vector3a(Vec3A::from(ray.direction)),
        ),
        ViewSpaceFlavour::CameraRelative => (
            Vec3A::from((rotation * (ray.origin.as_dvec3() - eye)).as_vec3()),
            Vec3A::from((rotation * ray.direction.as_dvec3()).as_vec3()),
        ),
    };
    let mut view_positions: Vec<Vec3A> = Vec::new();
    // (instance, triangle, t, u, v, front face of the view-space winding).
    let mut best: Option<(InstanceId, u32, f32, f32, f32, bool)> = None;
    let mut t_max = f32::INFINITY;
    for (id, inst) in scene.instances() {
        let view_from_local = match flavour {
            ViewSpaceFlavour::Naive => {
                Affine3A::from_mat4(view_from_world_f32 * glam::Mat4::from(inst.world_from_local))
            }
            ViewSpaceFlavour::CameraRelative => {
                let linear = rotation * inst.world_from_local.matrix3.as_dmat3();
                let translation = rotation * (inst.world_from_local.translation.as_dvec3() - eye);
                Affine3A::from_mat3_translation(linear.as_mat3(), translation.as_vec3())
            }
        };
        let mesh = scene.model(inst.model)?.mesh();
        view_positions.clear();
        view_positions.extend(
            mesh.positions()
                .iter()
                .map(|&p| view_from_local.transform_point3a(Vec3A::from(p))),
        );
        for (triangle, corners) in mesh.triangles().iter().enumerate() {
            // Mesh::new guarantees every index is in range.
            let view_corners = corners.map(|i| view_positions[i as usize]);
            let Some(hit) = moller_trumbore(origin, direction, view_corners, 0.0, t_max) else {
                continue;
            };
            // Inclusive t_max lets an equal t through: keep the earlier
            // (smaller instance, triangle), as the engine does.
            if best.is_none() || hit.t < t_max {
                t_max = hit.t;
                best = Some((id, triangle as u32, hit.t, hit.u, hit.v, hit.front_face));
            }
        }
    }
    // The view transform is rigid: the winding seen in view space is the
    // world's, which is what `RayHit::front_face` reports.
    let (instance, triangle, t, u, v, front_face) = best?;
    let ray_hit = RayHit {
        instance,
        model: scene.instance(instance)?.model,
        triangle,
        t,
        u,
        v,
        geometric_normal: scene.geometric_normal(instance, triangle)?,
        front_face,
    };
    scene.complete_hit(&ray_hit)
}
