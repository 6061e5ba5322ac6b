//! Brute-force oracle of line and point picking, in f64, written apart
//! from the library's code: every segment and point of every instance,
//! world positions composed in f64, clipped at the near plane in view space
//! and projected by the camera's own formulas
//! ([`Image::pixel`](crate::select_oracle::Image::pixel)); occlusion by an
//! explicit f64 ray against every triangle of the scene (Möller–Trumbore
//! without epsilon). Region selection of segments and points by parametric
//! cuts against the region's edges. Random scenes of triangles, segments
//! and points.

use glam::{DVec2, DVec3, Vec3};
use raypick::{InstanceId, Mesh, Model, Projection, Scene};

use crate::rng::Rng;
use std::collections::BTreeSet;

use crate::select_oracle::{
    self, closest_on_segment, for_each_world_triangle, in_poly, overlap, random_scene, Image,
};

/// What the oracle found: a segment (with its parameter) or a point.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum LineWant {
    /// Segment index and parameter of the world point.
    Line(u32, f64),
    /// Point index.
    Point(u32),
}

/// A line or point pick found by brute force.
#[derive(Clone, Copy, Debug)]
pub struct LinePickWant {
    /// The instance.
    pub instance: InstanceId,
    /// The segment or point.
    pub what: LineWant,
    /// World point, f64.
    pub point: DVec3,
    /// Distance from the cursor, pixels.
    pub distance: f64,
    /// View depth of the point.
    pub depth: f64,
    /// A segment that crosses the near plane (only its part in front was
    /// projected).
    pub clipped: bool,
}

/// Whether `p` is seen: no triangle of the scene meets the segment from the
/// camera (its eye; for an orthographic camera the foot of `p` on the
/// camera plane) to `p`, beyond view depth `near` and short of `p` by 1e-4
/// of the segment's length. Every triangle tested, in f64.
pub fn seen_f64(scene: &Scene, image: &Image, p: DVec3) -> bool {
    seen_f64_grown(scene, image, p, 0.0)
}

/// [`seen_f64`] with every triangle grown by `grow` in barycentric units
/// (and the segment's end moved by `grow` of its length): `grow > 0` hides
/// what passes within that margin of an occluder, `grow < 0` shows it. A
/// feature whose verdict differs between the two lies within rounding of
/// an occluder's edge or surface, where an f32 query may decide either way.
pub fn seen_f64_grown(scene: &Scene, image: &Image, p: DVec3, grow: f64) -> bool {
    let pose = image.camera.world_from_view();
    let forward = -pose.matrix3.z_axis;
    let origin = match image.camera.projection() {
        Projection::Orthographic { .. } => p - forward * forward.dot(p - pose.translation),
        _ => pose.translation,
    };
    let d = p - origin;
    let mut hidden = false;
    for_each_world_triangle(scene, |_, _, [a, b, c]| {
        if hidden {
            return;
        }
        // Möller–Trumbore in f64, edges inclusive, no epsilon.
        let (e1, e2) = (b - a, c - a);
        let q = d.cross(e2);
        let det = e1.dot(q);
        if det == 0.0 {
            return;
        }
        let s = origin - a;
        let u = s.dot(q) / det;
        let r = s.cross(e1);
        let v = d.dot(r) / det;
        let t = e2.dot(r) / det;
        if u < -grow || v < -grow || u + v > 1.0 + grow || t >= 1.0 - 1e-4 + grow || t <= 0.0 {
            return;
        }
        let depth = -image.view(origin + d * t).z;
        hidden = depth >= image.near;
    });
    !hidden
}

/// The part `[s0, s1]` of the view-space segment `ab` with view depth
/// `−z ≥ near`, as segment parameters; `None` when none is.
fn clip_params(a: DVec3, b: DVec3, near: f64) -> Option<(f64, f64)> {
    let (da, db) = (-a.z, -b.z);
    match (da >= near, db >= near) {
        (true, true) => Some((0.0, 1.0)),
        (false, false) => None,
        (ain, _) => {
            let s = (near - da) / (db - da);
            Some(if ain { (0.0, s) } else { (s, 1.0) })
        }
    }
}

/// The nearest segment or point within `radius` pixels of `cursor`: ties
/// by view depth, then instance, then segments before points, then index;
/// the first one seen (by [`seen_f64`]) unless `through`.
pub fn pick_lines(
    scene: &Scene,
    image: &Image,
    cursor: DVec2,
    radius: f64,
    through: bool,
) -> Option<LinePickWant> {
    line_candidates(scene, image, cursor, radius)
        .into_iter()
        .find(|w| through || seen_f64(scene, image, w.point))
}

/// Every segment and point within `radius` pixels of `cursor`, seen or
/// not, in [`pick_lines`]'s order.
pub fn line_candidates(
    scene: &Scene,
    image: &Image,
    cursor: DVec2,
    radius: f64,
) -> Vec<LinePickWant> {
    let ray =
        image
            .camera
            .ray_through_pixel(cursor.x as f32, cursor.y as f32, image.width, image.height);
    let (o, dir) = (ray.origin.as_dvec3(), ray.direction.as_dvec3());
    let mut all = Vec::new();
    for (id, inst) in scene.instances() {
        let mesh = scene.model(inst.model).unwrap().mesh();
        let m = inst.world_from_local.matrix3.as_dmat3();
        let tr = Vec3::from(inst.world_from_local.translation).as_dvec3();
        let world = |v: u32| m * mesh.positions()[v as usize].as_dvec3() + tr;
        for (k, &[a, b]) in mesh.lines().iter().enumerate() {
            let (pa, pb) = (world(a), world(b));
            let (va, vb) = (image.view(pa), image.view(pb));
            let Some((s0, s1)) = clip_params(va, vb, image.near) else {
                continue;
            };
            let (qa, qb) = (
                image.pixel(va + (vb - va) * s0),
                image.pixel(va + (vb - va) * s1),
            );
            let distance = closest_on_segment(cursor, qa, qb).distance(cursor);
            // The point of the segment's visible part nearest the cursor's
            // ray: minimise |pa + s·u − (o + t·dir)| over t, then s, clamped.
            let u = pb - pa;
            let w = pa - o;
            let den = u.dot(u) * dir.dot(dir) - u.dot(dir).powi(2);
            let s = if den > 0.0 && u.dot(u) > 0.0 {
                ((u.dot(dir) * dir.dot(w) - dir.dot(dir) * u.dot(w)) / den).clamp(s0, s1)
            } else {
                s0
            };
            let point = pa + u * s;
            all.push(LinePickWant {
                instance: id,
                what: LineWant::Line(k as u32, s),
                point,
                distance,
                depth: -image.view(point).z,
                clipped: (s0, s1) != (0.0, 1.0),
            });
        }
        for (k, &v) in mesh.points().iter().enumerate() {
            let p = world(v);
            let view = image.view(p);
            if -view.z >= image.near {
                all.push(LinePickWant {
                    instance: id,
                    what: LineWant::Point(k as u32),
                    point: p,
                    distance: image.pixel(view).distance(cursor),
                    depth: -view.z,
                    clipped: false,
                });
            }
        }
    }
    all.retain(|w| w.distance <= radius);
    let key = |w: &LinePickWant| match w.what {
        LineWant::Line(k, _) => (w.instance, 0, k),
        LineWant::Point(k) => (w.instance, 1, k),
    };
    all.sort_by(|a, b| {
        a.distance
            .total_cmp(&b.distance)
            .then(a.depth.total_cmp(&b.depth))
            .then(key(a).cmp(&key(b)))
    });
    all
}

/// Calls `f` with every (instance, projected part) of the scene's
/// segments and points: a segment's part with view depth `≥ near`
/// projected (two ends), a point in front of it (one), in f64.
pub fn for_each_projected_wire(
    scene: &Scene,
    image: &Image,
    mut f: impl FnMut(InstanceId, &[DVec2]),
) {
    for (id, inst) in scene.instances() {
        let mesh = scene.model(inst.model).unwrap().mesh();
        let m = inst.world_from_local.matrix3.as_dmat3();
        let tr = Vec3::from(inst.world_from_local.translation).as_dvec3();
        let view = |v: u32| image.view(m * mesh.positions()[v as usize].as_dvec3() + tr);
        for &[a, b] in mesh.lines() {
            let (va, vb) = (view(a), view(b));
            if let Some((s0, s1)) = clip_params(va, vb, image.near) {
                let at = |s: f64| image.pixel(va + (vb - va) * s);
                f(id, &[at(s0), at(s1)]);
            }
        }
        for &v in mesh.points() {
            let p = view(v);
            if -p.z >= image.near {
                f(id, &[image.pixel(p)]);
            }
        }
    }
}

/// Whether the closed segment `ab` lies inside the closed polygon
/// `region` (even-odd): every parameter where it meets an edge of the
/// region (a proper or touching intersection, or the ends of a collinear
/// overlap) cuts it, and both ends and the midpoint of every piece are in
/// the region (cuts closer than 1e-9 merged, so that a vertex met through
/// its two edges is one cut).
pub fn segment_inside(region: &[DVec2], a: DVec2, b: DVec2) -> bool {
    let u = b - a;
    if u == DVec2::ZERO {
        return in_poly(a, region);
    }
    let cross = |p: DVec2, q: DVec2| p.x * q.y - p.y * q.x;
    let mut ts = vec![0.0, 1.0];
    for k in 0..region.len() {
        let (c, d) = (region[k], region[(k + 1) % region.len()]);
        let q = d - c;
        let den = cross(u, q);
        if den != 0.0 {
            let t = cross(c - a, q) / den;
            let s = cross(c - a, u) / den;
            if (0.0..=1.0).contains(&t) && (0.0..=1.0).contains(&s) {
                ts.push(t);
            }
        } else if cross(u, c - a) == 0.0 {
            for p in [c, d] {
                let t = (p - a).dot(u) / u.dot(u);
                if (0.0..=1.0).contains(&t) {
                    ts.push(t);
                }
            }
        }
    }
    ts.sort_by(f64::total_cmp);
    ts.dedup_by(|x, y| (*x - *y).abs() < 1e-9);
    in_poly(a, region)
        && in_poly(b, region)
        && ts
            .windows(2)
            .all(|w| in_poly(a + u * ((w[0] + w[1]) / 2.0), region))
}

/// `Touching` over triangles, segments and points: the instances with a
/// triangle, segment or point whose clipped projection meets the region.
pub fn touching(scene: &Scene, image: &Image, region: &[DVec2]) -> BTreeSet<u32> {
    let mut out = select_oracle::touching(scene, image, region);
    for_each_projected_wire(scene, image, |id, p| {
        if overlap(p, region) {
            out.insert(id.0);
        }
    });
    out
}

/// `Enclosed` over triangles, segments and points: the instances with
/// something in front of the near plane, all of whose triangles', segments'
/// and points' parts in front project inside the region.
pub fn enclosed(scene: &Scene, image: &Image, region: &[DVec2]) -> BTreeSet<u32> {
    let (mut seen, mut escaped) = select_oracle::enclosed_parts(scene, image, region);
    for_each_projected_wire(scene, image, |id, p| {
        seen.insert(id.0);
        let held = match *p {
            [a, b] => segment_inside(region, a, b),
            _ => in_poly(p[0], region),
        };
        if !held {
            escaped.insert(id.0);
        }
    });
    seen.difference(&escaped).copied().collect()
}

/// A mesh of `n` random segments within `[−1, 1]³` (about one in eight of
/// zero length), a polyline through them, and `2n` points.
pub fn random_wires(rng: &mut Rng, n: usize) -> Mesh {
    let mut positions = Vec::new();
    let mut lines = Vec::new();
    for _ in 0..n {
        let a = rng.vec3(-1.0, 1.0);
        let b = if rng.below(8) == 0 {
            a
        } else {
            rng.vec3(-1.0, 1.0)
        };
        let i = positions.len() as u32;
        positions.extend([a, b]);
        lines.push([i, i + 1]);
    }
    let chained: Vec<[u32; 2]> = (1..positions.len() as u32).map(|i| [i - 1, i]).collect();
    lines.extend(chained.into_iter().step_by(3));
    let first_point = positions.len() as u32;
    positions.extend((0..2 * n).map(|_| rng.vec3(-1.0, 1.0)));
    let points = (first_point..positions.len() as u32).collect();
    Mesh::from_primitives(positions, Vec::new(), lines, points).unwrap()
}

/// [`random_scene`] with `wires` more instances of two random line and
/// point models (one with triangles as well), under random transforms.
pub fn random_line_scene(rng: &mut Rng, n: usize, wires: usize, spread: f32) -> Scene {
    let mut scene = random_scene(rng, n, spread);
    let plain = scene.add_model(Model::new(random_wires(rng, 6)));
    // The cube with two face diagonals as segments (each also a triangle
    // edge), one segment out to (1.5, 0, 0), and three corners as points.
    let mut positions = cube().positions().to_vec();
    positions.push(Vec3::new(1.5, 0.0, 0.0));
    let cube = Mesh::from_primitives(
        positions,
        cube().triangles().to_vec(),
        vec![[0, 6], [1, 7], [7, 8]],
        vec![0, 3, 5],
    )
    .unwrap();
    let mixed = scene.add_model(Model::new(cube));
    for k in 0..wires {
        let t = glam::Affine3A::from_scale(Vec3::splat(0.8)) * rng.transform(spread);
        scene
            .add_instance(if k % 3 == 2 { mixed } else { plain }, t)
            .unwrap();
    }
    scene
}

/// The unit cube `[−0.5, 0.5]³`, twelve triangles, vertex `i` at
/// `(±0.5, ±0.5, ±0.5)` by the bits of `i` (x, y, z).
fn cube() -> Mesh {
    let positions = (0..8)
        .map(|i| {
            Vec3::new(
                (i & 1) as f32 - 0.5,
                ((i >> 1) & 1) as f32 - 0.5,
                ((i >> 2) & 1) as f32 - 0.5,
            )
        })
        .collect();
    let quads = [
        [0, 2, 3, 1],
        [4, 5, 7, 6],
        [0, 1, 5, 4],
        [2, 6, 7, 3],
        [0, 4, 6, 2],
        [1, 3, 7, 5],
    ];
    let triangles = quads
        .iter()
        .flat_map(|&[a, b, c, d]| [[a, b, c], [a, c, d]])
        .collect();
    Mesh::new(positions, triangles).unwrap()
}
