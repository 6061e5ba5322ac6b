//! The speed-versus-accuracy experiment behind `raypick accuracy`.
//!
//! A unit-radius icosphere (scaled to `radius` s) is placed at distance
//! `D` from the world origin along a random direction, the camera 4 radii
//! from it looking at it. Rays from the eye through random points of the
//! sphere's silhouette disc, and rays aimed exactly at shared edges and
//! vertices of its visible side, are picked by every [`Method`]. For each
//! method and distance, [`run`] measures:
//! - ns per pick (median over repeated passes over the same rays);
//! - the hit-point error in object radii against an f64 reference: f64
//!   Möller–Trumbore on the mesh transformed in f64 (the f32 vertices and
//!   the f32 transform taken as exact). The error is measured *on the mesh*:
//!   the method's (triangle, u, v) is mapped to world space in f64, because
//!   an f32 world point at 1e7 cannot be better than half an ulp, 0.5;
//! - the misses among rays the reference hits, and the leaks among edge-
//!   and vertex-aimed rays, which must all hit the near side: a ray that
//!   slips between two triangles goes on to hit the far side from behind
//!   (the mesh is closed and the eye outside), or misses.
//!
//! What it shows (docs/benchmarks.md has the figures): what decides accuracy is whether the large translations
//! cancel before anything is rounded, not model space versus view space.

use std::fmt;
use std::sync::{Arc, OnceLock};
use std::time::Instant;

use glam::{Affine3A, DAffine3, DVec3, Quat, Vec2, Vec3};
use raypick::idbuffer::{IdBuffer, IdBufferSettings, PixelHit};

use crate::rng::Rng;
use thiserror::Error;

use crate::idbuffer::pixel_of;
use crate::view_space::{pick_view_space, ViewSpaceFlavour};
use raypick::Mesh;
use raypick::Model;
use raypick::{Camera, CameraError, Projection};
use raypick::{InstanceId, Scene, SceneError};
use raypick::{Kernel, Ray, RayCastSettings};

/// A picking method compared by the experiment.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, serde::Serialize)]
#[serde(rename_all = "kebab-case")]
pub enum Method {
    /// [`Scene::cast_ray`] with [`Kernel::MollerTrumbore`].
    RaypickMt,
    /// [`Scene::cast_ray`] with [`Kernel::Watertight`].
    RaypickWatertight,
    /// Model-space pick with the ray origin moved by the f32 inverse matrix
    /// as a whole, `L⁻¹·o + (−L⁻¹·T)` (what Embree's instances do), then the
    /// same BVH and watertight kernel as `RaypickWatertight`: the two differ
    /// only in how the ray enters model space.
    F32Inverse,
    /// [`pick_view_space`] with [`ViewSpaceFlavour::Naive`].
    ViewNaive,
    /// [`pick_view_space`] with [`ViewSpaceFlavour::CameraRelative`].
    ViewRelative,
    /// The ID buffer's 1×1 pass ([`Scene::pick_id`]) at the ray's pixel
    /// position in an [`IMAGE`]-sized view (projected in f64, rounded to
    /// f32), its point from the pass's barycentrics.
    IdBuffer1x1,
    /// One whole [`IMAGE`]-sized ID buffer ([`Scene::render_ids`]) per pick
    /// (draw the index image when the user clicks, as editors may), read at
    /// the pixel holding the ray's position: its point is the one at that
    /// pixel's centre, up to half a pixel from the ray's.
    IdBufferFrame,
    /// Embree 3 (`RTC_SCENE_FLAG_ROBUST`), the reference implementation.
    #[cfg(feature = "embree")]
    Embree,
}

impl Method {
    /// Every method compiled in, in table order.
    pub fn all() -> Vec<Method> {
        vec![
            Method::RaypickMt,
            Method::RaypickWatertight,
            Method::F32Inverse,
            Method::ViewNaive,
            Method::ViewRelative,
            Method::IdBuffer1x1,
            Method::IdBufferFrame,
            #[cfg(feature = "embree")]
            Method::Embree,
        ]
    }

    /// The stable name used in tables, JSON and charts (`raypick-mt`,
    /// `raypick-watertight`, `f32-inverse`, `view-naive`, `view-relative`,
    /// `id-buffer-1x1`, `id-buffer-frame`, `embree`).
    pub fn name(self) -> &'static str {
        match self {
            Method::RaypickMt => "raypick-mt",
            Method::RaypickWatertight => "raypick-watertight",
            Method::F32Inverse => "f32-inverse",
            Method::ViewNaive => "view-naive",
            Method::ViewRelative => "view-relative",
            Method::IdBuffer1x1 => "id-buffer-1x1",
            Method::IdBufferFrame => "id-buffer-frame",
            #[cfg(feature = "embree")]
            Method::Embree => "embree",
        }
    }
}

impl fmt::Display for Method {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

/// What every method reports for a hit: enough to put the point on the mesh.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct MethodHit {
    /// The instance hit.
    pub instance: InstanceId,
    /// Index into the model mesh's triangle list.
    pub triangle: u32,
    /// Ray parameter in units of the ray direction.
    pub t: f32,
    /// Barycentric weight of `v1` (`P = (1 − u − v)·v0 + u·v1 + v·v2`).
    pub u: f32,
    /// Barycentric weight of `v2`.
    pub v: f32,
}

/// The f64 reference hit.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ReferenceHit {
    /// Index into the mesh's triangle list.
    pub triangle: u32,
    /// Ray parameter in units of the ray direction.
    pub t: f64,
    /// Barycentric weight of `v1`.
    pub u: f64,
    /// Barycentric weight of `v2`.
    pub v: f64,
    /// World point on the mesh, f64.
    pub point: DVec3,
}

/// Why the experiment could not be set up or its charts written.
#[derive(Debug, Error)]
pub enum AccuracyError {
    /// `D/s` must be finite and non-negative.
    #[error("distance D/s = {0} is not finite and non-negative")]
    InvalidDistance(f64),
    /// The radius must be finite and positive, and `D·s` finite in f32.
    #[error("radius {0} is not finite and positive, or D·s overflows f32")]
    InvalidRadius(f32),
    /// More than [`MAX_SUBDIVISIONS`] subdivisions.
    #[error("{0} icosphere subdivisions (at most {MAX_SUBDIVISIONS})")]
    TooManySubdivisions(u32),
    /// The object's transform was refused.
    #[error("placing the object")]
    Scene(#[source] SceneError),
    /// The camera could not be built (the object is so far that the eye
    /// rounds onto the target).
    #[error("building the camera")]
    Camera(#[source] CameraError),
    /// Embree could not build the scene.
    #[cfg(feature = "embree")]
    #[error("building the Embree scene")]
    Embree(#[source] crate::embree::EmbreeError),
    /// A chart could not be drawn or written.
    #[error("writing chart {path}")]
    Chart {
        /// The chart's path.
        path: std::path::PathBuf,
        /// The drawing or I/O error.
        #[source]
        source: Box<dyn std::error::Error + Send + Sync>,
    },
}

/// The image the ID-buffer methods draw: the command's default size.
pub const IMAGE: (u32, u32) = (800, 600);

/// Icosphere subdivisions accepted by [`FarObject::new`] (7 is 327,680
/// triangles).
pub const MAX_SUBDIVISIONS: u32 = 7;

/// A unit icosphere: the icosahedron subdivided `subdivisions` times, every
/// vertex on the unit sphere (normalised in f64, rounded once). Closed:
/// every edge is shared by exactly two triangles; counter-clockwise seen from
/// outside. `20·4^n` triangles, `10·4^n + 2` vertices.
pub fn unit_icosphere(subdivisions: u32) -> Mesh {
    let g = (1.0 + 5f64.sqrt()) / 2.0;
    let mut points: Vec<DVec3> = [
        (-1.0, g, 0.0),
        (1.0, g, 0.0),
        (-1.0, -g, 0.0),
        (1.0, -g, 0.0),
        (0.0, -1.0, g),
        (0.0, 1.0, g),
        (0.0, -1.0, -g),
        (0.0, 1.0, -g),
        (g, 0.0, -1.0),
        (g, 0.0, 1.0),
        (-g, 0.0, -1.0),
        (-g, 0.0, 1.0),
    ]
    .iter()
    .map(|&(x, y, z)| DVec3::new(x, y, z).normalize())
    .collect();
    let mut triangles: Vec<[u32; 3]> = vec![
        [0, 11, 5],
        [0, 5, 1],
        [0, 1, 7],
        [0, 7, 10],
        [0, 10, 11],
        [1, 5, 9],
        [5, 11, 4],
        [11, 10, 2],
        [10, 7, 6],
        [7, 1, 8],
        [3, 9, 4],
        [3, 4, 2],
        [3, 2, 6],
        [3, 6, 8],
        [3, 8, 9],
        [4, 9, 5],
        [2, 4, 11],
        [6, 2, 10],
        [8, 6, 7],
        [9, 8, 1],
    ];
    for _ in 0..subdivisions {
        let mut midpoints = std::collections::HashMap::new();
        let mut next = Vec::with_capacity(triangles.len() * 4);
        for [a, b, c] in triangles {
            let mut mid = |i: u32, j: u32| {
                *midpoints.entry((i.min(j), i.max(j))).or_insert_with(|| {
                    points.push(((points[i as usize] + points[j as usize]) * 0.5).normalize());
                    points.len() as u32 - 1
                })
            };
            let (ab, bc, ca) = (mid(a, b), mid(b, c), mid(c, a));
            next.extend([[a, ab, ca], [b, bc, ab], [c, ca, bc], [ab, bc, ca]]);
        }
        triangles = next;
    }
    let positions = points.iter().map(|p| p.as_vec3()).collect();
    Mesh::new(positions, triangles).expect("the icosphere is a valid mesh by construction")
}

/// Every f32 vector whose components are within `k` ulps of `v`'s (by
/// bit pattern, so across zero the neighbours may be far or not finite:
/// callers filter what they score).
fn ulp_neighbours(v: Vec3, k: i32) -> impl Iterator<Item = Vec3> {
    let step = move |x: f32, i: i32| f32::from_bits(x.to_bits().wrapping_add_signed(i));
    (-k..=k).flat_map(move |i| {
        (-k..=k).flat_map(move |j| {
            (-k..=k).map(move |l| Vec3::new(step(v.x, i), step(v.y, j), step(v.z, l)))
        })
    })
}

/// How far a candidate ray `(eye, direction)` passes from what it aims at.
type Miss = Box<dyn Fn(DVec3, DVec3) -> f64>;

/// f64 Möller–Trumbore without epsilon: `(t, u, v)` for `t ≥ 0`.
fn mt64(o: DVec3, d: DVec3, [v0, v1, v2]: [DVec3; 3]) -> Option<(f64, f64, f64)> {
    let (e1, e2) = (v1 - v0, v2 - v0);
    let p = d.cross(e2);
    let det = e1.dot(p);
    if det == 0.0 {
        return None;
    }
    let s = o - v0;
    let u = s.dot(p) / det;
    let q = s.cross(e1);
    let v = d.dot(q) / det;
    let t = e2.dot(q) / det;
    (u >= 0.0 && v >= 0.0 && u + v <= 1.0 && t >= 0.0).then_some((t, u, v))
}

/// One rung of the experiment: the object at one distance, its camera, and
/// every method ready to pick it.
pub struct FarObject {
    distance: f64,
    radius: f32,
    scene: Scene,
    instance: InstanceId,
    mesh: Arc<Mesh>,
    camera: Camera,
    /// The f32 `world_from_local`, taken as exact, in f64.
    world_from_local: DAffine3,
    /// The f32 inverse of `world_from_local`, as the engine caches it.
    local_from_world: Affine3A,
    /// The same model under the identity: [`Method::F32Inverse`] moves the
    /// ray itself and casts here.
    model_space: Scene,
    /// The ID buffer of the camera's [`IMAGE`], drawn on first need
    /// ([`Method::IdBufferFrame`] reads it; its timing draws it anew).
    frame: OnceLock<IdBuffer>,
    #[cfg(feature = "embree")]
    embree: crate::embree::EmbreeScene,
}

impl fmt::Debug for FarObject {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.debug_struct("FarObject")
            .field("distance", &self.distance)
            .field("radius", &self.radius)
            .field("triangles", &self.mesh.triangles().len())
            .field("world_from_local", &self.world_from_local)
            .finish()
    }
}

impl FarObject {
    /// An icosphere of `radius` s (`subdivisions` as in [`unit_icosphere`])
    /// with a random rotation, centred at distance `distance · s` (`distance`
    /// is `D/s`) from the origin along a random direction; the camera
    /// `4·s` from its centre in a random direction, looking at it. `seed`
    /// chooses the directions.
    pub fn new(
        distance: f64,
        radius: f32,
        subdivisions: u32,
        seed: u64,
    ) -> Result<Self, AccuracyError> {
        if !(distance.is_finite() && distance >= 0.0) {
            return Err(AccuracyError::InvalidDistance(distance));
        }
        let far = distance * radius as f64;
        if !(radius.is_finite() && radius > 0.0 && far < f32::MAX as f64 / 8.0) {
            return Err(AccuracyError::InvalidRadius(radius));
        }
        if subdivisions > MAX_SUBDIVISIONS {
            return Err(AccuracyError::TooManySubdivisions(subdivisions));
        }
        let mut rng = Rng::new(seed);
        let centre = (rng.unit() * far).as_vec3();
        let rotation = Quat::from_scaled_axis((rng.unit() * rng.f64() * 3.0).as_vec3());
        let transform =
            Affine3A::from_scale_rotation_translation(Vec3::splat(radius), rotation, centre);
        let mesh = Arc::new(unit_icosphere(subdivisions));
        let mut scene = Scene::new();
        let model = scene.add_model(Model::new(mesh.clone()));
        let instance = scene
            .add_instance(model, transform)
            .map_err(AccuracyError::Scene)?;
        let mut model_space = Scene::new();
        let local_model = model_space.add_model(Model::new(mesh.clone()));
        model_space
            .add_instance(local_model, Affine3A::IDENTITY)
            .map_err(AccuracyError::Scene)?;
        let local_from_world = scene
            .instance(instance)
            .map(|i| i.local_from_world)
            .ok_or(AccuracyError::Scene(SceneError::UnknownInstance(instance)))?;
        let towards_eye = rng.unit();
        let eye = (centre.as_dvec3() + towards_eye * 4.0 * radius as f64).as_vec3();
        let up = if towards_eye.y.abs() > 0.9 {
            Vec3::X
        } else {
            Vec3::Y
        };
        let camera = Camera::look_at(eye, centre, up, Projection::Perspective { fov_y: 0.8 })
            .map_err(AccuracyError::Camera)?;
        Ok(Self {
            distance,
            radius,
            #[cfg(feature = "embree")]
            embree: crate::embree::EmbreeScene::try_new(
                &scene,
                crate::embree::EmbreeQuality::Medium,
            )
            .map_err(AccuracyError::Embree)?,
            scene,
            instance,
            mesh,
            camera,
            world_from_local: DAffine3 {
                matrix3: transform.matrix3.as_dmat3(),
                translation: transform.translation.as_dvec3(),
            },
            local_from_world,
            model_space,
            frame: OnceLock::new(),
        })
    }

    /// `D/s`.
    pub fn distance(&self) -> f64 {
        self.distance
    }

    /// The object's radius s.
    pub fn radius(&self) -> f32 {
        self.radius
    }

    /// The scene: one instance of the icosphere.
    pub fn scene(&self) -> &Scene {
        &self.scene
    }

    /// The camera looking at the object.
    pub fn camera(&self) -> &Camera {
        &self.camera
    }

    /// The f64 world point of barycentrics `(u, v)` on mesh triangle
    /// `triangle`: the f32 corners and the f32 transform taken as exact.
    /// `None` for a triangle index out of range.
    pub fn point_on_mesh(&self, triangle: u32, u: f64, v: f64) -> Option<DVec3> {
        let [a, b, c] = self.world_corners(*self.mesh.triangles().get(triangle as usize)?);
        Some(a * (1.0 - u - v) + b * u + c * v)
    }

    /// The distance from a method's hit point to the reference point, on
    /// the mesh, in object radii. `None` for a triangle index out of range.
    pub fn error(&self, hit: &MethodHit, reference: &ReferenceHit) -> Option<f64> {
        let p = self.point_on_mesh(hit.triangle, hit.u as f64, hit.v as f64)?;
        Some(p.distance(reference.point) / self.radius as f64)
    }

    /// Whether `hit` is on the near side of the closed mesh as seen along
    /// `ray`: its triangle (f64, world winding) faces against the ray. The
    /// eye is outside, so a ray that slips between two triangles of the
    /// near side goes on to the far side and meets a triangle from behind:
    /// that is how a leak shows from outside (from inside it is a miss).
    /// `false` for a triangle index out of range.
    pub fn is_near_side(&self, hit: &MethodHit, ray: &Ray) -> bool {
        let Some(&triangle) = self.mesh.triangles().get(hit.triangle as usize) else {
            return false;
        };
        let [a, b, c] = self.world_corners(triangle);
        (b - a).cross(c - a).dot(ray.direction.as_dvec3()) < 0.0
    }

    fn world_corners(&self, triangle: [u32; 3]) -> [DVec3; 3] {
        let positions = self.mesh.positions();
        triangle.map(|i| {
            self.world_from_local
                .transform_point3(positions[i as usize].as_dvec3())
        })
    }

    /// The f64 reference: the closest hit with `t ≥ 0` over every triangle
    /// (f64 Möller–Trumbore on the f64-transformed mesh; equal `t` goes to
    /// the smaller triangle index).
    pub fn reference(&self, ray: &Ray) -> Option<ReferenceHit> {
        let (o, d) = (ray.origin.as_dvec3(), ray.direction.as_dvec3());
        let mut best: Option<ReferenceHit> = None;
        for (i, &tri) in self.mesh.triangles().iter().enumerate() {
            let corners = self.world_corners(tri);
            if let Some((t, u, v)) = mt64(o, d, corners) {
                if best.is_none_or(|b| t < b.t) {
                    let [a, b, c] = corners;
                    best = Some(ReferenceHit {
                        triangle: i as u32,
                        t,
                        u,
                        v,
                        point: a * (1.0 - u - v) + b * u + c * v,
                    });
                }
            }
        }
        best
    }

    /// `n` rays from the eye through random points of the silhouette disc
    /// (uniform over the disc of radius 0.9·s through the centre, facing the
    /// eye: inside the mesh's outline, so the reference hits them all).
    pub fn disc_rays(&self, n: usize, seed: u64) -> Vec<Ray> {
        let mut rng = Rng::new(seed);
        let eye = self.camera.world_from_view().translation;
        let centre = self.world_from_local.translation;
        let (a, b) = (centre - eye).normalize().any_orthonormal_pair();
        (0..n)
            .map(|_| {
                let r = 0.9 * self.radius as f64 * rng.f64().sqrt();
                let phi = std::f64::consts::TAU * rng.f64();
                let target = centre + (a * phi.cos() + b * phi.sin()) * r;
                self.ray_from_eye(target)
            })
            .collect()
    }

    /// `n` rays from the eye aimed at points of edges of triangles that
    /// face the eye (`cos > 0.5`, so the neighbour across the edge faces it
    /// too): each must hit one of the two triangles sharing the edge. Of the
    /// f32 directions within 2 ulps of the ideal one, the ray takes the one
    /// whose line passes closest to the edge's line (in f64), so it passes
    /// the edge far closer than the rounding of one direction allows.
    pub fn edge_rays(&self, n: usize, seed: u64) -> Vec<Ray> {
        self.aimed_rays(n, seed, |rng, [a, b, c]| {
            let (p, q) = [(a, b), (b, c), (c, a)][rng.below(3)];
            let target = p.lerp(q, 0.05 + 0.9 * rng.f64());
            let edge = q - p;
            // Distance between the ray's line and the edge's line.
            let miss = move |eye: DVec3, d: DVec3| {
                let n = d.cross(edge);
                ((eye - p).dot(n) / n.length()).abs()
            };
            (target, Box::new(miss) as Miss)
        })
    }

    /// `n` rays from the eye aimed at vertices of triangles facing the eye:
    /// each must hit one of the triangles around the vertex. The direction
    /// is chosen as in [`FarObject::edge_rays`], its line closest to the
    /// vertex.
    pub fn vertex_rays(&self, n: usize, seed: u64) -> Vec<Ray> {
        self.aimed_rays(n, seed, |rng, corners| {
            let vertex = corners[rng.below(3)];
            // Distance from the vertex to the ray's line.
            let miss = move |eye: DVec3, d: DVec3| (vertex - eye).cross(d).length() / d.length();
            (vertex, Box::new(miss) as Miss)
        })
    }

    /// Rays from the eye towards points chosen by `aim` on triangles facing
    /// the eye; `aim` also gives how far a candidate ray (eye, direction)
    /// passes from what it aims at.
    fn aimed_rays(
        &self,
        n: usize,
        seed: u64,
        mut aim: impl FnMut(&mut Rng, [DVec3; 3]) -> (DVec3, Miss),
    ) -> Vec<Ray> {
        let eye = self.camera.world_from_view().translation;
        let facing: Vec<[DVec3; 3]> = self
            .mesh
            .triangles()
            .iter()
            .map(|&t| self.world_corners(t))
            .filter(|&[a, b, c]| {
                let normal = (b - a).cross(c - a).normalize_or_zero();
                normal.dot((eye - (a + b + c) / 3.0).normalize_or_zero()) > 0.5
            })
            .collect();
        if facing.is_empty() {
            return Vec::new();
        }
        let mut rng = Rng::new(seed);
        (0..n)
            .map(|_| {
                let corners = facing[rng.below(facing.len())];
                let (target, miss) = aim(&mut rng, corners);
                let ray = self.ray_from_eye(target);
                let candidates = ulp_neighbours(ray.direction, 2);
                let best = candidates
                    .map(|d| (miss(eye, d.as_dvec3()), d))
                    .filter(|(m, _)| m.is_finite())
                    .min_by(|a, b| a.0.total_cmp(&b.0))
                    .map_or(ray.direction, |(_, d)| d);
                Ray::new(ray.origin, best)
            })
            .collect()
    }

    /// The f32 ray from the eye (exact in f32) towards an f64 point, unit
    /// direction rounded once.
    fn ray_from_eye(&self, target: DVec3) -> Ray {
        let eye = self.camera.world_from_view().translation;
        Ray::new(eye.as_vec3(), (target - eye).normalize().as_vec3())
    }

    /// The pixel position of `ray`'s direction from the eye in the camera's
    /// [`IMAGE`] (projected in f64, so that far from the origin the eye's
    /// magnitude does not swamp the direction); `None` outside the image.
    fn pixel(&self, ray: &Ray) -> Option<Vec2> {
        let (w, h) = IMAGE;
        let eye = self.camera.world_from_view().translation;
        let p = pixel_of(&self.camera, w, h, eye + ray.direction.as_dvec3())?.as_vec2();
        (p.x >= 0.0 && p.y >= 0.0 && p.x < w as f32 && p.y < h as f32).then_some(p)
    }

    /// The camera's [`IMAGE`]-sized ID buffer (drawn once).
    fn frame(&self) -> &IdBuffer {
        let (w, h) = IMAGE;
        self.frame.get_or_init(|| {
            self.scene
                .render_ids(&self.camera, w, h, &IdBufferSettings::default())
        })
    }

    /// An ID-buffer pixel as a method's hit along `ray` (its `t` that of
    /// the pixel's point).
    fn method_hit(&self, pixel: PixelHit, ray: &Ray) -> Option<MethodHit> {
        let hit = pixel.ray_hit(&self.scene, ray)?;
        Some(MethodHit {
            instance: hit.instance,
            triangle: hit.triangle,
            t: hit.t,
            u: hit.u,
            v: hit.v,
        })
    }

    /// Picks with `method`: the closest hit with `t ≥ 0`, both faces.
    pub fn pick(&self, method: Method, ray: &Ray) -> Option<MethodHit> {
        let from_hit = |h: raypick::Hit| MethodHit {
            instance: h.instance,
            triangle: h.triangle,
            t: h.t,
            u: h.u,
            v: h.v,
        };
        let settings = RayCastSettings::default();
        match method {
            Method::RaypickMt => self
                .scene
                .cast_ray(ray, &settings.with_kernel(Kernel::MollerTrumbore))
                .map(from_hit),
            Method::RaypickWatertight => self
                .scene
                .cast_ray(ray, &settings.with_kernel(Kernel::Watertight))
                .map(from_hit),
            Method::F32Inverse => {
                // The whole f32 inverse applied to the origin: its
                // translation −L⁻¹·T is as large as the distance and cancels
                // against L⁻¹·o only after both are rounded.
                let local = Ray::new(
                    self.local_from_world.transform_point3(ray.origin),
                    self.local_from_world.transform_vector3(ray.direction),
                );
                let hit = self
                    .model_space
                    .cast_ray(&local, &settings.with_kernel(Kernel::Watertight))?;
                Some(MethodHit {
                    instance: self.instance,
                    ..from_hit(hit)
                })
            }
            Method::ViewNaive => {
                pick_view_space(&self.scene, &self.camera, ray, ViewSpaceFlavour::Naive)
                    .map(from_hit)
            }
            Method::ViewRelative => pick_view_space(
                &self.scene,
                &self.camera,
                ray,
                ViewSpaceFlavour::CameraRelative,
            )
            .map(from_hit),
            Method::IdBuffer1x1 => {
                let (w, h) = IMAGE;
                let p = self.pixel(ray)?;
                let settings = IdBufferSettings::default();
                let pixel = self
                    .scene
                    .pick_id(&self.camera, p.x, p.y, w, h, &settings)?;
                self.method_hit(pixel, ray)
            }
            Method::IdBufferFrame => {
                let p = self.pixel(ray)?;
                let pixel = self.frame().get(p.x as u32, p.y as u32)?;
                self.method_hit(pixel, ray)
            }
            #[cfg(feature = "embree")]
            Method::Embree => self
                .embree
                .cast_ray(ray, 0.0, f32::INFINITY)
                .map(|h| MethodHit {
                    instance: h.instance,
                    triangle: h.triangle,
                    t: h.t,
                    u: h.u,
                    v: h.v,
                }),
        }
    }
}

/// What [`run`] does.
#[derive(Clone, Debug, PartialEq)]
pub struct AccuracyConfig {
    /// Object distances `D/s` from the origin.
    pub distances: Vec<f64>,
    /// Object radius s.
    pub radius: f32,
    /// Icosphere subdivisions (3: 1,280 triangles, 642 vertices).
    pub subdivisions: u32,
    /// Random silhouette rays per distance.
    pub rays: usize,
    /// Edge-aimed rays per distance, and as many vertex-aimed rays.
    pub aimed_rays: usize,
    /// Timed passes over the rays per method (the median is reported).
    pub repeats: usize,
    /// Seed of every random choice.
    pub seed: u64,
}

impl Default for AccuracyConfig {
    /// D/s ∈ {1, 1e3, 1e5, 1e7}, s = 1, 1,280 triangles, 1,000 rays of each
    /// kind, 7 timed passes.
    fn default() -> Self {
        Self {
            distances: vec![1.0, 1e3, 1e5, 1e7],
            radius: 1.0,
            subdivisions: 3,
            rays: 1000,
            aimed_rays: 1000,
            repeats: 7,
            seed: 0x0ACC_0005,
        }
    }
}

/// One method at one distance.
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize)]
pub struct AccuracyRow {
    /// The method.
    pub method: Method,
    /// `D/s`.
    pub distance: f64,
    /// Median over the timed passes of the mean time per pick, ns (random
    /// silhouette rays, the full hit record built).
    pub median_ns: f64,
    /// Median hit-point error in object radii over the rays both the
    /// reference and the method hit (NaN when there are none).
    pub median_error: f64,
    /// 99th percentile (nearest rank) of the same errors.
    pub p99_error: f64,
    /// Largest of the same errors.
    pub max_error: f64,
    /// Random rays the reference hits.
    pub rays: usize,
    /// Of those, the rays the method missed.
    pub misses: usize,
    /// Edge-aimed rays.
    pub edge_rays: usize,
    /// Edge-aimed rays that leaked: missed, or went through the near side
    /// and hit the far side from behind ([`FarObject::is_near_side`]).
    pub edge_leaks: usize,
    /// Vertex-aimed rays.
    pub vertex_rays: usize,
    /// Vertex-aimed rays that leaked (as for edges).
    pub vertex_leaks: usize,
}

impl AccuracyRow {
    /// Leaks over edge- and vertex-aimed rays together (0 when there are no
    /// such rays).
    pub fn leak_rate(&self) -> f64 {
        let n = self.edge_rays + self.vertex_rays;
        if n == 0 {
            0.0
        } else {
            (self.edge_leaks + self.vertex_leaks) as f64 / n as f64
        }
    }
}

/// The result of [`run`]: rows by distance, then method.
#[derive(Clone, Debug, PartialEq, serde::Serialize)]
pub struct AccuracyTable {
    /// One row per (distance, method).
    pub rows: Vec<AccuracyRow>,
}

impl AccuracyTable {
    /// The row of `method` at `distance`, if measured.
    pub fn row(&self, method: Method, distance: f64) -> Option<&AccuracyRow> {
        self.rows
            .iter()
            .find(|r| r.method == method && r.distance == distance)
    }
}

impl fmt::Display for AccuracyTable {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        writeln!(
            f,
            "{:>6}  {:<19} {:>10} {:>10} {:>10} {:>10} {:>9} {:>11} {:>11}",
            "D/s",
            "method",
            "ns/pick",
            "median err",
            "p99 err",
            "max err",
            "misses",
            "edge leaks",
            "vert leaks"
        )?;
        for r in &self.rows {
            writeln!(
                f,
                "{:>6.0e}  {:<19} {:>10.0} {:>10.2e} {:>10.2e} {:>10.2e} {:>9} {:>11} {:>11}",
                r.distance,
                r.method.name(),
                r.median_ns,
                r.median_error,
                r.p99_error,
                r.max_error,
                format!("{}/{}", r.misses, r.rays),
                format!("{}/{}", r.edge_leaks, r.edge_rays),
                format!("{}/{}", r.vertex_leaks, r.vertex_rays),
            )?;
        }
        Ok(())
    }
}

/// Runs the experiment for every compiled-in [`Method`].
pub fn run(config: &AccuracyConfig) -> Result<AccuracyTable, AccuracyError> {
    run_with_progress(config, |_, _| {})
}

/// [`run`], calling `progress(done, total)` after each (distance, method).
pub fn run_with_progress(
    config: &AccuracyConfig,
    mut progress: impl FnMut(usize, usize),
) -> Result<AccuracyTable, AccuracyError> {
    let methods = Method::all();
    let total = config.distances.len() * methods.len();
    let mut rows = Vec::with_capacity(total);
    for (k, &distance) in config.distances.iter().enumerate() {
        let seed = config.seed.wrapping_add(k as u64 * 0x1000);
        let object = FarObject::new(distance, config.radius, config.subdivisions, seed)?;
        let rays = object.disc_rays(config.rays, seed + 1);
        let edge = object.edge_rays(config.aimed_rays, seed + 2);
        let vertex = object.vertex_rays(config.aimed_rays, seed + 3);
        let reference: Vec<Option<ReferenceHit>> =
            rays.iter().map(|r| object.reference(r)).collect();
        for &method in &methods {
            rows.push(measure(
                &object,
                method,
                &rays,
                &reference,
                &edge,
                &vertex,
                config.repeats,
            ));
            progress(rows.len(), total);
        }
    }
    Ok(AccuracyTable { rows })
}

fn measure(
    object: &FarObject,
    method: Method,
    rays: &[Ray],
    reference: &[Option<ReferenceHit>],
    edge: &[Ray],
    vertex: &[Ray],
    repeats: usize,
) -> AccuracyRow {
    let mut errors = Vec::with_capacity(rays.len());
    let (mut hit_rays, mut misses) = (0, 0);
    for (ray, reference) in rays.iter().zip(reference) {
        let Some(reference) = reference else { continue };
        hit_rays += 1;
        match object.pick(method, ray) {
            Some(hit) => errors.push(object.error(&hit, reference).unwrap_or(f64::INFINITY)),
            None => misses += 1,
        }
    }
    errors.sort_by(f64::total_cmp);
    let leaks = |aimed: &[Ray]| {
        aimed
            .iter()
            .filter(|r| {
                object
                    .pick(method, r)
                    .is_none_or(|h| !object.is_near_side(&h, r))
            })
            .count()
    };
    // Timing: a warm-up pass, then `repeats` passes; the median of the
    // per-pass mean (timing each pick alone would add Instant's own cost).
    // A pick of the frame method costs a whole frame: its passes draw one.
    let mut pass_ns = Vec::with_capacity(repeats);
    for pass in 0..=repeats {
        let start = Instant::now();
        let n = if method == Method::IdBufferFrame {
            let (w, h) = IMAGE;
            let settings = IdBufferSettings::default();
            std::hint::black_box(object.scene.render_ids(&object.camera, w, h, &settings));
            1
        } else {
            for ray in rays {
                std::hint::black_box(object.pick(method, std::hint::black_box(ray)));
            }
            rays.len()
        };
        if pass > 0 {
            pass_ns.push(start.elapsed().as_nanos() as f64 / n.max(1) as f64);
        }
    }
    pass_ns.sort_by(f64::total_cmp);
    AccuracyRow {
        method,
        distance: object.distance,
        median_ns: quantile(&pass_ns, 0.5),
        median_error: quantile(&errors, 0.5),
        p99_error: quantile(&errors, 0.99),
        max_error: errors.last().copied().unwrap_or(f64::NAN),
        rays: hit_rays,
        misses,
        edge_rays: edge.len(),
        edge_leaks: leaks(edge),
        vertex_rays: vertex.len(),
        vertex_leaks: leaks(vertex),
    }
}

/// Nearest-rank quantile of sorted values (NaN for none).
fn quantile(sorted: &[f64], q: f64) -> f64 {
    if sorted.is_empty() {
        return f64::NAN;
    }
    let rank = (q * sorted.len() as f64).ceil() as usize;
    sorted[rank.clamp(1, sorted.len()) - 1]
}

/// Errors below this are drawn at it: a log axis cannot show an exact 0.
const ERROR_FLOOR: f64 = 1e-9;

/// Writes the two charts of the table as SVG: `accuracy_svg`, p99 error
/// against ns per pick (log–log, one series per method, a point per
/// distance labelled with `D/s`), and `precision_svg`, p99 error against
/// `D/s` (log–log, one line per method). Errors below 1e-9 are drawn at
/// 1e-9; rows without hits are left out.
pub fn write_charts(
    table: &AccuracyTable,
    accuracy_svg: &std::path::Path,
    precision_svg: &std::path::Path,
) -> Result<(), AccuracyError> {
    let wrap = |path: &std::path::Path| {
        let path = path.to_path_buf();
        move |message: String| AccuracyError::Chart {
            path,
            source: message.into(),
        }
    };
    chart::draw(table, accuracy_svg, chart::Axis::Speed).map_err(wrap(accuracy_svg))?;
    chart::draw(table, precision_svg, chart::Axis::Distance).map_err(wrap(precision_svg))
}

mod chart {
    use plotters::prelude::*;

    use super::{AccuracyRow, AccuracyTable, Method, ERROR_FLOOR};
    use crate::chart::{log_log, Labels, Series};

    /// The x axis of a chart.
    #[derive(Clone, Copy, PartialEq)]
    pub(super) enum Axis {
        /// ns per pick.
        Speed,
        /// D/s.
        Distance,
    }

    pub(super) fn draw(
        table: &AccuracyTable,
        path: &std::path::Path,
        axis: Axis,
    ) -> Result<(), String> {
        let x_of = |r: &AccuracyRow| match axis {
            Axis::Speed => r.median_ns,
            Axis::Distance => r.distance.max(1.0),
        };
        // Each point's label: its D/s on the speed chart; on the distance
        // chart the misses, when there are any (a miss has no error to draw).
        let label = |r: &AccuracyRow| match axis {
            Axis::Speed => format!("{:.0e}", r.distance),
            Axis::Distance if r.misses > 0 => format!("{} of {} missed", r.misses, r.rays),
            Axis::Distance => String::new(),
        };
        let series: Vec<Series> = Method::all()
            .into_iter()
            .map(|m| {
                let rows: Vec<&AccuracyRow> = table
                    .rows
                    .iter()
                    .filter(|r| r.method == m && r.p99_error.is_finite())
                    .collect();
                Series {
                    name: m.name().into(),
                    points: rows
                        .iter()
                        .map(|r| (x_of(r), r.p99_error.max(ERROR_FLOOR)))
                        .collect(),
                    labels: rows.iter().map(|r| label(r)).collect(),
                }
            })
            .collect();
        let (caption, x_desc) = match axis {
            Axis::Speed => (
                "Speed against accuracy (p99 hit-point error)",
                "ns per pick (median)",
            ),
            Axis::Distance => (
                "Precision far from the origin",
                "distance from the origin D/s",
            ),
        };
        let labels = Labels {
            caption,
            x_desc,
            y_desc: "p99 hit-point error (object radii)",
            legend: SeriesLabelPosition::UpperLeft,
        };
        let err = |e: &dyn std::fmt::Display| format!("{}: {e}", path.display());
        let root = SVGBackend::new(path, (960, 640)).into_drawing_area();
        root.fill(&WHITE).map_err(|e| err(&e))?;
        log_log(&root, &labels, &series).map_err(|e| err(&e))?;
        root.present().map_err(|e| err(&e))
    }
}
