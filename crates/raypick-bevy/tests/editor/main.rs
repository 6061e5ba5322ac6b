//! The editor's logic in headless apps (no window, no renderer), driven by
//! mouse `PointerInput` messages as a window would send them, each checked
//! against raypick computed independently through a raypick camera built
//! from the same pose and field of view with `Camera::look_at`.

#[allow(dead_code)]
#[path = "../picking/support.rs"]
mod support;

mod gestures;
mod hover;

use bevy_app::App;
use bevy_camera::NormalizedRenderTarget;
use bevy_camera::{Camera as BevyCamera, PerspectiveProjection, Projection, RenderTarget};
use bevy_ecs::prelude::*;
use bevy_math::{UVec2, Vec2, Vec3};
use bevy_picking::pointer::{
    Location, PointerAction, PointerButton, PointerId, PointerInput, PointerLocation,
};
use bevy_picking::PickingSettings;
use bevy_transform::components::{GlobalTransform, Transform};
use raypick::{Camera, Projection as RaypickProjection};
use raypick_bevy::editor::{EditorCamera, EditorPlugin};

/// The viewport, physical pixels (scale factor 1).
pub const WIDTH: u32 = 640;
pub const HEIGHT: u32 = 480;
/// Vertical field of view, radians.
pub const FOV: f32 = 0.8;

/// A headless app with the editor, its camera at `eye` looking at `target`
/// (y up) through a window-less `WIDTH × HEIGHT` target, and the mouse
/// pointer; input processing on, so `PointerInput` messages move the
/// pointer. Returns the independent raypick camera of the same view.
pub fn editor_app(eye: Vec3, target: Vec3) -> (App, Camera) {
    let mut app = support::app();
    app.add_plugins(EditorPlugin::default())
        .insert_resource(PickingSettings {
            is_input_enabled: true,
            is_window_picking_enabled: false,
            ..Default::default()
        });
    let pose = Transform::from_translation(eye).looking_at(target, Vec3::Y);
    app.world_mut().spawn((
        BevyCamera::default(),
        RenderTarget::None {
            size: UVec2::new(WIDTH, HEIGHT),
        },
        Projection::Perspective(PerspectiveProjection {
            fov: FOV,
            ..Default::default()
        }),
        pose,
        GlobalTransform::from(pose),
        EditorCamera,
    ));
    app.world_mut()
        .spawn((PointerId::Mouse, PointerLocation::new(location(Vec2::ZERO))));
    let camera = Camera::look_at(
        eye,
        target,
        Vec3::Y,
        RaypickProjection::Perspective { fov_y: FOV },
    )
    .expect("a valid camera");
    (app, camera)
}

/// A location on the window-less target.
pub fn location(position: Vec2) -> Location {
    Location {
        target: NormalizedRenderTarget::None {
            width: WIDTH,
            height: HEIGHT,
        },
        position,
    }
}

/// Sends one mouse input at `position` and runs a frame.
pub fn send(app: &mut App, position: Vec2, action: PointerAction) {
    app.world_mut()
        .resource_mut::<Messages<PointerInput>>()
        .write(PointerInput::new(
            PointerId::Mouse,
            location(position),
            action,
        ));
    app.update();
}

/// Moves the mouse to `position`.
pub fn move_to(app: &mut App, position: Vec2) {
    send(app, position, PointerAction::Move { delta: Vec2::ZERO });
}

/// A primary-button press and release at `position`.
pub fn click(app: &mut App, position: Vec2) {
    move_to(app, position);
    send(app, position, PointerAction::Press(PointerButton::Primary));
    send(
        app,
        position,
        PointerAction::Release(PointerButton::Primary),
    );
}

/// Press at the first point, move through the others, release at the last.
pub fn drag(app: &mut App, path: &[Vec2]) {
    move_to(app, path[0]);
    send(app, path[0], PointerAction::Press(PointerButton::Primary));
    for &p in &path[1..] {
        move_to(app, p);
    }
    send(
        app,
        *path.last().expect("a path"),
        PointerAction::Release(PointerButton::Primary),
    );
}
