//! Our traversal over obvhs's BVH2: obvhs builds the tree, we walk it.
//!
//! We walk obvhs's `Bvh2` nodes ourselves (they are plain data) instead of
//! calling its `ray_traverse`, for three measured reasons (FACTS.md):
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

use glam::{BVec3A, Vec3A};

use obvhs::{
    aabb::Aabb as ObvhsAabb, bvh2::builder::build_bvh2, bvh2::Bvh2, splits::split_aabbs_preset,
    triangle::Triangle, Boundable, BvhBuildParams,
};

use crate::bounds::Aabb;

/// Which obvhs build preset a BVH is built with (obvhs's
/// `BvhBuildParams::*_build()`). Faster builds give slower traversal.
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
/// do not build in quadratic time. `primitive_indices` name triangles (a
/// split triangle appears in several leaves).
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

/// The depth of the tree (root = 1), which bounds the traversal stack.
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

/// A ray prepared for slab tests: reciprocal direction (IEEE: `1/±0 = ±∞`)
/// and, per axis, whether the direction is negative (sign bit, so `−0`
/// counts as negative, consistently with its `−∞` reciprocal).
#[derive(Clone, Copy, Debug)]
pub(crate) struct BoxRay {
    origin: Vec3A,
    inv_dir: Vec3A,
    negative: BVec3A,
}

/// pbrt's `1 + 2·γ(3)`, `γ(n) = nε/(1 − nε)`, `ε = 2⁻²⁴`: the exit distance of
/// a slab test is scaled by it so that rounding in `(bound − o)·(1/d)` can
/// never cull a box the ray truly meets.
const EXIT_SLACK: f32 = 1.0 + 2.0 * (3.0 * f32::EPSILON * 0.5) / (1.0 - 3.0 * f32::EPSILON * 0.5);

impl BoxRay {
    pub(crate) fn new(origin: Vec3A, direction: Vec3A) -> Self {
        let bits = |x: f32| x.is_sign_negative();
        Self {
            origin,
            inv_dir: Vec3A::ONE / direction,
            negative: BVec3A::new(bits(direction.x), bits(direction.y), bits(direction.z)),
        }
    }

    /// The entry distance when the ray meets `b` within `[t_min, t_max]`.
    ///
    /// NaN (from `0·∞` when the origin lies on a slab plane of a zero
    /// direction component) is ignored lane by lane: `x.max(t_min)` and
    /// `x.min(t_max)` return the splat operand for a NaN `x` (SSE `maxps`
    /// semantics, and `f32::max` on other targets), so such a slab does not
    /// constrain the interval, which is right: the origin is on its face.
    #[inline(always)]
    pub(crate) fn entry(&self, b: &ObvhsAabb, t_min: f32, t_max: f32) -> Option<f32> {
        let near = Vec3A::select(self.negative, b.max, b.min);
        let far = Vec3A::select(self.negative, b.min, b.max);
        let t_near = (near - self.origin) * self.inv_dir;
        let t_far = (far - self.origin) * self.inv_dir * EXIT_SLACK;
        let entry = t_near.max(Vec3A::splat(t_min)).max_element();
        let exit = t_far.min(Vec3A::splat(t_max)).min_element();
        (entry <= exit).then_some(entry)
    }
}

/// Nearest-first stack traversal of `bvh`. `leaf` is called with each slot
/// of `bvh.primitive_indices` in a leaf the ray enters, and may shrink
/// `t_max` (closest hit) or break (any hit). Nodes whose entry exceeds the
/// current `t_max` are skipped; equal entries are kept.
#[inline(always)]
pub(crate) fn traverse(
    bvh: &Bvh2,
    depth: usize,
    ray: &BoxRay,
    t_min: f32,
    t_max: &mut f32,
    mut leaf: impl FnMut(usize, &mut f32) -> ControlFlow<()>,
) -> ControlFlow<()> {
    let nodes = &bvh.nodes;
    let Some(root) = nodes.first() else {
        return ControlFlow::Continue(());
    };
    if ray.entry(root.aabb(), t_min, *t_max).is_none() {
        return ControlFlow::Continue(());
    }
    // The stack holds at most one entry per level. Left uninitialised: zeroing
    // 512 bytes cost more than a box test per traversal (callgrind).
    const INLINE: usize = 64;
    let mut inline = [const { MaybeUninit::<(u32, f32)>::uninit() }; INLINE];
    let mut heap = Vec::new();
    let stack: &mut [MaybeUninit<(u32, f32)>] = if depth <= INLINE {
        &mut inline
    } else {
        heap.resize(depth, MaybeUninit::uninit());
        &mut heap
    };
    let mut len = 0;
    let mut current = 0u32;
    loop {
        let node = &nodes[current as usize];
        if node.is_leaf() {
            for slot in node.first_index..node.first_index + node.prim_count {
                leaf(slot as usize, t_max)?;
            }
        } else {
            let (l, r) = (node.first_index, node.first_index + 1);
            let tl = ray.entry(nodes[l as usize].aabb(), t_min, *t_max);
            let tr = ray.entry(nodes[r as usize].aabb(), t_min, *t_max);
            match (tl, tr) {
                (Some(a), Some(b)) => {
                    let (near, far, t_far) = if a <= b { (l, r, b) } else { (r, l, a) };
                    stack[len].write((far, t_far));
                    len += 1;
                    current = near;
                    continue;
                }
                (Some(_), None) => {
                    current = l;
                    continue;
                }
                (None, Some(_)) => {
                    current = r;
                    continue;
                }
                (None, None) => {}
            }
        }
        // Pop the next node still in range.
        loop {
            if len == 0 {
                return ControlFlow::Continue(());
            }
            len -= 1;
            // SAFETY: entries below `len` were written by the push above.
            let (next, entry) = unsafe { stack[len].assume_init() };
            if entry <= *t_max {
                current = next;
                break;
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
}
