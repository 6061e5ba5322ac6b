//! The f64 brute-force oracle the tests judge the engine by. It never calls
//! the engine's traversal or kernels: it tests every triangle of every
//! instance in f64.
//!
//! - the oracle: [`WorldTriangles`] (world corners in f64 computed once, an
//!   exact f64 box reject, [`mt64`] on every triangle), [`oracle_all`] for a
//!   one-off query;
//! - comparisons: [`agrees`], [`WorldTriangles::check_closest`],
//!   [`WorldTriangles::check_all`], with the tie classification of
//!   [`slack`]; [`point_error`] and [`distance_to_triangle`] for hit points.

use glam::{DAffine3, DVec3};
use raypick::{Backfaces, Hit, InstanceId, Ray, RayCastSettings, Scene};

/// An oracle hit: f64 Möller–Trumbore on world-space corners.
#[derive(Clone, Copy, Debug)]
pub struct OracleHit {
    /// The instance hit.
    pub instance: InstanceId,
    /// Index into its model mesh's triangle list.
    pub triangle: u32,
    /// Ray parameter, in units of the ray's direction.
    pub t: f64,
    /// Barycentric weight of `v1`.
    pub u: f64,
    /// Barycentric weight of `v2`.
    pub v: f64,
    /// Smallest barycentric: near 0 means the ray passes near an edge.
    pub edge_distance: f64,
    /// The ray meets the front of the world-space winding.
    pub front_face: bool,
    /// World distance from the hit point to the nearest edge of its triangle
    /// (in the plane: smallest barycentric times that corner's height).
    pub edge_gap: f64,
    /// How far (world units) f32 rounding may move the engine's hit point
    /// along the plane: see [`slack`].
    pub slack: f64,
    /// `|direction|`, to turn `t` differences into world distances.
    pub speed: f64,
}

impl OracleHit {
    /// The ray passes within `slack` of an edge: f32 rounding may decide
    /// which side, or whether it hits at all.
    pub fn near_edge(&self) -> bool {
        self.edge_gap < self.slack
    }

    /// Whether an engine `t` is this hit's, within `slack` of world distance.
    pub fn same_t(&self, t: f32) -> bool {
        (t as f64 - self.t).abs() * self.speed <= self.slack
    }
}

/// f64 Möller–Trumbore, no epsilon. Returns (t, u, v, det).
pub fn mt64(o: DVec3, d: DVec3, v: [DVec3; 3]) -> Option<(f64, f64, f64, f64)> {
    let e1 = v[1] - v[0];
    let e2 = v[2] - v[0];
    let p = d.cross(e2);
    let det = e1.dot(p);
    if det == 0.0 {
        return None;
    }
    let s = o - v[0];
    let u = s.dot(p) / det;
    let q = s.cross(e1);
    let w = d.dot(q) / det;
    let t = e2.dot(q) / det;
    (u >= 0.0 && w >= 0.0 && u + w <= 1.0).then_some((t, u, w, det))
}

/// World corners of a triangle of an instance, in f64.
pub fn world_corners(scene: &Scene, id: InstanceId, triangle: u32) -> [DVec3; 3] {
    let inst = scene.instance(id).expect("live");
    let m = DAffine3 {
        matrix3: inst.world_from_local.matrix3.as_dmat3(),
        translation: inst.world_from_local.translation.as_dvec3(),
    };
    let mesh = scene.model(inst.model).expect("model").mesh();
    mesh.triangle_positions(triangle as usize)
        .map(|p| m.transform_point3(p.as_dvec3()))
}

/// The tie tolerance: [`TIE`] of the larger of the hit distance and the
/// scene's coordinate magnitude is how far (world units) f32 rounding may
/// move the engine's hit point; see [`slack`].
pub const TIE: f64 = 1e-5;

/// How far (world units) the engine's hit point may slide along the
/// triangle's plane from the f64 one, for a hit at world distance
/// `distance` on a plane at angle θ to the ray (`cos = |cos θ|`) in a scene
/// whose coordinates (ray origin and vertices) reach `magnitude`:
/// `TIE · max(distance, magnitude) · max(1, 0.1 / cos) · conditioning`
/// (see [`conditioning`]: slivers and ill-conditioned transforms widen it).
///
/// Why: the engine rounds the ray into model space (`L⁻¹·(o − T)`, `L⁻¹·d`,
/// each a few ε of `magnitude` and of `distance`, times the transform's
/// condition number) and tests in f32; a perturbation δ of the ray moves the
/// hit by δ / cos θ along the plane. `TIE` = 1e-5 ≈ 84 ε leaves room for a
/// condition number of about 20 (Rng::transform's scales 0.2–3 with shear);
/// below cos θ = 0.1 (84° from the normal) the tolerance widens as 1 / cos θ
/// (a seed found a same-triangle hit at cos θ = 0.0017 with `t` off by
/// 2.7e-5 relative, 4.6e-8 / cos θ).
pub fn slack(distance: f64, magnitude: f64, cos: f64, conditioning: f64) -> f64 {
    TIE * distance.max(magnitude) * (0.1 / cos).max(1.0) * conditioning
}

/// World distance from the point of barycentrics `(1 − u − v, u, v)` to the
/// nearest edge of the triangle, and `|cos θ|` of a direction `d` with its
/// normal.
fn edge_gap_and_cos([a, b, c]: [DVec3; 3], u: f64, v: f64, d: DVec3) -> (f64, f64) {
    let n = (b - a).cross(c - a);
    let area2 = n.length();
    // Height over edge i (opposite corner i) = 2·area / |edge i|.
    let gap = [(1.0 - u - v, c - b), (u, a - c), (v, b - a)]
        .iter()
        .map(|&(w, e)| w * area2 / e.length())
        .fold(f64::INFINITY, f64::min);
    (gap, (n.dot(d) / (area2 * d.length())).abs())
}

/// The factor by which the engine's rounding may exceed [`TIE`]'s budget on
/// one triangle of one instance, from two measured causes (regression seeds
/// in tests/oracle.proptest-regressions, both Möller–Trumbore):
/// - a sliver: MT's `t = e2·(s × e1) / e1·(d × e2)` cancels as `1 / sin α`,
///   α the model-space angle at `v0` (a seed: sin α = 0.0094, `t` off by
///   1.3e-5 relative): `max(1, 0.1 / sin α)`;
/// - the transform: the ray is rounded in model space and mapped back by `L`,
///   so errors grow with its condition number κ(L) ≤ ‖L‖_F‖L⁻¹‖_F / 3 (= 1
///   for a rotation); [`TIE`] already allows κ ≈ 20: `max(1, κ / 20)`.
fn conditioning([a, b, c]: [DVec3; 3], linear: glam::DMat3) -> f64 {
    let (e1, e2) = (b - a, c - a);
    let sin = e1.cross(e2).length() / (e1.length() * e2.length());
    let frobenius = |m: glam::DMat3| {
        (m.x_axis.length_squared() + m.y_axis.length_squared() + m.z_axis.length_squared()).sqrt()
    };
    let kappa = frobenius(linear) * frobenius(linear.inverse()) / 3.0;
    (0.1 / sin).max(1.0) * (kappa / 20.0).max(1.0)
}

/// Every hit of the ray on every live instance, sorted by (t, instance,
/// triangle), honouring t range, mask, backfaces and `filter`.
pub fn oracle_all(
    scene: &Scene,
    ray: &Ray,
    settings: &RayCastSettings,
    filter: impl Fn(InstanceId) -> bool,
) -> Vec<OracleHit> {
    WorldTriangles::new(scene).all(ray, settings, filter)
}

/// One triangle of one instance in world space (f64), with its f64 box.
#[derive(Clone, Copy, Debug)]
pub struct WorldTriangle {
    /// Its instance.
    pub instance: InstanceId,
    /// Index into the instance's model mesh.
    pub triangle: u32,
    /// The instance's mask.
    pub mask: u32,
    /// World corners in mesh order.
    pub corners: [DVec3; 3],
    /// Smallest corner coordinates.
    pub min: DVec3,
    /// Largest corner coordinates.
    pub max: DVec3,
    /// How much worse than a well-shaped triangle under a well-conditioned
    /// transform the engine's rounding may be here (≥ 1); see [`conditioning`].
    pub conditioning: f64,
}

/// Every triangle of every live instance of a scene, in world space, f64:
/// the brute-force oracle with the world corners computed once, so that many
/// rays over a large scene stay affordable. Each triangle is still tested
/// (no hierarchy): a cheap f64 line/box test rejects first, then [`mt64`].
///
/// The box test cannot reject a hit `mt64` reports: `mt64` reports a point
/// within a few f64 ulps (1e-16 relative) of the triangle, and each box is
/// padded by `1e-9` of its largest coordinate magnitude (plus 1e-300 so a
/// box at the origin has some pad), far more than that.
pub struct WorldTriangles {
    /// In (instance, triangle) order.
    pub tris: Vec<WorldTriangle>,
    /// Largest |coordinate| of any world corner.
    pub magnitude: f64,
    /// Multiplies every slack: 1 for the watertight kernel, 4 for
    /// Möller–Trumbore, whose `t = e2·(s × e1)/det` cancels more (seeds in
    /// tests/oracle.proptest-regressions: MT `t` off by 3.4e-5 relative where
    /// the watertight kernel met the 1e-5 budget on the same ray).
    pub kernel_factor: f64,
}

impl WorldTriangles {
    /// The world triangles of `scene`'s live instances (masks as they are now).
    pub fn new(scene: &Scene) -> Self {
        let mut tris = Vec::new();
        let mut magnitude = 0.0f64;
        for (id, inst) in scene.instances() {
            let n = scene
                .model(inst.model)
                .expect("model")
                .mesh()
                .triangles()
                .len();
            let mesh = scene.model(inst.model).expect("model").mesh();
            let linear = inst.world_from_local.matrix3.as_dmat3();
            for triangle in 0..n as u32 {
                let corners = world_corners(scene, id, triangle);
                let local = mesh
                    .triangle_positions(triangle as usize)
                    .map(|p| p.as_dvec3());
                let min = corners[0].min(corners[1]).min(corners[2]);
                let max = corners[0].max(corners[1]).max(corners[2]);
                let big = min.abs().max(max.abs()).max_element();
                magnitude = magnitude.max(big);
                let pad = DVec3::splat(big * 1e-9 + 1e-300);
                tris.push(WorldTriangle {
                    instance: id,
                    triangle,
                    mask: inst.mask,
                    corners,
                    min: min - pad,
                    max: max + pad,
                    conditioning: conditioning(local, linear),
                });
            }
        }
        Self {
            tris,
            magnitude,
            kernel_factor: 1.0,
        }
    }

    /// The oracle judging hits of `kernel` (see [`WorldTriangles::kernel_factor`]).
    pub fn for_kernel(mut self, kernel: raypick::Kernel) -> Self {
        self.kernel_factor = match kernel {
            raypick::Kernel::MollerTrumbore => 4.0,
            // The watertight kernel, and any kernel added later until it is
            // measured.
            _ => 1.0,
        };
        self
    }

    /// The world triangle (instance, triangle).
    pub fn get(&self, instance: InstanceId, triangle: u32) -> Option<&WorldTriangle> {
        let i = self
            .tris
            .binary_search_by_key(&(instance, triangle), |w| (w.instance, w.triangle))
            .ok()?;
        Some(&self.tris[i])
    }

    /// The world corners of (instance, triangle).
    pub fn corners(&self, instance: InstanceId, triangle: u32) -> Option<[DVec3; 3]> {
        self.get(instance, triangle).map(|w| w.corners)
    }

    /// [`slack`] for a hit at `t` on a plane at `cos` to `ray`.
    pub fn slack(&self, ray: &Ray, t: f64, cos: f64, conditioning: f64) -> f64 {
        let d = ray.direction.as_dvec3();
        let magnitude = self.magnitude.max(ray.origin.abs().max_element() as f64);
        slack(t.abs() * d.length(), magnitude, cos, conditioning) * self.kernel_factor
    }

    /// Every hit of the ray, sorted by (t, instance, triangle), honouring t
    /// range, mask, backfaces and `filter` (the same contract as
    /// [`oracle_all`]).
    pub fn all(
        &self,
        ray: &Ray,
        settings: &RayCastSettings,
        filter: impl Fn(InstanceId) -> bool,
    ) -> Vec<OracleHit> {
        let o = ray.origin.as_dvec3();
        let d = ray.direction.as_dvec3();
        let mut hits = Vec::new();
        for w in &self.tris {
            if w.mask & settings.scope.mask == 0
                || !line_meets_box(o, d, w.min, w.max)
                || !filter(w.instance)
            {
                continue;
            }
            if let Some((t, u, v, det)) = mt64(o, d, w.corners) {
                let front_face = det > 0.0;
                // NaN t_min / t_max: no t passes (the engine's contract too).
                if !(t >= settings.t_min as f64 && t <= settings.t_max as f64) {
                    continue;
                }
                if settings.scope.backfaces == Backfaces::Cull && !front_face {
                    continue;
                }
                let (edge_gap, cos) = edge_gap_and_cos(w.corners, u, v, d);
                hits.push(OracleHit {
                    instance: w.instance,
                    triangle: w.triangle,
                    t,
                    u,
                    v,
                    edge_distance: u.min(v).min(1.0 - u - v),
                    front_face,
                    edge_gap,
                    slack: self.slack(ray, t, cos, w.conditioning),
                    speed: d.length(),
                });
            }
        }
        hits.sort_by(|a, b| {
            a.t.total_cmp(&b.t)
                .then((a.instance, a.triangle).cmp(&(b.instance, b.triangle)))
        });
        hits
    }

    /// An engine hit's world distance to the nearest edge of its own
    /// triangle (by the engine's barycentrics on the f64 world corners) and
    /// its own slack (its `t`, its triangle's angle to the ray).
    pub fn engine_gap_and_slack(&self, ray: &Ray, hit: &Hit) -> Option<(f64, f64)> {
        let w = self.get(hit.instance, hit.triangle)?;
        let (gap, cos) = edge_gap_and_cos(
            w.corners,
            hit.u as f64,
            hit.v as f64,
            ray.direction.as_dvec3(),
        );
        Some((gap, self.slack(ray, hit.t as f64, cos, w.conditioning)))
    }

    /// Whether an engine hit lies within its own slack of an edge of its
    /// triangle: there f32 rounding decides whether the ray passes inside.
    pub fn engine_near_edge(&self, ray: &Ray, hit: &Hit) -> bool {
        self.engine_gap_and_slack(ray, hit)
            .is_some_and(|(gap, slack)| gap < slack)
    }

    /// The closest-hit check: [`agrees`], plus the tie `agrees` cannot see
    /// because it lacks the engine's barycentrics: the engine hits a
    /// triangle within that triangle's own slack of its edge, at the oracle's
    /// closest `t` (within either hit's slack) or nearer, or with no oracle
    /// hit at all. (Found on a UV sphere's pole fan: an orthographic ray at
    /// the exact pole height touches only the pole vertex in exact
    /// arithmetic; the f32 kernel reports a fan triangle seen at
    /// |cos θ| ≈ 2e-4, 9e-4 before it. And by proptest: Möller–Trumbore
    /// reports a hit 4.7e-7 outside a boundary edge, with the oracle's first
    /// hit 60 % further on.)
    pub fn check_closest(
        &self,
        ray: &Ray,
        engine: Option<&Hit>,
        oracle: &[OracleHit],
    ) -> Result<(), String> {
        let plain = agrees(engine.map(|h| (h.instance, h.triangle, h.t)), oracle);
        let (Some(h), Err(e)) = (engine, &plain) else {
            return plain;
        };
        let Some((gap, slack)) = self.engine_gap_and_slack(ray, h) else {
            return plain;
        };
        let same_t_or_nearer = oracle.first().is_none_or(|b| {
            (h.t as f64) < b.t || (h.t as f64 - b.t).abs() * b.speed <= slack.max(b.slack)
        });
        if gap < slack && same_t_or_nearer {
            Ok(())
        } else {
            Err(format!("{e} (engine edge gap {gap:e}, slack {slack:e})"))
        }
    }

    /// Whether the engine's all-hits list agrees with the oracle's: the
    /// engine list is sorted by (t, instance, triangle) with no repeated
    /// triangle; each engine hit is an oracle hit with the same `t` (within
    /// its slack), except engine hits near an edge, where f32 rounding
    /// decides; each oracle hit the engine lacks is near an edge; and the
    /// engine's order is the oracle's up to ties (hits whose `t` differ by
    /// less than their slack).
    pub fn check_all(&self, ray: &Ray, engine: &[Hit], oracle: &[OracleHit]) -> Result<(), String> {
        for w in engine.windows(2) {
            let (a, b) = (&w[0], &w[1]);
            if (a.t, a.instance, a.triangle) >= (b.t, b.instance, b.triangle) {
                return Err(format!(
                    "engine list out of order or repeated: {a:?} then {b:?}"
                ));
            }
        }
        let mut latest: Option<&OracleHit> = None;
        for h in engine {
            match oracle
                .iter()
                .find(|o| o.instance == h.instance && o.triangle == h.triangle)
            {
                Some(o) => {
                    if !o.same_t(h.t) {
                        return Err(format!("t {} vs oracle {o:?}", h.t));
                    }
                    if let Some(l) = latest {
                        if o.t < l.t && (l.t - o.t) * o.speed > o.slack.max(l.slack) {
                            return Err(format!(
                                "order differs from the oracle: {o:?} after {l:?}"
                            ));
                        }
                    }
                    if latest.is_none_or(|l| o.t > l.t) {
                        latest = Some(o);
                    }
                }
                None if self.engine_near_edge(ray, h) => {}
                None => return Err(format!("engine hit {h:?} not in the oracle {oracle:?}")),
            }
        }
        for o in oracle {
            if !o.near_edge()
                && !engine
                    .iter()
                    .any(|h| h.instance == o.instance && h.triangle == o.triangle)
            {
                return Err(format!("engine lacks oracle hit {o:?}"));
            }
        }
        Ok(())
    }
}

/// Whether the line `o + t·d` (any t) meets the closed box `[min, max]`, in
/// f64. A zero direction component is handled exactly (the origin must lie
/// in that slab), so axis-aligned rays need no reciprocal of 0.
pub fn line_meets_box(o: DVec3, d: DVec3, min: DVec3, max: DVec3) -> bool {
    let (mut lo, mut hi) = (f64::NEG_INFINITY, f64::INFINITY);
    for k in 0..3 {
        if d[k] == 0.0 {
            if o[k] < min[k] || o[k] > max[k] {
                return false;
            }
        } else {
            let (a, b) = ((min[k] - o[k]) / d[k], (max[k] - o[k]) / d[k]);
            lo = lo.max(a.min(b));
            hi = hi.min(a.max(b));
        }
    }
    lo <= hi
}

/// Euclidean distance from `p` to the closed triangle `tri` (f64): the
/// plane distance when `p` projects inside, else the distance to the
/// nearest edge segment. A degenerate triangle degrades to its segments.
pub fn distance_to_triangle(p: DVec3, [a, b, c]: [DVec3; 3]) -> f64 {
    let seg = |a: DVec3, b: DVec3| {
        let ab = b - a;
        let l = ab.length_squared();
        let s = if l > 0.0 {
            ((p - a).dot(ab) / l).clamp(0.0, 1.0)
        } else {
            0.0
        };
        p.distance(a + ab * s)
    };
    let edges = seg(a, b).min(seg(b, c)).min(seg(c, a));
    let n = (b - a).cross(c - a);
    let nn = n.length_squared();
    if nn == 0.0 {
        return edges;
    }
    // Inside test of the projection: the three sub-triangle normals agree
    // with n. Then the distance is the plane distance, else an edge's.
    let inside = [(a, b), (b, c), (c, a)]
        .iter()
        .all(|&(x, y)| (y - x).cross(p - x).dot(n) >= 0.0);
    if inside {
        (p - a).dot(n).abs() / nn.sqrt()
    } else {
        edges
    }
}

/// Whether the engine's closest hit (instance, triangle, t) agrees with the
/// oracle: the same triangle with the same `t` (within the oracle hit's
/// slack), or a *tie*: the engine's `t` is the oracle's within its slack
/// and the engine's triangle is one the oracle also hits (two surfaces at
/// one distance: a shared edge or vertex, coincident copies), or the oracle
/// hit is near an edge, where f32 rounding decides which side the ray
/// passes. Oracle hits near an edge may be missed altogether: the engine's
/// answer is judged against the first oracle hit it did not skip (found by
/// proptest: Möller–Trumbore passes between two triangles 5e-7 from their
/// shared edge and reports the surface behind, 1 % further). A miss is a
/// tie only when every oracle hit is near an edge.
pub fn agrees(engine: Option<(InstanceId, u32, f32)>, oracle: &[OracleHit]) -> Result<(), String> {
    let Some((inst, tri, t)) = engine else {
        return match oracle.first() {
            None => Ok(()),
            Some(_) if oracle.iter().all(OracleHit::near_edge) => Ok(()),
            Some(best) => Err(format!("engine missed, oracle hit {best:?}")),
        };
    };
    let engine_is_an_oracle_hit = oracle
        .iter()
        .any(|h| h.instance == inst && h.triangle == tri);
    for h in oracle {
        if h.instance == inst && h.triangle == tri {
            return if h.same_t(t) {
                Ok(())
            } else {
                Err(format!("t {t} vs {h:?}"))
            };
        }
        if h.same_t(t) && (engine_is_an_oracle_hit || h.near_edge()) {
            return Ok(());
        }
        if !h.near_edge() {
            return Err(format!(
                "engine ({inst:?}, {tri}, t={t}) vs oracle best {:?}",
                oracle[0]
            ));
        }
    }
    match oracle.first() {
        None => Err(format!(
            "engine hit ({inst:?}, {tri}, t={t}), oracle missed"
        )),
        Some(best) => Err(format!(
            "engine ({inst:?}, {tri}, t={t}) vs oracle best {best:?}"
        )),
    }
}

/// How far (f64, world units) `hit.point` may lie from the f64 world
/// triangle it names, and the distance itself.
///
/// The engine forms the point as the f64 barycentric mix of the model-space
/// corners, rounded once to f32 (½ ulp of `|p_local|`), then transformed by
/// the f32 affine map (≤ 2ε·(‖L‖·|p_local| + |T|) per component: three
/// products, three sums, each rounded by ε/2); its weights come from the
/// kernel with `u + v ≤ 1 + 2ε` (the watertight kernel divides by the
/// determinant), which moves the point off the triangle by ≤ 2ε of its
/// size. With `s = |T|∞ + ‖L‖∞·max|local corner|∞` every term is below
/// 2ε·s per component, below 5ε·s·√3 < 9ε·s in all: the tolerance is
/// 16ε·s.
pub fn point_error(scene: &Scene, hit: &Hit) -> (f64, f64) {
    let inst = scene.instance(hit.instance).expect("live");
    let mesh = scene.model(inst.model).expect("model").mesh();
    let local = mesh.triangle_positions(hit.triangle as usize);
    let m = inst.world_from_local.matrix3;
    let norm = [m.row(0), m.row(1), m.row(2)]
        .iter()
        .map(|r| r.abs().element_sum())
        .fold(0.0f32, f32::max);
    let biggest = local
        .iter()
        .map(|p| p.abs().max_element())
        .fold(0.0f32, f32::max);
    let s =
        inst.world_from_local.translation.abs().max_element() as f64 + norm as f64 * biggest as f64;
    let distance = distance_to_triangle(
        hit.point.as_dvec3(),
        world_corners(scene, hit.instance, hit.triangle),
    );
    (distance, 16.0 * f32::EPSILON as f64 * s)
}
