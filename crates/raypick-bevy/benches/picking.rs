//! One pointer update through raypick's backend against the same through
//! Bevy's `MeshPickingPlugin` backend, in one run, and the frame's sync
//! cost beside it.
//!
//! `cargo bench -p raypick-bevy --bench picking`
//!
//! - `one_mesh/{raypick,bevy}/N`: one entity whose UV sphere has about N
//!   triangles, one pointer ray at it;
//! - `entities/{raypick,bevy}/E`: E entities sharing a 960-triangle sphere
//!   on a grid, one pointer ray along a diagonal through the grid;
//! - `sync/E`: `sync_scene` after 1 % of the E entities' transforms changed.
//!
//! Each measures only the backend system (Bevy's or ours) on a world set
//! up and synchronised once; the `PointerHits` messages are cleared between
//! runs.

use std::time::{Duration, Instant};

use bevy_app::{App, TaskPoolPlugin};
use bevy_asset::{AssetApp, AssetPlugin, Assets};
use bevy_camera::primitives::MeshAabb;
use bevy_camera::visibility::{InheritedVisibility, ViewVisibility};
use bevy_camera::Camera;
use bevy_ecs::message::Messages;
use bevy_ecs::prelude::*;
use bevy_ecs::schedule::Schedule;
use bevy_math::{Dir3, Vec3};
use bevy_mesh::{Mesh, Mesh3d, Meshable};
use bevy_picking::backend::ray::{RayId, RayMap};
use bevy_picking::backend::PointerHits;
use bevy_picking::mesh_picking::{update_hits as bevy_update_hits, MeshPickingPlugin};
use bevy_picking::pointer::PointerId;
use bevy_picking::{PickingPlugin, PickingSettings};
use bevy_shape::{Ray3d, Sphere};
use bevy_transform::components::{GlobalTransform, Transform};
use bevy_transform::TransformPlugin;
use criterion::{criterion_group, criterion_main, BenchmarkId, Criterion};
use raypick_bevy::{sync_scene, update_hits, RaypickPlugin};

/// An app with both backends, entities at `places`
/// sharing `mesh`, synchronised, and one pointer ray.
fn world(mesh: Mesh, places: &[Vec3], ray: Ray3d) -> App {
    let mut app = App::new();
    app.add_plugins((
        TaskPoolPlugin::default(),
        AssetPlugin::default(),
        TransformPlugin,
        PickingPlugin,
        MeshPickingPlugin,
        RaypickPlugin::default(),
    ))
    .init_asset::<Mesh>()
    .insert_resource(PickingSettings {
        is_input_enabled: false,
        is_window_picking_enabled: false,
        ..Default::default()
    });
    let aabb = mesh.get_aabb().expect("bounds");
    let handle = app.world_mut().resource_mut::<Assets<Mesh>>().add(mesh);
    for &p in places {
        let t = Transform::from_translation(p);
        app.world_mut().spawn((
            Mesh3d(handle.clone()),
            t,
            GlobalTransform::from(t),
            aabb,
            InheritedVisibility::VISIBLE,
            ViewVisibility::VISIBLE,
        ));
    }
    let camera = app.world_mut().spawn(Camera::default()).id();
    let mut map = RayMap::default();
    map.map.insert(RayId::new(camera, PointerId::Mouse), ray);
    app.insert_resource(map);
    // Two frames: the scene is synchronised, the models and top level built.
    app.update();
    app.update();
    app
}

/// Times `system` alone on the app's world, clearing the hits it sends.
fn backend<M>(
    app: &mut App,
    system: impl IntoScheduleConfigs<bevy_ecs::system::ScheduleSystem, M>,
) -> impl FnMut() + '_ {
    let mut schedule = Schedule::default();
    schedule.add_systems(system);
    move || {
        schedule.run(app.world_mut());
        app.world_mut()
            .resource_mut::<Messages<PointerHits>>()
            .clear();
    }
}

fn sphere(triangles: u32) -> Mesh {
    // A UV sphere of s sectors and s/2 stacks has about s² triangles.
    let sectors = (triangles as f32).sqrt().round() as u32;
    Sphere::new(1.0).mesh().uv(sectors, (sectors / 2).max(2))
}

fn one_mesh(c: &mut Criterion) {
    let mut group = c.benchmark_group("one_mesh");
    group
        .warm_up_time(Duration::from_millis(500))
        .measurement_time(Duration::from_secs(2));
    for n in [1_000u32, 10_000, 100_000, 1_000_000] {
        let ray = Ray3d::new(Vec3::new(0.1, 0.2, 5.0), Dir3::NEG_Z);
        let mut app = world(sphere(n), &[Vec3::ZERO], ray);
        {
            let mut run = backend(&mut app, update_hits);
            group.bench_with_input(BenchmarkId::new("raypick", n), &n, |b, _| b.iter(&mut run));
        }
        let mut run = backend(&mut app, bevy_update_hits);
        group.bench_with_input(BenchmarkId::new("bevy", n), &n, |b, _| b.iter(&mut run));
    }
    group.finish();
}

/// E places on a cubic grid of spacing 3 and a ray along its diagonal.
fn grid(e: usize) -> (Vec<Vec3>, Ray3d) {
    let side = (e as f32).cbrt().ceil() as usize;
    let places = (0..e)
        .map(|i| {
            Vec3::new(
                (i % side) as f32,
                ((i / side) % side) as f32,
                (i / side / side) as f32,
            ) * 3.0
        })
        .collect();
    let ray = Ray3d::new(
        Vec3::splat(-5.0),
        Dir3::new(Vec3::new(1.0, 1.02, 0.98)).unwrap(),
    );
    (places, ray)
}

fn entities(c: &mut Criterion) {
    let mut group = c.benchmark_group("entities");
    group
        .warm_up_time(Duration::from_millis(500))
        .measurement_time(Duration::from_secs(2));
    for e in [100usize, 1_000, 10_000] {
        let (places, ray) = grid(e);
        let mut app = world(sphere(960), &places, ray);
        {
            let mut run = backend(&mut app, update_hits);
            group.bench_with_input(BenchmarkId::new("raypick", e), &e, |b, _| b.iter(&mut run));
        }
        let mut run = backend(&mut app, bevy_update_hits);
        group.bench_with_input(BenchmarkId::new("bevy", e), &e, |b, _| b.iter(&mut run));
    }
    group.finish();
}

/// `sync_scene` alone after 1 % of the entities moved (the moves are not
/// timed).
fn sync(c: &mut Criterion) {
    let mut group = c.benchmark_group("sync");
    group
        .warm_up_time(Duration::from_millis(500))
        .measurement_time(Duration::from_secs(2));
    for e in [100usize, 1_000, 10_000] {
        let (places, ray) = grid(e);
        let mut app = world(sphere(960), &places, ray);
        let mut schedule = Schedule::default();
        schedule.add_systems(sync_scene);
        schedule.run(app.world_mut());
        let moved = (e / 100).max(1);
        let mut frame = 0u32;
        group.bench_with_input(BenchmarkId::from_parameter(e), &e, |b, _| {
            b.iter_custom(|iterations| {
                let mut total = Duration::ZERO;
                for _ in 0..iterations {
                    frame += 1;
                    let world = app.world_mut();
                    let mut query = world.query::<&mut GlobalTransform>();
                    for (i, mut t) in query.iter_mut(world).enumerate() {
                        if i % (e / moved) == (frame as usize) % (e / moved) {
                            *t = GlobalTransform::from_translation(
                                t.translation() + Vec3::splat(0.01),
                            );
                        }
                    }
                    let start = Instant::now();
                    schedule.run(world);
                    total += start.elapsed();
                }
                total
            })
        });
    }
    group.finish();
}

criterion_group!(benches, one_mesh, entities, sync);
criterion_main!(benches);
