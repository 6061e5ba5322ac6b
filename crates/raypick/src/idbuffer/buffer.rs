//! The buffer a pass draws into: ids, depths and barycentrics per pixel of
//! its scissor, and what a pixel reads back as.

use glam::{DVec3, Vec2};

use super::raster::Fragment;
use super::Rect;
use crate::hit::RayHit;
use crate::query::Ray;
use crate::scene::{InstanceId, Scene};

/// An empty pixel's id.
const EMPTY: u64 = u64::MAX;

/// The id of `triangle` of instance `index`: instance in the high 32 bits,
/// so ids order as (instance, triangle) do.
pub(crate) fn pixel_id(index: u32, triangle: u32) -> u64 {
    ((index as u64) << 32) | triangle as u64
}

/// What a pixel of an ID buffer holds: the instance and the triangle drawn
/// there, and with the barycentric buffer the point's barycentrics.
#[derive(Clone, Copy, Debug, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct PixelHit {
    /// The instance drawn.
    pub instance: InstanceId,
    /// Index into its model mesh's own triangle list.
    pub triangle: u32,
    /// `(u, v)`, the weights of `v1` and `v2` of the point drawn at the
    /// pixel's centre (`P = (1 − u − v)·v0 + u·v1 + v·v2`, as on
    /// [`RayHit`]), perspective-correct; `None` when the pass kept no
    /// barycentrics.
    pub barycentrics: Option<Vec2>,
}

impl PixelHit {
    /// The [`RayHit`] a ray pick along `ray` (the ray through the same
    /// pixel centre, [`Camera::ray_through_pixel`]) gives for this point:
    /// `t` of the point (its barycentric combination in f64, transformed
    /// once) along `ray`, the triangle's world geometric normal, and
    /// `front_face` as `dot(direction, normal) < 0`.
    /// [`Scene::complete_hit`] then builds the full record. `None` without
    /// barycentrics, or for an instance or triangle the scene no longer has.
    ///
    /// [`Camera::ray_through_pixel`]: crate::Camera::ray_through_pixel
    pub fn ray_hit(&self, scene: &Scene, ray: &Ray) -> Option<RayHit> {
        let uv = self.barycentrics?;
        let inst = scene.instance(self.instance)?;
        let mesh = scene.model(inst.model)?.mesh();
        if self.triangle as usize >= mesh.triangles().len() {
            return None;
        }
        let corners = mesh.triangle_positions(self.triangle as usize);
        let (u, v) = (uv.x as f64, uv.y as f64);
        let local = corners[0].as_dvec3() * (1.0 - u - v)
            + corners[1].as_dvec3() * u
            + corners[2].as_dvec3() * v;
        let m = inst.world_from_local;
        let world = m.matrix3.as_dmat3() * local + DVec3::from(glam::Vec3::from(m.translation));
        let d = ray.direction.as_dvec3();
        let t = (world - ray.origin.as_dvec3()).dot(d) / d.length_squared();
        let geometric_normal = scene.geometric_normal(self.instance, self.triangle)?;
        Some(RayHit {
            instance: self.instance,
            model: inst.model,
            triangle: self.triangle,
            t: t as f32,
            u: uv.x,
            v: uv.y,
            geometric_normal,
            front_face: ray.direction.dot(geometric_normal) < 0.0,
        })
    }
}

/// An ID buffer: for each pixel of its scissor, the instance and triangle
/// drawn there (8 bytes), the depth of the drawn point (8 bytes, f64) and
/// optionally its barycentrics (8 bytes). Pixels outside the scissor are
/// not stored and read as empty.
#[derive(Clone, Debug, PartialEq)]
pub struct IdBuffer {
    width: u32,
    height: u32,
    scissor: Rect,
    ids: Vec<u64>,
    depth: Vec<f64>,
    barycentrics: Option<Vec<[f32; 2]>>,
}

impl IdBuffer {
    /// An empty buffer for the scissor `scissor` (clamped to the image) of a
    /// `width × height` image.
    pub(crate) fn new(width: u32, height: u32, scissor: Rect, barycentrics: bool) -> Self {
        let scissor = scissor.intersect(&Rect::full(width, height));
        let n = scissor.width() as usize * scissor.height() as usize;
        Self {
            width,
            height,
            scissor,
            ids: vec![EMPTY; n],
            depth: vec![f64::INFINITY; n],
            barycentrics: barycentrics.then(|| vec![[0.0; 2]; n]),
        }
    }

    /// Image width in pixels.
    pub fn width(&self) -> u32 {
        self.width
    }

    /// Image height in pixels.
    pub fn height(&self) -> u32 {
        self.height
    }

    /// The pixels drawn (the image's pixels within the pass's scissor).
    pub fn scissor(&self) -> Rect {
        self.scissor
    }

    fn index(&self, x: u32, y: u32) -> Option<usize> {
        let s = &self.scissor;
        s.contains(x, y)
            .then(|| (y - s.y0) as usize * s.width() as usize + (x - s.x0) as usize)
    }

    /// What pixel `(x, y)` shows; `None` for the background or outside
    /// the scissor.
    pub fn get(&self, x: u32, y: u32) -> Option<PixelHit> {
        let i = self.index(x, y)?;
        let id = self.ids[i];
        (id != EMPTY).then(|| PixelHit {
            instance: InstanceId((id >> 32) as u32),
            triangle: id as u32,
            barycentrics: self.barycentrics.as_ref().map(|b| Vec2::from(b[i])),
        })
    }

    /// The instance pixel `(x, y)` shows.
    pub fn instance(&self, x: u32, y: u32) -> Option<InstanceId> {
        let id = self.ids[self.index(x, y)?];
        (id != EMPTY).then_some(InstanceId((id >> 32) as u32))
    }

    /// Every instance shown in `rect` (clamped to the scissor), ascending,
    /// each once: the instances visible there at pixel resolution.
    pub fn instances_in(&self, rect: Rect) -> Vec<InstanceId> {
        let r = rect.intersect(&self.scissor);
        let mut ids: Vec<u32> = (r.y0..r.y1)
            .flat_map(|y| (r.x0..r.x1).map(move |x| (x, y)))
            .filter_map(|(x, y)| self.instance(x, y).map(|i| i.0))
            .collect();
        ids.sort_unstable();
        ids.dedup();
        ids.into_iter().map(InstanceId).collect()
    }

    /// Every instance shown anywhere in the buffer, ascending, each once.
    pub fn instances(&self) -> Vec<InstanceId> {
        self.instances_in(self.scissor)
    }

    /// Pixels that show something.
    pub fn covered(&self) -> usize {
        self.ids.iter().filter(|&&id| id != EMPTY).count()
    }

    /// Bytes held by the buffer's pixels.
    pub fn bytes(&self) -> usize {
        use std::mem::size_of_val;
        size_of_val(self.ids.as_slice())
            + size_of_val(self.depth.as_slice())
            + self
                .barycentrics
                .as_ref()
                .map_or(0, |b| size_of_val(b.as_slice()))
    }

    /// The depth test at pixel `(x, y)` (inside the scissor): `fragment`
    /// of `id` replaces what is there when nearer, or as near with a
    /// smaller id.
    #[inline]
    pub(crate) fn offer(&mut self, x: u32, y: u32, id: u64, fragment: &Fragment) {
        let Some(i) = self.index(x, y) else { return };
        let d = self.depth[i];
        if fragment.depth < d || (fragment.depth == d && id < self.ids[i]) {
            self.depth[i] = fragment.depth;
            self.ids[i] = id;
            if let Some(b) = &mut self.barycentrics {
                b[i] = [fragment.weights[1] as f32, fragment.weights[2] as f32];
            }
        }
    }
}
