//! Reproducible benchmark workloads: the scene ladder and its camera rays,
//! shared by `raypick bench` and the criterion benches so both measure the
//! same thing.

use std::time::{Duration, Instant};

use glam::{Affine3A, Quat, Vec3};
use raypick::{BvhPreset, Mesh, MeshError};

use crate::rng::Rng;
use raypick::shapes::teapot_mesh;
use raypick::Model;
use raypick::Ray;
use raypick::Scene;
use raypick::{Camera, Projection};

/// The teapot subdivision whose triangle count (`64 n² − 8 n`) is nearest to
/// `triangles`.
pub fn teapot_subdivisions_for(triangles: usize) -> usize {
    let count = |n: usize| 64 * n * n - 8 * n;
    (1..=2000)
        .min_by_key(|&n| count(n).abs_diff(triangles))
        .unwrap_or(1)
}

/// A benchmark scene with its camera and how long its BVHs took to build.
pub struct Workload {
    /// The scene (top level already built).
    pub scene: Scene,
    /// A camera framing it.
    pub camera: Camera,
    /// Time to build the one model's BVH.
    pub model_build: Duration,
    /// Time to build the top-level BVH over the instances.
    pub top_build: Duration,
}

/// `instances` copies of one teapot model of about `triangles` triangles,
/// on a square grid in the xz-plane (spacing 4, so neighbours do not
/// overlap), each turned by a seeded pseudo-random rotation, with a camera
/// framing the grid from above at an angle.
pub fn grid_scene(instances: usize, triangles: usize, seed: u64) -> Workload {
    let mut scene = Scene::new();
    let mesh = teapot_mesh(teapot_subdivisions_for(triangles));
    let start = Instant::now();
    let model = Model::new(mesh);
    model.build();
    let model_build = start.elapsed();
    let model = scene.add_model(model);
    let side = (instances as f64).sqrt().ceil().max(1.0) as usize;
    let mut rng = Rng::new(seed);
    for i in 0..instances {
        let (x, z) = ((i % side) as f32, (i / side) as f32);
        let angle = rng.f32() * std::f32::consts::TAU;
        let axis = Vec3::new(rng.f32() - 0.5, 1.0, rng.f32() - 0.5).normalize();
        let world_from_local = Affine3A::from_rotation_translation(
            Quat::from_axis_angle(axis, angle),
            Vec3::new(x * 4.0, 0.0, z * 4.0),
        );
        scene
            .add_instance(model, world_from_local)
            .expect("rotations are invertible");
    }
    let extent = side as f32 * 4.0;
    let center = Vec3::new(extent * 0.5 - 2.0, 0.0, extent * 0.5 - 2.0);
    let eye = center + Vec3::new(0.0, extent * 0.8 + 3.0, extent * 0.9 + 6.0);
    committed(scene, eye, center, model_build)
}

/// A workload over `scene` (committed here, the commit timed as the top
/// level's build; a model's BVH not yet built is built by the commit too),
/// with a camera looking at its bounds from the front and above, twice
/// their largest extent from their centre, as the ray sets need.
pub fn framed(scene: Scene) -> Workload {
    let b = scene.world_bounds();
    let (center, size) = (b.center(), (b.max - b.min).max_element());
    let eye = center + Vec3::new(0.3, 0.4, 1.0).normalize() * 2.0 * size.max(1e-3);
    committed(scene, eye, center, Duration::ZERO)
}

/// `scene` committed (timed as the top level's build) with a perspective
/// camera at `eye` looking at `center`.
fn committed(scene: Scene, eye: Vec3, center: Vec3, model_build: Duration) -> Workload {
    let camera = Camera::look_at(eye, center, Vec3::Y, Projection::Perspective { fov_y: 0.8 })
        .expect("the framing camera is valid");
    let start = Instant::now();
    scene.commit();
    Workload {
        scene,
        camera,
        model_build,
        top_build: start.elapsed(),
    }
}

/// `mesh` as a user loading one mesh gets it: one model built with
/// `preset` (the build timed alone, one thread unless raypick's `parallel`
/// feature is on), one instance with the identity transform, [`framed`].
pub fn model_scene(mesh: impl Into<std::sync::Arc<Mesh>>, preset: BvhPreset) -> Workload {
    let model = Model::with_preset(mesh, preset);
    let start = Instant::now();
    model.build();
    let model_build = start.elapsed();
    let mut scene = Scene::new();
    let model = scene.add_model(model);
    scene
        .add_instance(model, Affine3A::IDENTITY)
        .expect("the identity is invertible");
    Workload {
        model_build,
        ..framed(scene)
    }
}

/// One mesh of every instance of `scene` in world space: positions moved
/// by each instance's transform, triangles renumbered after the ones
/// before; UVs kept if every model has them, normals (through each
/// instance's normal matrix) if every model has them. What a loaded file of
/// several objects becomes as the single mesh a one-mesh engine takes.
pub fn single_mesh(scene: &Scene) -> Result<Mesh, MeshError> {
    let parts: Vec<_> = scene
        .instances()
        .filter_map(|(_, inst)| Some((inst, scene.model(inst.model)?.mesh())))
        .collect();
    let mut positions = Vec::new();
    let mut triangles = Vec::new();
    for (inst, mesh) in &parts {
        let base = positions.len() as u32;
        positions.extend(
            mesh.positions()
                .iter()
                .map(|p| inst.world_from_local.transform_point3(*p)),
        );
        triangles.extend(mesh.triangles().iter().map(|t| t.map(|i| i + base)));
    }
    let mut joined = Mesh::new(positions, triangles)?;
    if parts.iter().all(|(_, m)| m.uvs().is_some()) {
        joined = joined.with_uvs(
            parts
                .iter()
                .flat_map(|(_, m)| m.uvs().unwrap_or(&[]).iter().copied())
                .collect(),
        )?;
    }
    if parts.iter().all(|(_, m)| m.normals().is_some()) {
        let normals = parts
            .iter()
            .flat_map(|(inst, m)| {
                m.normals().unwrap_or(&[]).iter().map(|n| {
                    Vec3::from(inst.normal_matrix * glam::Vec3A::from(*n)).normalize_or_zero()
                })
            })
            .collect();
        joined = joined.with_normals(normals)?;
    }
    Ok(joined)
}

/// `n` rays from the camera's eye, each aimed at a seeded pseudo-random
/// point of a random triangle of a random live instance: the picks an editor
/// makes on objects (every ray is meant to hit; occluders may win first).
pub fn camera_rays(scene: &Scene, camera: &Camera, n: usize, seed: u64) -> Vec<Ray> {
    let mut rng = Rng::new(seed ^ 0x5eed);
    let instances: Vec<_> = scene.instances().collect();
    let eye = camera.eye();
    (0..n)
        .filter_map(|_| {
            let (_, inst) = instances.get(index(&mut rng, instances.len()))?;
            let mesh = scene.model(inst.model)?.mesh();
            let [a, b, c] = mesh.triangle_positions(index(&mut rng, mesh.triangles().len()));
            let (mut u, mut v) = (rng.f32(), rng.f32());
            if u + v > 1.0 {
                (u, v) = (1.0 - u, 1.0 - v);
            }
            let target = inst
                .world_from_local
                .transform_point3(a + (b - a) * u + (c - a) * v);
            Some(Ray::new(eye, (target - eye).normalize()))
        })
        .collect()
}

/// `0..len` from a uniform float (so the streams match the workloads
/// measured in the README).
fn index(rng: &mut Rng, len: usize) -> usize {
    ((rng.f32() * len as f32) as usize).min(len.saturating_sub(1))
}

/// The rays a bench measures, named in its rows (`rays`).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum RaySet {
    /// [`camera_rays`]: from the eye, each aimed at a point of a triangle.
    Aimed,
    /// [`framing_rays`]: through random pixels of a view framing the whole
    /// scene, so silhouettes and empty pixels count as they do for a user.
    Framing,
    /// [`incoherent_rays`]: random origins in and around the scene's bounds,
    /// random directions.
    Incoherent,
}

impl RaySet {
    /// Every set, in the order the bench measures them.
    pub const ALL: [RaySet; 3] = [RaySet::Aimed, RaySet::Framing, RaySet::Incoherent];

    /// The name rows carry.
    pub fn name(self) -> &'static str {
        match self {
            RaySet::Aimed => "aimed",
            RaySet::Framing => "framing",
            RaySet::Incoherent => "incoherent",
        }
    }

    /// `n` rays of this set for the workload `w`.
    pub fn rays(self, w: &Workload, n: usize, seed: u64) -> Vec<Ray> {
        match self {
            RaySet::Aimed => camera_rays(&w.scene, &w.camera, n, seed),
            RaySet::Framing => framing_rays(&w.scene, &w.camera, n, seed),
            RaySet::Incoherent => incoherent_rays(&w.scene, n, seed),
        }
    }
}

/// `n` rays through seeded random pixels of an 800×600 view from the
/// direction of `camera`'s eye, framing the scene's box as a user frames
/// what they work on (its largest half-extent over 90 % of the vertical
/// field of view, measured from the box's centre): the mix of hits,
/// silhouettes and empty pixels a user's clicks and hovers make.
pub fn framing_rays(scene: &Scene, camera: &Camera, n: usize, seed: u64) -> Vec<Ray> {
    let bounds = scene.world_bounds();
    let center = bounds.center();
    let half = (0.5 * (bounds.max - bounds.min).max_element()).max(1e-3);
    let fov_y = 0.8f32;
    let distance = half / (0.5 * fov_y * 0.9).tan() + half;
    let back = (camera.eye() - center).try_normalize().unwrap_or(Vec3::Z);
    let up = if back.cross(Vec3::Y).length() > 1e-3 {
        Vec3::Y
    } else {
        Vec3::Z
    };
    let Ok(view) = Camera::look_at(
        center + back * distance,
        center,
        up,
        Projection::Perspective { fov_y },
    ) else {
        return Vec::new();
    };
    let mut rng = Rng::new(seed ^ 0xf4a3);
    (0..n)
        .map(|_| view.ray_through_pixel(rng.f32() * 800.0, rng.f32() * 600.0, 800, 600))
        .filter(Ray::is_valid)
        .collect()
}

/// `n` rays with origins uniform in the scene's bounds grown by half their
/// size on every side and directions uniform on the sphere: the rays of
/// visibility and physics queries, most of which miss.
pub fn incoherent_rays(scene: &Scene, n: usize, seed: u64) -> Vec<Ray> {
    let bounds = scene.world_bounds();
    let (center, half) = (bounds.center(), bounds.max - bounds.center());
    let mut rng = Rng::new(seed ^ 0x1c0e);
    (0..n)
        .map(|_| {
            let origin = center + 2.0 * half * rng.vec3(-1.0, 1.0);
            Ray::new(origin, rng.unit_vec3())
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;
    use glam::DMat3;

    /// Two instances of two models (one turned, scaled unevenly and moved),
    /// joined: every corner where the instance's transform in f64 puts it,
    /// UVs carried over, normals through the inverse transpose (in f64).
    #[test]
    fn single_mesh_moves_every_instance_to_world_space() {
        let mut scene = Scene::new();
        let a = scene.add_model(Model::new(teapot_mesh(2)));
        let b = scene.add_model(Model::new(crate::meshes::uv_sphere(6, 4, 0.5, Vec3::X)));
        let turned = Affine3A::from_scale_rotation_translation(
            Vec3::new(2.0, 0.5, 1.0),
            Quat::from_axis_angle(Vec3::new(1.0, 2.0, 0.5).normalize(), 0.7),
            Vec3::new(-3.0, 1.0, 4.0),
        );
        scene.add_instance(a, turned).unwrap();
        scene.add_instance(b, Affine3A::IDENTITY).unwrap();
        let joined = single_mesh(&scene).unwrap();
        let parts = [
            (scene.models()[0].mesh(), turned),
            (scene.models()[1].mesh(), Affine3A::IDENTITY),
        ];
        let total: usize = parts.iter().map(|(m, _)| m.triangles().len()).sum();
        assert_eq!(joined.triangles().len(), total);
        let (mut triangle, mut vertex) = (0, 0);
        for (mesh, xf) in parts {
            let m = DMat3::from_cols(
                xf.matrix3.x_axis.as_dvec3(),
                xf.matrix3.y_axis.as_dvec3(),
                xf.matrix3.z_axis.as_dvec3(),
            );
            let t = xf.translation.as_dvec3();
            for k in 0..mesh.triangles().len() {
                let want = mesh.triangle_positions(k).map(|p| m * p.as_dvec3() + t);
                let got = joined.triangle_positions(triangle + k);
                for (w, g) in want.iter().zip(got) {
                    assert!(
                        (*w - g.as_dvec3()).length() < 1e-5 * (1.0 + w.length()),
                        "{w} {g}"
                    );
                }
            }
            let normal_matrix = m.inverse().transpose();
            for (i, n) in mesh.normals().unwrap().iter().enumerate() {
                let want = (normal_matrix * n.as_dvec3()).normalize();
                let got = joined.normals().unwrap()[vertex + i].as_dvec3();
                assert!((want - got).length() < 1e-5, "{want} {got}");
                assert_eq!(joined.uvs().unwrap()[vertex + i], mesh.uvs().unwrap()[i]);
            }
            triangle += mesh.triangles().len();
            vertex += mesh.positions().len();
        }
        // A model without UVs: the joined mesh has none.
        let bare = Mesh::new(vec![Vec3::ZERO, Vec3::X, Vec3::Y], vec![[0, 1, 2]]).unwrap();
        let c = scene.add_model(Model::new(bare));
        scene.add_instance(c, Affine3A::IDENTITY).unwrap();
        let joined = single_mesh(&scene).unwrap();
        assert_eq!(joined.triangles().len(), total + 1);
        assert!(joined.uvs().is_none() && joined.normals().is_none());
        // No instances: a typed error or an empty mesh, never a panic.
        if let Ok(empty) = single_mesh(&Scene::new()) {
            assert!(empty.triangles().is_empty());
        }
    }

    /// One model, built before the scene is returned, one instance at the
    /// identity, and a camera outside the bounds whose aimed rays all hit
    /// (a convex mesh).
    #[test]
    fn model_scene_is_one_identity_instance_of_the_built_mesh() {
        let mesh = crate::meshes::icosphere(2, 1.5, Vec3::new(10.0, -2.0, 3.0));
        let triangles = mesh.triangles().len();
        let w = model_scene(mesh, BvhPreset::Fast);
        assert_eq!(w.scene.models().len(), 1);
        assert!(w.scene.models()[0].is_built());
        assert_eq!(w.scene.models()[0].mesh().triangles().len(), triangles);
        let instances: Vec<_> = w.scene.instances().collect();
        assert_eq!(instances.len(), 1);
        assert_eq!(instances[0].1.world_from_local, Affine3A::IDENTITY);
        assert!(w.model_build > Duration::ZERO);
        let b = w.scene.world_bounds();
        let eye = w.camera.eye();
        assert!(eye.cmplt(b.min).any() || eye.cmpgt(b.max).any(), "{eye}");
        let rays = RaySet::Aimed.rays(&w, 200, 3);
        assert_eq!(rays.len(), 200);
        let settings = raypick::RayCastSettings::default();
        assert!(rays
            .iter()
            .all(|r| w.scene.cast_ray_bare(r, &settings).is_some()));
    }
}
