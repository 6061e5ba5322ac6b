//! The editor's interaction logic, without a renderer: hover, click
//! selection with cycling through overlapping entities, a trackball drag of
//! the selection, the tangent frame at the hovered point, and marquee
//! selection, all on the [`RaypickScene`](crate::RaypickScene) through one
//! [`EditorCamera`].
//!
//! [`EditorPlugin`] (after [`RaypickPlugin`](crate::RaypickPlugin) and
//! `bevy_picking`'s `PickingPlugin`) reads the mouse pointer: its
//! `PointerLocation` for [`Hovered`] and [`TangentFrameGizmo`], and its
//! `PointerInput` messages (primary button) for the gestures:
//!
//! - press and release within [`EditorSettings::click_tolerance`] pixels:
//!   a click, which selects the next entity under the pointer
//!   ([`raypick::select::SelectCycle`]: nearest first, each repeated click
//!   at the same spot the next one deeper, wrapping; a click elsewhere
//!   starts again from the nearest; a click on nothing clears the
//!   selection);
//! - press on a selected entity and move: the trackball drag
//!   ([`SelectionDrag`]) writes the selected entities' `Transform`s;
//! - press elsewhere and move: the [`Marquee`], which on release selects
//!   the entities it touches (`Scene::select`, `Touching`).
//!
//! What a window would show is in resources, so headless apps can check
//! it: [`Hovered`], [`Selection`], [`TangentFrameGizmo`], [`Marquee`],
//! [`EditorGesture`]. Pixels are the viewport's physical pixels
//! ([`EditorView`]).

mod drag;
mod targets;
mod view;

use bevy_app::{App, Plugin, Update};
use bevy_ecs::hierarchy::ChildOf;
use bevy_ecs::prelude::*;
use bevy_math::{Affine3A, Mat4, Vec2, Vec3};
use bevy_picking::pointer::{
    PointerAction, PointerButton, PointerId, PointerInput, PointerLocation,
};
use bevy_transform::components::{GlobalTransform, Transform};
use raypick::select::SelectCycle;
use raypick::trackball::Trackball;
use raypick::Hit;

pub use drag::SelectionDrag;
pub use targets::EditorTargets;
pub use view::{update_view, EditorView, ViewInfo};

/// Marks the camera the editor looks through (the first active one).
#[derive(Component, Clone, Copy, Debug, Default)]
pub struct EditorCamera;

/// The editor's tunables.
#[derive(Resource, Clone, Copy, Debug)]
pub struct EditorSettings {
    /// How far (viewport pixels) the pointer may move between press and
    /// release for a click, and between clicks for the same cycle. 3.
    pub click_tolerance: f32,
    /// Length of the tangent-frame axes as a fraction of the hit's
    /// distance from the camera, so they look the same size at any zoom.
    /// 0.1.
    pub frame_scale: f32,
}

impl Default for EditorSettings {
    fn default() -> Self {
        Self {
            click_tolerance: 3.0,
            frame_scale: 0.1,
        }
    }
}

/// The entity under the mouse pointer and raypick's hit on it.
#[derive(Resource, Clone, Copy, Debug, Default)]
pub struct Hovered(pub Option<(Entity, Hit)>);

/// The selected entities and the click-cycling state.
#[derive(Resource, Clone, Debug)]
pub struct Selection {
    /// Selected entities: the one clicked, or a marquee's in instance order.
    pub entities: Vec<Entity>,
    /// The click-cycling state of the last clicks.
    pub cycle: SelectCycle,
}

impl Default for Selection {
    fn default() -> Self {
        Self {
            entities: Vec::new(),
            cycle: SelectCycle::new(EditorSettings::default().click_tolerance),
        }
    }
}

impl Selection {
    /// Whether `entity` is selected.
    pub fn contains(&self, entity: Entity) -> bool {
        self.entities.contains(&entity)
    }
}

/// The tangent frame at the hovered hit as three world segments from the
/// hit point, for gizmos.
#[derive(Resource, Clone, Copy, Debug, Default, PartialEq)]
pub struct TangentFrameGizmo(pub Option<FrameSegments>);

/// Three axes drawn from a point, world space.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct FrameSegments {
    /// The hit point.
    pub origin: Vec3,
    /// `origin + length · tangent`.
    pub tangent: Vec3,
    /// `origin + length · bitangent`.
    pub bitangent: Vec3,
    /// `origin + length · normal`.
    pub normal: Vec3,
}

impl FrameSegments {
    /// The segments of a hit's tangent frame, `length` long; `None` when
    /// the hit has no frame (a mesh without UVs or tangents).
    pub fn of(hit: &Hit, length: f32) -> Option<Self> {
        let frame = hit.frame?;
        let at = |axis: Vec3| hit.point + length * axis;
        Some(Self {
            origin: hit.point,
            tangent: at(frame.tangent),
            bitangent: at(frame.bitangent),
            normal: at(frame.normal),
        })
    }
}

/// The marquee being dragged: opposite corners in viewport pixels.
#[derive(Resource, Clone, Copy, Debug, Default, PartialEq)]
pub struct Marquee(pub Option<(Vec2, Vec2)>);

impl Marquee {
    /// Its four corners one unit along their pixel rays (for world-space
    /// gizmos in front of the camera), in outline order.
    pub fn outline(&self, view: &ViewInfo) -> Option<[Vec3; 4]> {
        let (a, b) = self.0?;
        let at = |p: Vec2| {
            let ray = view.ray(p);
            ray.origin + ray.direction
        };
        Some([
            at(a),
            at(Vec2::new(b.x, a.y)),
            at(b),
            at(Vec2::new(a.x, b.y)),
        ])
    }
}

/// The primary-button gesture in progress.
#[derive(Resource, Clone, Debug, Default)]
pub enum EditorGesture {
    /// No button held.
    #[default]
    Idle,
    /// Pressed at a pixel, not moved beyond the click tolerance yet.
    Pressed {
        /// Where, viewport pixels.
        at: Vec2,
        /// Whether a selected entity was under it (a move drags it).
        on_selection: bool,
    },
    /// Dragging the selection.
    Dragging {
        /// The drag.
        drag: Box<SelectionDrag>,
        /// The last pointer pixel.
        last: Vec2,
    },
    /// Dragging a marquee (its corners are in [`Marquee`]).
    Marquee,
}

/// Adds the editor's resources and, in `Update`, [`update_view`],
/// [`update_hover`] and [`handle_pointer_input`] in that order. Needs
/// [`RaypickPlugin`](crate::RaypickPlugin) and `PickingPlugin`.
#[derive(Clone, Copy, Debug, Default)]
pub struct EditorPlugin {
    /// The initial [`EditorSettings`].
    pub settings: EditorSettings,
}

impl Plugin for EditorPlugin {
    fn build(&self, app: &mut App) {
        app.insert_resource(self.settings)
            .insert_resource(Selection {
                entities: Vec::new(),
                cycle: SelectCycle::new(self.settings.click_tolerance),
            })
            .init_resource::<EditorView>()
            .init_resource::<Hovered>()
            .init_resource::<TangentFrameGizmo>()
            .init_resource::<Marquee>()
            .init_resource::<EditorGesture>()
            .add_systems(
                Update,
                (update_view, update_hover, handle_pointer_input).chain(),
            );
    }
}

/// Sets [`Hovered`] and [`TangentFrameGizmo`] from the mouse pointer's
/// location: the nearest hit through its pixel.
pub fn update_hover(
    view: Res<EditorView>,
    settings: Res<EditorSettings>,
    targets: EditorTargets,
    pointers: Query<(&PointerId, &PointerLocation)>,
    mut hovered: ResMut<Hovered>,
    mut frame: ResMut<TangentFrameGizmo>,
) {
    let position = pointers
        .iter()
        .find(|(id, _)| id.is_mouse())
        .and_then(|(_, l)| l.location())
        .map(|l| l.position);
    let hit = view
        .0
        .zip(position)
        .and_then(|(view, p)| targets.hit_at(&view, view.pixel(p)));
    hovered.0 = hit;
    frame.0 = hit.and_then(|(_, hit)| FrameSegments::of(&hit, settings.frame_scale * hit.t));
}

/// Runs the primary-button gestures of the mouse pointer (see the module
/// documentation) from this frame's `PointerInput` messages.
#[allow(clippy::too_many_arguments)]
pub fn handle_pointer_input(
    mut inputs: MessageReader<PointerInput>,
    view: Res<EditorView>,
    settings: Res<EditorSettings>,
    targets: EditorTargets,
    mut gesture: ResMut<EditorGesture>,
    mut selection: ResMut<Selection>,
    mut marquee: ResMut<Marquee>,
    globals: Query<&GlobalTransform>,
    mut transforms: Query<(&mut Transform, Option<&ChildOf>)>,
) {
    let Some(view) = view.0 else {
        inputs.clear();
        return;
    };
    for input in inputs.read().filter(|i| i.pointer_id.is_mouse()) {
        let p = view.pixel(input.location.position);
        match (&mut *gesture, &input.action) {
            (EditorGesture::Idle, PointerAction::Press(PointerButton::Primary)) => {
                let on_selection = targets
                    .hit_at(&view, p)
                    .is_some_and(|(e, _)| selection.contains(e));
                *gesture = EditorGesture::Pressed {
                    at: p,
                    on_selection,
                };
            }
            (&mut EditorGesture::Pressed { at, on_selection }, PointerAction::Move { .. }) => {
                if at.distance(p) <= settings.click_tolerance {
                    continue;
                }
                if on_selection {
                    let starts = selection
                        .entities
                        .iter()
                        .filter_map(|&e| Some((e, globals.get(e).ok()?.affine())))
                        .collect();
                    let trackball = Trackball::new(view.camera, view.height);
                    *gesture = match SelectionDrag::new(trackball, starts) {
                        Some(mut drag) => {
                            drag.update(at, p);
                            apply(&drag, &globals, &mut transforms);
                            EditorGesture::Dragging {
                                drag: Box::new(drag),
                                last: p,
                            }
                        }
                        None => EditorGesture::Idle,
                    };
                } else {
                    marquee.0 = Some((at, p));
                    *gesture = EditorGesture::Marquee;
                }
            }
            (EditorGesture::Dragging { drag, last }, PointerAction::Move { .. }) => {
                drag.update(*last, p);
                *last = p;
                apply(drag, &globals, &mut transforms);
            }
            (EditorGesture::Marquee, PointerAction::Move { .. }) => {
                if let Some((_, to)) = &mut marquee.0 {
                    *to = p;
                }
            }
            (EditorGesture::Pressed { .. }, PointerAction::Release(PointerButton::Primary)) => {
                let selection = &mut *selection;
                selection.entities = targets
                    .click(&mut selection.cycle, &view, p)
                    .map(|(e, _)| e)
                    .into_iter()
                    .collect();
                *gesture = EditorGesture::Idle;
            }
            (EditorGesture::Marquee, PointerAction::Release(PointerButton::Primary)) => {
                if let Some((from, _)) = marquee.0.take() {
                    selection.entities = targets.marquee(&view, from, p);
                    selection.cycle.reset();
                }
                *gesture = EditorGesture::Idle;
            }
            (EditorGesture::Dragging { .. }, PointerAction::Release(PointerButton::Primary))
            | (_, PointerAction::Cancel) => {
                marquee.0 = None;
                *gesture = EditorGesture::Idle;
            }
            _ => {}
        }
    }
}

/// Writes a drag's world transforms as the entities' `Transform`s
/// (relative to the parent's `GlobalTransform` for a child).
fn apply(
    drag: &SelectionDrag,
    globals: &Query<&GlobalTransform>,
    transforms: &mut Query<(&mut Transform, Option<&ChildOf>)>,
) {
    for (entity, world) in drag.transforms() {
        let Ok((mut transform, parent)) = transforms.get_mut(entity) else {
            continue;
        };
        let parent = parent.and_then(|c| globals.get(c.parent()).ok());
        let local: Affine3A = match parent {
            Some(p) => p.affine().inverse() * world,
            None => world,
        };
        *transform = Transform::from_matrix(Mat4::from(local));
    }
}
