//! Click-cycling: repeated clicks at one spot step through the distinct
//! instances under it, nearest first, as editors do for overlapping
//! objects.

use glam::Vec2;

use crate::camera::Camera;
use crate::hit::Hit;
use crate::query::{Ray, RayCastSettings};
use crate::scene::{InstanceId, Scene};

/// Every distinct instance along `ray`, each with its nearest hit, in
/// cycling order: by that hit's `t`, equal `t` by instance id (then
/// triangle), from [`Scene::cast_ray_all`].
pub fn distinct_hits(scene: &Scene, ray: &Ray, settings: &RayCastSettings) -> Vec<Hit> {
    let mut hits = scene.cast_ray_all(ray, settings);
    // Sorted by (t, instance, triangle): the first of each instance is its
    // nearest, and a stable sort by nothing else keeps that order.
    let mut seen = std::collections::HashSet::new();
    hits.retain(|h| seen.insert(h.ray_hit.instance));
    hits
}

/// The state of click-cycling. Each [`SelectCycle::click`] at the same
/// spot (within `tolerance` pixels of the click that started the cycle),
/// with the same camera and image size and no scene edit since
/// ([`Scene::generation`]), returns the next distinct instance under it,
/// nearest first, wrapping around; any other click starts again from the
/// nearest. Settings are the caller's: after changing them, call
/// [`SelectCycle::reset`].
#[derive(Clone, Debug)]
pub struct SelectCycle {
    tolerance: f32,
    state: Option<CycleState>,
}

#[derive(Clone, Debug)]
struct CycleState {
    anchor: Vec2,
    camera: Camera,
    size: (u32, u32),
    generation: u64,
    hits: Vec<Hit>,
    next: usize,
}

impl Default for SelectCycle {
    /// A tolerance of 3 pixels (a hand's jitter between clicks).
    fn default() -> Self {
        Self::new(3.0)
    }
}

impl SelectCycle {
    /// Cycling with clicks counted as the same spot within `tolerance`
    /// pixels (Euclidean; negative or NaN counts as 0).
    pub fn new(tolerance: f32) -> Self {
        Self {
            tolerance: if tolerance > 0.0 { tolerance } else { 0.0 },
            state: None,
        }
    }

    /// The tolerance in pixels.
    pub fn tolerance(&self) -> f32 {
        self.tolerance
    }

    /// Forgets the cycle: the next click starts from the nearest.
    pub fn reset(&mut self) {
        self.state = None;
    }

    /// A click at pixel position `(x, y)` of the `width × height` image of
    /// `camera` (pixel centres at `+0.5`, `y` down): the next instance in
    /// the cycle under it, with its nearest hit; `None` when nothing is
    /// under it.
    #[allow(clippy::too_many_arguments)]
    pub fn click(
        &mut self,
        scene: &Scene,
        camera: &Camera,
        x: f32,
        y: f32,
        width: u32,
        height: u32,
        settings: &RayCastSettings,
    ) -> Option<Hit> {
        let at = Vec2::new(x, y);
        let same = self.state.as_ref().is_some_and(|s| {
            s.generation == scene.generation()
                && s.camera == *camera
                && s.size == (width, height)
                && s.anchor.distance(at) <= self.tolerance
        });
        if !same {
            let ray = camera.ray_through_pixel(x, y, width, height);
            self.state = Some(CycleState {
                anchor: at,
                camera: *camera,
                size: (width, height),
                generation: scene.generation(),
                hits: distinct_hits(scene, &ray, settings),
                next: 0,
            });
        }
        let state = self.state.as_mut()?;
        if state.hits.is_empty() {
            return None;
        }
        let hit = state.hits[state.next % state.hits.len()];
        state.next = (state.next + 1) % state.hits.len();
        Some(hit)
    }

    /// The instances of the current cycle in order (empty before a click).
    pub fn order(&self) -> Vec<InstanceId> {
        self.state
            .as_ref()
            .map(|s| s.hits.iter().map(|h| h.ray_hit.instance).collect())
            .unwrap_or_default()
    }
}
