//! The cross-check: raypick's closest hits against Embree's on the same rays
//! (feature `embree`).
//!
//! Five classes of rays, `rays` of each:
//! - [`RayClass::Random`]: origins uniform in the scene box enlarged 1.5×;
//!   half aimed at a uniform point of a uniform triangle of a uniform
//!   instance, half in a uniform direction (mostly misses);
//! - [`RayClass::Camera`]: a perspective pixel grid from a camera framing the
//!   scene's bounding sphere;
//! - [`RayClass::Orthographic`]: orthographic pixel grids looking exactly
//!   along `−z`, `+x` (from 2 scene radii), `−y` and `+z` (from 80: far,
//!   yet within D/s ≤ 1e3 where Embree's f32 instance inverse stays close):
//!   axis-aligned rays, a known BVH trap (obvhs's own slab test clamps
//!   `1/0` to `2^23`);
//! - [`RayClass::Edge`] / [`RayClass::Vertex`]: from random points on a
//!   sphere around the scene, aimed exactly (in f64, rounded once) at a
//!   random point of an edge shared by two triangles of a mesh, or at a
//!   vertex shared by several. Sharing is by position bits, so meshes with
//!   split vertices count their seams too.
//!
//! Each ray is cast by raypick with the watertight kernel and, separately,
//! with Möller–Trumbore, and by [`EmbreeScene::cast_ray`], all with
//! `t ∈ [0, ∞]`. Hit/miss, instance and triangle decide agreement; on
//! agreeing hits the report keeps the largest relative `t` difference and
//! the largest `|Δu|`, `|Δv|`, leaving out (and counting) *grazing* hits,
//! where the ray meets the triangle's plane within about 87° of its normal
//! (`|cos θ| <` [`GRAZING_COS`]): there `t`, `u` and `v` move by `δ/|cos θ|`
//! for a rounding `δ` of the ray, which measures the ray, not the engines.
//!
//! # Ties
//!
//! A hit is *near an edge* when its barycentric distance to an edge is below
//! the larger of [`TIE_BARYCENTRIC`] and the rounding band
//! `TIE_ULPS · ε · S / (|cos θ| · h)`: `ε` is f32's epsilon, `h` the
//! triangle's world height over that edge, and
//! `S = cond(M) · (|o| + |T|) + |p|` the magnitude rounded when the ray
//! enters the instance (`M` its linear part, `T` its translation, `o` the
//! ray origin, `p` the hit point; Embree applies an f32 inverse to `o`, so
//! its error grows with `|o|`). A disagreement is a **tie**,
//! counted apart, when rounding may legitimately decide it:
//! - both sides hit triangles whose planes meet the ray at the same `t`
//!   within [`TIE_SAME_T`] relative (coincident or coplanar geometry), or
//!   both hits are near an edge (the two sides of a shared edge);
//! - otherwise the closer hit (or the only one) is near an edge that the
//!   other side passed: a leak through a shared edge or vertex, or a
//!   silhouette edge clipped by one side only. Leaks that can be told apart
//!   (the leaking side met the same instance farther on, and the f64 oracle
//!   confirms the surface) are counted per side
//!   ([`ClassReport::raypick_leaks`], [`ClassReport::embree_leaks`]).
//!
//! Every other disagreement is listed, with the f64 brute-force answer
//! ([`Disagreement::oracle`]) to say which side was right.
//!
//! # Precision
//!
//! Agreeing, non-grazing hits must match within [`T_TOLERANCE`] relative in
//! `t` and [`UV_TOLERANCE`] in `u`, `v`, unless the hit's own rounding band
//! is wider (`band / (t·|d|)` for `t`, `band / h_min` for `u`, `v`, with the
//! band above): f32 engines cannot do better on a small triangle seen from
//! far at a glancing angle, and both engines' distance to the f64 answer is
//! of that size there. Hits outside both are listed as
//! [`ClassReport::imprecise`]. [`CrosscheckReport::passed`] asks for no
//! listed disagreement and no imprecise hit.

use std::collections::HashMap;
use std::fmt;

use glam::{DAffine3, DVec3, Vec3};

use crate::rng::Rng;

use crate::embree::EmbreeScene;
use raypick::{Camera, Projection};
use raypick::{Hit, RayHit};
use raypick::{Instance, InstanceId, Scene};
use raypick::{Kernel, Ray, RayCastSettings};

/// Barycentric distance to an edge (`min(u, v, 1 − u − v)`) under which a
/// hit is always near it: about 84 ulps of 1.0, above the few ulps by which
/// two f32 kernels round the side of an edge differently on a well-shaped
/// triangle near the origin, and 10× below the `1e-4` within which agreeing
/// hits must match.
pub const TIE_BARYCENTRIC: f32 = 1e-5;

/// Ulps of the rounded magnitude `S` (see the module docs) that an engine
/// may be off by where a ray meets a triangle: the ray's entry into the
/// instance (a 3×3 product and a sum, a few roundings in each engine), the
/// kernel's edge functions or cross products (a few more), with a factor 2
/// of margin for two engines rounding in opposite directions.
pub const TIE_ULPS: f64 = 16.0;

/// Relative `t` within which agreeing hits must match (the target),
/// unless the hit's rounding band is wider.
pub const T_TOLERANCE: f64 = 1e-5;

/// `|Δu|`, `|Δv|` within which agreeing hits must match (the issue's
/// target), unless the hit's rounding band (over its smallest height) is
/// wider.
pub const UV_TOLERANCE: f64 = 1e-4;

/// `|cos θ|` between the ray and the triangle's normal under which a hit is
/// grazing (θ > 87°) and left out of the error maxima.
pub const GRAZING_COS: f64 = 0.05;

/// Relative `t` within which the f64 oracle's hit confirms the surface at
/// a hit near an edge (see [`ClassReport::raypick_leaks`]): f32 engines get
/// `t` to a few ulps times the conditioning, far inside this.
pub const LEAK_SAME_T: f64 = 1e-5;

/// Relative difference of the f64 ray/plane `t` of two triangles under which
/// hitting either is a tie: coincident or coplanar triangles (duplicated
/// instances, overlapping soups) meet the ray at the same depth, and then
/// which one is "closest" is decided by ulps.
pub const TIE_SAME_T: f64 = 1e-6;

/// A kind of ray in the cross-check.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum RayClass {
    /// Random origins in the enlarged scene box, aimed at triangles or in
    /// random directions.
    Random,
    /// Perspective pixel grid.
    Camera,
    /// Axis-aligned orthographic pixel grids.
    Orthographic,
    /// Aimed exactly at shared edges.
    Edge,
    /// Aimed exactly at shared vertices.
    Vertex,
}

impl RayClass {
    /// Every class, in report order.
    pub const ALL: [RayClass; 5] = [
        Self::Random,
        Self::Camera,
        Self::Orthographic,
        Self::Edge,
        Self::Vertex,
    ];

    /// Lower-case name for tables and JSON.
    pub fn name(self) -> &'static str {
        match self {
            Self::Random => "random",
            Self::Camera => "camera",
            Self::Orthographic => "ortho",
            Self::Edge => "edge",
            Self::Vertex => "vertex",
        }
    }
}

/// The fields of one side's answer that the cross-check compares.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct HitSummary {
    /// Instance hit.
    pub instance: InstanceId,
    /// Mesh triangle index.
    pub triangle: u32,
    /// Ray parameter.
    pub t: f32,
    /// Barycentric weight of `v1`.
    pub u: f32,
    /// Barycentric weight of `v2`.
    pub v: f32,
}

impl HitSummary {
    /// `min(u, v, 1 − u − v)`: 0 on an edge.
    pub fn edge_distance(&self) -> f32 {
        self.u.min(self.v).min(1.0 - self.u - self.v)
    }
}

impl From<&Hit> for HitSummary {
    fn from(h: &Hit) -> Self {
        Self {
            instance: h.instance,
            triangle: h.triangle,
            t: h.t,
            u: h.u,
            v: h.v,
        }
    }
}

impl From<&RayHit> for HitSummary {
    fn from(h: &RayHit) -> Self {
        Self {
            instance: h.instance,
            triangle: h.triangle,
            t: h.t,
            u: h.u,
            v: h.v,
        }
    }
}

impl fmt::Display for HitSummary {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(
            f,
            "instance {} triangle {} t={:e} u={:e} v={:e}",
            self.instance.0, self.triangle, self.t, self.u, self.v
        )
    }
}

/// A listed case (a non-tie disagreement, or an imprecise agreeing hit),
/// with everything needed to replay it.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Disagreement {
    /// The ray's class.
    pub class: RayClass,
    /// raypick's kernel.
    pub kernel: Kernel,
    /// The world ray (cast with `t ∈ [0, ∞]`).
    pub ray: Ray,
    /// raypick's answer.
    pub raypick: Option<HitSummary>,
    /// Embree's answer.
    pub embree: Option<HitSummary>,
    /// The f64 brute-force closest hit (Möller–Trumbore without epsilon on
    /// world corners computed in f64): which side was right.
    pub oracle: Option<HitSummary>,
}

impl fmt::Display for Disagreement {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let side = |h: &Option<HitSummary>| h.map_or("miss".to_string(), |h| h.to_string());
        write!(
            f,
            "{}/{}: origin {:?} direction {:?}: raypick {} | embree {} | f64 {}",
            self.class.name(),
            self.kernel.name(),
            self.ray.origin.to_array(),
            self.ray.direction.to_array(),
            side(&self.raypick),
            side(&self.embree),
            side(&self.oracle)
        )
    }
}

/// One row of the report: a ray class under one raypick kernel.
#[derive(Clone, Debug, PartialEq)]
pub struct ClassReport {
    /// The ray class.
    pub class: RayClass,
    /// raypick's kernel.
    pub kernel: Kernel,
    /// Rays cast.
    pub rays: usize,
    /// Same answer: both missed, or both hit the same (instance, triangle).
    pub agree: usize,
    /// Of `agree`, how many were hits.
    pub agree_hits: usize,
    /// Of `agree_hits`, how many were grazing (left out of the maxima).
    pub grazing: usize,
    /// Disagreements classified as ties (see the module docs).
    pub ties: usize,
    /// Of `ties`: raypick leaked. Embree hit closer, near an edge; raypick
    /// hit the same instance farther on (it slipped through and met the
    /// far side); and the f64 oracle confirms that the ray crosses the
    /// surface where Embree hit (hits on that instance within
    /// [`LEAK_SAME_T`] relative of Embree's `t`, all entering or all
    /// leaving). A side that sees nothing at all, or passes a silhouette
    /// edge the ray only touches, makes a tie that is not counted here (a
    /// leak through an open mesh is among those: without topology it cannot
    /// be told from a touch).
    pub raypick_leaks: usize,
    /// Of `ties`: Embree leaked, as above with the sides swapped.
    pub embree_leaks: usize,
    /// Every other disagreement.
    pub disagreements: Vec<Disagreement>,
    /// Agreeing, non-grazing hits whose `t` differs by more than
    /// [`T_TOLERANCE`] relative or whose `u` or `v` by more than
    /// [`UV_TOLERANCE`], and by more than the hit's rounding band (see the
    /// module docs).
    pub imprecise: Vec<Disagreement>,
    /// Largest `|t_raypick − t_embree| / |t_embree|` on agreeing,
    /// non-grazing hits.
    pub max_rel_t: f64,
    /// Largest `|u_raypick − u_embree|` on agreeing, non-grazing hits.
    pub max_du: f64,
    /// Largest `|v_raypick − v_embree|` on agreeing, non-grazing hits.
    pub max_dv: f64,
    /// 99.9th percentile (nearest rank) of the relative `t` difference on
    /// agreeing, non-grazing hits.
    pub p999_rel_t: f64,
    /// 99.9th percentile of `|Δu|` on agreeing, non-grazing hits.
    pub p999_du: f64,
    /// 99.9th percentile of `|Δv|` on agreeing, non-grazing hits.
    pub p999_dv: f64,
}

impl ClassReport {
    /// The kernel's name for tables and JSON: `"watertight"` or `"mt"`.
    pub fn kernel_name(&self) -> &'static str {
        self.kernel.name()
    }

    fn new(class: RayClass, kernel: Kernel) -> Self {
        Self {
            class,
            kernel,
            rays: 0,
            agree: 0,
            agree_hits: 0,
            grazing: 0,
            ties: 0,
            raypick_leaks: 0,
            embree_leaks: 0,
            disagreements: Vec::new(),
            imprecise: Vec::new(),
            max_rel_t: 0.0,
            max_du: 0.0,
            max_dv: 0.0,
            p999_rel_t: 0.0,
            p999_du: 0.0,
            p999_dv: 0.0,
        }
    }
}

/// The cross-check's result: one row per (class, kernel).
#[derive(Clone, Debug, PartialEq)]
pub struct CrosscheckReport {
    /// The seed the rays came from.
    pub seed: u64,
    /// Live instances.
    pub instances: usize,
    /// Triangles over live instances.
    pub triangles: usize,
    /// Rows: every class under the watertight kernel, then under
    /// Möller–Trumbore.
    pub rows: Vec<ClassReport>,
}

impl CrosscheckReport {
    /// The row of a class and kernel.
    pub fn row(&self, class: RayClass, kernel: Kernel) -> Option<&ClassReport> {
        self.rows
            .iter()
            .find(|r| r.class == class && r.kernel == kernel)
    }

    /// Rows of one kernel.
    pub fn rows_of(&self, kernel: Kernel) -> impl Iterator<Item = &ClassReport> {
        self.rows.iter().filter(move |r| r.kernel == kernel)
    }

    /// Non-tie disagreements over every row.
    pub fn disagreements(&self) -> usize {
        self.rows.iter().map(|r| r.disagreements.len()).sum()
    }

    /// Imprecise agreeing hits over every row.
    pub fn imprecise(&self) -> usize {
        self.rows.iter().map(|r| r.imprecise.len()).sum()
    }

    /// `true` when no row has a non-tie disagreement or an imprecise hit
    /// (what the CLI's exit status reports).
    pub fn passed(&self) -> bool {
        self.disagreements() == 0 && self.imprecise() == 0
    }

    /// The largest relative `t` difference and `|Δu|`, `|Δv|` over the rows
    /// of one kernel.
    pub fn max_errors(&self, kernel: Kernel) -> (f64, f64, f64) {
        self.rows_of(kernel).fold((0.0, 0.0, 0.0), |(t, u, v), r| {
            (t.max(r.max_rel_t), u.max(r.max_du), v.max(r.max_dv))
        })
    }
}

/// Rows of disagreements printed by `Display` (the struct keeps all).
const LISTED: usize = 50;

impl fmt::Display for CrosscheckReport {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        writeln!(
            f,
            "crosscheck against Embree (robust): {} instances, {} triangles, seed {}",
            self.instances, self.triangles, self.seed
        )?;
        writeln!(
            f,
            "ties: hits within max({TIE_BARYCENTRIC:e}, {TIE_ULPS} ulps of the rounded magnitude / |cos θ|) \
             (barycentric) of an edge, or the same plane t within {TIE_SAME_T:e} relative"
        )?;
        writeln!(
            f,
            "imprecise: agreeing hits off by more than {T_TOLERANCE:e} in t (relative) or \
             {UV_TOLERANCE:e} in u, v, and by more than their rounding band"
        )?;
        writeln!(
            f,
            "maxima and percentiles leave out {} grazing hits (|cos θ| < {GRAZING_COS})",
            self.rows.iter().map(|r| r.grazing).sum::<usize>()
        )?;
        writeln!(
            f,
            "{:<7} {:<10} {:>7} {:>7} {:>6} {:>8} {:>8} {:>9} {:>9} {:>10} {:>9} {:>9} {:>10} {:>9} {:>9}",
            "class",
            "kernel",
            "rays",
            "agree",
            "ties",
            "rp-leak",
            "em-leak",
            "disagree",
            "imprecise",
            "max rel t",
            "max |Δu|",
            "max |Δv|",
            "p999 rel t",
            "p999 |Δu|",
            "p999 |Δv|"
        )?;
        for r in &self.rows {
            writeln!(
                f,
                "{:<7} {:<10} {:>7} {:>7} {:>6} {:>8} {:>8} {:>9} {:>9} {:>10.2e} {:>9.2e} {:>9.2e} {:>10.2e} {:>9.2e} {:>9.2e}",
                r.class.name(),
                r.kernel.name(),
                r.rays,
                r.agree,
                r.ties,
                r.raypick_leaks,
                r.embree_leaks,
                r.disagreements.len(),
                r.imprecise.len(),
                r.max_rel_t,
                r.max_du,
                r.max_dv,
                r.p999_rel_t,
                r.p999_du,
                r.p999_dv
            )?;
        }
        for (label, list) in [
            (
                "DISAGREE",
                self.rows
                    .iter()
                    .flat_map(|r| &r.disagreements)
                    .collect::<Vec<_>>(),
            ),
            (
                "IMPRECISE",
                self.rows.iter().flat_map(|r| &r.imprecise).collect(),
            ),
        ] {
            for d in list.iter().take(LISTED) {
                writeln!(f, "{label} {d}")?;
            }
            if list.len() > LISTED {
                writeln!(f, "… and {} more {label}", list.len() - LISTED)?;
            }
        }
        Ok(())
    }
}

/// Builds an [`EmbreeScene`] of `scene` and runs [`crosscheck_with`]:
/// `rays` rays of each [`RayClass`] from `seed`.
///
/// # Panics
///
/// When Embree cannot build the scene (see [`EmbreeScene::from_scene`]);
/// build with [`EmbreeScene::try_new`] and call [`crosscheck_with`] to
/// handle that instead.
pub fn crosscheck(scene: &Scene, rays: usize, seed: u64) -> CrosscheckReport {
    crosscheck_with(scene, &EmbreeScene::from_scene(scene), rays, seed)
}

/// Cross-checks `scene` against an Embree scene built from it (or, to test
/// the check itself, from something else): `rays` rays of each
/// [`RayClass`], generated from `seed`.
pub fn crosscheck_with(
    scene: &Scene,
    embree: &EmbreeScene,
    rays: usize,
    seed: u64,
) -> CrosscheckReport {
    crosscheck_with_progress(scene, embree, rays, seed, |_, _| {})
}

/// [`crosscheck_with`], calling `progress(done, total)` after each ray
/// (`total` is `rays` times the number of ray classes).
pub fn crosscheck_with_progress(
    scene: &Scene,
    embree: &EmbreeScene,
    rays: usize,
    seed: u64,
    mut progress: impl FnMut(usize, usize),
) -> CrosscheckReport {
    let total = rays * RayClass::ALL.len();
    let mut done = 0;
    let targets = Targets::new(scene);
    let mut rng = Rng::new(seed);
    let kernels = [Kernel::Watertight, Kernel::MollerTrumbore];
    let mut rows: Vec<ClassReport> = kernels
        .iter()
        .flat_map(|&k| RayClass::ALL.map(|c| ClassReport::new(c, k)))
        .collect();
    let mut samples = vec![Vec::new(); rows.len()];
    for (ci, class) in RayClass::ALL.into_iter().enumerate() {
        for ray in targets.rays(class, rays, &mut rng) {
            let e = embree.cast_ray(&ray, 0.0, f32::INFINITY);
            for (ki, &kernel) in kernels.iter().enumerate() {
                let settings = RayCastSettings::default().with_kernel(kernel);
                let r = scene.cast_ray(&ray, &settings);
                let i = ki * RayClass::ALL.len() + ci;
                compare(
                    scene,
                    &mut rows[i],
                    &mut samples[i],
                    ray,
                    r.as_ref(),
                    e.as_ref(),
                );
            }
            done += 1;
            progress(done, total);
        }
    }
    for (row, samples) in rows.iter_mut().zip(&samples) {
        [row.p999_rel_t, row.p999_du, row.p999_dv] =
            [0, 1, 2].map(|k| percentile_999(samples.iter().map(|s| s[k])));
    }
    CrosscheckReport {
        seed,
        instances: scene.instances().count(),
        triangles: scene.instanced_triangles(),
        rows,
    }
}

fn compare(
    scene: &Scene,
    row: &mut ClassReport,
    samples: &mut Vec<[f64; 3]>,
    ray: Ray,
    raypick: Option<&Hit>,
    embree: Option<&RayHit>,
) {
    row.rays += 1;
    let (r, e) = (raypick.map(HitSummary::from), embree.map(HitSummary::from));
    let geometry = |h: &HitSummary| HitGeometry::new(scene, &ray, h);
    let near_edge = |h: &HitSummary| geometry(h).is_some_and(|g| g.near_edge(h));
    let tie = match (&r, &e) {
        (None, None) => {
            row.agree += 1;
            return;
        }
        (Some(a), Some(b)) if (a.instance, a.triangle) == (b.instance, b.triangle) => {
            row.agree += 1;
            row.agree_hits += 1;
            if geometry(a).is_none_or(|g| g.cos < GRAZING_COS) {
                row.grazing += 1;
                return;
            }
            let rel_t = (a.t as f64 - b.t as f64).abs() / (b.t.abs() as f64).max(f64::MIN_POSITIVE);
            let (du, dv) = (
                (a.u as f64 - b.u as f64).abs(),
                (a.v as f64 - b.v as f64).abs(),
            );
            row.max_rel_t = row.max_rel_t.max(rel_t);
            row.max_du = row.max_du.max(du);
            row.max_dv = row.max_dv.max(dv);
            samples.push([rel_t, du, dv]);
            if let Some(g) = geometry(a) {
                let band_t = g.band / (b.t.abs() as f64 * g.direction_length);
                let band_uv = g.band / g.heights.iter().copied().fold(f64::INFINITY, f64::min);
                if rel_t > T_TOLERANCE.max(band_t) || du.max(dv) > UV_TOLERANCE.max(band_uv) {
                    row.imprecise.push(Disagreement {
                        class: row.class,
                        kernel: row.kernel,
                        ray,
                        raypick: r,
                        embree: e,
                        oracle: oracle_closest(scene, &ray),
                    });
                }
            }
            return;
        }
        (Some(a), Some(b)) => {
            let (ta, tb) = (
                geometry(a).map(|g| g.plane_t),
                geometry(b).map(|g| g.plane_t),
            );
            let same_t = match (ta, tb) {
                (Some(ta), Some(tb)) => (ta - tb).abs() <= TIE_SAME_T * ta.abs().max(tb.abs()),
                _ => false,
            };
            if same_t || (near_edge(a) && near_edge(b)) {
                true
            } else if a.t <= b.t {
                let tie = near_edge(a);
                row.embree_leaks += (tie && leak_confirmed(scene, &ray, a, b)) as usize;
                tie
            } else {
                let tie = near_edge(b);
                row.raypick_leaks += (tie && leak_confirmed(scene, &ray, b, a)) as usize;
                tie
            }
        }
        // One side saw nothing: a touch, or a leak through an open mesh,
        // which the oracle cannot tell apart; a tie, not counted as a leak.
        (Some(a), None) => near_edge(a),
        (None, Some(b)) => near_edge(b),
    };
    if tie {
        row.ties += 1;
    } else {
        row.disagreements.push(Disagreement {
            class: row.class,
            kernel: row.kernel,
            ray,
            raypick: r,
            embree: e,
            oracle: oracle_closest(scene, &ray),
        });
    }
}

/// The 99.9th percentile (nearest rank; 0 for no samples).
fn percentile_999(values: impl Iterator<Item = f64>) -> f64 {
    let mut v: Vec<f64> = values.collect();
    if v.is_empty() {
        return 0.0;
    }
    v.sort_unstable_by(f64::total_cmp);
    let rank = ((v.len() as f64 * 0.999).ceil() as usize).clamp(1, v.len());
    v[rank - 1]
}

/// A hit's triangle in world space (f64) and what the tie rules need of it.
struct HitGeometry {
    /// `|cos θ|` between the ray and the triangle's normal.
    cos: f64,
    /// The f64 parameter at which the ray meets the triangle's plane.
    plane_t: f64,
    /// The rounding band in world length, before the division by `h`.
    band: f64,
    /// `|d|`, to turn the band into a relative `t`.
    direction_length: f64,
    /// World heights over the edges opposite `v1`, `v2`, `v0` (the edges
    /// that `u`, `v` and `1 − u − v` measure the distance to).
    heights: [f64; 3],
}

impl HitGeometry {
    /// `None` for a hit on an unknown instance or triangle, or a degenerate
    /// triangle.
    fn new(scene: &Scene, ray: &Ray, h: &HitSummary) -> Option<Self> {
        let inst = scene.instance(h.instance)?;
        let mesh = scene.model(inst.model)?.mesh();
        if h.triangle as usize >= mesh.triangles().len() {
            return None;
        }
        let m = daffine(inst);
        let [a, b, c] = mesh
            .triangle_positions(h.triangle as usize)
            .map(|p| m.transform_point3(p.as_dvec3()));
        let n = (b - a).cross(c - a);
        let double_area = n.length();
        if double_area.is_nan() || double_area <= 0.0 {
            return None;
        }
        let (o, d) = (ray.origin.as_dvec3(), ray.direction.as_dvec3());
        let plane_t = n.dot(a - o) / n.dot(d);
        let cos = (n.dot(d) / (double_area * d.length())).abs();
        let w = 1.0 - h.u as f64 - h.v as f64;
        let p = a * w + b * h.u as f64 + c * h.v as f64;
        let cond = m
            .matrix3
            .to_cols_array()
            .iter()
            .map(|x| x * x)
            .sum::<f64>()
            .sqrt()
            * m.matrix3
                .inverse()
                .to_cols_array()
                .iter()
                .map(|x| x * x)
                .sum::<f64>()
                .sqrt();
        let magnitude = cond * (o.length() + m.translation.length()) + p.length();
        let band = TIE_ULPS * f32::EPSILON as f64 * magnitude / cos;
        let heights = [(c - a), (b - a), (c - b)].map(|e| double_area / e.length());
        Some(Self {
            cos,
            plane_t,
            band,
            direction_length: d.length(),
            heights,
        })
    }

    fn near_edge(&self, h: &HitSummary) -> bool {
        let bary = [h.u as f64, h.v as f64, 1.0 - h.u as f64 - h.v as f64];
        bary.iter()
            .zip(self.heights)
            .any(|(&b, height)| b < (TIE_BARYCENTRIC as f64).max(self.band / height))
    }
}

/// The f64 brute-force closest hit: Möller–Trumbore without any epsilon on
/// every triangle of every instance with a non-zero mask, world corners
/// transformed in f64. Only run for disagreements.
fn oracle_closest(scene: &Scene, ray: &Ray) -> Option<HitSummary> {
    let mut best: Option<(f64, HitSummary)> = None;
    oracle_hits(
        scene,
        ray,
        |_| true,
        |t, _, h| {
            if best.as_ref().is_none_or(|(bt, _)| t < *bt) {
                best = Some((t, h));
            }
        },
    );
    best.map(|(_, h)| h)
}

/// Whether `closer`, a hit near an edge, and `farther`, the other side's
/// answer, mark a leak of the other side: `farther` lies on the same
/// instance (the ray went on through it and met it again, as a ray through
/// a closed mesh does when it slips between two triangles), and the f64
/// oracle, on that instance, hits within [`LEAK_SAME_T`] relative of
/// `closer.t` (the surface is really there) without both entering and
/// leaving within that window (a ray within rounding of a silhouette edge
/// only touches the mesh there: passing it is a tie).
fn leak_confirmed(scene: &Scene, ray: &Ray, closer: &HitSummary, farther: &HitSummary) -> bool {
    if farther.instance != closer.instance {
        return false;
    }
    let (mut front, mut back) = (false, false);
    let t0 = closer.t as f64;
    oracle_hits(
        scene,
        ray,
        |id| id == closer.instance,
        |t, front_face, _| {
            if (t - t0).abs() <= LEAK_SAME_T * t0.abs() {
                front |= front_face;
                back |= !front_face;
            }
        },
    );
    front != back
}

/// Visits every f64 hit `(t, front_face, summary)` on the instances
/// `filter` accepts (mask non-zero): Möller–Trumbore without any epsilon,
/// edges inclusive, `t ≥ 0`, world corners transformed in f64.
fn oracle_hits(
    scene: &Scene,
    ray: &Ray,
    filter: impl Fn(InstanceId) -> bool,
    mut visit: impl FnMut(f64, bool, HitSummary),
) {
    let (o, d) = (ray.origin.as_dvec3(), ray.direction.as_dvec3());
    for (id, inst) in scene.instances() {
        if inst.mask == 0 || !filter(id) {
            continue;
        }
        let Some(model) = scene.model(inst.model) else {
            continue;
        };
        let mesh = model.mesh();
        let m = daffine(inst);
        for tri in 0..mesh.triangles().len() {
            let [a, b, c] = mesh
                .triangle_positions(tri)
                .map(|p| m.transform_point3(p.as_dvec3()));
            let (e1, e2) = (b - a, c - a);
            let p = d.cross(e2);
            let det = e1.dot(p);
            if det == 0.0 {
                continue;
            }
            let s = o - a;
            let u = s.dot(p) / det;
            let q = s.cross(e1);
            let v = d.dot(q) / det;
            let t = e2.dot(q) / det;
            if u >= 0.0 && v >= 0.0 && u + v <= 1.0 && t >= 0.0 {
                let summary = HitSummary {
                    instance: id,
                    triangle: tri as u32,
                    t: t as f32,
                    u: u as f32,
                    v: v as f32,
                };
                // det = −dot(d, e1 × e2): positive when the ray meets the
                // front of the world winding.
                visit(t, det > 0.0, summary);
            }
        }
    }
}

fn daffine(inst: &Instance) -> DAffine3 {
    DAffine3 {
        matrix3: inst.world_from_local.matrix3.as_dmat3(),
        translation: inst.world_from_local.translation.as_dvec3(),
    }
}

/// A position's bit pattern: equal keys are the same f32 point.
type PositionKey = [u32; 3];

/// What the generators aim at: the live instances, each model's shared
/// edges and vertices, and the scene's bounds.
struct Targets<'a> {
    scene: &'a Scene,
    instances: Vec<(InstanceId, &'a Instance)>,
    /// Per model: edges shared by two or more triangles, model space.
    shared_edges: Vec<Vec<[Vec3; 2]>>,
    /// Per model: vertices shared by two or more triangles, model space.
    shared_vertices: Vec<Vec<Vec3>>,
    center: DVec3,
    /// Half extent of the scene box (each axis at least a quarter of the
    /// largest, so flat scenes still get a volume of origins).
    half: DVec3,
    /// Radius of the sphere around the box.
    radius: f64,
}

impl<'a> Targets<'a> {
    fn new(scene: &'a Scene) -> Self {
        let instances: Vec<_> = scene.instances().collect();
        let mut shared_edges = Vec::new();
        let mut shared_vertices = Vec::new();
        for model in scene.models() {
            let mesh = model.mesh();
            let key = |p: Vec3| p.to_array().map(f32::to_bits);
            let mut edges: HashMap<(PositionKey, PositionKey), (usize, [Vec3; 2])> = HashMap::new();
            let mut vertices: HashMap<PositionKey, (usize, Vec3)> = HashMap::new();
            for i in 0..mesh.triangles().len() {
                let p = mesh.triangle_positions(i);
                for k in 0..3 {
                    let (a, b) = (p[k], p[(k + 1) % 3]);
                    let (ka, kb) = (key(a), key(b));
                    let e = if ka <= kb { (ka, kb) } else { (kb, ka) };
                    edges.entry(e).or_insert((0, [a, b])).0 += 1;
                    vertices.entry(ka).or_insert((0, a)).0 += 1;
                }
            }
            let mut e: Vec<_> = edges.into_iter().filter(|(_, (n, _))| *n >= 2).collect();
            let mut v: Vec<_> = vertices.into_iter().filter(|(_, (n, _))| *n >= 2).collect();
            // HashMap order is random per process: sort so a seed replays.
            e.sort_unstable_by_key(|(k, _)| *k);
            v.sort_unstable_by_key(|(k, _)| *k);
            shared_edges.push(e.into_iter().map(|(_, (_, ab))| ab).collect());
            shared_vertices.push(v.into_iter().map(|(_, (_, p))| p).collect());
        }
        let b = scene.world_bounds();
        let (center, half) = if b.is_valid() {
            let h = ((b.max - b.min) * 0.5).as_dvec3();
            (
                b.center().as_dvec3(),
                h.max(DVec3::splat(h.max_element() * 0.25)),
            )
        } else {
            (DVec3::ZERO, DVec3::ONE)
        };
        Self {
            scene,
            instances,
            shared_edges,
            shared_vertices,
            center,
            half,
            radius: half.length(),
        }
    }

    fn rays(&self, class: RayClass, n: usize, rng: &mut Rng) -> Vec<Ray> {
        if self.instances.is_empty() || !(self.radius > 0.0 && self.radius.is_finite()) {
            return Vec::new();
        }
        match class {
            RayClass::Random => (0..n).filter_map(|i| self.random_ray(i, rng)).collect(),
            RayClass::Camera => {
                // Far enough that the bounding sphere fills a 45° view.
                let fov = 45f64.to_radians();
                let distance = self.radius / (fov * 0.5).sin() * 1.05;
                let dir = DVec3::new(0.48, 0.36, 0.8).normalize();
                let eye = self.center + dir * distance;
                let projection = Projection::Perspective { fov_y: fov as f32 };
                self.grid(eye, Vec3::Y, projection, n)
            }
            RayClass::Orthographic => {
                let projection = Projection::Orthographic {
                    height: (2.1 * self.radius) as f32,
                };
                // Near and far views: far from the camera an origin lies
                // within t·2⁻²³ of node faces, where axis-aligned rays
                // once went wrong in obvhs's own slab test.
                let views = [
                    (DVec3::Z, 2.0, Vec3::Y),
                    (DVec3::NEG_X, 2.0, Vec3::Y),
                    (DVec3::Y, 80.0, Vec3::Z),
                    (DVec3::NEG_Z, 80.0, Vec3::Y),
                ];
                let mut rays = Vec::with_capacity(n);
                for (i, (axis, distance, up)) in views.into_iter().enumerate() {
                    let count = n * (i + 1) / views.len() - n * i / views.len();
                    let eye = self.center + axis * distance * self.radius;
                    rays.extend(self.grid(eye, up, projection, count));
                }
                rays
            }
            RayClass::Edge => self.aimed_rays(n, rng, &self.shared_edges, |[a, b], s| {
                a.as_dvec3().lerp(b.as_dvec3(), s)
            }),
            RayClass::Vertex => self.aimed_rays(n, rng, &self.shared_vertices, |p, _| p.as_dvec3()),
        }
    }

    fn random_ray(&self, i: usize, rng: &mut Rng) -> Option<Ray> {
        let origin = rng.in_box(self.center, self.half * 1.5).as_vec3();
        let direction = if i % 2 == 0 {
            let (_, inst) = self.instances[rng.below(self.instances.len())];
            let mesh = self.scene.model(inst.model)?.mesh();
            let tri = rng.below(mesh.triangles().len());
            let m = daffine(inst);
            let [a, b, c] = mesh
                .triangle_positions(tri)
                .map(|p| m.transform_point3(p.as_dvec3()));
            // Uniform on the triangle: fold the unit square.
            let (mut s, mut t) = (rng.f64(), rng.f64());
            if s + t > 1.0 {
                (s, t) = (1.0 - s, 1.0 - t);
            }
            let target = a + (b - a) * s + (c - a) * t;
            (target - origin.as_dvec3()).as_vec3()
        } else {
            rng.unit().as_vec3()
        };
        let ray = Ray::new(origin, direction);
        ray.is_valid().then_some(ray)
    }

    /// A pixel grid of about `n` rays (the first `n` of a near-square grid),
    /// from `eye` looking at the scene's centre.
    fn grid(&self, eye: DVec3, up: Vec3, projection: Projection, n: usize) -> Vec<Ray> {
        let Ok(camera) = Camera::look_at(eye.as_vec3(), self.center.as_vec3(), up, projection)
        else {
            return Vec::new();
        };
        let w = (n as f64).sqrt().ceil().max(1.0) as u32;
        let h = (n as u32).div_ceil(w).max(1);
        (0..n as u32)
            .map(|k| camera.ray_through_pixel((k % w) as f32 + 0.5, (k / w) as f32 + 0.5, w, h))
            .filter(Ray::is_valid)
            .collect()
    }

    /// Rays from random points on a sphere of twice the scene's radius,
    /// aimed exactly at `point(target, s)` (model space, `s` uniform in
    /// [0, 1)) of a random target of a random instance, transformed to world
    /// space in f64 and rounded once.
    fn aimed_rays<T: Copy>(
        &self,
        n: usize,
        rng: &mut Rng,
        targets: &[Vec<T>],
        point: impl Fn(T, f64) -> DVec3,
    ) -> Vec<Ray> {
        let candidates: Vec<_> = self
            .instances
            .iter()
            .filter(|(_, inst)| !targets[inst.model.0 as usize].is_empty())
            .collect();
        if candidates.is_empty() {
            return Vec::new();
        }
        let mut rays = Vec::with_capacity(n);
        for _ in 0..n {
            let (_, inst) = candidates[rng.below(candidates.len())];
            let list = &targets[inst.model.0 as usize];
            let target = list[rng.below(list.len())];
            let world = daffine(inst).transform_point3(point(target, rng.f64()));
            let origin = (self.center + rng.unit() * 2.0 * self.radius).as_vec3();
            let ray = Ray::new(origin, (world - origin.as_dvec3()).as_vec3());
            if ray.is_valid() {
                rays.push(ray);
            }
        }
        rays
    }
}
