//! The same scene answered by tinybvh (Jacco Bikker's single-header BVH
//! library, 1.6.7, vendored under `vendor/tinybvh`): a second reference
//! beside Embree (feature `tinybvh`).
//!
//! # Why the header and not a binding
//!
//! tinybvh's fastest single-ray CPU layout is BVH8_CPU (8-wide nodes after
//! Fuetterling et al., "Accelerated Single Ray Tracing for Wide Vector
//! Units", HPG 2017; AVX2 and FMA). The `tinybvh-rs` binding compiles the
//! header with `-march=native` and offers BVH8_CPU's intersector only under
//! `cfg(target_feature = "avx2")`, which would move the whole build,
//! raypick included, to AVX2 and measure raypick's portable build against
//! nothing. Here `build.rs` compiles the header in a translation unit of
//! its own per layout, with only that unit's flags: raypick keeps its own.
//!
//! # Layouts and the CPU
//!
//! [`TinyBvhLayout::best`] picks BVH8_CPU where the CPU has AVX2, FMA and
//! POPCNT (`is_x86_feature_detected!`), else BVH4_CPU (4-wide, SSE4.2 and
//! POPCNT), else none: a layout's code runs only on a CPU that has its
//! instruction set. Each layout's copy of tinybvh lives in a namespace of
//! its own, so the linker cannot hand one layout's code to the other.
//!
//! # Mapping
//!
//! - The scene is flattened: every live instance's triangles are moved to
//!   world space in f32 (`world_from_local.transform_point3`, as Embree's
//!   flat layout does) and appended to one triangle soup, instance after
//!   instance; a hit's soup index maps back to (instance, triangle). This is
//!   what a tinybvh user picking one mesh builds.
//! - tinybvh's traversal is Möller–Trumbore in f32 (with an approximate
//!   reciprocal of the determinant on the SIMD layouts) and box tests that
//!   are not widened: it is not watertight, and may pass between two
//!   triangles through their shared edge. Its `t` is in units of the
//!   direction as given (the wrapper does not normalise it) and its
//!   barycentrics follow `P = (1 − u − v)·v0 + u·v1 + v·v2`, as raypick's.
//! - Segments: `t_min` is 0 (tinybvh has none) and `t_max` is capped at
//!   1e30 (tinybvh's own far value; its empty node slots hold boxes past
//!   it).
//! - raypick bounds meshes and instances to world coordinates of about
//!   1.1e12, far below tinybvh's far value (1e30, which also marks its
//!   empty node slots), so no scene reaches it.
//! - An instance whose mask is 0 is left out (no raypick query hits it);
//!   other masks are not applied.
//!
//! Builds are single-threaded, so they compare with one-thread builds.

use std::ffi::c_void;
use std::ptr::NonNull;
use std::time::{Duration, Instant};

use glam::Vec3;
use thiserror::Error;

use raypick::{Hit, InstanceId, ModelId, Ray, RayHit, Scene};

/// A tinybvh BVH layout this crate can build.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum TinyBvhLayout {
    /// `BVH8_CPU`: 8-wide nodes and 4-triangle SoA leaves, AVX2 + FMA;
    /// tinybvh's fastest single-ray CPU layout.
    Bvh8Cpu,
    /// `BVH4_CPU`: 4-wide nodes, SSE4.2; the fallback on CPUs without AVX2.
    Bvh4Cpu,
}

impl TinyBvhLayout {
    /// Every layout, fastest first.
    pub const ALL: [TinyBvhLayout; 2] = [TinyBvhLayout::Bvh8Cpu, TinyBvhLayout::Bvh4Cpu];

    /// The fastest layout this CPU runs, or `None` (not x86_64, or no
    /// SSE4.2).
    pub fn best() -> Option<Self> {
        Self::ALL.into_iter().find(|l| l.supported())
    }

    /// Whether this build holds the layout and this CPU has its instruction
    /// set (checked at run time).
    pub fn supported(self) -> bool {
        #[cfg(target_arch = "x86_64")]
        {
            // GCC's `-mavx2` and `-msse4.2` also enable POPCNT, which
            // tinybvh's traversal uses: checked too.
            let popcnt = std::arch::is_x86_feature_detected!("popcnt");
            popcnt
                && match self {
                    Self::Bvh8Cpu => {
                        std::arch::is_x86_feature_detected!("avx2")
                            && std::arch::is_x86_feature_detected!("fma")
                    }
                    Self::Bvh4Cpu => std::arch::is_x86_feature_detected!("sse4.2"),
                }
        }
        #[cfg(not(target_arch = "x86_64"))]
        {
            false
        }
    }

    /// tinybvh's name for it (`BVH8_CPU`, `BVH4_CPU`).
    pub fn name(self) -> &'static str {
        match self {
            Self::Bvh8Cpu => "BVH8_CPU",
            Self::Bvh4Cpu => "BVH4_CPU",
        }
    }

    /// The instruction set its code was compiled for.
    pub fn isa(self) -> &'static str {
        match self {
            Self::Bvh8Cpu => "AVX2 + FMA",
            Self::Bvh4Cpu => "SSE4.2",
        }
    }
}

/// Why tinybvh could not build the scene.
#[derive(Debug, Error, Clone, Copy, PartialEq, Eq)]
pub enum TinyBvhError {
    /// The layout is not in this build (not x86_64) or this CPU lacks its
    /// instruction set.
    #[error("tinybvh {} needs {}, which this CPU or build lacks", .0.name(), .0.isa())]
    Unsupported(TinyBvhLayout),
    /// No live instance with a triangle: tinybvh cannot build an empty BVH.
    #[error("no triangles to build tinybvh over")]
    Empty,
    /// More triangles than tinybvh's 32-bit counts (a soup of three
    /// vertices per triangle, and leaf flags in the top bits of its
    /// indices).
    #[error("too large for tinybvh: {0} triangles")]
    TooLarge(usize),
    /// tinybvh's build failed (allocation).
    #[error("the tinybvh build failed")]
    Build,
}

/// The closest hit as tinybvh reports it, mapped to the raypick scene.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct TinyBvhHit {
    /// The instance hit.
    pub instance: InstanceId,
    /// Its model.
    pub model: ModelId,
    /// Index into the model mesh's triangle list.
    pub triangle: u32,
    /// Ray parameter, in units of the ray's direction.
    pub t: f32,
    /// Barycentric weight of `v1`.
    pub u: f32,
    /// Barycentric weight of `v2`.
    pub v: f32,
}

#[repr(C)]
#[derive(Default)]
struct RawHit {
    t: f32,
    u: f32,
    v: f32,
    prim: u32,
}

/// The C ABI of `native/tinybvh_wrapper.cpp`, once per layout.
#[cfg(target_arch = "x86_64")]
mod ffi {
    use super::RawHit;
    use std::ffi::c_void;

    macro_rules! layout_abi {
        ($lib:literal, $build:ident, $bytes:ident, $intersect:ident, $free:ident) => {
            #[link(name = $lib, kind = "static")]
            extern "C" {
                pub fn $build(vertices: *const f32, triangles: u32) -> *mut c_void;
                pub fn $bytes(bvh: *const c_void) -> usize;
                pub fn $intersect(
                    bvh: *const c_void,
                    origin: *const f32,
                    direction: *const f32,
                    t_max: f32,
                    hit: *mut RawHit,
                ) -> i32;
                pub fn $free(bvh: *mut c_void);
            }
        };
    }
    layout_abi!(
        "raypick_tinybvh_bvh8",
        raypick_tinybvh_bvh8_build,
        raypick_tinybvh_bvh8_bytes,
        raypick_tinybvh_bvh8_intersect,
        raypick_tinybvh_bvh8_free
    );
    layout_abi!(
        "raypick_tinybvh_bvh4",
        raypick_tinybvh_bvh4_build,
        raypick_tinybvh_bvh4_bytes,
        raypick_tinybvh_bvh4_intersect,
        raypick_tinybvh_bvh4_free
    );
}

/// The functions of one layout's library.
#[derive(Clone, Copy)]
struct Abi {
    build: unsafe extern "C" fn(*const f32, u32) -> *mut c_void,
    bytes: unsafe extern "C" fn(*const c_void) -> usize,
    intersect: unsafe extern "C" fn(*const c_void, *const f32, *const f32, f32, *mut RawHit) -> i32,
    free: unsafe extern "C" fn(*mut c_void),
}

impl Abi {
    /// The layout's functions, only where [`TinyBvhLayout::supported`].
    fn of(layout: TinyBvhLayout) -> Option<Self> {
        if !layout.supported() {
            return None;
        }
        #[cfg(target_arch = "x86_64")]
        {
            Some(match layout {
                TinyBvhLayout::Bvh8Cpu => Abi {
                    build: ffi::raypick_tinybvh_bvh8_build,
                    bytes: ffi::raypick_tinybvh_bvh8_bytes,
                    intersect: ffi::raypick_tinybvh_bvh8_intersect,
                    free: ffi::raypick_tinybvh_bvh8_free,
                },
                TinyBvhLayout::Bvh4Cpu => Abi {
                    build: ffi::raypick_tinybvh_bvh4_build,
                    bytes: ffi::raypick_tinybvh_bvh4_bytes,
                    intersect: ffi::raypick_tinybvh_bvh4_intersect,
                    free: ffi::raypick_tinybvh_bvh4_free,
                },
            })
        }
        #[cfg(not(target_arch = "x86_64"))]
        {
            None
        }
    }
}

/// Where a run of the soup came from: soup triangles `first..` belong to
/// `instance` (whose model's triangles they are, in order).
#[derive(Clone, Copy, Debug)]
struct Run {
    first: u32,
    instance: InstanceId,
    model: ModelId,
}

/// A raypick [`Scene`] flattened into one tinybvh BVH (see the module
/// docs). A snapshot: later edits of the raypick scene are not seen.
pub struct TinyBvhScene {
    bvh: NonNull<c_void>,
    abi: Abi,
    layout: TinyBvhLayout,
    /// Three points of four floats per triangle; tinybvh keeps a pointer to
    /// it, so it lives (unmoved: a boxed slice) as long as `bvh`.
    soup: Box<[[f32; 4]]>,
    runs: Vec<Run>,
    build_time: Duration,
}

impl std::fmt::Debug for TinyBvhScene {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("TinyBvhScene")
            .field("layout", &self.layout)
            .field("triangles", &self.triangles())
            .field("bytes", &self.bytes())
            .field("build_time", &self.build_time)
            .finish()
    }
}

impl Drop for TinyBvhScene {
    fn drop(&mut self) {
        // SAFETY: `bvh` came from this layout's build and is freed once.
        unsafe { (self.abi.free)(self.bvh.as_ptr()) }
    }
}

impl TinyBvhScene {
    /// Builds the fastest layout this CPU runs ([`TinyBvhLayout::best`]).
    pub fn try_new(scene: &Scene) -> Result<Self, TinyBvhError> {
        let layout =
            TinyBvhLayout::best().ok_or(TinyBvhError::Unsupported(TinyBvhLayout::Bvh4Cpu))?;
        Self::try_new_with(scene, layout)
    }

    /// Builds the given layout.
    pub fn try_new_with(scene: &Scene, layout: TinyBvhLayout) -> Result<Self, TinyBvhError> {
        let abi = Abi::of(layout).ok_or(TinyBvhError::Unsupported(layout))?;
        let mut soup = Vec::new();
        let mut runs = Vec::new();
        for (id, inst) in scene.instances() {
            let Some(model) = scene.model(inst.model) else {
                continue;
            };
            let mesh = model.mesh();
            if inst.mask == 0 || mesh.triangles().is_empty() {
                continue;
            }
            let triangles = soup.len() / 3;
            let first = u32::try_from(triangles).map_err(|_| TinyBvhError::TooLarge(triangles))?;
            runs.push(Run {
                first,
                instance: id,
                model: inst.model,
            });
            for i in 0..mesh.triangles().len() {
                for p in mesh.triangle_positions(i) {
                    let w = inst.world_from_local.transform_point3(p);
                    soup.push([w.x, w.y, w.z, 0.0]);
                }
            }
        }
        let triangles = soup.len() / 3;
        if triangles == 0 {
            return Err(TinyBvhError::Empty);
        }
        // tinybvh addresses vertices as 3 · triangle in u32 and keeps leaf
        // flags in the top bits of its node indices.
        let count = u32::try_from(triangles)
            .ok()
            .filter(|&n| n < 1 << 28)
            .ok_or(TinyBvhError::TooLarge(triangles))?;
        let soup = soup.into_boxed_slice();
        let start = Instant::now();
        // SAFETY: the soup holds 3 · count points of 4 floats, and outlives
        // the BVH (dropped after it, never moved: a boxed slice).
        let bvh = unsafe { (abi.build)(soup.as_ptr().cast(), count) };
        let build_time = start.elapsed();
        let bvh = NonNull::new(bvh).ok_or(TinyBvhError::Build)?;
        Ok(Self {
            bvh,
            abi,
            layout,
            soup,
            runs,
            build_time,
        })
    }

    /// tinybvh's closest hit in `(0, t_max)` (`t_max` capped at 1e30), or
    /// `None`. An invalid ray (see [`Ray::is_valid`]) or a NaN `t_max`
    /// gives `None`.
    pub fn cast_ray(&self, ray: &Ray, t_max: f32) -> Option<TinyBvhHit> {
        self.intersect(ray, t_max).map(|(hit, _)| hit)
    }

    /// The hit and its index in the soup.
    fn intersect(&self, ray: &Ray, t_max: f32) -> Option<(TinyBvhHit, usize)> {
        if !ray.is_valid() || t_max.is_nan() {
            return None;
        }
        let mut raw = RawHit::default();
        let (o, d) = (ray.origin.to_array(), ray.direction.to_array());
        // SAFETY: `bvh` is this layout's live BVH, `o` and `d` hold three
        // finite floats each, `t_max` is not NaN, `raw` is writable.
        let hit = unsafe {
            (self.abi.intersect)(self.bvh.as_ptr(), o.as_ptr(), d.as_ptr(), t_max, &mut raw)
        };
        if hit == 0 {
            return None;
        }
        // The run holding the soup triangle (runs are in soup order).
        let run = self.runs[self
            .runs
            .partition_point(|r| r.first <= raw.prim)
            .checked_sub(1)?];
        let hit = TinyBvhHit {
            instance: run.instance,
            model: run.model,
            triangle: raw.prim - run.first,
            t: raw.t,
            u: raw.u,
            v: raw.v,
        };
        Some((hit, raw.prim as usize))
    }

    /// [`TinyBvhScene::cast_ray`] as raypick's [`RayHit`]: the world
    /// geometric normal from tinybvh's own world-space triangle (normalised
    /// `(v1 − v0) × (v2 − v0)`) and the face it says the ray meets.
    pub fn cast_ray_bare(&self, ray: &Ray, t_max: f32) -> Option<RayHit> {
        let (h, prim) = self.intersect(ray, t_max)?;
        let [a, b, c] = [0, 1, 2].map(|k| Vec3::from_slice(&self.soup[3 * prim + k][..3]));
        let geometric_normal = (b - a).cross(c - a).normalize_or_zero();
        Some(RayHit {
            instance: h.instance,
            model: h.model,
            triangle: h.triangle,
            t: h.t,
            u: h.u,
            v: h.v,
            geometric_normal,
            front_face: ray.direction.dot(geometric_normal) < 0.0,
        })
    }

    /// [`TinyBvhScene::cast_ray_bare`] completed into raypick's full
    /// [`Hit`] (world point, normals, UV, tangent frame) by the code that
    /// completes [`Scene::cast_ray`]'s winner: what an editor would still do
    /// with tinybvh's answer. `scene` must be the one this was built from.
    pub fn cast_ray_hit(&self, scene: &Scene, ray: &Ray, t_max: f32) -> Option<Hit> {
        scene.complete_hit(&self.cast_ray_bare(ray, t_max)?)
    }

    /// The layout built.
    pub fn layout(&self) -> TinyBvhLayout {
        self.layout
    }

    /// Triangles in the soup (every live instance's, counted per instance).
    pub fn triangles(&self) -> usize {
        self.soup.len() / 3
    }

    /// Bytes of the node and leaf data tinybvh's traversal reads (its
    /// leaves hold their own copies of the triangles); not the soup, nor
    /// the intermediate BVHs tinybvh keeps for refits.
    pub fn bytes(&self) -> usize {
        // SAFETY: `bvh` is this layout's live BVH.
        unsafe { (self.abi.bytes)(self.bvh.as_ptr()) }
    }

    /// How long tinybvh's build took (one thread), not counting the
    /// flattening into the soup.
    pub fn build_time(&self) -> Duration {
        self.build_time
    }
}
