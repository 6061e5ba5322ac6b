//! Our traversal over obvhs's BVH2: obvhs builds the tree, we collapse it
//! into an 8-wide BVH ([`Bvh8`], eight child boxes per node, tested as two
//! `Vec4` slabs) and walk that, for models and for the top level alike (the
//! top level keeps its BVH2 for refits and copies refitted boxes into the
//! collapse).
//!
//! We walk our own collapse of obvhs's `Bvh2` nodes (they are plain data)
//! instead of calling its `ray_traverse`, for three measured reasons
//! (FACTS.md):
//! its slab test clamps `1/0` to `2^23`, which culls nodes wrongly for the
//! axis-aligned rays of orthographic editor views; its box test is not
//! conservative, which loses watertightness at node boundaries; and its
//! closest-hit bookkeeping (`hit.t < ray.tmax`) cannot be nested. Ours is
//! nearest-first, keeps ties (a node whose entry equals the current best `t`
//! is still opened, so equal-`t` hits can be ordered by id), and its slab
//! test is pbrt's conservative one.

use std::mem::MaybeUninit;
use std::ops::ControlFlow;
use std::time::Duration;

use glam::{BVec3A, Vec3A, Vec4};

use obvhs::{
    aabb::Aabb as ObvhsAabb, bvh2::builder::build_bvh2, bvh2::Bvh2, splits::split_aabbs_preset,
    triangle::Triangle, Boundable, BvhBuildParams,
};

use crate::bounds::Aabb;

/// Which obvhs build preset a BVH is built with (obvhs's
/// `BvhBuildParams::*_build()`, see `build_triangles`). Faster builds give
/// slower traversal.
/// `Slow` and `VerySlow` split large triangles across leaves (a triangle may
/// then be found from several leaves; queries account for it).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash)]
pub enum BvhPreset {
    /// One primitive per leaf, cheapest build.
    Fastest,
    /// obvhs `very_fast_build`.
    VeryFast,
    /// obvhs `fast_build`.
    Fast,
    /// obvhs `medium_build`: the default (see README for the measurement).
    #[default]
    Medium,
    /// obvhs `slow_build` (spatial pre-splits).
    Slow,
    /// obvhs `very_slow_build` (spatial pre-splits).
    VerySlow,
}

impl BvhPreset {
    /// Every preset, fastest build first.
    pub const ALL: [BvhPreset; 6] = [
        Self::Fastest,
        Self::VeryFast,
        Self::Fast,
        Self::Medium,
        Self::Slow,
        Self::VerySlow,
    ];

    pub(crate) fn params(self) -> BvhBuildParams {
        match self {
            Self::Fastest => BvhBuildParams::fastest_build(),
            Self::VeryFast => BvhBuildParams::very_fast_build(),
            Self::Fast => BvhBuildParams::fast_build(),
            Self::Medium => BvhBuildParams::medium_build(),
            Self::Slow => BvhBuildParams::slow_build(),
            Self::VerySlow => BvhBuildParams::very_slow_build(),
        }
    }
}

pub(crate) fn to_obvhs(b: Aabb) -> ObvhsAabb {
    ObvhsAabb::new(b.min.into(), b.max.into())
}

/// `b` grown on every side by a pseudo-random amount (a hash of `index`),
/// below `max(2⁻¹² · largest extent, 2ε · its largest coordinate)` (2ε: 2–4 ulps),
/// for building only.
///
/// Why: obvhs's PLOC pairs each node with the neighbour (in Morton order) of
/// least merge cost, `half_area` of the union, and merges only mutual
/// choices. When neighbouring costs tie, as for a regular row of equal boxes
/// (objects placed in a line, a strip of equal triangles) or near-duplicates,
/// every node picks the same side, one pair merges per pass, and the build
/// is quadratic: 10^5 instances in a row took 38 s, a 3·10^4-triangle strip
/// 32 s with the default preset (tests/duplicates.rs). Distinct growths make
/// the costs distinct. Growing is safe: a box that holds its primitive
/// still holds it, so traversal stays conservative; the ulp floor keeps the
/// growth from rounding away far from the origin.
pub(crate) fn tie_broken(b: ObvhsAabb, index: usize) -> ObvhsAabb {
    // splitmix64 of the index: a fixed, well-spread fraction in [0, 1).
    let mut z = (index as u64)
        .wrapping_add(1)
        .wrapping_mul(0x9E3779B97F4A7C15);
    z = (z ^ (z >> 30)).wrapping_mul(0xBF58476D1CE4E5B9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94D049BB133111EB);
    let fraction = ((z ^ (z >> 31)) >> 40) as f32 / (1u32 << 24) as f32;
    let extent = (b.max - b.min).max_element();
    let magnitude = b.min.abs().max(b.max.abs()).max_element();
    let pad = fraction * (extent * (1.0 / 4096.0)).max(2.0 * f32::EPSILON * magnitude);
    ObvhsAabb::new(b.min - Vec3A::splat(pad), b.max + Vec3A::splat(pad))
}

/// The BVH of a triangle list with `preset`: obvhs's
/// `build_bvh2_from_tris` pipeline (spatial pre-splits for the presets that
/// ask for them, PLOC, reinsertion, collapse), built from the triangles'
/// boxes grown by [`tie_broken`] so that regular strips of equal triangles
/// do not build in quadratic time. The preset's leaf size stands (obvhs
/// merges leaves while a triangle test costs less than 3 node visits): with
/// the 4-wide packet kernels, smaller leaves (a cost of 2 or 1.5) measured
/// no faster per pick and take more nodes. `primitive_indices` name
/// triangles (a split triangle appears in several leaves).
pub(crate) fn build_triangles(triangles: &[Triangle], preset: BvhPreset) -> Bvh2 {
    let params = preset.params();
    let mut boxes: Vec<ObvhsAabb> = triangles.iter().map(Boundable::aabb).collect();
    let mut indices: Vec<u32> = (0..triangles.len() as u32).collect();
    if params.pre_split && !boxes.is_empty() {
        let areas = boxes.iter().map(ObvhsAabb::half_area);
        let largest = areas.clone().fold(0.0, f32::max);
        let average = areas.sum::<f32>() / boxes.len() as f32;
        split_aabbs_preset(&mut boxes, &mut indices, triangles, average, largest);
    }
    for (i, b) in boxes.iter_mut().enumerate() {
        *b = tie_broken(*b, i);
    }
    let mut bvh = build_bvh2(&boxes, params, &mut Duration::default());
    for p in &mut bvh.primitive_indices {
        *p = indices[*p as usize];
    }
    bvh.uses_spatial_splits = params.pre_split;
    bvh
}

/// The depth of the tree (root = 1).
#[cfg(test)]
pub(crate) fn depth(bvh: &Bvh2) -> usize {
    if bvh.nodes.is_empty() {
        return 0;
    }
    let mut deepest = 0;
    let mut stack = vec![(0usize, 1usize)];
    while let Some((i, d)) = stack.pop() {
        deepest = deepest.max(d);
        let node = &bvh.nodes[i];
        if !node.is_leaf() {
            stack.push((node.first_index as usize, d + 1));
            stack.push((node.first_index as usize + 1, d + 1));
        }
    }
    deepest
}

/// A ray prepared for slab tests: reciprocal direction (IEEE: `1/±0 = ±∞`),
/// the same scaled by [`EXIT_SLACK`] for exit distances, and, per axis,
/// whether the direction is negative (sign bit, so `−0` counts as
/// negative, consistently with its `−∞` reciprocal).
#[derive(Clone, Copy, Debug)]
pub(crate) struct BoxRay {
    origin: Vec3A,
    inv_dir: Vec3A,
    inv_dir_exit: Vec3A,
    negative: BVec3A,
}

/// pbrt's `1 + 2·γ(3)`, `γ(n) = nε/(1 − nε)`, `ε = 2⁻²⁴`: exit distances of a
/// slab test are scaled by it so that rounding can never cull a box the ray
/// truly meets. pbrt scales the rounded `(bound − o)·(1/d)`; we scale the
/// reciprocal once per ray, `(bound − o)·fl(fl(1/d)·S)`. Both round four
/// times, so both carry at most `(1 − ε)⁴` against `S ≈ 1 + 6ε`: the exit is
/// never below the true one (`(1 + 6ε)(1 − 4ε) > 1`). Infinite and NaN
/// components stay as they were (`±∞·S = ±∞`).
const EXIT_SLACK: f32 = 1.0 + 2.0 * (3.0 * f32::EPSILON * 0.5) / (1.0 - 3.0 * f32::EPSILON * 0.5);

impl BoxRay {
    pub(crate) fn new(origin: Vec3A, direction: Vec3A) -> Self {
        let bits = |x: f32| x.is_sign_negative();
        let inv_dir = Vec3A::ONE / direction;
        Self {
            origin,
            inv_dir,
            inv_dir_exit: inv_dir * EXIT_SLACK,
            negative: BVec3A::new(bits(direction.x), bits(direction.y), bits(direction.z)),
        }
    }

    /// The entry distance when the ray meets `b` within `[t_min, t_max]`:
    /// the scalar slab test, the oracle of the 4-wide one
    /// ([`BoxRays::entries`]) in the tests.
    ///
    /// NaN (from `0·∞` when the origin lies on a slab plane of a zero
    /// direction component) is ignored lane by lane: `x.max(t_min)` and
    /// `x.min(t_max)` return the splat operand for a NaN `x` (SSE `maxps`
    /// semantics, and `f32::max` on other targets), so such a slab does not
    /// constrain the interval, which is right: the origin is on its face.
    #[cfg(test)]
    pub(crate) fn entry(&self, b: &ObvhsAabb, t_min: f32, t_max: f32) -> Option<f32> {
        let near = Vec3A::select(self.negative, b.max, b.min);
        let far = Vec3A::select(self.negative, b.min, b.max);
        let t_near = (near - self.origin) * self.inv_dir;
        let t_far = (far - self.origin) * self.inv_dir_exit;
        let entry = t_near.max(Vec3A::splat(t_min)).max_element();
        let exit = t_far.min(Vec3A::splat(t_max)).min_element();
        (entry <= exit).then_some(entry)
    }
}

/// A wide BVH collapsed from obvhs's BVH2 after the build: inner nodes of
/// up to `4·C` children whose boxes are tested `C` `Vec4` slabs at a time
/// (FACTS: one 4-wide test does the work of three BVH2 node visits; wider
/// nodes shorten the chain of dependent node loads further). Leaves are
/// ranges `(first, count)`: of the BVH2's leaf slots after the collapse (the
/// caller keeps `primitive_indices`), or of whatever the caller maps them to
/// with [`Bvh::remap_leaves`].
#[derive(Clone, Debug)]
pub(crate) struct Bvh<const C: usize> {
    /// Inner nodes; the root is `nodes[0]` (empty for an empty BVH2).
    nodes: Vec<Node<C>>,
    /// The most entries the traversal stack can hold (see `collapse`).
    stack_bound: usize,
    /// Whether the traversal prefetches the children it will visit: worth
    /// it only when the tree and its leaves outgrow the caches (see
    /// [`Bvh::prefetch_when`]).
    prefetch: bool,
}

/// Eight children to a node: what models and the top level use. Against
/// four (`Bvh<1>`, tested against the same oracles so that the comparison
/// can be re-run by changing this alias), bare picks were 5–8 % faster on
/// models of 1e3 and 1e6 triangles, on 100 instances of 1e4 and on 1e5
/// instances, and within noise on one 1e5-triangle model (README).
pub(crate) type Bvh8 = Bvh<2>;

impl<const C: usize> Default for Bvh<C> {
    fn default() -> Self {
        Self {
            nodes: Vec::new(),
            stack_bound: 0,
            prefetch: false,
        }
    }
}

/// A lane of a node (`node · width + lane`), or none.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) struct LaneRef(u32);

/// What a BVH2 node folded into a wide node (no lane of its own) maps to.
const NO_LANE: LaneRef = LaneRef(u32::MAX);

/// One inner node: the boxes of its (up to) `4·C` children, structure of
/// arrays so that one `Vec4` operation handles four, and what each child
/// is. 128 bytes for four children, 256 for eight.
#[derive(Clone, Copy, Debug)]
#[repr(align(64))]
struct Node<const C: usize> {
    /// `bounds[axis][0][k]` holds the minima along `axis` of children
    /// `4k..4k + 4`, `bounds[axis][1][k]` their maxima. A missing child has
    /// the empty box `min = +∞, max = −∞`, which no ray enters (see
    /// `BoxRays::entries`).
    bounds: [[[Vec4; C]; 2]; 3],
    /// Inner child: its index in `nodes`; leaf: its first slot (lane `l` is
    /// `child[l / 4][l % 4]`).
    child: [[u32; 4]; C],
    /// Leaf child: its slot count (≥ 1); inner or missing child: 0.
    count: [[u32; 4]; C],
}

impl<const C: usize> Node<C> {
    /// Children per node.
    const WIDTH: usize = 4 * C;

    /// A node with no children (the collapse fills lanes in).
    const EMPTY: Self = Self {
        bounds: [[[Vec4::INFINITY; C], [Vec4::NEG_INFINITY; C]]; 3],
        child: [[0; 4]; C],
        count: [[0; 4]; C],
    };

    /// Stores child `lane`: its box (copied exactly, no rounding) and what
    /// it is.
    fn set_lane(&mut self, lane: usize, b: &ObvhsAabb, child: u32, count: u32) {
        let (k, l) = (lane / 4, lane % 4);
        for axis in 0..3 {
            self.bounds[axis][0][k][l] = b.min[axis];
            self.bounds[axis][1][k][l] = b.max[axis];
        }
        self.child[k][l] = child;
        self.count[k][l] = count;
    }

    /// Child `lane`: what it is, `(child, count)` as the fields say.
    #[inline(always)]
    fn lane(&self, lane: usize) -> (u32, u32) {
        (
            self.child.as_flattened()[lane],
            self.count.as_flattened()[lane],
        )
    }

    /// Whether lane `lane` holds a child (its box is not the empty one).
    fn is_used(&self, lane: usize) -> bool {
        self.bounds[0][0][lane / 4][lane % 4] != f32::INFINITY
    }

    /// The box of child `lane`.
    #[cfg(test)]
    fn lane_box(&self, lane: usize) -> ObvhsAabb {
        let (k, l) = (lane / 4, lane % 4);
        let side = |m: usize| Vec3A::from_array([0, 1, 2].map(|a| self.bounds[a][m][k][l]));
        ObvhsAabb::new(side(0), side(1))
    }
}

/// A [`BoxRay`] splatted for four boxes at once.
struct BoxRays {
    /// Per axis, the origin's component in every lane.
    origin: [Vec4; 3],
    /// Per axis, the IEEE reciprocal of the direction's component.
    inv_dir: [Vec4; 3],
    /// Per axis, the same scaled by [`EXIT_SLACK`].
    inv_dir_exit: [Vec4; 3],
    /// Per axis, whether the direction is negative: `bounds[axis][negative]`
    /// is then the near plane (a `bool` index, so no bounds check).
    negative: [bool; 3],
    /// The range's start in every lane.
    t_min: Vec4,
}

/// The slab test of all of a node's children at once, as the walk asks it:
/// one implementation per instruction set, the same verdicts and entry
/// values from each (tested against the scalar `BoxRay::entry`).
trait ChildBoxes {
    /// The ray splatted for the lanes, from `t_min`.
    fn new(ray: &BoxRay, t_min: f32) -> Self;
    /// The entry distances of the node's children, four to a `Vec4`, and
    /// the mask of the lanes the ray enters within `[t_min, t_max]` (bit
    /// `l` for lane `l`).
    fn entries<const C: usize>(&self, node: &Node<C>, t_max: f32) -> ([Vec4; C], u32);
}

impl ChildBoxes for BoxRays {
    /// Splats each component of `ray` across four lanes (exact copies: the
    /// lane test rounds exactly like the scalar one).
    #[inline(always)]
    fn new(ray: &BoxRay, t_min: f32) -> Self {
        let n = ray.negative;
        Self {
            origin: [0, 1, 2].map(|a| Vec4::splat(ray.origin[a])),
            inv_dir: [0, 1, 2].map(|a| Vec4::splat(ray.inv_dir[a])),
            inv_dir_exit: [0, 1, 2].map(|a| Vec4::splat(ray.inv_dir_exit[a])),
            negative: [n.test(0), n.test(1), n.test(2)],
            t_min: Vec4::splat(t_min),
        }
    }

    /// Lane by lane the same test as `BoxRay::entry` (the same rounded
    /// operations, so the same verdicts and entry values; only the sign of a
    /// zero entry may differ, as `max(−0, +0)` depends on operand order):
    /// the entry distances of the node's children, four to a `Vec4`, and the
    /// mask of the lanes the ray enters within `[t_min, t_max]` (bit `l`
    /// for lane `l`).
    ///
    /// Numerics, per axis `a` and lane:
    /// - `(plane − o)·(1/d)`: IEEE reciprocal, `1/±0 = ±∞`, so an
    ///   axis-parallel ray gets `±∞` outside the slab and is culled exactly.
    /// - NaN (`0·∞`: origin on a plane of a zero direction component) is
    ///   ignored: each `max`/`min` puts the possibly-NaN operand first, and
    ///   SSE `maxps`/`minps` (and glam's scalar fallback) return the second
    ///   operand, which is never NaN (it starts as the `t_min`/`t_max`
    ///   splat). The origin is then on the slab's face, so the slab must not
    ///   constrain the interval.
    /// - The exit goes through the reciprocal scaled by `EXIT_SLACK`
    ///   (`1 + 2γ(3)`) so that the four roundings (reciprocal, scaling,
    ///   subtraction, product) can never cull a box the ray truly meets:
    ///   conservative, as pbrt proves for its order of the same operations.
    /// - A missing child (`min = +∞, max = −∞`) gets a near distance of `+∞`
    ///   and a far one of `−∞` on every axis whatever the sign of `d` (the
    ///   difference with a finite origin stays infinite, never `0·∞`), so
    ///   `entry ≤ exit` fails for any `t_min`, `t_max`.
    /// - Ties are kept: `entry ≤ exit` admits a box whose entry equals
    ///   `t_max`.
    #[inline(always)]
    fn entries<const C: usize>(&self, node: &Node<C>, t_max: f32) -> ([Vec4; C], u32) {
        let mut entries = [self.t_min; C];
        let mut mask = 0;
        for (k, entry) in entries.iter_mut().enumerate() {
            let mut exit = Vec4::splat(t_max);
            for a in 0..3 {
                let neg = self.negative[a];
                let near = node.bounds[a][neg as usize][k];
                let far = node.bounds[a][!neg as usize][k];
                let t_near = (near - self.origin[a]) * self.inv_dir[a];
                let t_far = (far - self.origin[a]) * self.inv_dir_exit[a];
                *entry = t_near.max(*entry);
                exit = t_far.min(exit);
            }
            mask |= entry.cmple(exit).bitmask() << (4 * k);
        }
        (entries, mask)
    }
}

/// The same slab test eight lanes at a time in AVX's 256-bit registers:
/// the same operations in the same order as [`BoxRays::entries`], so the
/// same roundings, verdicts and entry values (AVX's `vmaxps`/`vminps`
/// return their second operand on NaN exactly as SSE's do). For even `C`
/// only: the walk chooses it only then, and only when the CPU has AVX.
#[cfg(target_arch = "x86_64")]
struct BoxRays8 {
    origin: [std::arch::x86_64::__m256; 3],
    inv_dir: [std::arch::x86_64::__m256; 3],
    inv_dir_exit: [std::arch::x86_64::__m256; 3],
    negative: [bool; 3],
    t_min: std::arch::x86_64::__m256,
}

#[cfg(target_arch = "x86_64")]
impl ChildBoxes for BoxRays8 {
    #[inline(always)]
    fn new(ray: &BoxRay, t_min: f32) -> Self {
        use std::arch::x86_64::_mm256_set1_ps;
        // No closures (nor `array::map`) here or below: a closure is a
        // function of its own, compiled without AVX, into which the
        // intrinsics would not inline.
        #[inline(always)]
        fn splat(v: Vec3A) -> [std::arch::x86_64::__m256; 3] {
            let [x, y, z] = v.to_array();
            // SAFETY: only reached from `Bvh::walk_avx`, on a CPU with AVX.
            unsafe { [_mm256_set1_ps(x), _mm256_set1_ps(y), _mm256_set1_ps(z)] }
        }
        let n = ray.negative;
        Self {
            origin: splat(ray.origin),
            inv_dir: splat(ray.inv_dir),
            inv_dir_exit: splat(ray.inv_dir_exit),
            negative: [n.test(0), n.test(1), n.test(2)],
            // SAFETY: as above.
            t_min: unsafe { _mm256_set1_ps(t_min) },
        }
    }

    #[inline(always)]
    fn entries<const C: usize>(&self, node: &Node<C>, t_max: f32) -> ([Vec4; C], u32) {
        use std::arch::x86_64::*;
        let mut entries = [Vec4::ZERO; C];
        let mut mask = 0;
        for pair in 0..C / 2 {
            // SAFETY: AVX as above; lanes `8·pair..8·pair + 8` of each plane
            // are two adjacent `Vec4`s of the node, read unaligned-safe.
            unsafe {
                let mut entry = self.t_min;
                let mut exit = _mm256_set1_ps(t_max);
                for a in 0..3 {
                    let neg = self.negative[a] as usize;
                    let near = _mm256_loadu_ps(node.bounds[a][neg][2 * pair..].as_ptr().cast());
                    let far = _mm256_loadu_ps(node.bounds[a][1 - neg][2 * pair..].as_ptr().cast());
                    let t_near =
                        _mm256_mul_ps(_mm256_sub_ps(near, self.origin[a]), self.inv_dir[a]);
                    let t_far =
                        _mm256_mul_ps(_mm256_sub_ps(far, self.origin[a]), self.inv_dir_exit[a]);
                    entry = _mm256_max_ps(t_near, entry);
                    exit = _mm256_min_ps(t_far, exit);
                }
                let hit = _mm256_movemask_ps(_mm256_cmp_ps::<_CMP_LE_OQ>(entry, exit)) as u32;
                mask |= hit << (8 * pair);
                _mm256_storeu_ps(entries[2 * pair..].as_mut_ptr().cast(), entry);
            }
        }
        (entries, mask)
    }
}

/// Whether this CPU runs [`BoxRays8`] (std caches the answer: one load).
/// The AVX tests are skipped where it does not, as the traversal never
/// chooses it there.
#[cfg(target_arch = "x86_64")]
fn has_avx() -> bool {
    std::is_x86_feature_detected!("avx")
}

/// Asks the cache for the `lines` 64-byte lines from `start` without
/// waiting: the traversal names every child it will visit before it visits
/// the first, so their loads overlap instead of queueing. A fixed count of
/// lines from a pointer, with no loop and no bounds check (callgrind: the
/// slice-walking version cost 386 instructions per pick on a 1e5-triangle
/// model, this one ~150). A hint: no effect on results whatever the
/// address (a pointer past the end is never dereferenced), and a no-op off
/// x86-64.
#[inline(always)]
pub(crate) fn prefetch<T>(start: *const T, lines: usize) {
    #[cfg(target_arch = "x86_64")]
    for line in 0..lines {
        use std::arch::x86_64::{_mm_prefetch, _MM_HINT_T0};
        let at = start.cast::<i8>().wrapping_add(64 * line);
        // SAFETY: prefetching never faults, whatever the address.
        unsafe { _mm_prefetch::<_MM_HINT_T0>(at) };
    }
    #[cfg(not(target_arch = "x86_64"))]
    let _ = (start, lines);
}

/// The size from which a tree's traversal prefetches: this machine's L2 per
/// core (2 MB), between the sizes measured faster without (0.5 MB) and with
/// (5 MB) prefetching.
pub(crate) const PREFETCH_BYTES: usize = 2 << 20;

/// A child waiting on the traversal stack with its entry distance.
#[derive(Clone, Copy)]
struct Pending {
    /// As [`Node::child`].
    child: u32,
    /// As [`Node::count`].
    count: u32,
    /// Its entry distance when pushed (it is skipped if the best hit has
    /// since come nearer).
    t: f32,
}

/// Per BVH2 node, the slot range `(first, count)` its subtree's leaves
/// cover, when they cover one contiguous range (obvhs usually lays sibling
/// leaves out side by side, not always: `None` where they are not).
fn subtree_ranges(bvh: &Bvh2) -> Vec<Option<(u32, u32)>> {
    let src = &bvh.nodes;
    let mut ranges = vec![None; src.len()];
    if src.is_empty() {
        return ranges;
    }
    // Post-order with an explicit stack (no recursion, whatever the depth).
    let mut stack = vec![(0usize, false)];
    while let Some((n, children_done)) = stack.pop() {
        let first = src[n].first_index;
        if src[n].is_leaf() {
            ranges[n] = Some((first, src[n].prim_count));
        } else if !children_done {
            stack.extend([
                (n, true),
                (first as usize, false),
                (first as usize + 1, false),
            ]);
        } else {
            ranges[n] = match (ranges[first as usize], ranges[first as usize + 1]) {
                (Some(a), Some(b)) if a.0 + a.1 == b.0 => Some((a.0, a.1 + b.1)),
                (Some(a), Some(b)) if b.0 + b.1 == a.0 => Some((b.0, a.1 + b.1)),
                _ => None,
            };
        }
    }
    ranges
}

impl<const C: usize> Bvh<C> {
    /// Children per node.
    const WIDTH: usize = Node::<C>::WIDTH;

    /// Collapses `bvh` into a wide tree: each node takes its BVH2 node's
    /// two children, then repeatedly replaces the inner child of largest
    /// surface area by its two children while fewer than `4·C` (the usual
    /// SAH-friendly collapse: big boxes are the ones rays enter most).
    /// Children boxes are the BVH2's, copied exactly, so every box still
    /// holds its primitives and the traversal stays conservative.
    ///
    /// An inner child whose subtree covers at most `merge_up_to` slots, one
    /// contiguous range of them, becomes a single leaf over that range
    /// instead of a node of its own. Under a full parent the greedy collapse
    /// leaves such small subtrees behind as nodes of two or three leaves
    /// (41 % of a 1e5-triangle model's nodes had two); a few more packet
    /// tests cost less than visiting them (README).
    pub(crate) fn collapse(bvh: &Bvh2, merge_up_to: u32) -> Self {
        Self::collapse_with_lanes(bvh, merge_up_to).0
    }

    /// [`Bvh::collapse`], also returning for each BVH2 node the lane that
    /// holds its box (for [`Bvh::refit_lane`]; none for the nodes inside a
    /// merged leaf, whose root's lane holds their boxes).
    pub(crate) fn collapse_with_lanes(bvh: &Bvh2, merge_up_to: u32) -> (Self, Vec<LaneRef>) {
        const { assert!(C == 1 || C == 2, "4 or 8 children") };
        let src = &bvh.nodes;
        if src.is_empty() {
            return (Self::default(), Vec::new());
        }
        let mut lane_of = vec![NO_LANE; src.len()];
        // Only a merging collapse needs them (the top level's, redone per
        // insertion, does not).
        let ranges = if merge_up_to > 0 {
            subtree_ranges(bvh)
        } else {
            Vec::new()
        };
        let mut nodes = vec![Node::EMPTY];
        // (BVH2 node, wide node it becomes, its depth): explicit work list,
        // no recursion, whatever the tree's depth.
        let mut work = vec![(0usize, 0usize, 1usize)];
        let mut deepest = 1;
        while let Some((n2, n4, d)) = work.pop() {
            deepest = deepest.max(d);
            // The BVH2 nodes that become this node's lanes (no allocation:
            // collapses run once per build and once per top-level insertion).
            let mut lanes = [0usize; 8];
            let mut used = if src[n2].is_leaf() {
                lanes[0] = n2; // a one-leaf tree: the root holds the leaf
                1
            } else {
                let first = src[n2].first_index as usize;
                lanes[..2].copy_from_slice(&[first, first + 1]);
                2
            };
            while used < Self::WIDTH {
                let widest = lanes[..used]
                    .iter()
                    .enumerate()
                    .filter(|(_, &c)| !src[c].is_leaf())
                    .max_by(|(_, &a), (_, &b)| {
                        src[a]
                            .aabb()
                            .half_area()
                            .total_cmp(&src[b].aabb().half_area())
                    })
                    .map(|(i, _)| i);
                let Some(i) = widest else { break };
                let first = src[lanes[i]].first_index as usize;
                lanes[i] = first;
                lanes[used] = first + 1;
                used += 1;
            }
            for (lane, &c) in lanes[..used].iter().enumerate() {
                let node = &src[c];
                lane_of[c] = LaneRef((n4 * Self::WIDTH + lane) as u32);
                let merged = ranges
                    .get(c)
                    .copied()
                    .flatten()
                    .filter(|&(_, count)| !node.is_leaf() && count <= merge_up_to);
                if let Some((first, count)) = merged {
                    nodes[n4].set_lane(lane, node.aabb(), first, count);
                } else if node.is_leaf() {
                    nodes[n4].set_lane(lane, node.aabb(), node.first_index, node.prim_count);
                } else {
                    let index = nodes.len();
                    nodes.push(Node::EMPTY);
                    nodes[n4].set_lane(lane, node.aabb(), index as u32, 0);
                    work.push((c, index, d + 1));
                }
            }
        }
        // Each inner node visited leaves at most `width − 1` children on the
        // stack while its nearest child is visited, so along a root-to-leaf
        // path of `deepest` inner nodes the stack never exceeds
        // (width − 1)·deepest + 1.
        let bvh = Self {
            nodes,
            stack_bound: (Self::WIDTH - 1) * deepest + 1,
            prefetch: true,
        };
        (bvh, lane_of)
    }

    /// Prefetches children only when the nodes and `leaf_bytes` (what the
    /// leaves lead to) come to at least [`PREFETCH_BYTES`]. Measured per pick
    /// without any prefetch, with 4-wide nodes: 2 % faster on a
    /// 1e3-triangle model (53 KB) and on 100 instances of a 1e4-triangle one
    /// (0.57 MB), 8–9 % slower on 1e5- and 1e6-triangle models (5–50 MB);
    /// with 8-wide nodes and the pointer prefetch, 5 % slower on those two.
    pub(crate) fn prefetch_when(mut self, leaf_bytes: usize) -> Self {
        self.prefetch = self.bytes() + leaf_bytes >= PREFETCH_BYTES;
        self
    }

    /// Every leaf's slot range `(first, count)`, in node order.
    pub(crate) fn leaf_ranges(&self) -> impl Iterator<Item = (u32, u32)> + '_ {
        self.nodes.iter().flat_map(|n| {
            (0..Self::WIDTH)
                .map(|lane| n.lane(lane))
                .filter(|&(_, count)| count > 0)
        })
    }

    /// Replaces every leaf's slot range `(first, count)` by `f(first,
    /// count)` (a range of whatever the caller's leaves index; `count ≥ 1`).
    pub(crate) fn remap_leaves(&mut self, f: impl Fn(u32, u32) -> (u32, u32)) {
        for node in &mut self.nodes {
            let lanes = node.child.as_flattened_mut().iter_mut();
            for (child, count) in lanes.zip(node.count.as_flattened_mut()) {
                if *count > 0 {
                    (*child, *count) = f(*child, *count);
                    debug_assert!(*count > 0);
                }
            }
        }
    }

    /// Sets the box of `lane` (a BVH2 node's lane from
    /// [`Bvh::collapse_with_lanes`]; nothing for a node without one): after
    /// a refit of the BVH2, doing this for every node refitted keeps the two
    /// trees' boxes equal.
    pub(crate) fn refit_lane(&mut self, lane: LaneRef, b: &ObvhsAabb) {
        if lane != NO_LANE {
            let (node, lane) = (lane.0 as usize / Self::WIDTH, lane.0 as usize % Self::WIDTH);
            let (child, count) = self.nodes[node].lane(lane);
            self.nodes[node].set_lane(lane, b, child, count);
        }
    }

    /// Checks that every lane's box holds the boxes `leaf_box` gives for
    /// the leaves beneath it (the property traversal needs: a box that
    /// misses one of its leaves culls it); the first lane that does not, as
    /// `Err`.
    #[cfg(test)]
    pub(crate) fn check_holds_leaves(
        &self,
        leaf_box: &impl Fn(u32, u32) -> ObvhsAabb,
    ) -> Result<(), String> {
        fn held<const C: usize>(
            bvh: &Bvh<C>,
            n: usize,
            leaf_box: &impl Fn(u32, u32) -> ObvhsAabb,
        ) -> Result<ObvhsAabb, String> {
            let node = &bvh.nodes[n];
            let mut all = ObvhsAabb::empty();
            for lane in 0..Bvh::<C>::WIDTH {
                let (child, count) = node.lane(lane);
                let b = match count {
                    0 if !node.is_used(lane) => continue,
                    0 => held(bvh, child as usize, leaf_box)?,
                    count => leaf_box(child, count),
                };
                let lane_box = node.lane_box(lane);
                if !(lane_box.min.cmple(b.min).all() && lane_box.max.cmpge(b.max).all()) {
                    return Err(format!("node {n} lane {lane} does not hold {b:?}"));
                }
                all = all.union(&b);
            }
            Ok(all)
        }
        if self.nodes.is_empty() {
            return Ok(());
        }
        held(self, 0, leaf_box).map(|_| ())
    }

    /// The number of inner nodes.
    pub(crate) fn len(&self) -> usize {
        self.nodes.len()
    }

    /// Bytes held by the nodes.
    pub(crate) fn bytes(&self) -> usize {
        std::mem::size_of_val(self.nodes.as_slice())
    }

    /// Nearest-first stack traversal: `leaf` is called once per leaf the ray
    /// enters, with its slot range `(first, count)`, and may shrink `t_max`
    /// (closest hit) or break (any hit); children whose entry exceeds the
    /// current `t_max` are skipped, equal entries are kept (so equal-`t`
    /// hits can be ordered by id).
    /// `prefetch_leaf` is told the first slot of every leaf entered as soon
    /// as its box is tested (when the node had other children to visit
    /// first), so that the caller can ask for its triangles early.
    ///
    /// A tree of one leaf (a scene of one instance, a model of a few
    /// triangles) calls `leaf` with no box test at all: what the leaf holds
    /// tests itself more tightly (an instance's bounding sphere, a model's
    /// triangles), so the box would only repeat that work.
    ///
    /// The node test runs eight lanes at a time in AVX ([`BoxRays8`]) for
    /// even `C` on a CPU that has it, else in `Vec4`s ([`BoxRays`]): the
    /// same verdicts and entries, so the same visits in the same order.
    #[inline(always)]
    pub(crate) fn traverse(
        &self,
        ray: &BoxRay,
        t_min: f32,
        t_max: &mut f32,
        prefetch_leaf: impl Fn(u32),
        mut leaf: impl FnMut(u32, u32, &mut f32) -> ControlFlow<()>,
    ) -> ControlFlow<()> {
        if let [root] = self.nodes.as_slice() {
            let (child, count) = root.lane(0);
            if count > 0 && !root.is_used(1) {
                return leaf(child, count, t_max);
            }
        }
        if self.nodes.is_empty() {
            return ControlFlow::Continue(());
        }
        #[cfg(target_arch = "x86_64")]
        if C % 2 == 0 && has_avx() {
            // SAFETY: the CPU has AVX.
            return unsafe { self.walk_avx(ray, t_min, t_max, prefetch_leaf, leaf) };
        }
        self.walk::<BoxRays>(ray, t_min, t_max, prefetch_leaf, leaf)
    }

    /// [`Bvh::walk`] with the slab test in AVX ([`BoxRays8`]), the whole
    /// walk compiled for AVX so that the 256-bit operations inline.
    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx")]
    unsafe fn walk_avx(
        &self,
        ray: &BoxRay,
        t_min: f32,
        t_max: &mut f32,
        prefetch_leaf: impl Fn(u32),
        leaf: impl FnMut(u32, u32, &mut f32) -> ControlFlow<()>,
    ) -> ControlFlow<()> {
        self.walk::<BoxRays8>(ray, t_min, t_max, prefetch_leaf, leaf)
    }

    /// The walk of [`Bvh::traverse`] over a tree of at least one node, with
    /// the slab test `L`.
    #[inline(always)]
    fn walk<L: ChildBoxes>(
        &self,
        ray: &BoxRay,
        t_min: f32,
        t_max: &mut f32,
        prefetch_leaf: impl Fn(u32),
        mut leaf: impl FnMut(u32, u32, &mut f32) -> ControlFlow<()>,
    ) -> ControlFlow<()> {
        let nodes = &self.nodes;
        let ray = L::new(ray, t_min);
        // Left uninitialised (zeroing it cost more than a node test per
        // traversal, callgrind). Bound: `stack_bound ≤ INLINE`
        // for trees up to 31 levels of 4-wide nodes (13 of 8-wide), else on
        // the heap.
        const INLINE: usize = 96;
        let mut inline = [const { MaybeUninit::<Pending>::uninit() }; INLINE];
        let mut heap = Vec::new();
        let stack: &mut [MaybeUninit<Pending>] = if self.stack_bound <= INLINE {
            &mut inline
        } else {
            heap.resize(self.stack_bound, MaybeUninit::uninit());
            &mut heap
        };
        let mut len = 0;
        let mut current = 0usize;
        loop {
            let node = &nodes[current];
            let (entries, mask) = ray.entries(node, *t_max);
            if mask != 0 {
                let entries = entries.map(|e| e.to_array());
                let entry = entries.as_flattened();
                let pending = |lane: u32| {
                    let (child, count) = node.lane(lane as usize);
                    Pending {
                        child,
                        count,
                        t: entry[lane as usize],
                    }
                };
                // With more than one child to visit, each is named to the
                // cache as it is read, before the nearest is visited.
                let ask = |p: &Pending| {
                    if self.prefetch {
                        if p.count == 0 {
                            let lines = std::mem::size_of::<Node<C>>() / 64;
                            prefetch(nodes.as_ptr().wrapping_add(p.child as usize), lines);
                        } else {
                            prefetch_leaf(p.child);
                        }
                    }
                };
                let first = mask.trailing_zeros();
                let rest = mask & (mask - 1);
                // The nearest entered child is visited next without a trip
                // through the stack; the others are pushed. Its entry is at
                // most its exit, which is at most `t_max`: no range check.
                let nearest = if rest == 0 {
                    pending(first)
                } else if rest & (rest - 1) == 0 {
                    let (a, b) = (pending(first), pending(rest.trailing_zeros()));
                    ask(&a);
                    ask(&b);
                    // Strict `<`: on equal entries the lower lane goes first.
                    let (near, far) = if b.t < a.t { (b, a) } else { (a, b) };
                    stack[len].write(far);
                    len += 1;
                    near
                } else {
                    // Three or more: insertion sort into the stack so that
                    // `stack[base..len]` is in decreasing entry order, then
                    // take the top (the nearest).
                    let base = len;
                    let mut m = mask;
                    while m != 0 {
                        let p = pending(m.trailing_zeros());
                        m &= m - 1;
                        ask(&p);
                        let mut j = len;
                        // SAFETY: `base ≤ j − 1 < len`: written by this loop.
                        while j > base && unsafe { stack[j - 1].assume_init() }.t < p.t {
                            stack[j] = stack[j - 1];
                            j -= 1;
                        }
                        stack[j].write(p);
                        len += 1;
                    }
                    len -= 1;
                    // SAFETY: three or more were written above; `len` is the top.
                    unsafe { stack[len].assume_init() }
                };
                if nearest.count == 0 {
                    current = nearest.child as usize;
                    continue;
                }
                leaf(nearest.child, nearest.count, t_max)?;
            }
            // Pop until an inner node still in range, running leaves on the way.
            loop {
                if len == 0 {
                    return ControlFlow::Continue(());
                }
                len -= 1;
                // SAFETY: entries below `len` were written by the pushes above.
                let p = unsafe { stack[len].assume_init() };
                if p.t > *t_max {
                    continue;
                }
                if p.count == 0 {
                    current = p.child as usize;
                    break;
                }
                leaf(p.child, p.count, t_max)?;
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn unit_box() -> ObvhsAabb {
        ObvhsAabb::new(Vec3A::ZERO, Vec3A::ONE)
    }

    #[test]
    fn axis_aligned_rays_on_and_inside_faces_enter() {
        // Regression (FACTS.md trap 1): obvhs clamps 1/0 to 2^23 and culled
        // boxes for axis-aligned rays whose origin is near a face.
        let b = unit_box();
        for o in [
            Vec3A::new(0.5, 1.0 - 1e-7, 1000.0), // just inside the y face, far away
            Vec3A::new(0.5, 1.0, 1000.0),        // exactly on the y face: 0·∞ = NaN
            Vec3A::new(0.0, 0.0, 1e4),           // on an edge
        ] {
            let r = BoxRay::new(o, -Vec3A::Z);
            assert!(r.entry(&b, 0.0, f32::INFINITY).is_some(), "{o}");
            let r = BoxRay::new(o, Vec3A::new(0.0, -0.0, -1.0));
            assert!(r.entry(&b, 0.0, f32::INFINITY).is_some(), "{o} with -0");
        }
        let outside = BoxRay::new(Vec3A::new(0.5, 1.0 + 1e-6, 1000.0), -Vec3A::Z);
        assert!(outside.entry(&b, 0.0, f32::INFINITY).is_none());
    }

    /// A row of `n` equal unit triangles, spacing 1 along x.
    fn strip(n: usize) -> Vec<Triangle> {
        (0..n)
            .map(|i| {
                let x = Vec3A::X * i as f32;
                Triangle {
                    v0: x,
                    v1: x + Vec3A::X,
                    v2: x + Vec3A::Y,
                }
            })
            .collect()
    }

    #[test]
    fn regular_strips_build_shallow_trees_for_every_preset() {
        // Regression: PLOC's merge costs tie on a regular row, every node
        // picks the same neighbour, one pair merges per pass: ~n passes of
        // O(n) each, a quadratic build (3·10^4 triangles: 32 s, Medium).
        // Not a timing assertion: obvhs records the pass count in
        // `max_depth` (= max(96, passes + 1)); a balanced build of 2·10^4
        // leaves needs a few dozen passes, the tie chain about 10^4.
        let tris = strip(20_000);
        for preset in BvhPreset::ALL {
            let bvh = build_triangles(&tris, preset);
            assert!(
                bvh.max_depth <= 96,
                "{preset:?}: {} PLOC passes",
                bvh.max_depth
            );
            assert!(depth(&bvh) <= 96, "{preset:?}: depth {}", depth(&bvh));
            // Every triangle is still in the tree (spatial splits may repeat).
            let mut seen = vec![false; tris.len()];
            for &p in &bvh.primitive_indices {
                seen[p as usize] = true;
            }
            assert!(seen.iter().all(|&s| s), "{preset:?}");
        }
    }

    #[test]
    fn tie_breaking_growth_only_grows_and_survives_rounding_far_away() {
        for center in [0.0f32, 1.0, 1e3, 1e6] {
            let b = ObvhsAabb::new(Vec3A::splat(center), Vec3A::splat(center + 1.0));
            let grown: Vec<_> = (0..64).map(|i| tie_broken(b, i)).collect();
            for g in &grown {
                assert!(g.min.cmple(b.min).all() && g.max.cmpge(b.max).all());
            }
            // Distinct growths (what breaks the ties), even where an ulp is 0.06.
            let mut extents: Vec<u32> = grown
                .iter()
                .map(|g| (g.max.x - g.min.x).to_bits())
                .collect();
            extents.sort_unstable();
            extents.dedup();
            assert!(extents.len() >= 3, "{center}: {} distinct", extents.len());
        }
    }

    #[test]
    fn range_limits_are_respected() {
        let r = BoxRay::new(Vec3A::new(0.5, 0.5, 3.0), -Vec3A::Z);
        assert_eq!(r.entry(&unit_box(), 0.0, 10.0), Some(2.0));
        assert!(r.entry(&unit_box(), 0.0, 1.9).is_none());
        assert!(r.entry(&unit_box(), 3.1, 10.0).is_none());
        // Origin inside: entry is t_min.
        let inside = BoxRay::new(Vec3A::splat(0.5), Vec3A::X);
        assert_eq!(inside.entry(&unit_box(), 0.0, 10.0), Some(0.0));
    }

    /// A box from a seeded stream: mostly ordinary, some flat on an axis
    /// (zero-thickness slabs, where `0·∞` lanes occur), corners on a coarse
    /// grid so that ray origins land exactly on planes.
    fn random_box(rng: &mut crate::rng::SplitMix64) -> ObvhsAabb {
        let mut coord = || (rng.next_f32() * 8.0).floor() - 4.0;
        let a = Vec3A::new(coord(), coord(), coord());
        let b = Vec3A::new(coord(), coord(), coord());
        ObvhsAabb::new(a.min(b), a.max(b))
    }

    /// A ray from a random point around the soups' cube, in a direction
    /// with some components exactly `±0`.
    fn random_ray(rng: &mut crate::rng::SplitMix64) -> BoxRay {
        let o = Vec3A::new(rng.next_f32(), rng.next_f32(), rng.next_f32()) * 30.0 - 10.0;
        BoxRay::new(o, random_direction(rng))
    }

    /// Asserts that a full traversal of `bvh` by `ray` (no `t_max`
    /// shrinking) hands each of `slots` slots to its leaf callback at most
    /// once, and exactly once when the scalar slab test (the oracle) enters
    /// `slot_box(slot)`.
    fn assert_every_entered_slot_reached_once<const C: usize>(
        bvh: &Bvh<C>,
        ray: &BoxRay,
        slots: usize,
        slot_box: impl Fn(usize) -> ObvhsAabb,
        context: &str,
    ) {
        let mut seen = vec![0u32; slots];
        let _ = bvh.traverse(
            ray,
            0.0,
            &mut f32::INFINITY.clone(),
            |_| {},
            |f, c, _| {
                (f..f + c).for_each(|s| seen[s as usize] += 1);
                ControlFlow::Continue(())
            },
        );
        for (slot, &n) in seen.iter().enumerate() {
            let enters = ray.entry(&slot_box(slot), 0.0, f32::INFINITY).is_some();
            assert!(
                n <= 1 && (!enters || n == 1),
                "{context}: slot {slot} seen {n}"
            );
        }
    }

    /// A direction with some components exactly `±0`.
    fn random_direction(rng: &mut crate::rng::SplitMix64) -> Vec3A {
        let mut c = || match (rng.next_f32() * 5.0) as u32 {
            0 => 0.0,
            1 => -0.0,
            _ => rng.next_f32() * 2.0 - 1.0,
        };
        let d = Vec3A::new(c(), c(), c());
        if d == Vec3A::ZERO {
            Vec3A::X
        } else {
            d
        }
    }

    #[test]
    fn the_slab_test_never_culls_a_box_the_ray_meets_exactly_on_its_boundary() {
        // Oracle: the ray is aimed from far away at a point on a face, an
        // edge or a corner of the box (exact in f32, so the true ray meets
        // the closed box there); the f32 test must enter it. Without the
        // exit slack it culls 6,552 of these 200,000 boxes.
        let mut rng = crate::rng::SplitMix64::new(17);
        let mut culled = Vec::new();
        for case in 0..200_000 {
            let lo = Vec3A::new(rng.next_f32(), rng.next_f32(), rng.next_f32()) * 200.0 - 100.0;
            let size = Vec3A::new(rng.next_f32(), rng.next_f32(), rng.next_f32()) * 3.0 + 0.01;
            let b = ObvhsAabb::new(lo, lo + size);
            // A boundary point: each axis at the min, the max or inside,
            // at least one of them on a plane.
            let pick = |i: usize, r: f32| match (r * 3.0) as u32 {
                0 => b.min[i],
                1 => b.max[i],
                _ => b.min[i] + size[i] * 0.5,
            };
            let mut target = Vec3A::new(
                pick(0, rng.next_f32()),
                pick(1, rng.next_f32()),
                pick(2, rng.next_f32()),
            );
            let on = (rng.next_f32() * 3.0) as usize;
            target[on] = if rng.next_f32() < 0.5 {
                b.min[on]
            } else {
                b.max[on]
            };
            let origin =
                target + (Vec3A::new(rng.next_f32(), rng.next_f32(), rng.next_f32()) - 0.5) * 1e4;
            let d = target - origin;
            // The aimed point is at t where origin + t·d = target; rounding
            // of `d` moves the true ray by less than an ulp, so take the
            // exact f64 line through origin along the rounded d and keep
            // only cases where it still meets the closed box (f64 slabs).
            let (o64, d64) = (origin.as_dvec3(), d.as_dvec3());
            let (mut enter, mut exit) = (0.0f64, f64::INFINITY);
            for a in 0..3 {
                let (lo, hi) = (b.min[a] as f64, b.max[a] as f64);
                if d64[a] == 0.0 {
                    if o64[a] < lo || o64[a] > hi {
                        exit = -1.0;
                    }
                    continue;
                }
                let (t0, t1) = ((lo - o64[a]) / d64[a], (hi - o64[a]) / d64[a]);
                enter = enter.max(t0.min(t1));
                exit = exit.min(t0.max(t1));
            }
            if enter > exit {
                continue;
            }
            let ray = BoxRay::new(origin, d);
            if ray.entry(&b, 0.0, f32::INFINITY).is_none() {
                culled.push(case);
            }
        }
        assert!(
            culled.is_empty(),
            "{} culled, first {:?}",
            culled.len(),
            &culled[..culled.len().min(5)]
        );
    }

    /// The wide slab test `L` against the scalar one, lane by lane, on a
    /// node of `4·C` random boxes.
    fn wide_test_equals_the_scalar_slab_test<const C: usize, L: ChildBoxes>() {
        // The oracle is `BoxRay::entry`, tested above on the faces and
        // ranges; the lane test must give the same verdict and the same
        // entry for every lane, including 0·∞ lanes (origins on the
        // grid of box planes with zero direction components).
        let mut rng = crate::rng::SplitMix64::new(11);
        let (mut entered, mut missed, mut zero_lanes) = (0, 0, 0);
        for _ in 0..20_000 / C {
            let boxes: Vec<ObvhsAabb> = (0..4 * C).map(|_| random_box(&mut rng)).collect();
            let mut node = Node::<C>::EMPTY;
            for (lane, b) in boxes.iter().enumerate() {
                node.set_lane(lane, b, 0, 1);
            }
            let o = Vec3A::new(
                (rng.next_f32() * 12.0).floor() - 6.0,
                (rng.next_f32() * 12.0).floor() - 6.0,
                rng.next_f32() * 12.0 - 6.0,
            );
            // Aimed at the boxes' region, with some components zeroed.
            let aim = Vec3A::new(rng.next_f32(), rng.next_f32(), rng.next_f32()) * 6.0 - 3.0;
            let zeros = random_direction(&mut rng); // keeps its ±0 components
            let d = Vec3A::select(zeros.cmpeq(Vec3A::ZERO), zeros, aim - o);
            let d = if d == Vec3A::ZERO { Vec3A::X } else { d };
            zero_lanes += d.cmpeq(Vec3A::ZERO).bitmask().count_ones();
            let ray = BoxRay::new(o, d);
            let t_min = [0.0, -f32::INFINITY, 0.5][(rng.next_f32() * 3.0) as usize];
            let t_max = [f32::INFINITY, 3.0, t_min][(rng.next_f32() * 3.0) as usize];
            let (entries, mask) = L::new(&ray, t_min).entries(&node, t_max);
            for (lane, b) in boxes.iter().enumerate() {
                let scalar = ray.entry(b, t_min, t_max);
                assert_eq!(mask >> lane & 1 == 1, scalar.is_some(), "{b:?} {ray:?}");
                if let Some(t) = scalar {
                    // Equal values (±0 may differ: `max(−0, +0)` is order-dependent).
                    assert_eq!(entries[lane / 4][lane % 4], t);
                    entered += 1;
                } else {
                    missed += 1;
                }
            }
        }
        assert!(
            entered > 5_000 && missed > 5_000 && zero_lanes > 1_000 / C as u32,
            "{entered} {missed} {zero_lanes}"
        );
    }

    #[test]
    fn four_and_eight_lane_tests_equal_the_scalar_slab_test() {
        wide_test_equals_the_scalar_slab_test::<1, BoxRays>();
        wide_test_equals_the_scalar_slab_test::<2, BoxRays>();
        #[cfg(target_arch = "x86_64")]
        if has_avx() {
            wide_test_equals_the_scalar_slab_test::<2, BoxRays8>();
            wide_test_equals_the_scalar_slab_test::<4, BoxRays8>();
        }
    }

    #[test]
    fn missing_children_are_never_entered() {
        let ranges = [(0.0, f32::INFINITY), (-f32::INFINITY, f32::INFINITY)];
        let signs = [1.0f32, -1.0, 0.0, -0.0];
        for x in signs {
            for y in signs {
                for z in signs {
                    let d = Vec3A::new(x, y, z);
                    if d == Vec3A::ZERO {
                        continue;
                    }
                    for o in [Vec3A::ZERO, Vec3A::splat(-1e30), Vec3A::splat(3.0)] {
                        let ray = BoxRay::new(o, d);
                        for (t_min, t_max) in ranges {
                            let masks = [
                                BoxRays::new(&ray, t_min)
                                    .entries(&Node::<1>::EMPTY, t_max)
                                    .1,
                                BoxRays::new(&ray, t_min)
                                    .entries(&Node::<2>::EMPTY, t_max)
                                    .1,
                                #[cfg(target_arch = "x86_64")]
                                if has_avx() {
                                    BoxRays8::new(&ray, t_min)
                                        .entries(&Node::<2>::EMPTY, t_max)
                                        .1
                                } else {
                                    0
                                },
                            ];
                            assert_eq!(masks, [0; _], "{o} {d} [{t_min}, {t_max}]");
                        }
                    }
                }
            }
        }
    }

    /// Random small triangles in a cube, and a BVH2 of them.
    fn soup(n: usize, preset: BvhPreset) -> (Vec<Triangle>, Bvh2) {
        let mut rng = crate::rng::SplitMix64::new(n as u64);
        let mut p = || Vec3A::new(rng.next_f32(), rng.next_f32(), rng.next_f32()) * 10.0;
        let tris: Vec<Triangle> = (0..n)
            .map(|_| {
                let c = p();
                let v = |q: Vec3A| c + (q - Vec3A::splat(5.0)) * 0.05;
                Triangle {
                    v0: v(p()),
                    v1: v(p()),
                    v2: v(p()),
                }
            })
            .collect();
        let bvh = build_triangles(&tris, preset);
        (tris, bvh)
    }

    /// The collapse into `4·C`-wide nodes keeps every BVH2 leaf once, with
    /// its box, and references every inner node once.
    fn collapse_keeps_every_leaf_once_with_its_box<const C: usize>() {
        for (n, preset) in [
            (1, BvhPreset::Medium),
            (3, BvhPreset::Fastest),
            (2000, BvhPreset::Medium),
            (2000, BvhPreset::Fastest),
        ] {
            let (_, bvh2) = soup(n, preset);
            let wide = Bvh::<C>::collapse(&bvh2, 0);
            let mut leaves2: Vec<_> = bvh2
                .nodes
                .iter()
                .filter(|n| n.is_leaf())
                .map(|n| (n.first_index, n.prim_count, *n.aabb()))
                .collect();
            let mut leaves = Vec::new();
            let mut inner_refs = vec![0; wide.nodes.len()];
            for node in &wide.nodes {
                let used = (0..4 * C).filter(|&l| node.is_used(l)).count();
                // Used lanes come first, and a node has at least two children
                // unless it is the root of a one-leaf tree.
                assert!((0..used).all(|l| node.is_used(l)));
                assert!(used >= 2 || wide.nodes.len() == 1, "{used} children");
                // The collapse stops short of full only when every child is
                // a leaf (nothing left to open).
                assert!(
                    used == 4 * C || (0..used).all(|l| node.lane(l).1 > 0),
                    "{used} children, an inner one among them"
                );
                for lane in 0..used {
                    let (child, count) = node.lane(lane);
                    if count == 0 {
                        inner_refs[child as usize] += 1;
                    } else {
                        leaves.push((child, count, node.lane_box(lane)));
                    }
                }
            }
            // Every inner node but the root is referenced exactly once.
            assert_eq!(inner_refs[0], 0);
            assert!(inner_refs[1..].iter().all(|&r| r == 1));
            let key = |l: &(u32, u32, ObvhsAabb)| (l.0, l.1);
            leaves2.sort_by_key(key);
            leaves.sort_by_key(key);
            assert_eq!(leaves2.len(), leaves.len(), "{n} {preset:?}");
            for (a, b) in leaves2.iter().zip(&leaves) {
                assert_eq!((a.0, a.1), (b.0, b.1));
                assert!(a.2.min == b.2.min && a.2.max == b.2.max);
            }
        }
    }

    #[test]
    fn collapses_into_four_and_eight_keep_every_leaf_once_with_its_box() {
        collapse_keeps_every_leaf_once_with_its_box::<1>();
        collapse_keeps_every_leaf_once_with_its_box::<2>();
    }

    /// The traversal of a `4·C`-wide tree against the scalar slab test on
    /// every leaf box.
    fn traversal_opens_every_leaf_whose_box_the_ray_enters_once_nearest_first<const C: usize>() {
        // Oracle: the scalar slab test on each BVH2 leaf box. Every leaf it
        // enters must be visited exactly once (ancestor boxes hold their
        // leaves, so a conservative test never culls one); and with `t_max`
        // shrunk to each leaf's entry, nothing farther is visited after.
        let (_, bvh2) = soup(3000, BvhPreset::Medium);
        let wide = Bvh::<C>::collapse(&bvh2, 0);
        let leaf_of_slot: Vec<_> = {
            let mut v = vec![usize::MAX; bvh2.primitive_indices.len()];
            for (i, n) in bvh2.nodes.iter().enumerate().filter(|(_, n)| n.is_leaf()) {
                for s in n.first_index..n.first_index + n.prim_count {
                    v[s as usize] = i;
                }
            }
            v
        };
        let mut rng = crate::rng::SplitMix64::new(5);
        for _ in 0..300 {
            let ray = random_ray(&mut rng);
            assert_every_entered_slot_reached_once(
                &wide,
                &ray,
                leaf_of_slot.len(),
                |slot| *bvh2.nodes[leaf_of_slot[slot]].aabb(),
                "BVH2 leaf box",
            );
            // Closest-leaf search: shrinking t_max to each leaf's entry
            // must end on the nearest entered leaf.
            let nearest = leaf_of_slot
                .iter()
                .filter_map(|&l| ray.entry(bvh2.nodes[l].aabb(), 0.0, f32::INFINITY))
                .fold(f32::INFINITY, f32::min);
            let mut t_max = f32::INFINITY;
            let _ = wide.traverse(
                &ray,
                0.0,
                &mut t_max,
                |_| {},
                |first, _, t_max| {
                    let leaf = bvh2.nodes[leaf_of_slot[first as usize]].aabb();
                    if let Some(t) = ray.entry(leaf, 0.0, *t_max) {
                        *t_max = t;
                    }
                    ControlFlow::Continue(())
                },
            );
            assert_eq!(t_max, nearest);
        }
    }

    #[test]
    fn merging_small_subtrees_keeps_every_slot_once_held_and_reached() {
        // Oracle: the triangles themselves. With small subtrees merged into
        // leaves, the leaves still cover every slot exactly once, in ranges
        // of at most the limit (or obvhs's own leaf size), every box holds
        // the triangles beneath it, and a ray reaches every slot whose
        // triangle box it enters (scalar slab test), once. Merging must
        // also take nodes away: this soup loses more than a quarter. (Presets
        // without spatial splits: a split triangle's leaves hold only its
        // pieces' boxes.)
        for preset in [BvhPreset::Medium, BvhPreset::VeryFast] {
            let (tris, bvh2) = soup(3000, preset);
            let plain = Bvh8::collapse(&bvh2, 0);
            let merged = Bvh8::collapse(&bvh2, 12);
            assert!(
                (merged.len() as f64) < 0.75 * plain.len() as f64,
                "{preset:?}: {} nodes merged, {} plain",
                merged.len(),
                plain.len()
            );
            let tri_box = |slot: u32| {
                let t = &tris[bvh2.primitive_indices[slot as usize] as usize];
                ObvhsAabb::from_point(t.v0)
                    .union(&ObvhsAabb::from_point(t.v1))
                    .union(&ObvhsAabb::from_point(t.v2))
            };
            let mut ranges: Vec<(u32, u32)> = merged.leaf_ranges().collect();
            ranges.sort_unstable();
            let mut next = 0;
            for &(first, count) in &ranges {
                assert_eq!(first, next, "{preset:?}: slots skipped or shared");
                assert!(count <= 12, "{preset:?}: a leaf of {count}");
                next += count;
            }
            assert_eq!(next as usize, bvh2.primitive_indices.len());
            let leaf_box = |first: u32, count: u32| {
                (first..first + count)
                    .map(tri_box)
                    .fold(ObvhsAabb::empty(), |a, b| a.union(&b))
            };
            merged.check_holds_leaves(&leaf_box).unwrap();
            let mut rng = crate::rng::SplitMix64::new(9);
            for _ in 0..200 {
                let ray = random_ray(&mut rng);
                assert_every_entered_slot_reached_once(
                    &merged,
                    &ray,
                    bvh2.primitive_indices.len(),
                    |slot| tri_box(slot as u32),
                    &format!("{preset:?}"),
                );
            }
        }
    }

    #[test]
    fn a_tree_of_one_leaf_hands_its_leaf_to_every_ray_once() {
        // One triangle: a BVH2 of one leaf, a root holding only it. Rays
        // that enter its box and rays that miss it alike get the leaf once
        // (its contents test themselves); a two-leaf tree still culls.
        let (_, one) = soup(1, BvhPreset::Medium);
        let wide = Bvh8::collapse(&one, 0);
        let (_, many) = soup(50, BvhPreset::Medium);
        let culling = Bvh8::collapse(&many, 0);
        for (o, d) in [
            (Vec3A::splat(-50.0), Vec3A::ONE),
            (Vec3A::splat(-50.0), -Vec3A::ONE),
        ] {
            let ray = BoxRay::new(o, d);
            let mut calls = Vec::new();
            let _ = wide.traverse(
                &ray,
                0.0,
                &mut f32::INFINITY.clone(),
                |_| {},
                |f, c, _| {
                    calls.push((f, c));
                    ControlFlow::Continue(())
                },
            );
            assert_eq!(calls, vec![(0, 1)], "{d}");
        }
        let away = BoxRay::new(Vec3A::splat(-50.0), -Vec3A::ONE);
        let mut calls = 0;
        let _ = culling.traverse(
            &away,
            0.0,
            &mut f32::INFINITY.clone(),
            |_| {},
            |_, _, _| {
                calls += 1;
                ControlFlow::Continue(())
            },
        );
        assert_eq!(calls, 0);
    }

    #[test]
    #[cfg(target_arch = "x86_64")]
    fn the_avx_walk_opens_the_same_leaves_in_the_same_order_as_the_sse_walk() {
        // Oracle: the SSE walk (tested against the scalar slab test above),
        // on the trees the engine builds (8-wide, small subtrees merged),
        // closest-hit style: `t_max` shrinks to each leaf's entry, so the
        // order of visits and every culling decision must agree.
        if !has_avx() {
            return;
        }
        let (_, bvh2) = soup(3000, BvhPreset::Medium);
        let wide = Bvh8::collapse(&bvh2, 12);
        let mut rng = crate::rng::SplitMix64::new(21);
        let (mut visits, mut rays_in) = (0, 0);
        for i in 0..2_000 {
            // Aimed into the soup's cube, so that most rays enter.
            let mut point = || Vec3A::new(rng.next_f32(), rng.next_f32(), rng.next_f32());
            let (o, target) = (point() * 30.0 - 10.0, point() * 10.0);
            let ray = BoxRay::new(o, target - o);
            // Every third ray keeps its whole range (all-hits style).
            let shrink = i % 3 != 0;
            let run = |avx: bool| {
                let mut seen = Vec::new();
                let mut t_max = f32::INFINITY;
                let leaf = |first: u32, count: u32, t_max: &mut f32| {
                    seen.push((first, count, t_max.to_bits()));
                    if shrink {
                        *t_max = if t_max.is_finite() {
                            *t_max * 0.9
                        } else {
                            30.0
                        };
                    }
                    ControlFlow::Continue(())
                };
                let _ = if avx {
                    // SAFETY: `has_avx` above.
                    unsafe { wide.walk_avx(&ray, 0.0, &mut t_max, |_| {}, leaf) }
                } else {
                    wide.walk::<BoxRays>(&ray, 0.0, &mut t_max, |_| {}, leaf)
                };
                seen
            };
            let sse = run(false);
            assert_eq!(run(true), sse, "ray {i}");
            visits += sse.len();
            rays_in += usize::from(!sse.is_empty());
        }
        assert!(
            rays_in > 500 && visits > 5_000,
            "{rays_in} rays, {visits} leaves"
        );
    }

    #[test]
    fn four_and_eight_wide_traversals_open_every_entered_leaf_once_nearest_first() {
        traversal_opens_every_leaf_whose_box_the_ray_enters_once_nearest_first::<1>();
        traversal_opens_every_leaf_whose_box_the_ray_enters_once_nearest_first::<2>();
    }
}
