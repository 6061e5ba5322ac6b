//! The traversal core every query shares: the top-level BVH nearest first,
//! per instance the world bounding-sphere reject, the ray into model space,
//! the model BVH and the kernel.

use std::ops::ControlFlow;

use glam::Vec3A;

use super::{Backfaces, InstanceScope, Kernel, Ray, RayCastSettings};
use crate::bvh::BoxRay;
use crate::isa::{Isa, PerIsa};
use crate::kernel::{RayLanes, ShearedLanes};
use crate::model::{LocalRay, ModelHit};
use crate::scene::{Instance, InstanceId, Scene};

impl Scene {
    /// The instance a query's hit came from (live: queries skip removed
    /// slots).
    pub(super) fn hit_instance(&self, index: u32) -> &Instance {
        self.instances[index as usize]
            .as_ref()
            .expect("hit on a live instance")
    }

    /// The traversal core every query shares: top-level BVH nearest first,
    /// per instance the world bounding-sphere reject, the ray into model
    /// space, the model BVH and the kernel. `visit` sees each accepted hit
    /// (instance index, model hit) and may shrink `t_max` or break. In
    /// instruction set `I`: inlined into the query's own instance, as is
    /// everything it calls on the way (closures included), except each
    /// instance the cull keeps and each model leaf, calls of their own
    /// ([`Isa::call`]).
    #[inline(always)]
    pub(super) fn for_each_hit<I: Isa>(
        &self,
        ray: &Ray,
        settings: &RayCastSettings,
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
        top.wide.traverse_in::<I>(
            &world_box_ray,
            t_min,
            &mut t_max,
            #[inline(always)]
            |_| {},
            #[inline(always)]
            |first, count, t_max| {
                for &index in top.members(first, count) {
                    let Some(inst) =
                        self.culled(index, origin, direction, &settings.scope, t_min, *t_max)
                    else {
                        continue;
                    };
                    I::call(InstanceWalk {
                        scene: self,
                        index,
                        inst,
                        origin,
                        direction,
                        settings,
                        t_min,
                        t_max,
                        visit: &mut visit,
                    })?;
                }
                ControlFlow::Continue(())
            },
        )
    }

    /// The instance at `index` if it is live, `scope` takes it and the ray
    /// can meet its world sphere within `[t_min, t_max]`: the per-instance
    /// cull of every walk of the top level, inlined into it so that a
    /// rejected instance costs no call.
    #[inline(always)]
    pub(crate) fn culled(
        &self,
        index: u32,
        origin: Vec3A,
        direction: Vec3A,
        scope: &InstanceScope,
        t_min: f32,
        t_max: f32,
    ) -> Option<&Instance> {
        let inst = self.instances[index as usize].as_ref()?;
        (scope.accepts(InstanceId(index), inst.mask)
            && inst
                .world_sphere
                .intersects_ray(origin, direction, t_min, t_max))
        .then_some(inst)
    }

    /// One instance: the ray into model space ([`Instance::local_ray`]),
    /// then the model BVH.
    #[allow(clippy::too_many_arguments)]
    #[inline(always)]
    fn instance_hits<I: Isa>(
        &self,
        inst: &Instance,
        origin: Vec3A,
        direction: Vec3A,
        settings: &RayCastSettings,
        t_min: f32,
        t_max: &mut f32,
        mut visit: impl FnMut(ModelHit, &mut f32) -> ControlFlow<()>,
    ) -> ControlFlow<()> {
        let (local_origin, local_direction) = inst.local_ray(origin, direction);
        let local = match settings.kernel {
            Kernel::MollerTrumbore => {
                LocalRay::MollerTrumbore(RayLanes::new(local_origin, local_direction))
            }
            Kernel::Watertight => {
                LocalRay::Watertight(ShearedLanes::new(local_origin, local_direction))
            }
        };
        let box_ray = BoxRay::new(local_origin, local_direction);
        let cull = settings.scope.backfaces == Backfaces::Cull;
        let mirrored = inst.is_mirrored();
        let model = &self.models[inst.model.0 as usize];
        model.for_each_hit::<I>(
            &local,
            &box_ray,
            t_min,
            t_max,
            #[inline(always)]
            |mh, t_max| {
                if cull && mh.hit.front_face == mirrored {
                    return ControlFlow::Continue(());
                }
                visit(mh, t_max)
            },
        )
    }
}

/// [`Scene::instance_hits`]'s arguments for one instance the cull kept: a
/// call of its own ([`Isa::call`]), so that the instance's model walk does
/// not share its registers with the top level's walk.
struct InstanceWalk<'a, V> {
    scene: &'a Scene,
    index: u32,
    inst: &'a Instance,
    origin: Vec3A,
    direction: Vec3A,
    settings: &'a RayCastSettings<'a>,
    t_min: f32,
    t_max: &'a mut f32,
    visit: &'a mut V,
}

impl<V: FnMut(u32, ModelHit, &mut f32) -> ControlFlow<()>> PerIsa for InstanceWalk<'_, V> {
    type Output = ControlFlow<()>;
    #[inline(always)]
    fn run<I: Isa>(self) -> ControlFlow<()> {
        let w = self;
        let index = w.index;
        let visit = w.visit;
        w.scene.instance_hits::<I>(
            w.inst,
            w.origin,
            w.direction,
            w.settings,
            w.t_min,
            w.t_max,
            #[inline(always)]
            |mh, t_max| visit(index, mh, t_max),
        )
    }
}
