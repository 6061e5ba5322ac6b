//! The surface record of the winning hit: the world geometric normal, the
//! world point, the UV and the shading frame, built once.

use glam::{DVec3, Vec3, Vec3A};

use super::{Hit, RayHit, TangentFrame};
use crate::isa::{self, Isa, PerIsa};
use crate::model::ModelHit;
use crate::scene::{Instance, InstanceId, Scene};
use crate::tangent::{barycentric_mix, interpolated_tangent};

/// The unit world normal of a triangle with model-space `corners` on `inst`:
/// `cross(c1 − c0, c2 − c0)` through the inverse transpose, times the sign of
/// the determinant (a mirror flips the winding). Zero for a degenerate one.
///
/// The cross product is taken in f64 (tiny triangles, edges of 1e-10, would
/// underflow in f32) and scaled to a largest component of 1 before it is
/// rounded to f32, so the product with the cached f32 normal matrix and the
/// normalisation run in f32 SIMD with nothing to underflow or overflow. Their
/// rounding turns the normal by about ε·κ at most, κ = `||M|·|n|| / |M·n|`
/// (measured: 0.85 ε·κ against the same product in f64), the order of the
/// rounding already in the cached matrix.
#[inline(always)]
fn world_geometric_normal(inst: &Instance, corners: [Vec3; 3]) -> Vec3 {
    let local = winding_normal(corners);
    let largest = local.abs().max_element();
    // Zero for a degenerate triangle; not finite only for corners beyond
    // f32's range once subtracted.
    if largest == 0.0 || !largest.is_finite() {
        return Vec3::ZERO;
    }
    let sign = if inst.is_mirrored() { -1.0 } else { 1.0 };
    let world = inst.normal_matrix * Vec3A::from((local * (sign / largest)).as_vec3());
    let l2 = world.length_squared();
    if l2 > 0.0 && l2.is_finite() {
        (world / l2.sqrt()).into()
    } else {
        Vec3::ZERO
    }
}

impl Scene {
    /// The short record of a kernel hit on instance `index`: the one place
    /// where the kernel's face (of the model's winding) becomes the face of
    /// the world's winding.
    #[inline(always)]
    pub(crate) fn ray_hit(&self, index: u32, inst: &Instance, mh: &ModelHit) -> RayHit {
        RayHit {
            instance: InstanceId(index),
            model: inst.model,
            triangle: mh.triangle,
            t: mh.hit.t,
            u: mh.hit.u,
            v: mh.hit.v,
            geometric_normal: world_geometric_normal(inst, mh.corners),
            front_face: mh.hit.front_face != inst.is_mirrored(),
        }
    }

    /// The full record of `hit` (world point, UV, tangent frame): for a hit
    /// of [`Scene::cast_ray_bare`], the same [`Hit`] that [`Scene::cast_ray`]
    /// returns for the ray (`cast_ray` is the bare query completed by the same
    /// code). `None` if the instance has since been removed or the triangle
    /// is not in its model's mesh; a moved instance gives the record on its
    /// current transform.
    pub fn complete_hit(&self, hit: &RayHit) -> Option<Hit> {
        /// The record's code in the queries' instruction set.
        struct CompleteHit<'a>(&'a Scene, &'a RayHit);
        impl PerIsa for CompleteHit<'_> {
            type Output = Option<Hit>;
            #[inline(always)]
            fn run<I: Isa>(self) -> Option<Hit> {
                let CompleteHit(scene, hit) = self;
                let inst = scene.instance(hit.instance)?;
                let mesh = scene.models[inst.model.0 as usize].mesh();
                if hit.triangle as usize >= mesh.triangles().len() {
                    return None;
                }
                let corners = mesh.triangle_positions(hit.triangle as usize);
                Some(scene.record(inst, *hit, corners))
            }
        }
        isa::dispatch(CompleteHit(self, hit))
    }

    /// The unit world normal of `triangle` of `instance` as wound in world
    /// space, as [`RayHit::geometric_normal`] gives it (zero for a degenerate
    /// triangle); `None` for a removed instance or a triangle out of range.
    pub fn geometric_normal(&self, instance: InstanceId, triangle: u32) -> Option<Vec3> {
        let inst = self.instance(instance)?;
        let mesh = self.models[inst.model.0 as usize].mesh();
        if triangle as usize >= mesh.triangles().len() {
            return None;
        }
        Some(world_geometric_normal(
            inst,
            mesh.triangle_positions(triangle as usize),
        ))
    }

    /// The surface record of `ray_hit` on `inst`, whose triangle has the
    /// model-space `corners` (from the leaf packet the traversal tested, or
    /// from the mesh): the world point, the UV and the shading frame.
    #[inline(always)]
    pub(crate) fn record(&self, inst: &Instance, ray_hit: RayHit, corners: [Vec3; 3]) -> Hit {
        let model = &self.models[inst.model.0 as usize];
        let mesh = model.mesh();
        let tri = mesh.triangles()[ray_hit.triangle as usize].map(|i| i as usize);
        let (u, v) = (ray_hit.u, ray_hit.v);
        let w = [1.0 - u as f64 - v as f64, u as f64, v as f64];
        // The point in f64 (the world point must be exact to f32 rounding
        // far from the origin); attributes, which are normalised or only
        // looked up with, in f32.
        let local_point = (corners[0].as_dvec3() * w[0]
            + corners[1].as_dvec3() * w[1]
            + corners[2].as_dvec3() * w[2])
            .as_vec3();
        let wf = w.map(|x| x as f32);
        let corner_uvs = mesh.uvs().map(|uvs| tri.map(|i| uvs[i]));
        let uv = corner_uvs.map(|c| barycentric_mix(c, wf));
        let frame = model.tangents().map(
            #[inline(always)]
            |tangents| {
                let local_n = mesh
                    .normals()
                    .map(|ns| barycentric_mix(tri.map(|i| ns[i]), wf))
                    .filter(|n| n.length_squared() > 0.0)
                    .unwrap_or_else(|| winding_normal(corners).normalize_or_zero().as_vec3());
                let t4 = interpolated_tangent(
                    corners,
                    corner_uvs,
                    tri.map(|i| tangents[i]),
                    local_n,
                    wf,
                );
                TangentFrame::through(
                    &inst.world_from_local.matrix3,
                    &inst.normal_matrix,
                    inst.is_mirrored(),
                    local_n,
                    t4.truncate(),
                    t4.w,
                )
            },
        );
        Hit {
            ray_hit,
            point: inst.world_from_local.transform_point3(local_point),
            local_point,
            uv,
            frame,
        }
    }
}

/// `cross(c1 − c0, c2 − c0)` in f64: the (unnormalised) normal of a
/// triangle's winding, in the corners' space.
#[inline(always)]
fn winding_normal(corners: [Vec3; 3]) -> DVec3 {
    (corners[1] - corners[0])
        .as_dvec3()
        .cross((corners[2] - corners[0]).as_dvec3())
}

#[cfg(test)]
mod tests {
    use super::*;
    use glam::{Affine3A, Quat, Vec3};

    #[test]
    fn the_f32_geometric_normal_stays_within_rounding_of_the_f64_product() {
        // Oracle: the same cached normal matrix applied in f64 to the f64
        // winding normal. Random rotated, scaled (condition up to 100),
        // sheared and mirrored instances; triangles from unit size down to
        // edges of 1e-10, whose `|n|²` underflows f32 unless scaled first.
        use crate::{Mesh, Model};
        let mut rng = raypick_eval::rng::Rng::new(31);
        let mesh = Mesh::new(vec![Vec3::ZERO, Vec3::X, Vec3::Y], vec![[0, 1, 2]]).unwrap();
        let mut scene = Scene::new();
        let model = scene.add_model(Model::new(mesh));
        let id = scene.add_instance(model, Affine3A::IDENTITY).unwrap();
        let mut r = || rng.f32() * 2.0 - 1.0;
        let mut worst = 0.0f64;
        for case in 0..4000 {
            let scale = Vec3::new(r(), r(), r()).abs() * 9.9 + 0.1;
            let scale = if case % 3 == 0 { -scale } else { scale };
            let rotation = Quat::from_scaled_axis(Vec3::new(r(), r(), r()) * 3.0);
            let shear = Affine3A::from_mat3(glam::Mat3::from_cols(
                Vec3::X,
                Vec3::new(r() * 0.5, 1.0, 0.0),
                Vec3::new(r() * 0.5, r() * 0.5, 1.0),
            ));
            let xf = Affine3A::from_scale_rotation_translation(scale, rotation, Vec3::ZERO) * shear;
            scene.set_transform(id, xf).unwrap();
            let inst = scene.instance(id).unwrap();
            let edge = [1.0f32, 1e-4, 1e-10][case % 3];
            let c = Vec3::new(r(), r(), r()) * edge * 10.0;
            let corners = [
                c,
                c + Vec3::new(r(), r(), r()) * edge,
                c + Vec3::new(r(), r(), r()) * edge,
            ];
            let n = world_geometric_normal(inst, corners).as_dvec3();
            let sign = if inst.is_mirrored() { -1.0 } else { 1.0 };
            let m = inst.normal_matrix.as_dmat3();
            let local = winding_normal(corners);
            let oracle = m * local * sign;
            if oracle.length() == 0.0 {
                assert_eq!(n, DVec3::ZERO, "case {case}");
                continue;
            }
            assert!(
                (n.length() - 1.0).abs() < 1e-6,
                "case {case}: |n| = {}",
                n.length()
            );
            // How much the product amplifies rounding: |M|·|n̂| against |M·n̂|.
            let local = local.normalize();
            let abs_m = glam::DMat3::from_cols(m.x_axis.abs(), m.y_axis.abs(), m.z_axis.abs());
            let kappa = (abs_m * local.abs()).length() / (m * local).length();
            let angle = n.angle_between(oracle) / (f32::EPSILON as f64 * kappa);
            worst = worst.max(angle);
            // Measured: at most 0.85 ε·κ (the f32 product and the rounding of
            // the scaled normal to f32).
            assert!(angle < 4.0, "case {case}: {angle} ε·κ, κ {kappa}");
        }
        eprintln!("worst angle: {worst} ε·κ");
    }
}
