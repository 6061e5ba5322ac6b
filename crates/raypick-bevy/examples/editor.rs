//! A small editor over raypick picking: hover highlight, click to select
//! (repeated clicks cycle through what is under the pointer), drag the
//! selection to turn it with a trackball, the tangent frame at the hovered
//! point, and a marquee (press off the selection and drag).
//!
//! `cargo run -p raypick-bevy --example editor --features editor`
//! (needs a window and a GPU). The interaction is
//! `raypick_bevy::editor`'s; this file adds the camera, window, lights,
//! meshes, materials, highlight colours and gizmos.

use bevy::core_pipeline::tonemapping::Tonemapping;
use bevy::prelude::*;
use raypick_bevy::editor::{
    EditorCamera, EditorPlugin, EditorView, Hovered, Marquee, Selection, TangentFrameGizmo,
};
use raypick_bevy::RaypickPlugin;

fn main() {
    App::new()
        .add_plugins(DefaultPlugins.set(WindowPlugin {
            primary_window: Some(Window {
                title: "raypick editor".into(),
                ..default()
            }),
            ..default()
        }))
        .add_plugins((RaypickPlugin::default(), EditorPlugin::default()))
        .add_systems(Startup, setup)
        .add_systems(Update, (highlight, draw_gizmos))
        .run();
}

/// The palette of an object: its own material and the shared highlights.
#[derive(Component)]
struct Shade {
    base: Handle<StandardMaterial>,
}

#[derive(Resource)]
struct Highlights {
    hovered: Handle<StandardMaterial>,
    selected: Handle<StandardMaterial>,
}

fn setup(
    mut commands: Commands,
    mut meshes: ResMut<Assets<Mesh>>,
    mut materials: ResMut<Assets<StandardMaterial>>,
) {
    commands.spawn((
        Camera3d::default(),
        Tonemapping::None,
        Transform::from_xyz(0.0, 3.0, 9.0).looking_at(Vec3::new(0.0, 0.5, 0.0), Vec3::Y),
        EditorCamera,
    ));
    commands.spawn((
        DirectionalLight {
            illuminance: 8000.0,
            ..default()
        },
        Transform::from_xyz(3.0, 8.0, 5.0).looking_at(Vec3::ZERO, Vec3::Y),
    ));
    commands.spawn((
        DirectionalLight {
            illuminance: 2500.0,
            ..default()
        },
        Transform::from_xyz(-6.0, 2.0, -4.0).looking_at(Vec3::ZERO, Vec3::Y),
    ));
    commands.insert_resource(Highlights {
        hovered: materials.add(Color::srgb(0.95, 0.85, 0.45)),
        selected: materials.add(Color::srgb(1.0, 0.45, 0.1)),
    });

    let sphere = meshes.add(Sphere::new(0.8).mesh().uv(48, 24));
    let cube = meshes.add(Cuboid::new(1.2, 1.2, 1.2));
    let torus = meshes.add(Torus::new(0.35, 0.9));
    let ground = meshes.add(Cuboid::new(12.0, 0.1, 12.0));
    let objects = [
        // A row along the view axis: click repeatedly to cycle through it.
        (
            sphere.clone(),
            Vec3::new(0.0, 0.8, 2.0),
            Color::srgb(0.3, 0.5, 0.9),
        ),
        (
            cube.clone(),
            Vec3::new(0.0, 0.8, 0.0),
            Color::srgb(0.35, 0.75, 0.4),
        ),
        (
            torus.clone(),
            Vec3::new(0.0, 0.8, -2.0),
            Color::srgb(0.75, 0.35, 0.7),
        ),
        (
            sphere,
            Vec3::new(-3.0, 0.8, 0.5),
            Color::srgb(0.8, 0.8, 0.85),
        ),
        (cube, Vec3::new(3.0, 0.8, 0.5), Color::srgb(0.6, 0.45, 0.3)),
        (
            torus,
            Vec3::new(2.0, 2.4, -1.0),
            Color::srgb(0.4, 0.7, 0.75),
        ),
        (
            ground,
            Vec3::new(0.0, -0.05, 0.0),
            Color::srgb(0.25, 0.25, 0.27),
        ),
    ];
    for (mesh, at, color) in objects {
        let base = materials.add(color);
        commands.spawn((
            Mesh3d(mesh),
            MeshMaterial3d(base.clone()),
            Transform::from_translation(at),
            Shade { base },
        ));
    }
}

/// Selected objects in orange, the hovered one in yellow, the rest in
/// their own colour.
fn highlight(
    hovered: Res<Hovered>,
    selection: Res<Selection>,
    highlights: Res<Highlights>,
    mut objects: Query<(Entity, &Shade, &mut MeshMaterial3d<StandardMaterial>)>,
) {
    let hovered = hovered.0.map(|(e, _)| e);
    for (entity, shade, mut material) in &mut objects {
        let want = if selection.contains(entity) {
            &highlights.selected
        } else if hovered == Some(entity) {
            &highlights.hovered
        } else {
            &shade.base
        };
        if material.0 != *want {
            material.0 = want.clone();
        }
    }
}

/// The tangent frame at the hovered point (tangent red, bitangent green,
/// normal blue) and the marquee outline.
fn draw_gizmos(
    frame: Res<TangentFrameGizmo>,
    marquee: Res<Marquee>,
    view: Res<EditorView>,
    mut gizmos: Gizmos,
) {
    if let Some(f) = frame.0 {
        gizmos.line(f.origin, f.tangent, Color::srgb(1.0, 0.2, 0.2));
        gizmos.line(f.origin, f.bitangent, Color::srgb(0.2, 1.0, 0.2));
        gizmos.line(f.origin, f.normal, Color::srgb(0.3, 0.4, 1.0));
    }
    if let Some(corners) = view.0.and_then(|v| marquee.outline(&v)) {
        gizmos.linestrip(corners.iter().chain(corners.first()).copied(), Color::WHITE);
    }
}
