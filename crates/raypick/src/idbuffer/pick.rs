//! The 1×1 pass of one pick: the triangles that can cover the sample,
//! found through the BVHs along its ray, drawn with the same setup and
//! depth test as the frame pass.

use std::ops::ControlFlow;

use glam::{DVec2, DVec3, Vec2, Vec3A};

use super::buffer::{pixel_id, PixelHit};
use super::raster::{box_holds, screen_box, Fragment, Setup};
use super::screen::Screen;
use super::IdBufferSettings;
use crate::bvh::BoxRay;
use crate::camera::Camera;
use crate::query::Backfaces;
use crate::scene::{InstanceId, Scene};

/// How far beyond the best point found so far (relative to its `t`) the
/// search still opens BVH nodes: the depth test runs in f64 on the exact
/// line, the node tests in f32 on the rounded ray, which may disagree by a
/// few ulps; 2⁻¹⁰ is far above that and still prunes everything behind.
const PRUNE_SLACK: f64 = 1.0 / 1024.0;

impl Scene {
    /// What the `width × height` image of `camera` shows at pixel position
    /// `(x, y)` (a pixel's centre is `(i + 0.5, j + 0.5)`): the ID buffer's
    /// answer at that sample from a 1×1 pass. Only triangles whose screen
    /// bounds hold the sample are drawn: the sample's ray walks the
    /// top-level BVH and each instance's model BVH nearest first (with the
    /// bounding-sphere reject), a triangle of each leaf entered is set up
    /// and drawn only when its screen box holds the sample, and a drawn
    /// point prunes the walk beyond it. The answer is the pixel
    /// [`Scene::render_ids`] draws there (same setup, rules and depth
    /// test; the walk is on the f32 ray, so it can differ only where a
    /// leaf's box passes within rounding of the line); `None` for the
    /// background and for an image without pixels. Any finite position is
    /// sampled, inside the image or not.
    pub fn pick_id(
        &self,
        camera: &Camera,
        x: f32,
        y: f32,
        width: u32,
        height: u32,
        settings: &IdBufferSettings,
    ) -> Option<PixelHit> {
        if width == 0 || height == 0 {
            return None;
        }
        let screen = Screen::new(camera, width, height)?;
        let sample = DVec2::new(x as f64, y as f64);
        let ray = screen.world_ray(sample.x, sample.y)?;
        let near = settings.near_plane();
        let cull = settings.scope.backfaces == Backfaces::Cull;
        let (origin, direction) = (Vec3A::from(ray.origin), Vec3A::from(ray.direction));
        let top = self.top_level();
        let mut best: Option<(u64, Fragment)> = None;
        let mut t_max = f32::INFINITY;
        let _ = top.wide.traverse(
            &BoxRay::new(origin, direction),
            0.0,
            &mut t_max,
            |_| {},
            |first, count, t_max| {
                for &index in top.members(first, count) {
                    let Some(inst) =
                        self.culled(index, origin, direction, &settings.scope, 0.0, *t_max)
                    else {
                        continue;
                    };
                    let rows = screen.rows_for(inst);
                    let (local_origin, local_direction) = inst.local_ray(origin, direction);
                    let local_ray = BoxRay::new(local_origin, local_direction);
                    let model = &self.models[inst.model.0 as usize];
                    let mesh = model.mesh();
                    let world_from_local = inst.world_from_local;
                    model.for_each_leaf_triangle(&local_ray, 0.0, t_max, |triangle, t_max| {
                        let tri = mesh.triangles()[triangle as usize];
                        let positions = tri.map(|i| mesh.positions()[i as usize]);
                        let corners = positions.map(|p| rows.local_corner(p));
                        let holds = screen_box(corners.each_ref(), near)
                            .is_some_and(|(lo, hi)| box_holds(lo, hi, sample));
                        if !holds {
                            return;
                        }
                        let Some(f) = Setup::new(corners.each_ref(), screen.front_sign(), cull)
                            .and_then(|s| s.sample(sample.x, sample.y, near))
                        else {
                            return;
                        };
                        let id = pixel_id(index, triangle);
                        let better = best.is_none_or(|(bid, b)| {
                            f.depth < b.depth || (f.depth == b.depth && id < bid)
                        });
                        if better {
                            best = Some((id, f));
                            // The point's t along the ray bounds the rest.
                            let local = positions
                                .iter()
                                .zip(f.weights)
                                .fold(DVec3::ZERO, |a, (p, w)| a + p.as_dvec3() * w);
                            let world = world_from_local.matrix3.as_dmat3() * local
                                + DVec3::from(glam::Vec3::from(world_from_local.translation));
                            let t = (world - ray.origin.as_dvec3())
                                .dot(ray.direction.as_dvec3())
                                .max(0.0);
                            *t_max = (t * (1.0 + PRUNE_SLACK)) as f32;
                        }
                    });
                }
                ControlFlow::Continue(())
            },
        );
        let (id, f) = best?;
        Some(PixelHit {
            instance: InstanceId((id >> 32) as u32),
            triangle: id as u32,
            barycentrics: settings
                .barycentrics
                .then(|| Vec2::new(f.weights[1] as f32, f.weights[2] as f32)),
        })
    }
}
