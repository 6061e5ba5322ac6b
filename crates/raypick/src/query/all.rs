//! All hits along a ray, sorted: pick-through and select-cycling.

use std::ops::ControlFlow;

use super::{Ray, RayCastSettings};
use crate::hit::Hit;
use crate::isa::{self, Isa, PerIsa};
use crate::scene::Scene;

impl Scene {
    /// Every hit in range, sorted by (t, instance, triangle): pick-through
    /// and select-cycling.
    pub fn cast_ray_all(&self, ray: &Ray, settings: &RayCastSettings) -> Vec<Hit> {
        isa::dispatch(CastRayAll {
            scene: self,
            ray,
            settings,
        })
    }

    /// [`Scene::cast_ray_all`] in instruction set `I`.
    #[inline(always)]
    fn cast_ray_all_in<I: Isa>(&self, ray: &Ray, settings: &RayCastSettings) -> Vec<Hit> {
        let mut found = Vec::new();
        let _ = self.for_each_hit::<I>(
            ray,
            settings,
            #[inline(always)]
            |index, mh, _| {
                found.push((index, mh));
                ControlFlow::Continue(())
            },
        );
        found.sort_by(|(ia, a), (ib, b)| {
            a.hit
                .t
                .total_cmp(&b.hit.t)
                .then((ia, a.triangle).cmp(&(ib, b.triangle)))
        });
        // A triangle split across leaves (spatial-split presets) is found
        // once per leaf.
        found.dedup_by_key(|(i, mh)| (*i, mh.triangle));
        found
            .into_iter()
            .map(|(index, mh)| {
                let inst = self.hit_instance(index);
                self.record(inst, self.ray_hit(index, inst, &mh), mh.corners)
            })
            .collect()
    }
}

/// The all-hits query, compiled once per instruction set.
#[derive(Clone, Copy)]
pub(super) struct CastRayAll<'a> {
    pub(super) scene: &'a Scene,
    pub(super) ray: &'a Ray,
    pub(super) settings: &'a RayCastSettings<'a>,
}

impl PerIsa for CastRayAll<'_> {
    type Output = Vec<Hit>;
    #[inline(always)]
    fn run<I: Isa>(self) -> Vec<Hit> {
        self.scene.cast_ray_all_in::<I>(self.ray, self.settings)
    }
}
