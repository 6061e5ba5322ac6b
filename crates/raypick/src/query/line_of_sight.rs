//! Line of sight between points: the any-hit query on the segment.

use glam::Vec3;

use super::{Ray, RayCastSettings};
use crate::scene::Scene;

impl Scene {
    /// `true` when nothing blocks the segment from `from` to `to`: the
    /// any-hit query ([`Scene::intersects`]) on the ray from `from` along
    /// `to − from` (so `t = 1` at `to`), with `t ∈ [settings.t_min,
    /// min(settings.t_max, 1)]`. Mask, filter, kernel and backface policy
    /// are the settings'.
    ///
    /// Both ends are included as given: a point lying on a surface is
    /// blocked by it. For points on surfaces (an eye on a head, a target on
    /// the floor), leave a margin in units of the segment,
    /// `settings.with_t_min(1e-4).with_t_max(1.0 - 1e-4)`.
    ///
    /// `from == to` sees itself (`true`); a non-finite point sees nothing
    /// (`false`).
    pub fn line_of_sight(&self, from: Vec3, to: Vec3, settings: &RayCastSettings) -> bool {
        if !(from.is_finite() && to.is_finite()) {
            return false;
        }
        let direction = to - from;
        if direction == Vec3::ZERO {
            return true;
        }
        let segment = settings.with_t_max(settings.t_max.min(1.0));
        !self.intersects(&Ray::new(from, direction), &segment)
    }

    /// [`Scene::line_of_sight`] for every pair `(from, to)`, in order (a
    /// guard watching many points, every agent against the player). With the
    /// `parallel` feature the pairs are split across rayon's threads; the
    /// answers are the same.
    pub fn lines_of_sight(&self, pairs: &[(Vec3, Vec3)], settings: &RayCastSettings) -> Vec<bool> {
        #[cfg(feature = "parallel")]
        {
            use rayon::prelude::*;
            pairs
                .par_iter()
                .map(|&(a, b)| self.line_of_sight(a, b, settings))
                .collect()
        }
        #[cfg(not(feature = "parallel"))]
        {
            pairs
                .iter()
                .map(|&(a, b)| self.line_of_sight(a, b, settings))
                .collect()
        }
    }
}
