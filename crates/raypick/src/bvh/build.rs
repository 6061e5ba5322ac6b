//! The build: obvhs presets, our boxes into obvhs's, and tie-breaking so
//! that regular input builds in O(n log n).

use std::time::Duration;

use glam::Vec3A;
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
#[non_exhaustive]
pub enum BvhPreset {
    /// One primitive per leaf, cheapest build.
    Fastest,
    /// obvhs `very_fast_build`.
    VeryFast,
    /// obvhs `fast_build`.
    Fast,
    /// obvhs `medium_build`: the default, the best pick time per build
    /// time on the bench ladder (docs/benchmarks.md).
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
/// merges leaves while a triangle test costs less than 3 node visits):
/// with the 4-wide packet kernels, smaller leaves are no faster per pick
/// and take more nodes. `primitive_indices` name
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
