//! Brute-force oracles for the selection tests, in f64, written apart
//! from the library's code: every triangle of every instance, world
//! corners composed in f64, clipped at the near plane in view space, then
//! projected by the camera's own formulas; polygon predicates by
//! parametric segment intersection and upward crossing counts; `Visible`
//! as one ray per pixel centre; snapping over every vertex and edge with an
//! explicit occlusion ray.
#![allow(dead_code)]

use std::collections::BTreeSet;

use glam::{DVec2, DVec3, DVec4, Vec2, Vec3};
use raypick::{Camera, InstanceId, Projection, Ray, RayCastSettings, Scene};
use raypick_eval::meshes::{icosphere, soup};
use raypick_eval::rng::Rng;
use raypick::{Model, Mesh};

/// A camera's image of a scene.
pub struct Image<'a> {
    pub camera: &'a Camera,
    pub width: u32,
    pub height: u32,
    pub near: f64,
}

impl Image<'_> {
    /// View-space point of a world point.
    pub fn view(&self, p: DVec3) -> DVec3 {
        self.camera.view_from_world().transform_point3(p)
    }

    /// Pixel of a view-space point in front of the camera.
    pub fn pixel(&self, v: DVec3) -> DVec2 {
        let (w, h) = (self.width as f64, self.height as f64);
        let ndc = match self.camera.projection() {
            Projection::Perspective { fov_y } => {
                let k = (fov_y as f64 / 2.0).tan();
                DVec2::new(v.x / (-v.z * k * w / h), v.y / (-v.z * k))
            }
            Projection::Orthographic { height } => {
                let half = height as f64 / 2.0;
                DVec2::new(v.x / (half * w / h), v.y / half)
            }
            Projection::Matrix(m) => {
                let c = m.as_dmat4() * DVec4::new(v.x, v.y, v.z, 1.0);
                DVec2::new(c.x / c.w, c.y / c.w)
            }
            _ => unreachable!("the tests use these three"),
        };
        DVec2::new((ndc.x + 1.0) * w / 2.0, (1.0 - ndc.y) * h / 2.0)
    }

    /// The part of a view-space polygon with view depth `−z ≥ near`.
    pub fn clip(&self, poly: &[DVec3]) -> Vec<DVec3> {
        let inside = |p: DVec3| -p.z >= self.near;
        let mut out = Vec::new();
        for i in 0..poly.len() {
            let (a, b) = (poly[i], poly[(i + 1) % poly.len()]);
            if inside(a) {
                out.push(a);
            }
            if inside(a) != inside(b) {
                let s = (-self.near - a.z) / (b.z - a.z);
                out.push(a + (b - a) * s);
            }
        }
        out
    }

    /// A world triangle clipped and projected.
    pub fn projected(&self, tri: [DVec3; 3]) -> Vec<DVec2> {
        self.clip(&tri.map(|p| self.view(p)))
            .into_iter()
            .map(|v| self.pixel(v))
            .collect()
    }

    /// The pixel ray through `(x, y)` and the `t` of the near plane on it.
    pub fn ray(&self, x: f32, y: f32) -> (Ray, f32) {
        let ray = self.camera.ray_through_pixel(x, y, self.width, self.height);
        let forward = -self.camera.world_from_view().matrix3.z_axis;
        let along = forward.dot(ray.direction.as_dvec3());
        let start = forward.dot(ray.origin.as_dvec3() - self.camera.world_from_view().translation);
        (ray, ((self.near - start) / along) as f32)
    }
}

/// Every (instance, triangle, world corners) of the scene, in f64.
pub fn world_triangles(scene: &Scene) -> Vec<(InstanceId, u32, [DVec3; 3])> {
    let mut out = Vec::new();
    for (id, inst) in scene.instances() {
        let mesh = scene.model(inst.model).unwrap().mesh();
        let m = inst.world_from_local.matrix3.as_dmat3();
        let t = Vec3::from(inst.world_from_local.translation).as_dvec3();
        for (k, tri) in mesh.triangles().iter().enumerate() {
            let c = tri.map(|i| m * mesh.positions()[i as usize].as_dvec3() + t);
            out.push((id, k as u32, c));
        }
    }
    out
}

fn cross2(a: DVec2, b: DVec2) -> f64 {
    a.x * b.y - a.y * b.x
}

/// Closed segments meet: solve `a + s·(b−a) = c + u·(d−c)`; parallel
/// ones meet when collinear and overlapping.
pub fn seg_meet(a: DVec2, b: DVec2, c: DVec2, d: DVec2) -> bool {
    let (r, q) = (b - a, d - c);
    let within = |p: DVec2, a: DVec2, b: DVec2| {
        p.x >= a.x.min(b.x) && p.x <= a.x.max(b.x) && p.y >= a.y.min(b.y) && p.y <= a.y.max(b.y)
    };
    let den = cross2(r, q);
    if den == 0.0 {
        return match (r == DVec2::ZERO, q == DVec2::ZERO) {
            (true, true) => a == c,
            (true, false) => cross2(q, a - c) == 0.0 && within(a, c, d),
            (false, true) => cross2(r, c - a) == 0.0 && within(c, a, b),
            (false, false) => {
                cross2(r, c - a) == 0.0
                    && (within(c, a, b) || within(d, a, b) || within(a, c, d) || within(b, c, d))
            }
        };
    }
    let s = cross2(c - a, q) / den;
    let u = cross2(c - a, r) / den;
    (0.0..=1.0).contains(&s) && (0.0..=1.0).contains(&u)
}

/// Proper crossing: interior points of both.
fn seg_cross(a: DVec2, b: DVec2, c: DVec2, d: DVec2) -> bool {
    let (r, q) = (b - a, d - c);
    let den = cross2(r, q);
    if den == 0.0 {
        return false;
    }
    let s = cross2(c - a, q) / den;
    let u = cross2(c - a, r) / den;
    s > 0.0 && s < 1.0 && u > 0.0 && u < 1.0
}

fn ring(poly: &[DVec2]) -> impl Iterator<Item = (DVec2, DVec2)> + '_ {
    (0..poly.len()).map(move |i| (poly[i], poly[(i + 1) % poly.len()]))
}

/// Even-odd point in polygon by counting crossings of the upward ray,
/// boundary inside.
pub fn in_poly(p: DVec2, poly: &[DVec2]) -> bool {
    if ring(poly).any(|(a, b)| seg_meet(p, p, a, b)) {
        return true;
    }
    let mut n = 0;
    for (a, b) in ring(poly) {
        if (a.x > p.x) != (b.x > p.x) {
            let y = a.y + (p.x - a.x) * (b.y - a.y) / (b.x - a.x);
            if y < p.y {
                n += 1;
            }
        }
    }
    n % 2 == 1
}

/// Point in a convex polygon by barycentric signs over a fan (boundary
/// inside; a polygon of no area is its edges).
fn in_convex(p: DVec2, poly: &[DVec2], strict: bool) -> bool {
    let area: f64 = ring(poly).map(|(a, b)| cross2(a, b)).sum();
    if area == 0.0 {
        return !strict && ring(poly).any(|(a, b)| seg_meet(p, p, a, b));
    }
    ring(poly).all(|(a, b)| {
        let s = cross2(b - a, p - a) * area.signum();
        if strict {
            s > 0.0
        } else {
            s >= 0.0
        }
    })
}

pub fn overlap(p: &[DVec2], r: &[DVec2]) -> bool {
    !p.is_empty()
        && (p.iter().any(|&v| in_poly(v, r))
            || r.iter().any(|&v| in_convex(v, p, false))
            || ring(p).any(|(a, b)| ring(r).any(|(c, d)| seg_meet(a, b, c, d))))
}

pub fn inside(r: &[DVec2], p: &[DVec2]) -> bool {
    p.iter().all(|&v| in_poly(v, r))
        && !r.iter().any(|&v| in_convex(v, p, true))
        && !ring(p).any(|(a, b)| ring(r).any(|(c, d)| seg_cross(a, b, c, d)))
}

pub fn touching(scene: &Scene, image: &Image, region: &[DVec2]) -> BTreeSet<u32> {
    world_triangles(scene)
        .into_iter()
        .filter(|(_, _, tri)| overlap(&image.projected(*tri), region))
        .map(|(id, _, _)| id.0)
        .collect()
}

pub fn enclosed(scene: &Scene, image: &Image, region: &[DVec2]) -> BTreeSet<u32> {
    let mut seen = BTreeSet::new();
    let mut out_ = BTreeSet::new();
    for (id, _, tri) in world_triangles(scene) {
        let p = image.projected(tri);
        if p.is_empty() {
            continue;
        }
        seen.insert(id.0);
        if !inside(region, &p) {
            out_.insert(id.0);
        }
    }
    seen.difference(&out_).copied().collect()
}

/// One ray per pixel centre of the image inside the region.
pub fn visible(
    scene: &Scene,
    image: &Image,
    contains: impl Fn(DVec2) -> bool,
) -> BTreeSet<u32> {
    let mut out = BTreeSet::new();
    for y in 0..image.height {
        for x in 0..image.width {
            let c = DVec2::new(x as f64 + 0.5, y as f64 + 0.5);
            if !contains(c) {
                continue;
            }
            let (ray, t_min) = image.ray(c.x as f32, c.y as f32);
            let s = RayCastSettings::default().with_t_min(t_min);
            if let Some(h) = scene.cast_ray_bare(&ray, &s) {
                out.insert(h.instance.0);
            }
        }
    }
    out
}

/// A random scene: `n` instances of soups and icospheres under random
/// affine transforms within `spread` of the origin.
pub fn random_scene(rng: &mut Rng, n: usize, spread: f32) -> Scene {
    let mut scene = Scene::new();
    let meshes: Vec<Mesh> = vec![
        soup(rng, 12),
        icosphere(1, 0.8, Vec3::ZERO),
        soup(rng, 5),
    ];
    let models: Vec<_> = meshes.into_iter().map(|m| scene.add_model(Model::new(m))).collect();
    for _ in 0..n {
        let m = models[rng.below(models.len())];
        let t = rng.transform(spread);
        let t = glam::Affine3A::from_scale(Vec3::splat(0.6)) * t;
        scene.add_instance(m, t).unwrap();
    }
    scene
}

/// A camera looking at the origin from a random direction at `distance`,
/// perspective, orthographic or a hand-written OpenGL matrix.
pub fn random_camera(rng: &mut Rng, distance: f32, kind: usize) -> Camera {
    let eye = rng.unit_vec3() * distance;
    let target = rng.vec3(-0.5, 0.5);
    match kind % 3 {
        0 => Camera::look_at(eye, target, Vec3::Y, Projection::Perspective { fov_y: rng.range(0.5, 1.4) }),
        1 => Camera::look_at(eye, target, Vec3::Y, Projection::Orthographic { height: rng.range(3.0, 9.0) }),
        _ => {
            let view = crate::projections::look_at(eye, target, Vec3::Y);
            let proj = crate::projections::gl::perspective(0.9, 4.0 / 3.0, 0.1, 100.0);
            Camera::from_matrices(view, proj)
        }
    }
    .unwrap()
}

/// A random region: a rectangle, a concave lasso (a star), a zero-area
/// rectangle (a segment or a point), one off the image, or a large one.
pub fn random_region(rng: &mut Rng, width: u32, height: u32, kind: usize) -> Vec<Vec2> {
    let (w, h) = (width as f32, height as f32);
    let c = Vec2::new(rng.range(0.0, w), rng.range(0.0, h));
    match kind % 6 {
        5 => {
            let lo = Vec2::new(rng.range(-0.2, 0.4) * w, rng.range(-0.2, 0.4) * h);
            vec![lo, lo + Vec2::new(rng.range(0.4, 1.0) * w, rng.range(0.4, 1.0) * h)]
        }
        0 => {
            let d = Vec2::new(rng.range(-w, w), rng.range(-h, h)) * 0.4;
            vec![c, c + d]
        }
        1 => {
            let n = 5 + rng.below(4);
            let r = rng.range(0.1, 0.4) * w;
            (0..2 * n)
                .map(|i| {
                    let a = i as f32 * std::f32::consts::PI / n as f32 + 0.3;
                    let rr = if i % 2 == 0 { r } else { r * rng.range(0.2, 0.6) };
                    c + Vec2::new(a.cos(), a.sin()) * rr
                })
                .collect()
        }
        2 => vec![c, c + Vec2::new(0.0, rng.range(0.0, h * 0.5))],
        3 => vec![c, c],
        _ => {
            let off = Vec2::new(-w * 0.8, rng.range(-h, 2.0 * h));
            vec![off, off + Vec2::new(w * 0.5, h * 0.3)]
        }
    }
}
