//! Rays, query settings, and the closest / any / all-hits queries.

use std::ops::ControlFlow;

use glam::{Vec3, Vec3A};

use crate::bvh::BoxRay;
use crate::hit::{Hit, RayHit};
use crate::model::{LocalRay, ModelHit};
use crate::scene::{Instance, InstanceId, Scene};
use crate::triangle::{RayLanes, ShearedLanes};

/// A world-space ray `origin + t·direction`. The direction need not be
/// unit: `t` is in units of it, in world and in model space alike.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Ray {
    /// Origin.
    pub origin: Vec3,
    /// Direction (non-zero, finite; not re-normalised anywhere).
    pub direction: Vec3,
}

impl Ray {
    /// A ray from `origin` along `direction`.
    pub fn new(origin: Vec3, direction: Vec3) -> Self {
        Self { origin, direction }
    }

    /// The point at parameter `t`.
    pub fn at(&self, t: f32) -> Vec3 {
        self.origin + self.direction * t
    }

    /// `true` for a finite origin and a finite, non-zero direction. Queries
    /// return no hit for any other ray.
    pub fn is_valid(&self) -> bool {
        self.origin.is_finite() && self.direction.is_finite() && self.direction != Vec3::ZERO
    }
}

/// Whether triangles seen from behind count.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash)]
pub enum Backfaces {
    /// Both sides hit (what an editor's pick wants).
    #[default]
    Include,
    /// Only the front of the world-space winding hits.
    Cull,
}

/// Which ray/triangle kernel a query uses.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash)]
pub enum Kernel {
    /// Möller–Trumbore: the fast baseline; leaks on rays aimed exactly at
    /// shared edges and vertices.
    MollerTrumbore,
    /// Woop–Benthin–Wald with the f64 fallback: never leaks between
    /// triangles sharing an edge. The default: a missed click on an edge is a
    /// visible bug, and it costs little more per pick (README figures).
    #[default]
    Watertight,
}

/// Settings of a query. `Default` gives `t ∈ [0, ∞]`, both faces, the
/// watertight kernel and every mask bit.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct RayCastSettings {
    /// Smallest accepted `t` (inclusive), in units of the ray direction.
    pub t_min: f32,
    /// Largest accepted `t` (inclusive).
    pub t_max: f32,
    /// Backface policy.
    pub backfaces: Backfaces,
    /// Triangle kernel.
    pub kernel: Kernel,
    /// Instances whose mask shares no bit with this are skipped.
    pub mask: u32,
}

impl Default for RayCastSettings {
    fn default() -> Self {
        Self {
            t_min: 0.0,
            t_max: f32::INFINITY,
            backfaces: Backfaces::default(),
            kernel: Kernel::default(),
            mask: u32::MAX,
        }
    }
}

impl RayCastSettings {
    /// With a smallest `t`.
    pub fn with_t_min(self, t_min: f32) -> Self {
        Self { t_min, ..self }
    }
    /// With a largest `t`.
    pub fn with_t_max(self, t_max: f32) -> Self {
        Self { t_max, ..self }
    }
    /// With a backface policy.
    pub fn with_backfaces(self, backfaces: Backfaces) -> Self {
        Self { backfaces, ..self }
    }
    /// With a kernel.
    pub fn with_kernel(self, kernel: Kernel) -> Self {
        Self { kernel, ..self }
    }
    /// With a mask.
    pub fn with_mask(self, mask: u32) -> Self {
        Self { mask, ..self }
    }
}

/// Accepts every instance.
fn all_instances(_: InstanceId) -> bool {
    true
}

impl Scene {
    /// The closest hit along the ray, or `None`. Equal `t` is broken by the
    /// smaller (instance, triangle).
    pub fn cast_ray(&self, ray: &Ray, settings: &RayCastSettings) -> Option<Hit> {
        self.cast_ray_filtered(ray, settings, all_instances)
    }

    /// [`Scene::cast_ray`] over the instances for which `filter` is true.
    pub fn cast_ray_filtered(
        &self,
        ray: &Ray,
        settings: &RayCastSettings,
        filter: impl Fn(InstanceId) -> bool,
    ) -> Option<Hit> {
        let (index, mh) = self.closest(ray, settings, &filter, true)?;
        Some(self.hit_record(index, mh))
    }

    /// The closest hit as [`Scene::cast_ray`] finds it, without building
    /// the surface record (world point, UV, tangent frame): what hovering
    /// and highlighting need, and the like-for-like comparison with
    /// Embree's `rtcIntersect1`. [`Scene::complete_hit`] turns it into the
    /// same [`Hit`] that `cast_ray` returns.
    pub fn cast_ray_bare(&self, ray: &Ray, settings: &RayCastSettings) -> Option<RayHit> {
        let (index, mh) = self.closest(ray, settings, &all_instances, false)?;
        Some(self.ray_hit(index, self.hit_instance(index), &mh))
    }

    /// The closest kernel hit and its instance index. Equal `t` is broken
    /// by the smaller (instance, triangle). With `for_record`, each hit that
    /// becomes the best starts loading what its full record will read
    /// (`Model::prefetch_record`).
    fn closest(
        &self,
        ray: &Ray,
        settings: &RayCastSettings,
        filter: &impl Fn(InstanceId) -> bool,
        for_record: bool,
    ) -> Option<(u32, ModelHit)> {
        let mut best: Option<(u32, ModelHit)> = None;
        let _ = self.for_each_hit(ray, settings, filter, |index, mh, t_max| {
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
        });
        best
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

    /// `true` when anything is hit in range (occlusion / visibility): stops
    /// at the first hit found.
    pub fn intersects(&self, ray: &Ray, settings: &RayCastSettings) -> bool {
        self.intersects_filtered(ray, settings, all_instances)
    }

    /// [`Scene::intersects`] over the instances for which `filter` is true.
    pub fn intersects_filtered(
        &self,
        ray: &Ray,
        settings: &RayCastSettings,
        filter: impl Fn(InstanceId) -> bool,
    ) -> bool {
        self.for_each_hit(ray, settings, &filter, |_, _, _| ControlFlow::Break(()))
            .is_break()
    }

    /// Every hit in range, sorted by (t, instance, triangle): pick-through
    /// and select-cycling.
    pub fn cast_ray_all(&self, ray: &Ray, settings: &RayCastSettings) -> Vec<Hit> {
        self.cast_ray_all_filtered(ray, settings, all_instances)
    }

    /// [`Scene::cast_ray_all`] over the instances for which `filter` is true.
    pub fn cast_ray_all_filtered(
        &self,
        ray: &Ray,
        settings: &RayCastSettings,
        filter: impl Fn(InstanceId) -> bool,
    ) -> Vec<Hit> {
        let mut found = Vec::new();
        let _ = self.for_each_hit(ray, settings, &filter, |index, mh, _| {
            found.push((index, mh));
            ControlFlow::Continue(())
        });
        found.sort_by(|(ia, a), (ib, b)| {
            a.hit
                .t
                .total_cmp(&b.hit.t)
                .then((ia, a.triangle).cmp(&(ib, b.triangle)))
        });
        // A triangle split across leaves (Slow presets) is found once per leaf.
        found.dedup_by_key(|(i, mh)| (*i, mh.triangle));
        found
            .into_iter()
            .map(|(i, mh)| self.hit_record(i, mh))
            .collect()
    }

    fn hit_record(&self, index: u32, mh: ModelHit) -> Hit {
        self.make_hit(index, self.hit_instance(index), mh)
    }

    /// The instance a query's hit came from (live: queries skip removed
    /// slots).
    fn hit_instance(&self, index: u32) -> &Instance {
        self.instances[index as usize]
            .as_ref()
            .expect("hit on a live instance")
    }

    /// The traversal core every query shares: top-level BVH nearest first,
    /// per instance the world bounding-sphere reject, the ray into model
    /// space, the model BVH and the kernel. `visit` sees each accepted hit
    /// (instance index, model hit) and may shrink `t_max` or break.
    fn for_each_hit(
        &self,
        ray: &Ray,
        settings: &RayCastSettings,
        filter: &impl Fn(InstanceId) -> bool,
        mut visit: impl FnMut(u32, ModelHit, &mut f32) -> ControlFlow<()>,
    ) -> ControlFlow<()> {
        let (t_min, mut t_max) = (settings.t_min, settings.t_max);
        if !ray.is_valid() || t_min.is_nan() || t_max.is_nan() || t_min > t_max {
            return ControlFlow::Continue(());
        }
        let top = self.top_level();
        let origin = Vec3A::from(ray.origin);
        let direction = Vec3A::from(ray.direction);
        let world_box_ray = BoxRay::new(origin, direction);
        top.wide.traverse(
            &world_box_ray,
            t_min,
            &mut t_max,
            |_| {},
            |first, count, t_max| {
                for &index in top.members(first, count) {
                    let Some(inst) = &self.instances[index as usize] else {
                        continue;
                    };
                    if inst.mask & settings.mask == 0 || !filter(InstanceId(index)) {
                        continue;
                    }
                    if !inst
                        .world_sphere
                        .intersects_ray(origin, direction, t_min, *t_max)
                    {
                        continue;
                    }
                    self.instance_hits(
                        inst,
                        origin,
                        direction,
                        settings,
                        t_min,
                        t_max,
                        |mh, t_max| visit(index, mh, t_max),
                    )?;
                }
                ControlFlow::Continue(())
            },
        )
    }

    /// One instance: the ray into model space as `L⁻¹·(o − T)` (subtract
    /// first, so large translations cancel before anything is rounded) and
    /// `L⁻¹·d` (never re-normalised, so `t` is shared), then the model BVH.
    #[allow(clippy::too_many_arguments)]
    #[inline(always)]
    fn instance_hits(
        &self,
        inst: &Instance,
        origin: Vec3A,
        direction: Vec3A,
        settings: &RayCastSettings,
        t_min: f32,
        t_max: &mut f32,
        mut visit: impl FnMut(ModelHit, &mut f32) -> ControlFlow<()>,
    ) -> ControlFlow<()> {
        let inverse = inst.local_from_world.matrix3;
        let local_origin = inverse * (origin - inst.world_from_local.translation);
        let local_direction = inverse * direction;
        let local = match settings.kernel {
            Kernel::MollerTrumbore => {
                LocalRay::MollerTrumbore(RayLanes::new(local_origin, local_direction))
            }
            Kernel::Watertight => {
                LocalRay::Watertight(ShearedLanes::new(local_origin, local_direction))
            }
        };
        let box_ray = BoxRay::new(local_origin, local_direction);
        let cull = settings.backfaces == Backfaces::Cull;
        let mirrored = inst.is_mirrored();
        let model = &self.models[inst.model.0 as usize];
        model.for_each_hit(&local, &box_ray, t_min, t_max, |mh, t_max| {
            if cull && mh.hit.front_face == mirrored {
                return ControlFlow::Continue(());
            }
            visit(mh, t_max)
        })
    }
}
