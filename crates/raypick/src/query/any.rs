//! Any hit: occlusion and visibility.

use std::ops::ControlFlow;

use super::{Ray, RayCastSettings};
use crate::scene::Scene;

impl Scene {
    /// `true` when anything is hit in range (occlusion / visibility): stops
    /// at the first hit found.
    pub fn intersects(&self, ray: &Ray, settings: &RayCastSettings) -> bool {
        self.for_each_hit(ray, settings, |_, _, _| ControlFlow::Break(()))
            .is_break()
    }
}
