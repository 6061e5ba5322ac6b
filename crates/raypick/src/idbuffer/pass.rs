//! The frame pass: every accepted instance whose box can reach the scissor,
//! every triangle, drawn with the depth test.

use super::buffer::{pixel_id, IdBuffer};
use glam::{DVec2, Vec3};

use super::raster::{sample_bounds, samples_in, Corners, Setup};
use super::screen::{Corner, Rows, Screen};
use super::{IdBufferSettings, Rect};
use crate::bounds::Aabb;
use crate::camera::Camera;
use crate::query::Backfaces;
use crate::scene::Scene;

/// Draws the triangle with `corners` (id `id`) into `buffer` at every
/// sample of `scissor` it covers.
#[inline]
pub(super) fn draw(
    buffer: &mut IdBuffer,
    corners: Corners,
    id: u64,
    screen: &Screen,
    cull: bool,
    near: f64,
    scissor: Rect,
) {
    let Some(r) = sample_bounds(corners, near, scissor) else {
        return;
    };
    let Some(setup) = Setup::new(corners, screen.front_sign(), cull) else {
        return;
    };
    for y in r.y0..r.y1 {
        let sy = y as f64 + 0.5;
        for x in r.x0..r.x1 {
            if let Some(f) = setup.sample(x as f64 + 0.5, sy, near) {
                buffer.offer(x, y, id, &f);
            }
        }
    }
}

/// Whether anything inside `aabb` (model space, under `rows`) can cover a
/// sample of `scissor` in front of the near plane: its eight corners
/// bound the image of everything inside it when they are all in front of
/// the eye.
fn box_may_cover(rows: &Rows, aabb: Aabb, near: f64, scissor: Rect) -> bool {
    if !aabb.is_valid() {
        return false;
    }
    let corners: [Corner; 8] = std::array::from_fn(|k| {
        let pick = |bit: usize, lo: f32, hi: f32| if k & bit == 0 { lo } else { hi };
        rows.local_corner(Vec3::new(
            pick(1, aabb.min.x, aabb.max.x),
            pick(2, aabb.min.y, aabb.max.y),
            pick(4, aabb.min.z, aabb.max.z),
        ))
    });
    if corners.iter().all(|c| c.forward < near) {
        return false;
    }
    if !corners.iter().all(|c| c.h.z > 0.0) {
        return true;
    }
    let lo = corners.iter().fold(DVec2::INFINITY, |a, c| a.min(c.pixel));
    let hi = corners
        .iter()
        .fold(DVec2::NEG_INFINITY, |a, c| a.max(c.pixel));
    samples_in(lo, hi, scissor).is_some()
}

impl Scene {
    /// Draws the whole `width × height` image of `camera` into an ID
    /// buffer: [`Scene::render_ids_in`] over every pixel.
    pub fn render_ids(
        &self,
        camera: &Camera,
        width: u32,
        height: u32,
        settings: &IdBufferSettings,
    ) -> IdBuffer {
        self.render_ids_in(camera, width, height, Rect::full(width, height), settings)
    }

    /// Draws the pixels of `scissor` (clamped to the image) of the `width ×
    /// height` image of `camera`: every instance `settings` accepts whose
    /// box can reach the scissor, every triangle of it, with the depth test
    /// (see the [module documentation](super) for the rules). The cost is
    /// the triangles of the instances that reach it plus the pixels they
    /// cover; the BVHs are not used (a triangle is either drawn or skipped
    /// by its screen box).
    pub fn render_ids_in(
        &self,
        camera: &Camera,
        width: u32,
        height: u32,
        scissor: Rect,
        settings: &IdBufferSettings,
    ) -> IdBuffer {
        let mut buffer = IdBuffer::new(width, height, scissor, settings.barycentrics);
        let scissor = buffer.scissor();
        let Some(screen) = Screen::new(camera, width, height) else {
            return buffer;
        };
        if scissor.is_empty() {
            return buffer;
        }
        let near = settings.near_plane();
        let cull = settings.scope.backfaces == Backfaces::Cull;
        let mut corners: Vec<Corner> = Vec::new();
        for (id, inst) in self.instances() {
            if !settings.scope.accepts(id, inst.mask) {
                continue;
            }
            let model = &self.models[inst.model.0 as usize];
            let rows = screen.rows_for(inst);
            if !box_may_cover(&rows, model.aabb(), near, scissor) {
                continue;
            }
            let mesh = model.mesh();
            corners.clear();
            corners.extend(mesh.positions().iter().map(|&p| rows.local_corner(p)));
            for (t, tri) in mesh.triangles().iter().enumerate() {
                let c = tri.map(|i| &corners[i as usize]);
                let pid = pixel_id(id.0, t as u32);
                draw(&mut buffer, c, pid, &screen, cull, near, scissor);
            }
        }
        buffer
    }
}
