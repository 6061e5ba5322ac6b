//! The closest hit: the full [`Hit`], the bare [`RayHit`], and batches.

use std::ops::ControlFlow;

use glam::Vec3;

use super::{Ray, RayCastSettings};
use crate::hit::{Hit, RayHit};
use crate::isa::{self, Isa, PerIsa};
use crate::model::ModelHit;
use crate::scene::Scene;

impl Scene {
    /// The closest hit along the ray, or `None`. Equal `t` is broken by the
    /// smaller (instance, triangle). The bare query
    /// ([`Scene::cast_ray_bare`]) completed by [`Scene::complete_hit`]'s code.
    pub fn cast_ray(&self, ray: &Ray, settings: &RayCastSettings) -> Option<Hit> {
        isa::dispatch(Closest::<true> {
            scene: self,
            ray,
            settings,
        })
    }

    /// The closest hit as [`Scene::cast_ray`] finds it, without building
    /// the surface record (world point, UV, tangent frame): what hovering
    /// and highlighting need, and the like-for-like comparison with
    /// Embree's `rtcIntersect1`. [`Scene::complete_hit`] turns it into the
    /// same [`Hit`] that `cast_ray` returns.
    pub fn cast_ray_bare(&self, ray: &Ray, settings: &RayCastSettings) -> Option<RayHit> {
        isa::dispatch(Closest::<false> {
            scene: self,
            ray,
            settings,
        })
    }

    /// The closest hit of every ray, in order: a batch (marquee selection,
    /// hover over many points, rendering). With the `parallel` feature the
    /// rays are split across rayon's threads; the answers are the same.
    pub fn cast_rays(&self, rays: &[Ray], settings: &RayCastSettings) -> Vec<Option<Hit>> {
        #[cfg(feature = "parallel")]
        {
            use rayon::prelude::*;
            rays.par_iter()
                .map(|r| self.cast_ray(r, settings))
                .collect()
        }
        #[cfg(not(feature = "parallel"))]
        {
            rays.iter().map(|r| self.cast_ray(r, settings)).collect()
        }
    }

    /// The closest hit and its triangle's model-space corners (from the leaf
    /// packet, for the record). Equal `t` is broken by the smaller (instance,
    /// triangle). With `for_record`, each hit that becomes the best starts
    /// loading what its record will read (`Model::prefetch_record`).
    #[inline(always)]
    fn closest<I: Isa>(
        &self,
        ray: &Ray,
        settings: &RayCastSettings,
        for_record: bool,
    ) -> Option<(RayHit, [Vec3; 3])> {
        let mut best: Option<(u32, ModelHit)> = None;
        let _ = self.for_each_hit::<I>(
            ray,
            settings,
            #[inline(always)]
            |index, mh, t_max| {
                let better = match &best {
                    None => true,
                    Some((bi, b)) => {
                        mh.hit.t < b.hit.t
                            || (mh.hit.t == b.hit.t && (index, mh.triangle) < (*bi, b.triangle))
                    }
                };
                if better {
                    if for_record {
                        let model = self.hit_instance(index).model;
                        self.models[model.0 as usize].prefetch_record(mh.triangle);
                    }
                    best = Some((index, mh));
                    *t_max = mh.hit.t;
                }
                ControlFlow::Continue(())
            },
        );
        let (index, mh) = best?;
        Some((
            self.ray_hit(index, self.hit_instance(index), &mh),
            mh.corners,
        ))
    }
}

/// The closest-hit query, with (`RECORD`) or without the surface record,
/// compiled once per instruction set.
#[derive(Clone, Copy)]
pub(super) struct Closest<'a, const RECORD: bool> {
    pub(super) scene: &'a Scene,
    pub(super) ray: &'a Ray,
    pub(super) settings: &'a RayCastSettings<'a>,
}

impl PerIsa for Closest<'_, true> {
    type Output = Option<Hit>;
    #[inline(always)]
    fn run<I: Isa>(self) -> Option<Hit> {
        let scene = self.scene;
        let (ray_hit, corners) = scene.closest::<I>(self.ray, self.settings, true)?;
        let inst = scene.instance(ray_hit.instance)?;
        Some(scene.record(inst, ray_hit, corners))
    }
}

impl PerIsa for Closest<'_, false> {
    type Output = Option<RayHit>;
    #[inline(always)]
    fn run<I: Isa>(self) -> Option<RayHit> {
        let closest = self.scene.closest::<I>(self.ray, self.settings, false);
        closest.map(|(ray_hit, _)| ray_hit)
    }
}
