//! Any hit: occlusion and visibility.

use std::ops::ControlFlow;

use super::{Ray, RayCastSettings};
use crate::isa::{self, Isa, PerIsa};
use crate::scene::Scene;

impl Scene {
    /// `true` when anything is hit in range (occlusion / visibility): stops
    /// at the first hit found.
    pub fn intersects(&self, ray: &Ray, settings: &RayCastSettings) -> bool {
        isa::dispatch(Intersects {
            scene: self,
            ray,
            settings,
        })
    }
}

/// The any-hit query, compiled once per instruction set.
#[derive(Clone, Copy)]
pub(super) struct Intersects<'a> {
    pub(super) scene: &'a Scene,
    pub(super) ray: &'a Ray,
    pub(super) settings: &'a RayCastSettings<'a>,
}

impl PerIsa for Intersects<'_> {
    type Output = bool;
    #[inline(always)]
    fn run<I: Isa>(self) -> bool {
        let stop = self.scene.for_each_hit::<I>(
            self.ray,
            self.settings,
            #[inline(always)]
            |_, _, _| ControlFlow::Break(()),
        );
        stop.is_break()
    }
}
