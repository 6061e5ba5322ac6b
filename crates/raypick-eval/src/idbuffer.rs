//! The ID buffer against ray picking, pixel by pixel over whole frames
//! ([`agreement`]): every pixel where the buffer and the ray through the
//! pixel's centre disagree is explained, or counted as unexplained.
//!
//! A disagreement is explained when
//! - **an edge** of one of the two triangles passes within [`OFFSET_PX`]
//!   of the pixel's centre (screen distance computed in f64 by an
//!   independent projection, [`pixel_of`]), and the rays through the
//!   centre moved [`OFFSET_PX`] to either side across that edge answer
//!   differently: the centre lies on the boundary between two answers,
//!   within rounding distance of it; or
//! - **a depth tie**: both triangles cover the centre (the f64 oracle ray
//!   meets both) at depths within [`TIE_RELATIVE`] of each other, where two
//!   surfaces cross or coincide and f32 rounding decides.

use glam::{DVec2, DVec3, DVec4};
use raypick::idbuffer::{IdBuffer, IdBufferSettings};
use raypick::{Camera, InstanceId, Projection, RayCastSettings, Scene};

use crate::oracle::{mt64, world_corners};

/// How far to either side of an edge the proving rays are moved, and how
/// near the edge the centre must be, in pixels. The rays' own rounding
/// (f32 directions, the ray moved into model space in f32) is of the order
/// of 1e-4 px for the frames measured here.
pub const OFFSET_PX: f64 = 1e-3;

/// Depths within this relative difference are a tie that f32 rounding of
/// the ray decides ([`crate::oracle::TIE`]).
pub const TIE_RELATIVE: f64 = crate::oracle::TIE;

/// A pixel's answer: instance and triangle.
pub type Answer = Option<(InstanceId, u32)>;

/// Why a pixel's answers differ.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Cause {
    /// An edge passes `distance` pixels from the centre, and the rays
    /// [`OFFSET_PX`] either side of it answer differently (`sides`, the
    /// side the edge's normal points to first).
    Edge {
        /// Screen distance from the centre to the edge, pixels.
        distance: f64,
        /// The ray answers at the centre ∓ and ± the offset.
        sides: [Answer; 2],
    },
    /// Both triangles cover the centre, their depths `relative` apart.
    DepthTie {
        /// `|t_a − t_b| / max(t_a, t_b)` of the f64 ray.
        relative: f64,
    },
    /// Neither: a defect.
    Unexplained,
}

/// One pixel where the two answers differ.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Disagreement {
    /// Column.
    pub x: u32,
    /// Row.
    pub y: u32,
    /// What the ray through the centre hit.
    pub ray: Answer,
    /// What the ID buffer shows.
    pub buffer: Answer,
    /// Why.
    pub cause: Cause,
}

/// A frame compared pixel by pixel.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Agreement {
    /// Pixels compared.
    pub pixels: usize,
    /// Pixels where the ray hit something.
    pub ray_covered: usize,
    /// Pixels where the buffer shows something.
    pub buffer_covered: usize,
    /// Every pixel that differs.
    pub disagreements: Vec<Disagreement>,
}

impl Agreement {
    /// Disagreements explained by an edge.
    pub fn edges(&self) -> usize {
        self.count(|c| matches!(c, Cause::Edge { .. }))
    }

    /// Disagreements explained by a depth tie.
    pub fn depth_ties(&self) -> usize {
        self.count(|c| matches!(c, Cause::DepthTie { .. }))
    }

    /// Disagreements not explained.
    pub fn unexplained(&self) -> usize {
        self.count(|c| matches!(c, Cause::Unexplained))
    }

    /// The largest centre-to-edge distance of the edge disagreements, px.
    pub fn max_edge_distance(&self) -> f64 {
        self.disagreements
            .iter()
            .filter_map(|d| match d.cause {
                Cause::Edge { distance, .. } => Some(distance),
                _ => None,
            })
            .fold(0.0, f64::max)
    }

    /// The largest relative depth difference of the depth ties.
    pub fn max_tie(&self) -> f64 {
        self.disagreements
            .iter()
            .filter_map(|d| match d.cause {
                Cause::DepthTie { relative } => Some(relative),
                _ => None,
            })
            .fold(0.0, f64::max)
    }

    fn count(&self, f: impl Fn(&Cause) -> bool) -> usize {
        self.disagreements.iter().filter(|d| f(&d.cause)).count()
    }
}

/// The pixel position of world point `p` in the `width × height` image of
/// `camera`, in f64 throughout (an oracle apart from the rasteriser: the
/// fov and height formulas, or clip `x`, `y` over `w` for a matrix);
/// `None` behind the camera.
pub fn pixel_of(camera: &Camera, width: u32, height: u32, p: DVec3) -> Option<DVec2> {
    let (w, h) = (width as f64, height as f64);
    let v = camera.view_from_world().transform_point3(p);
    let ndc = match camera.projection() {
        Projection::Perspective { fov_y } => {
            if v.z >= 0.0 {
                return None;
            }
            let k = (fov_y as f64 * 0.5).tan();
            DVec2::new(v.x / (-v.z * k * w / h), v.y / (-v.z * k))
        }
        Projection::Orthographic { height } => {
            let half = height as f64 * 0.5;
            DVec2::new(v.x / (half * w / h), v.y / half)
        }
        Projection::Matrix(m) => {
            let c = m.as_dmat4() * DVec4::new(v.x, v.y, v.z, 1.0);
            if c.w <= 0.0 {
                return None;
            }
            DVec2::new(c.x / c.w, c.y / c.w)
        }
        _ => return None,
    };
    Some(DVec2::new((ndc.x + 1.0) * 0.5 * w, (1.0 - ndc.y) * 0.5 * h))
}

/// Distance from `p` to the segment `a b`, and the segment's unit normal.
fn segment_distance(p: DVec2, a: DVec2, b: DVec2) -> (f64, DVec2) {
    let e = b - a;
    let s = ((p - a).dot(e) / e.length_squared()).clamp(0.0, 1.0);
    (p.distance(a + e * s), e.perp().normalize_or_zero())
}

/// The screen distance (pixels, f64) from `centre` to the nearest edge of
/// the triangles of `answers` whose two ends are in front of the camera,
/// and that edge's unit normal on screen; `None` for no such edge.
pub fn nearest_edge(
    scene: &Scene,
    camera: &Camera,
    (w, h): (u32, u32),
    centre: DVec2,
    answers: &[Answer],
) -> Option<(f64, DVec2)> {
    answers
        .iter()
        .flatten()
        .flat_map(|&(id, tri)| {
            let corners = world_corners(scene, id, tri);
            let pixels = corners.map(|c| pixel_of(camera, w, h, c));
            (0..3).filter_map(move |k| {
                let (a, b) = (pixels[k]?, pixels[(k + 1) % 3]?);
                Some(segment_distance(centre, a, b))
            })
        })
        .min_by(|a, b| a.0.total_cmp(&b.0))
}

/// The ray pick through pixel position `(x, y)`.
fn ray_answer(
    scene: &Scene,
    camera: &Camera,
    (x, y): (f64, f64),
    (w, h): (u32, u32),
    settings: &RayCastSettings,
) -> Answer {
    let ray = camera.ray_through_pixel(x as f32, y as f32, w, h);
    scene
        .cast_ray_bare(&ray, settings)
        .map(|hit| (hit.instance, hit.triangle))
}

/// Why the answers of a ray pick and an ID buffer at pixel position
/// `centre` (a pixel's centre, or any sample) differ (see the module
/// documentation).
pub fn explain(
    scene: &Scene,
    camera: &Camera,
    size: (u32, u32),
    centre: DVec2,
    answers: [Answer; 2],
    settings: &RayCastSettings,
) -> Cause {
    let nearest = nearest_edge(scene, camera, size, centre, &answers);
    if let Some((distance, normal)) = nearest {
        if distance <= OFFSET_PX {
            let side = |s: f64| {
                let p = centre + normal * (s * OFFSET_PX);
                ray_answer(scene, camera, (p.x, p.y), size, settings)
            };
            let sides = [side(-1.0), side(1.0)];
            if sides[0] != sides[1] {
                return Cause::Edge { distance, sides };
            }
        }
    }
    if let [Some(a), Some(b)] = answers {
        let ray = camera.ray_through_pixel(centre.x as f32, centre.y as f32, size.0, size.1);
        let (o, d) = (ray.origin.as_dvec3(), ray.direction.as_dvec3());
        let t = |(id, tri): (InstanceId, u32)| mt64(o, d, world_corners(scene, id, tri));
        if let (Some(ta), Some(tb)) = (t(a), t(b)) {
            let relative = (ta.0 - tb.0).abs() / ta.0.abs().max(tb.0.abs());
            if relative <= TIE_RELATIVE {
                return Cause::DepthTie { relative };
            }
        }
    }
    Cause::Unexplained
}

/// Compares `buffer` (the `width × height` image of `camera`) with the ray
/// pick through every pixel centre of its scissor, under `settings` (which
/// should ask for what the buffer's settings did: faces, mask, filter).
pub fn compare(
    scene: &Scene,
    camera: &Camera,
    buffer: &IdBuffer,
    settings: &RayCastSettings,
) -> Agreement {
    let size = (buffer.width(), buffer.height());
    let r = buffer.scissor();
    let mut agreement = Agreement::default();
    for y in r.y0..r.y1 {
        for x in r.x0..r.x1 {
            let centre = (x as f64 + 0.5, y as f64 + 0.5);
            let ray = ray_answer(scene, camera, centre, size, settings);
            let ids = buffer.get(x, y).map(|p| (p.instance, p.triangle));
            agreement.pixels += 1;
            agreement.ray_covered += ray.is_some() as usize;
            agreement.buffer_covered += ids.is_some() as usize;
            if ray != ids {
                let at = DVec2::new(centre.0, centre.1);
                let cause = explain(scene, camera, size, at, [ray, ids], settings);
                agreement.disagreements.push(Disagreement {
                    x,
                    y,
                    ray,
                    buffer: ids,
                    cause,
                });
            }
        }
    }
    agreement
}

/// [`compare`] of the whole frame [`Scene::render_ids`] draws with
/// default settings, against default ray picks.
pub fn agreement(scene: &Scene, camera: &Camera, width: u32, height: u32) -> Agreement {
    let buffer = scene.render_ids(camera, width, height, &IdBufferSettings::default());
    compare(scene, camera, &buffer, &RayCastSettings::default())
}
