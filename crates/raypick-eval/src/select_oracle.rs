//! Brute-force oracles of selection and snapping, in f64, written apart
//! from the library's code (the tests compare with them, the benches
//! measure against them): every triangle of every instance, world corners
//! composed in f64, clipped at the near plane in view space, then projected
//! by the camera's own formulas; polygon predicates by parametric segment
//! intersection and upward crossing counts; `Visible` as one ray per pixel
//! centre; snapping over every vertex and edge with an explicit occlusion
//! ray. Random scenes and regions for the property tests.

use std::collections::BTreeSet;

use glam::{DVec2, DVec3, DVec4, Vec2, Vec3};
use raypick::select::{Feature, Snap, SnapPrimitive};
use raypick::{Camera, InstanceId, Projection, Ray, RayCastSettings, Scene};
use raypick::{Mesh, Model};

use crate::meshes::{icosphere, soup};
use crate::rng::Rng;

/// A camera's image of a scene.
pub struct Image<'a> {
    /// The camera.
    pub camera: &'a Camera,
    /// Image width, pixels.
    pub width: u32,
    /// Image height, pixels.
    pub height: u32,
    /// View depth of the near plane.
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

/// Calls `f` with every (instance, triangle, world corners) of the scene,
/// corners in f64.
pub fn for_each_world_triangle(scene: &Scene, mut f: impl FnMut(InstanceId, u32, [DVec3; 3])) {
    for (id, inst) in scene.instances() {
        let Some(model) = scene.model(inst.model) else {
            continue;
        };
        let mesh = model.mesh();
        let m = inst.world_from_local.matrix3.as_dmat3();
        let t = Vec3::from(inst.world_from_local.translation).as_dvec3();
        for (k, tri) in mesh.triangles().iter().enumerate() {
            f(
                id,
                k as u32,
                tri.map(|i| m * mesh.positions()[i as usize].as_dvec3() + t),
            );
        }
    }
}

fn cross2(a: DVec2, b: DVec2) -> f64 {
    a.x * b.y - a.y * b.x
}

/// Whether the closed segments `ab` and `cd` meet: solve `a + s·(b−a) = c + u·(d−c)`; parallel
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

/// Whether the convex polygon `p` meets the polygon `r` (closed sets).
pub fn overlap(p: &[DVec2], r: &[DVec2]) -> bool {
    !p.is_empty()
        && (p.iter().any(|&v| in_poly(v, r))
            || r.iter().any(|&v| in_convex(v, p, false))
            || ring(p).any(|(a, b)| ring(r).any(|(c, d)| seg_meet(a, b, c, d))))
}

/// Whether the convex polygon `p` lies inside the polygon `r`.
pub fn inside(r: &[DVec2], p: &[DVec2]) -> bool {
    p.iter().all(|&v| in_poly(v, r))
        && !r.iter().any(|&v| in_convex(v, p, true))
        && !ring(p).any(|(a, b)| ring(r).any(|(c, d)| seg_cross(a, b, c, d)))
}

/// `Touching`: the instances with a triangle whose clipped projection
/// meets the region polygon.
pub fn touching(scene: &Scene, image: &Image, region: &[DVec2]) -> BTreeSet<u32> {
    let mut out = BTreeSet::new();
    for_each_world_triangle(scene, |id, _, tri| {
        if overlap(&image.projected(tri), region) {
            out.insert(id.0);
        }
    });
    out
}

/// `Enclosed`: the instances with some triangle in front of the near plane
/// and every such triangle's clipped projection inside the region.
pub fn enclosed(scene: &Scene, image: &Image, region: &[DVec2]) -> BTreeSet<u32> {
    let (seen, escaped) = enclosed_parts(scene, image, region);
    seen.difference(&escaped).copied().collect()
}

/// [`enclosed`]'s two sets: the instances with some triangle in front of
/// the near plane, and those with such a triangle whose clipped projection
/// leaves the region.
pub fn enclosed_parts(
    scene: &Scene,
    image: &Image,
    region: &[DVec2],
) -> (BTreeSet<u32>, BTreeSet<u32>) {
    let mut seen = BTreeSet::new();
    let mut escaped = BTreeSet::new();
    for_each_world_triangle(scene, |id, _, tri| {
        let p = image.projected(tri);
        if p.is_empty() {
            return;
        }
        seen.insert(id.0);
        if !inside(region, &p) {
            escaped.insert(id.0);
        }
    });
    (seen, escaped)
}

/// `Visible`: one ray per pixel centre of the image inside the region
/// (from the near plane on), the instances they hit first.
pub fn visible(scene: &Scene, image: &Image, contains: impl Fn(DVec2) -> bool) -> BTreeSet<u32> {
    visible_hits(scene, image, contains)
        .into_iter()
        .map(|(i, _)| i)
        .collect()
}

/// The (instance, triangle) pairs the rays of [`visible`] hit first.
pub fn visible_hits(
    scene: &Scene,
    image: &Image,
    contains: impl Fn(DVec2) -> bool,
) -> BTreeSet<(u32, u32)> {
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
                out.insert((h.instance.0, h.triangle));
            }
        }
    }
    out
}

/// A random scene: `n` instances of soups and icospheres under random
/// affine transforms within `spread` of the origin.
pub fn random_scene(rng: &mut Rng, n: usize, spread: f32) -> Scene {
    let mut scene = Scene::new();
    let meshes: Vec<Mesh> = vec![soup(rng, 12), icosphere(1, 0.8, Vec3::ZERO), soup(rng, 5)];
    let models: Vec<_> = meshes
        .into_iter()
        .map(|m| scene.add_model(Model::new(m)))
        .collect();
    for _ in 0..n {
        let m = models[rng.below(models.len())];
        let t = rng.transform(spread);
        let t = glam::Affine3A::from_scale(Vec3::splat(0.6)) * t;
        scene.add_instance(m, t).unwrap();
    }
    scene
}

/// A random region: a rectangle, a concave lasso (a star), a zero-area
/// rectangle (a segment or a point), one off the image, or a large one.
pub fn random_region(rng: &mut Rng, width: u32, height: u32, kind: usize) -> Vec<Vec2> {
    let (w, h) = (width as f32, height as f32);
    let c = Vec2::new(rng.range(0.0, w), rng.range(0.0, h));
    match kind % 6 {
        5 => {
            let lo = Vec2::new(rng.range(-0.2, 0.4) * w, rng.range(-0.2, 0.4) * h);
            vec![
                lo,
                lo + Vec2::new(rng.range(0.4, 1.0) * w, rng.range(0.4, 1.0) * h),
            ]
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
                    let rr = if i % 2 == 0 {
                        r
                    } else {
                        r * rng.range(0.2, 0.6)
                    };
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

/// A snap found by brute force.
pub struct SnapWant {
    /// The instance.
    pub instance: InstanceId,
    /// The feature.
    pub feature: Feature,
    /// What it belongs to: the triangles, a segment or a point.
    pub primitive: SnapPrimitive,
    /// Its world point, f64.
    pub point: DVec3,
    /// Its distance from the cursor, pixels.
    pub distance: f64,
}

/// Whether the camera sees `p`: nothing on the segment from the camera to
/// it, short of it by 1e-4 of its distance, beyond the near plane.
pub fn seen(scene: &Scene, image: &Image, p: DVec3) -> bool {
    let pose = image.camera.world_from_view();
    let forward = -pose.matrix3.z_axis;
    let (origin, dir) = match image.camera.projection() {
        Projection::Orthographic { .. } => {
            let depth = forward.dot(p - pose.translation);
            (p - forward * depth, forward)
        }
        _ => (pose.translation, (p - pose.translation).normalize()),
    };
    let t = (p - origin).length();
    let t_min = image.near / dir.dot(forward);
    let ray = Ray::new(origin.as_vec3(), dir.as_vec3());
    let s = RayCastSettings::default()
        .with_t_min(t_min as f32)
        .with_t_max((t * (1.0 - 1e-4)) as f32);
    t * (1.0 - 1e-4) <= t_min || !scene.intersects(&ray, &s)
}

/// The closest point to `p` of the segment `ab`.
pub fn closest_on_segment(p: DVec2, a: DVec2, b: DVec2) -> DVec2 {
    let ab = b - a;
    if ab == DVec2::ZERO {
        return a;
    }
    a + ab * ((p - a).dot(ab) / ab.dot(ab)).clamp(0.0, 1.0)
}

/// The nearest vertex or edge (`to`) within `radius` pixels of `cursor`,
/// ties by (instance, feature, primitive), the first one seen unless
/// `through`. Vertices are the triangles' corners, the segments' ends and
/// the points; edges the triangles' edges and the segments, each clipped
/// from its smaller vertex index to its larger.
pub fn snap(
    scene: &Scene,
    image: &Image,
    cursor: DVec2,
    radius: f64,
    to: Snap,
    through: bool,
) -> Option<SnapWant> {
    let ray =
        image
            .camera
            .ray_through_pixel(cursor.x as f32, cursor.y as f32, image.width, image.height);
    let (o, d) = (ray.origin.as_dvec3(), ray.direction.as_dvec3());
    let mut all = Vec::new();
    for (id, inst) in scene.instances() {
        let mesh = scene.model(inst.model).unwrap().mesh();
        let m = inst.world_from_local.matrix3.as_dmat3();
        let tr = Vec3::from(inst.world_from_local.translation).as_dvec3();
        let world = |v: u32| m * mesh.positions()[v as usize].as_dvec3() + tr;
        let tris = mesh.triangles().iter().map(|_| SnapPrimitive::Triangles);
        let lines = (0..mesh.lines().len() as u32).map(SnapPrimitive::Line);
        let (mut vertices, mut edges) = (Vec::new(), Vec::new());
        for (tri, on) in mesh.triangles().iter().zip(tris) {
            vertices.extend(tri.iter().map(|&v| (v, on)));
            edges.extend((0..3).map(|i| ([tri[i], tri[(i + 1) % 3]], on)));
        }
        for (&[a, b], on) in mesh.lines().iter().zip(lines) {
            vertices.extend([(a, on), (b, on)]);
            edges.push(([a, b], on));
        }
        for (k, &v) in mesh.points().iter().enumerate() {
            vertices.push((v, SnapPrimitive::Point(k as u32)));
        }
        match to {
            Snap::Vertex => {
                for (v, primitive) in vertices {
                    let p = world(v);
                    let view = image.view(p);
                    if -view.z >= image.near {
                        all.push(SnapWant {
                            instance: id,
                            feature: Feature::Vertex(v),
                            primitive,
                            point: p,
                            distance: image.pixel(view).distance(cursor),
                        });
                    }
                }
            }
            _ => {
                for ([a, b], primitive) in edges {
                    let (a, b) = (a.min(b), a.max(b));
                    let clipped = image.clip(&[image.view(world(a)), image.view(world(b))]);
                    if clipped.len() < 2 {
                        continue;
                    }
                    let q = closest_on_segment(
                        cursor,
                        image.pixel(clipped[0]),
                        image.pixel(clipped[1]),
                    );
                    // The point of the 3D edge nearest the cursor's ray.
                    let (pa, pb) = (world(a), world(b));
                    let u = pb - pa;
                    let w = pa - o;
                    let den = u.dot(u) * d.dot(d) - u.dot(d).powi(2);
                    let s = if den > 0.0 {
                        ((u.dot(d) * d.dot(w) - d.dot(d) * u.dot(w)) / den).clamp(0.0, 1.0)
                    } else {
                        0.0
                    };
                    all.push(SnapWant {
                        instance: id,
                        feature: Feature::Edge([a, b]),
                        primitive,
                        point: pa + u * s,
                        distance: q.distance(cursor),
                    });
                }
            }
        }
    }
    all.retain(|w| w.distance <= radius);
    all.sort_by(|a, b| {
        a.distance
            .total_cmp(&b.distance)
            .then((a.instance, a.feature, a.primitive).cmp(&(b.instance, b.feature, b.primitive)))
    });
    all.into_iter()
        .find(|w| through || seen(scene, image, w.point))
}
