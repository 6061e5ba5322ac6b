//! A headless app with Bevy's picking, both backends' ray casts side by
//! side, and seeded worlds.

use bevy_app::{App, PostUpdate, TaskPoolPlugin};
use bevy_asset::{AssetApp, AssetPlugin, Assets, Handle};
use bevy_camera::visibility::{calculate_bounds, InheritedVisibility, ViewVisibility};
use bevy_ecs::prelude::*;
use bevy_ecs::system::RunSystemOnce;
use bevy_math::{Dir3, Quat, Vec3};
use bevy_mesh::{Mesh, Mesh3d, MeshBuilder, Meshable};
use bevy_picking::mesh_picking::ray_cast::{
    MeshRayCast, MeshRayCastSettings, RayCastVisibility, RayMeshHit,
};
use bevy_picking::{PickingPlugin, PickingSettings};
use bevy_shape::{Cuboid, Ray3d, Sphere, Torus};
use bevy_transform::components::{GlobalTransform, Transform};
use bevy_transform::TransformPlugin;
use raypick::Hit;
use raypick_bevy::{surface_normal, RaypickPlugin, RaypickRayCast, RaypickRayCastSettings};
use raypick_eval::rng::Rng;

/// An app with assets, transforms, picking (input off: tests fill the
/// `RayMap` themselves), the raypick plugin, and Bevy's bounds system (its
/// `MeshRayCast` needs each entity's `Aabb`).
pub fn app() -> App {
    let mut app = App::new();
    app.add_plugins((
        TaskPoolPlugin::default(),
        AssetPlugin::default(),
        TransformPlugin,
        PickingPlugin,
        RaypickPlugin::default(),
    ))
    .init_asset::<Mesh>()
    .add_systems(PostUpdate, calculate_bounds)
    .insert_resource(PickingSettings {
        is_input_enabled: false,
        is_window_picking_enabled: false,
        ..Default::default()
    });
    app
}

/// Adds a mesh asset.
pub fn add_mesh(app: &mut App, mesh: Mesh) -> Handle<Mesh> {
    app.world_mut().resource_mut::<Assets<Mesh>>().add(mesh)
}

/// Spawns a visible mesh entity whose `GlobalTransform` is already its
/// `Transform`.
pub fn spawn(app: &mut App, mesh: &Handle<Mesh>, transform: Transform) -> Entity {
    app.world_mut()
        .spawn((
            Mesh3d(mesh.clone()),
            transform,
            GlobalTransform::from(transform),
            InheritedVisibility::VISIBLE,
            ViewVisibility::VISIBLE,
        ))
        .id()
}

/// One hit as both sides report it, reduced to what `HitData` carries
/// plus the triangle.
#[derive(Clone, Copy, Debug)]
pub struct Seen {
    pub entity: Entity,
    pub depth: f32,
    pub position: Vec3,
    /// Unit (Bevy's normalised here).
    pub normal: Vec3,
    pub triangle: Option<usize>,
}

fn from_bevy((entity, hit): &(Entity, RayMeshHit)) -> Seen {
    Seen {
        entity: *entity,
        depth: hit.distance,
        position: hit.point,
        normal: hit.normal.normalize(),
        triangle: hit.triangle_index,
    }
}

/// How both ray casts answer a ray: Bevy's `MeshRayCast` and
/// `RaypickRayCast` with the same visibility mode, and either stopping at
/// the first hit or reporting every entity. Ours come with raypick's hits.
pub fn cast_both(
    app: &mut App,
    ray: Ray3d,
    visibility: RayCastVisibility,
    every_entity: bool,
) -> (Vec<Seen>, Vec<Seen>, Vec<Hit>) {
    app.world_mut()
        .run_system_once(move |mut bevy: MeshRayCast, mut ours: RaypickRayCast| {
            let exit = move |_: Entity| !every_entity;
            let bevy_settings = MeshRayCastSettings::default()
                .with_visibility(visibility)
                .with_early_exit_test(&exit);
            let theirs: Vec<Seen> = bevy
                .cast_ray(ray, &bevy_settings)
                .iter()
                .map(from_bevy)
                .collect();
            let settings = RaypickRayCastSettings::default()
                .with_visibility(visibility)
                .with_early_exit_test(&exit);
            let hits: Vec<(Entity, Hit)> = ours.cast_ray(ray, &settings).to_vec();
            let scene = ours.scene().scene();
            let seen = hits
                .iter()
                .map(|(entity, hit)| Seen {
                    entity: *entity,
                    depth: hit.t,
                    position: hit.point,
                    normal: surface_normal(scene, hit),
                    triangle: Some(hit.triangle as usize),
                })
                .collect();
            (theirs, seen, hits.into_iter().map(|(_, h)| h).collect())
        })
        .expect("the system runs")
}

/// Asserts two hit lists agree: the same entities and triangles in the
/// same order, depths within 1e-5 relative, positions within 1e-5 of the
/// depth (at least 1e-5), normals within 1e-4 rad plus what the points'
/// distance turns them by.
pub fn assert_same(bevy: &[Seen], ours: &[Seen], what: &str) {
    let ids = |s: &[Seen]| s.iter().map(|h| (h.entity, h.triangle)).collect::<Vec<_>>();
    assert_eq!(ids(bevy), ids(ours), "{what}: entities and triangles");
    for (b, o) in bevy.iter().zip(ours) {
        let scale = b.depth.abs().max(1.0);
        assert!(
            (b.depth - o.depth).abs() <= 1e-5 * scale,
            "{what}: depth {} vs {}",
            b.depth,
            o.depth
        );
        assert!(
            (b.position - o.position).length() <= 1e-5 * scale,
            "{what}: position {} vs {}",
            b.position,
            o.position
        );
        // The normals are interpolated at points that differ by `moved`:
        // on surfaces curved with radius 0.25 or more (the shapes at the
        // smallest scale) that turns them by at most 4·moved.
        let moved = (b.position - o.position).length();
        let angle = b.normal.cross(o.normal).length().asin();
        assert!(
            b.normal.dot(o.normal) > 0.0 && angle <= 1e-4 + 4.0 * moved,
            "{what}: normal {} vs {} ({angle} rad, points {moved} apart)",
            b.normal,
            o.normal
        );
    }
}

/// Three shapes Bevy meshes itself (normals and UVs included): a UV
/// sphere, a box and a torus.
pub fn shapes() -> Vec<Mesh> {
    vec![
        Sphere::new(1.0).mesh().uv(16, 12),
        Cuboid::new(1.5, 1.0, 0.5).mesh().build(),
        Torus::new(0.5, 1.0)
            .mesh()
            .minor_resolution(8)
            .major_resolution(16)
            .build(),
    ]
}

/// A rigid motion with uniform scale: a random axis and angle, scale in
/// [0.5, 2], translation within ±8.
pub fn random_placement(rng: &mut Rng) -> Transform {
    Transform {
        translation: rng.vec3(-8.0, 8.0),
        rotation: Quat::from_axis_angle(rng.unit_vec3(), rng.range(0.0, std::f32::consts::TAU)),
        scale: Vec3::splat(rng.range(0.5, 2.0)),
    }
}

/// A ray from a sphere of radius 30 toward a point within ±8 of the origin.
pub fn random_ray(rng: &mut Rng) -> Ray3d {
    let origin = rng.unit_vec3() * 30.0;
    let target = rng.vec3(-8.0, 8.0);
    Ray3d::new(
        origin,
        Dir3::new(target - origin).expect("not at the target"),
    )
}
