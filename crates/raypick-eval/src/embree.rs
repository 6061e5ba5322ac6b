//! The same scene and queries answered by Embree: the reference raypick is
//! checked against (feature `embree`).
//!
//! Embree 3.13.5 (Debian's `libembree-dev`) through the `embree3` crate
//! 0.4.1, chosen because it binds exactly that version, links it with no
//! build script or environment of ours, and covers everything used here
//! (robust scenes, instances with column-major 4×4 transforms, `Send + Sync`
//! committed scenes, the device memory monitor).
//!
//! # Mapping
//!
//! - Every [`Model`](raypick::Model) becomes one Embree triangle mesh in a scene
//!   of its own (positions and triangles copied into Embree-owned buffers, in
//!   mesh order, so Embree's `primID` is the mesh's own triangle index).
//! - Every live instance becomes one Embree instance of that scene with the
//!   same affine transform (column-major 4×4). Embree moves the ray into the
//!   instance with an f32 inverse applied to the origin, so far from the
//!   origin it loses `ulp(D)/scale` (`raypick accuracy` measures it): compare with raypick only where `D/s ≤ 1e3`.
//! - In the flat layout ([`EmbreeLayout::Flat`]) each live instance's
//!   triangles are moved to world space in f32 and attached to the top
//!   scene directly (`geomID` names the instance).
//! - Both levels use `RTC_SCENE_FLAG_ROBUST` (without it Embree leaks on
//!   4–30 % of edge- and vertex-aimed rays, as measured here).
//! - An instance whose mask is 0 is left out: no raypick query can hit it.
//!   Other masks are not applied (the queries here take no settings).
//!
//! # Threads and the FPU state
//!
//! The `embree3` crate sets flush-to-zero and denormals-are-zero (MXCSR) on
//! the thread that creates a `Device`. [`EmbreeScene`] therefore creates the
//! device, builds and commits everything on a short-lived thread of its own,
//! so the caller's own f32 code never runs with denormals flushed. Queries
//! run on the calling thread with its FPU state unchanged (Embree recommends
//! FTZ/DAZ there for speed only; results do not depend on it except for
//! denormal intermediate values). Queries take `&self` and are safe from many
//! threads at once (`rtcIntersect1` / `rtcOccluded1` on a committed scene).

use std::sync::atomic::{AtomicIsize, AtomicU32, Ordering};
use std::sync::Arc;
use std::time::{Duration, Instant};

use embree3::{
    BufferUsage, BuildQuality, Device, Format, Geometry, GeometryKind, IntersectContext,
    RayHit as RtcRayHit, SceneFlags, INVALID_ID,
};
use glam::{DMat3, Mat4, Vec3};
use thiserror::Error;

use raypick::Ray;
use raypick::{Hit, RayHit};
use raypick::{InstanceId, ModelId, Scene};

/// How the scene is laid out in Embree.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash)]
pub enum EmbreeLayout {
    /// One Embree scene per model, one Embree instance per live instance:
    /// the fair reference for scenes of instances.
    #[default]
    Instanced,
    /// Every live instance's triangles moved to world space and attached
    /// to the top scene as a geometry of its own, with no instance level:
    /// what an Embree user picking one mesh builds, the fair reference for
    /// one-instance scenes. Copies the geometry per instance.
    Flat,
}

/// Embree's BVH build quality (`RTCBuildQuality`), for both levels.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash)]
pub enum EmbreeQuality {
    /// Morton builder: fastest build, slower queries.
    Low,
    /// Binned SAH: Embree's default.
    #[default]
    Medium,
    /// SAH with spatial splits: slowest build, fastest queries.
    High,
}

impl EmbreeQuality {
    fn rtc(self) -> BuildQuality {
        match self {
            Self::Low => BuildQuality::LOW,
            Self::Medium => BuildQuality::MEDIUM,
            Self::High => BuildQuality::HIGH,
        }
    }
}

/// Why Embree could not build the scene.
#[derive(Debug, Error, Clone, PartialEq, Eq)]
pub enum EmbreeError {
    /// Embree reported an error (its `RTCError` code and message).
    #[error("embree error {code}: {message}")]
    Embree {
        /// The `RTCError` code as a number (0 none … 6 cancelled).
        code: u32,
        /// Embree's message, or the call that failed.
        message: String,
    },
    /// A mesh has more vertices or triangles than Embree's 32-bit counts,
    /// or the scene more instances.
    #[error("too large for Embree: {0}")]
    TooLarge(&'static str),
    /// The build thread could not be started or panicked.
    #[error("the Embree build thread failed")]
    Thread,
}

fn rtc_error(code: embree3::Error, message: impl Into<String>) -> EmbreeError {
    EmbreeError::Embree {
        code: code as u32,
        message: message.into(),
    }
}

/// How long the build took, measured on the build thread.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct EmbreeBuildTime {
    /// Every model's geometry and BVH (buffer copies and commits), summed.
    pub models: Duration,
    /// The instances and the top-level BVH.
    pub top: Duration,
}

/// What a hit needs from an Embree instance, indexed by its `geomID` in the
/// top scene.
#[derive(Clone, Copy, Debug)]
struct InstanceRecord {
    id: InstanceId,
    model: ModelId,
    /// `sign(det M) · M⁻ᵀ` of the linear part, in f64.
    normal_matrix: DMat3,
}

/// A raypick [`Scene`] mirrored into Embree: one Embree scene per model, one
/// Embree instance per live instance, committed with
/// `RTC_SCENE_FLAG_ROBUST`. A snapshot: later edits of the raypick scene are
/// not seen (build a new one).
pub struct EmbreeScene {
    // Field order is drop order: the top scene before the scenes it
    // instances, those before the device.
    top: embree3::Scene<'static>,
    _models: Vec<embree3::Scene<'static>>,
    _device: Device,
    instances: Vec<InstanceRecord>,
    layout: EmbreeLayout,
    memory: Arc<AtomicIsize>,
    build_time: EmbreeBuildTime,
    triangles: usize,
}

impl std::fmt::Debug for EmbreeScene {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("EmbreeScene")
            .field("instances", &self.instances.len())
            .field("triangles", &self.triangles)
            .field("bytes", &self.bytes())
            .field("build_time", &self.build_time)
            .finish()
    }
}

impl EmbreeScene {
    /// Builds with [`EmbreeQuality::Medium`].
    ///
    /// # Panics
    ///
    /// When Embree itself fails (no supported CPU, out of memory, a mesh
    /// beyond 32-bit counts); [`EmbreeScene::try_new`] returns those instead.
    pub fn from_scene(scene: &Scene) -> Self {
        Self::with_quality(scene, EmbreeQuality::Medium)
    }

    /// Builds with the given quality (for benchmarks).
    ///
    /// # Panics
    ///
    /// As [`EmbreeScene::from_scene`].
    pub fn with_quality(scene: &Scene, quality: EmbreeQuality) -> Self {
        match Self::try_new(scene, quality) {
            Ok(s) => s,
            Err(e) => panic!("building the Embree scene failed: {e}"),
        }
    }

    /// Builds the instanced layout on a thread of its own (see the module
    /// docs on FTZ/DAZ) and returns Embree's errors.
    pub fn try_new(scene: &Scene, quality: EmbreeQuality) -> Result<Self, EmbreeError> {
        Self::try_new_with(scene, quality, EmbreeLayout::Instanced)
    }

    /// [`EmbreeScene::try_new`] in the given layout.
    pub fn try_new_with(
        scene: &Scene,
        quality: EmbreeQuality,
        layout: EmbreeLayout,
    ) -> Result<Self, EmbreeError> {
        Self::try_new_on_threads(scene, quality, layout, 0)
    }

    /// [`EmbreeScene::try_new_with`] with Embree's build on `threads`
    /// threads (0: every hardware thread, Embree's default; 1 to compare
    /// with a one-thread build).
    pub fn try_new_on_threads(
        scene: &Scene,
        quality: EmbreeQuality,
        layout: EmbreeLayout,
        threads: u32,
    ) -> Result<Self, EmbreeError> {
        std::thread::scope(|s| {
            std::thread::Builder::new()
                .name("raypick-embree-build".into())
                .spawn_scoped(s, || build(scene, quality, layout, threads))
                .map_err(|_| EmbreeError::Thread)?
                .join()
                .map_err(|_| EmbreeError::Thread)?
        })
    }

    /// Embree's closest hit in `[t_min, t_max]` (`rtcIntersect1`), or
    /// `None`. Like [`Scene::cast_ray`], an invalid ray (see
    /// [`Ray::is_valid`]) or `!(t_min <= t_max)` gives `None`; so does
    /// `t_min < 0`, which is outside Embree's contract (its segment must lie
    /// in `[0, ∞]`).
    pub fn cast_ray(&self, ray: &Ray, t_min: f32, t_max: f32) -> Option<RayHit> {
        if !query_is_valid(ray, t_min, t_max) {
            return None;
        }
        let mut rayhit = RtcRayHit::from(rtc_ray(ray, t_min, t_max));
        let mut ctx = IntersectContext::incoherent();
        self.top.intersect(&mut ctx, &mut rayhit);
        let hit = rayhit.hit;
        if hit.geomID == INVALID_ID {
            return None;
        }
        // Instanced: only instances live in the top scene, so instID[0]
        // names one of ours. Flat: geometry ids are instance records. Any
        // other id would be an Embree bug and reads as a miss.
        let index = match self.layout {
            EmbreeLayout::Instanced => hit.instID[0],
            EmbreeLayout::Flat => hit.geomID,
        };
        let record = self.instances.get(index as usize)?;
        let ng = Vec3::new(hit.Ng_x, hit.Ng_y, hit.Ng_z).as_dvec3();
        let geometric_normal = (record.normal_matrix * ng).normalize_or_zero().as_vec3();
        Some(RayHit {
            instance: record.id,
            model: record.model,
            triangle: hit.primID,
            t: rayhit.ray.tfar,
            // Adding +0.0 turns −0.0 into +0.0 and leaves every other value.
            u: hit.u + 0.0,
            v: hit.v + 0.0,
            geometric_normal,
            front_face: ray.direction.dot(geometric_normal) < 0.0,
        })
    }

    /// [`EmbreeScene::cast_ray`] completed into the engine's full [`Hit`]
    /// (world point, normals, UV, tangent frame) by the code that completes
    /// [`Scene::cast_ray`]'s winner: what an editor would still have to do
    /// with Embree's answer, so the bench can compare like with like.
    /// `scene` must be the one this was built from.
    pub fn cast_ray_hit(&self, scene: &Scene, ray: &Ray, t_min: f32, t_max: f32) -> Option<Hit> {
        scene.complete_hit(&self.cast_ray(ray, t_min, t_max)?)
    }

    /// `true` when anything is hit in `[t_min, t_max]` (`rtcOccluded1`).
    /// Invalid queries give `false`, as in [`EmbreeScene::cast_ray`].
    pub fn intersects(&self, ray: &Ray, t_min: f32, t_max: f32) -> bool {
        if !query_is_valid(ray, t_min, t_max) {
            return false;
        }
        let mut r = rtc_ray(ray, t_min, t_max);
        let mut ctx = IntersectContext::incoherent();
        self.top.occluded(&mut ctx, &mut r)
    }

    /// Bytes Embree's device holds after the build, as reported to its
    /// memory monitor (`RTCMemoryMonitorFunction`): BVHs of both levels plus
    /// Embree's own copies of the vertex and index buffers (12 B per vertex
    /// and 12 B per triangle of every model). `None` if Embree reported
    /// nothing.
    pub fn bytes(&self) -> Option<usize> {
        let b = self.memory.load(Ordering::Relaxed);
        (b > 0).then_some(b as usize)
    }

    /// How long the build took (models, top level).
    pub fn build_time(&self) -> EmbreeBuildTime {
        self.build_time
    }

    /// Triangles over every model (each counted once, not per instance).
    pub fn model_triangles(&self) -> usize {
        self.triangles
    }
}

/// One committed triangle geometry over `positions` and `triangles`, in
/// Embree-owned buffers (so `primID` is the mesh's own triangle index).
fn triangle_geometry(
    device: &Device,
    positions: &[Vec3],
    triangles: &[[u32; 3]],
    quality: EmbreeQuality,
) -> Result<Geometry<'static>, EmbreeError> {
    if u32::try_from(positions.len()).is_err() || u32::try_from(triangles.len()).is_err() {
        return Err(EmbreeError::TooLarge("mesh"));
    }
    let mut geometry = device
        .create_geometry(GeometryKind::TRIANGLE)
        .map_err(|e| rtc_error(e, "rtcNewGeometry"))?;
    geometry
        .set_new_buffer::<[f32; 3]>(BufferUsage::VERTEX, 0, Format::FLOAT3, 12, positions.len())
        .map_err(|e| rtc_error(e, "vertex buffer"))?
        .iter_mut()
        .zip(positions)
        .for_each(|(dst, p)| *dst = p.to_array());
    geometry
        .set_new_buffer::<[u32; 3]>(BufferUsage::INDEX, 0, Format::UINT3, 12, triangles.len())
        .map_err(|e| rtc_error(e, "index buffer"))?
        .copy_from_slice(triangles);
    geometry.set_build_quality(quality.rtc());
    Ok(geometry.commit())
}

fn query_is_valid(ray: &Ray, t_min: f32, t_max: f32) -> bool {
    ray.is_valid() && t_min >= 0.0 && t_min <= t_max
}

fn rtc_ray(ray: &Ray, t_min: f32, t_max: f32) -> embree3::Ray {
    embree3::Ray::segment(
        ray.origin.to_array(),
        ray.direction.to_array(),
        t_min,
        t_max,
    )
}

/// An empty robust scene of the given quality. (`create_scene`, not
/// `create_scene_with_flags`, whose result borrows the device.)
fn new_scene(
    device: &Device,
    quality: EmbreeQuality,
) -> Result<embree3::Scene<'static>, EmbreeError> {
    let mut s = device
        .create_scene()
        .map_err(|e| rtc_error(e, "rtcNewScene"))?;
    s.set_flags(SceneFlags::ROBUST);
    s.set_build_quality(quality.rtc());
    Ok(s)
}

/// Runs on the build thread: device (its build on `threads` threads, 0 for
/// all), then the layout's geometry.
fn build(
    scene: &Scene,
    quality: EmbreeQuality,
    layout: EmbreeLayout,
    threads: u32,
) -> Result<EmbreeScene, EmbreeError> {
    let device = Device::with_config(embree3::Config {
        threads,
        ..embree3::Config::default()
    })
    .map_err(|e| rtc_error(e, "rtcNewDevice"))?;
    // The first error Embree reports asynchronously (from its own threads).
    let first_error = Arc::new(AtomicU32::new(0));
    {
        let first_error = first_error.clone();
        device.set_error_function(move |e, _msg| {
            let _ = first_error.compare_exchange(0, e as u32, Ordering::Relaxed, Ordering::Relaxed);
        });
    }
    let memory = Arc::new(AtomicIsize::new(0));
    {
        let memory = memory.clone();
        // Embree calls this once per allocation (bytes > 0) or release
        // (bytes < 0), before or after it; we never cancel, so the sum is the
        // device's holding.
        device.set_memory_monitor_function(move |bytes, _post| {
            memory.fetch_add(bytes, Ordering::Relaxed);
            true
        });
    }
    let start = Instant::now();
    let mut models = Vec::new();
    let triangles = scene
        .models()
        .iter()
        .map(|m| m.mesh().triangles().len())
        .sum();
    if layout == EmbreeLayout::Instanced {
        for model in scene.models() {
            let mesh = model.mesh();
            let geometry = triangle_geometry(&device, mesh.positions(), mesh.triangles(), quality)?;
            let mut s = new_scene(&device, quality)?;
            s.attach_geometry(&geometry);
            s.commit();
            models.push(s);
        }
    }
    let models_time = start.elapsed();

    let start = Instant::now();
    let mut top = new_scene(&device, quality)?;
    let mut instances = Vec::new();
    for (id, inst) in scene.instances() {
        if inst.mask == 0 {
            continue;
        }
        // Model ids of live instances are valid by construction of Scene.
        let Some(model) = scene.model(inst.model) else {
            continue;
        };
        let (geometry, normal_matrix) = match layout {
            EmbreeLayout::Instanced => {
                let mut geometry = device
                    .create_geometry(GeometryKind::INSTANCE)
                    .map_err(|e| rtc_error(e, "rtcNewGeometry"))?;
                let Some(model_scene) = models.get(inst.model.0 as usize) else {
                    continue;
                };
                geometry.set_instanced_scene(model_scene);
                geometry.set_transform(0, &Mat4::from(inst.world_from_local).to_cols_array());
                let m = inst.world_from_local.matrix3.as_dmat3();
                (
                    geometry.commit(),
                    m.inverse().transpose() * m.determinant().signum(),
                )
            }
            EmbreeLayout::Flat => {
                let world: Vec<Vec3> = model
                    .mesh()
                    .positions()
                    .iter()
                    .map(|&p| inst.world_from_local.transform_point3(p))
                    .collect();
                // World-space corners: Embree's normal already follows the
                // world winding.
                let geometry =
                    triangle_geometry(&device, &world, model.mesh().triangles(), quality)?;
                (geometry, DMat3::IDENTITY)
            }
        };
        let geom_id = top.attach_geometry(&geometry);
        // Embree numbers attached geometries 0, 1, 2, … when none is
        // detached; we rely on it and check it.
        if geom_id as usize != instances.len() {
            return Err(rtc_error(
                embree3::Error::UNKNOWN,
                format!("unexpected geomID {geom_id}"),
            ));
        }
        instances.push(InstanceRecord {
            id,
            model: inst.model,
            normal_matrix,
        });
    }
    top.commit();
    let top_time = start.elapsed();

    let code = first_error.load(Ordering::Relaxed);
    let device_error = device.get_error();
    if code != 0 || device_error != embree3::Error::NONE {
        return Err(EmbreeError::Embree {
            code: if code != 0 { code } else { device_error as u32 },
            message: "reported while building the scene".into(),
        });
    }
    Ok(EmbreeScene {
        top,
        _models: models,
        _device: device,
        instances,
        layout,
        memory,
        build_time: EmbreeBuildTime {
            models: models_time,
            top: top_time,
        },
        triangles,
    })
}
