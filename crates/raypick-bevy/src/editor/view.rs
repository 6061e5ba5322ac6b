//! The editor camera as a raypick [`Camera`]: the pose of its
//! `GlobalTransform`, the matrix of its `Projection` at the viewport's
//! aspect, and the viewport in physical pixels.

use bevy_camera::{Camera as BevyCamera, Projection as BevyProjection, RenderTarget};
use bevy_ecs::prelude::*;
use bevy_math::{URect, UVec2, Vec2};
use bevy_transform::components::GlobalTransform;
use raypick::{Camera, Ray};

use super::EditorCamera;

/// How the editor sees the world this frame: the [`EditorCamera`] as a
/// raypick camera over its viewport. `None` while there is no active
/// editor camera, its viewport size is unknown, or its pose is not rigid.
///
/// Pixels are raypick's (`(0, 0)` the viewport's top-left corner, `y`
/// down, physical pixels); [`ViewInfo::pixel`] takes a pointer position
/// (logical pixels of the render target, as `bevy_picking`'s `Location`
/// has it) there.
#[derive(Resource, Clone, Copy, Debug, Default)]
pub struct EditorView(pub Option<ViewInfo>);

/// One camera's view, see [`EditorView`].
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ViewInfo {
    /// The editor camera entity.
    pub entity: Entity,
    /// The raypick camera: `world_from_view` from the `GlobalTransform`,
    /// `clip_from_view` from the `Projection` at the viewport's aspect.
    pub camera: Camera,
    /// Viewport width, physical pixels.
    pub width: u32,
    /// Viewport height, physical pixels.
    pub height: u32,
    /// The viewport's top-left corner in the render target, physical pixels.
    pub origin: UVec2,
    /// Physical pixels per logical pixel of the render target.
    pub scale: f32,
}

impl ViewInfo {
    /// The raypick camera of a Bevy camera, or `None` for a singular or
    /// scaled camera transform (raypick needs a rigid pose), a projection
    /// that cannot be inverted, or an empty viewport.
    pub fn new(
        entity: Entity,
        transform: &GlobalTransform,
        projection: &BevyProjection,
        viewport: URect,
        scale: f32,
    ) -> Option<Self> {
        let size = viewport.size();
        if size.x == 0 || size.y == 0 || !(scale > 0.0 && scale.is_finite()) {
            return None;
        }
        let mut projection = projection.clone();
        projection.update(size.x as f32, size.y as f32);
        let view_from_world = transform.to_matrix().inverse();
        let camera =
            Camera::from_matrices(view_from_world, projection.get_clip_from_view()).ok()?;
        Some(Self {
            entity,
            camera,
            width: size.x,
            height: size.y,
            origin: viewport.min,
            scale,
        })
    }

    /// A pointer position (logical pixels of the render target) in the
    /// viewport's physical pixels.
    pub fn pixel(&self, position: Vec2) -> Vec2 {
        position * self.scale - self.origin.as_vec2()
    }

    /// The world ray through a viewport pixel (unit direction).
    pub fn ray(&self, pixel: Vec2) -> Ray {
        self.camera
            .ray_through_pixel(pixel.x, pixel.y, self.width, self.height)
    }
}

/// The viewport of a camera in physical pixels and the target's scale
/// factor: what Bevy's camera system computed when it ran (with a window
/// or an image target), otherwise the camera's own `Viewport`, otherwise
/// the size of a [`RenderTarget::None`] (a window-less camera) at scale 1.
fn viewport(camera: &BevyCamera, target: Option<&RenderTarget>) -> Option<(URect, f32)> {
    if let Some(rect) = camera.physical_viewport_rect() {
        return Some((rect, camera.target_scaling_factor().unwrap_or(1.0)));
    }
    if let Some(v) = &camera.viewport {
        let rect = URect::from_corners(v.physical_position, v.physical_position + v.physical_size);
        return Some((rect, 1.0));
    }
    match target {
        Some(RenderTarget::None { size }) => Some((URect::from_corners(UVec2::ZERO, *size), 1.0)),
        _ => None,
    }
}

/// What [`update_view`] reads of a camera.
type CameraParts<'a> = (
    Entity,
    &'a BevyCamera,
    &'a GlobalTransform,
    &'a BevyProjection,
    Option<&'a RenderTarget>,
);

/// Sets [`EditorView`] from the first active [`EditorCamera`].
pub fn update_view(mut view: ResMut<EditorView>, cameras: Query<CameraParts, With<EditorCamera>>) {
    view.0 = cameras
        .iter()
        .filter(|(_, camera, ..)| camera.is_active)
        .find_map(|(entity, camera, transform, projection, target)| {
            let (rect, scale) = viewport(camera, target)?;
            ViewInfo::new(entity, transform, projection, rect, scale)
        });
}
