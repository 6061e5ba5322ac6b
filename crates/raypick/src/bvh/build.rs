//! The build: obvhs presets, our boxes into obvhs's, and tie-breaking so
//! that regular input builds in O(n log n).

use glam::Vec3A;
use obvhs::{
    aabb::Aabb as ObvhsAabb,
    bvh2::{leaf_collapser::collapse, node::Bvh2Node, reinsertion::ReinsertionOptimizer, Bvh2},
    ploc::{PlocBuilder, PlocSearchDistance},
    splits::split_aabbs_preset,
    triangle::Triangle,
    Boundable, BvhBuildParams,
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
    /// obvhs `fast_build`: the default. It picks as fast as `Medium` on the
    /// bench ladder and the real models and builds in about three quarters
    /// of its time (docs/benchmarks.md, "Builder presets").
    #[default]
    Fast,
    /// obvhs `medium_build`.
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

/// A fixed pseudo-random number in `[0, 1)` for `(index, salt)`
/// (splitmix64).
fn hash_fraction(index: usize, salt: u64) -> f32 {
    let mut z = (index as u64)
        .wrapping_mul(4)
        .wrapping_add(salt + 1)
        .wrapping_mul(0x9E3779B97F4A7C15);
    z = (z ^ (z >> 30)).wrapping_mul(0xBF58476D1CE4E5B9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94D049BB133111EB);
    ((z ^ (z >> 31)) >> 40) as f32 / (1u32 << 24) as f32
}

/// The box PLOC clusters primitive `index` by: a cube of half-side `half`
/// (the same for every primitive) around the centre of its box `b`, the
/// centre moved on each axis by a pseudo-random amount below `2⁻¹⁶` of the
/// box's extent on that axis (at least a few ulps of its magnitude), so
/// that no two primitives share a place.
///
/// Why: PLOC merges each node with the neighbour (in Morton order) whose
/// union has the least area, and only mutual choices. When the real boxes
/// overlap heavily, a fan of long thin triangles around one vertex (what a
/// large polygon triangulates to), the union with a cluster costs hardly
/// more than the cluster itself, so one cluster absorbs one neighbour per
/// pass: n passes, quadratic time. The union of two
/// equal cubes costs a constant plus `4·half` times their distance (L1),
/// whatever the triangles' sizes, so clusters stay local; the jitter makes
/// equal distances (a regular strip, one triangle repeated) distinct. The
/// tree is then refitted to the real boxes and improved by reinsertion
/// with them, so traversal is conservative and picks exact.
fn stand_in(b: ObvhsAabb, index: usize, half: f32) -> ObvhsAabb {
    let magnitude = b.min.abs().max(b.max.abs()).max_element();
    let floor = (4.0 * f32::EPSILON * magnitude).max(f32::MIN_POSITIVE);
    let size = ((b.max - b.min) * (1.0 / 65536.0)).max(Vec3A::splat(floor));
    let jitter = Vec3A::new(
        hash_fraction(index, 0),
        hash_fraction(index, 1),
        hash_fraction(index, 2),
    ) - Vec3A::splat(0.5);
    let c = b.center() + jitter * size;
    ObvhsAabb::new(c - Vec3A::splat(half), c + Vec3A::splat(half))
}

/// PLOC over the [`stand_in`] cubes of `boxes` (half-side `2⁻¹⁰` of the
/// largest extent of `total`, the real boxes' union), Morton codes taken
/// over `total` grown to hold them.
fn ploc_on_stand_ins(boxes: &[ObvhsAabb], total: ObvhsAabb, params: &BvhBuildParams) -> Bvh2 {
    let half = ((total.max - total.min).max_element() * (1.0 / 1024.0)).max(f32::MIN_POSITIVE);
    let mut builder = PlocBuilder::with_capacity(boxes.len());
    builder.current_nodes = boxes
        .iter()
        .enumerate()
        .map(|(i, b)| Bvh2Node::new(stand_in(*b, i, half), 1, i as u32))
        .collect();
    let total = builder
        .current_nodes
        .iter()
        .fold(total, |t, n| t.union(n.aabb()));
    let mut bvh = Bvh2::default();
    bvh.reset_for_reuse(boxes.len(), Some((0..boxes.len() as u32).collect()));
    let (precision, threshold) = (params.sort_precision, params.search_depth_threshold);
    macro_rules! build {
        ($distance:literal) => {
            builder
                .build_ploc_from_leaves::<$distance, false>(&mut bvh, total, precision, threshold)
        };
    }
    match params.ploc_search_distance {
        PlocSearchDistance::Minimum => build!(1),
        PlocSearchDistance::VeryLow => build!(2),
        PlocSearchDistance::Low => build!(6),
        PlocSearchDistance::Medium => build!(14),
        PlocSearchDistance::High => build!(24),
        PlocSearchDistance::VeryHigh => build!(32),
    }
    bvh
}

/// The BVH of a triangle list with `preset`: obvhs's pipeline (spatial
/// pre-splits for the presets that ask for them, PLOC, reinsertion,
/// collapse, reinsertion), with PLOC run on [`stand_in`] cubes so that
/// fans, strips, slivers and duplicates build in O(n log n), the tree then
/// refitted to the triangles' boxes. The preset's leaf size stands (obvhs
/// merges leaves while a triangle test costs less than 3 node visits):
/// with the 4-wide packet kernels, smaller leaves are no faster per pick
/// and take more nodes. `primitive_indices` name triangles (a split
/// triangle appears in several leaves).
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
    if boxes.is_empty() {
        return Bvh2::default();
    }
    let total = boxes.iter().fold(ObvhsAabb::empty(), |t, b| t.union(b));
    let mut bvh = ploc_on_stand_ins(&boxes, total, &params);
    for node in bvh.nodes.iter_mut().filter(|n| n.is_leaf()) {
        node.set_aabb(boxes[bvh.primitive_indices[node.first_index as usize] as usize]);
    }
    bvh.refit_all();
    let limit = depth_limit(boxes.len());
    let budget = reinsertion_budget(&boxes, total);
    let mut reinsertion = ReinsertionOptimizer::default();
    reinsert_within(
        &mut bvh,
        &mut reinsertion,
        params.reinsertion_batch_ratio * budget,
        limit,
    );
    collapse(
        &mut bvh,
        params.max_prims_per_leaf.clamp(1, 255),
        params.collapse_traversal_cost,
    );
    reinsert_within(
        &mut bvh,
        &mut reinsertion,
        params.reinsertion_batch_ratio
            * params.post_collapse_reinsertion_batch_ratio_multiplier
            * budget,
        limit,
    );
    for p in &mut bvh.primitive_indices {
        *p = indices[*p as usize];
    }
    bvh.uses_spatial_splits = params.pre_split;
    bvh
}

/// The share of the preset's reinsertion batch a build over `boxes` (with
/// union `total`) can afford: `min(1, 8·log₂ n / overlap)`, where
/// `overlap = Σ area(box) / area(total)` is how many boxes a ray through
/// the root meets on average. Each reinsertion searches the tree for the
/// best place, and the search prunes only nodes the moved box does not
/// overlap, so it visits about `overlap` nodes; batches of `ratio·n` then
/// cost `ratio·n·overlap`, quadratic for needles that all cross the mesh
/// (`overlap ≈ n/4`: 10^5 needles spent 0.5 s in reinsertion where random
/// triangles spent 0.08 s). The budget bounds it by `8·ratio·n·log₂ n`;
/// ordinary meshes keep the whole batch.
fn reinsertion_budget(boxes: &[ObvhsAabb], total: ObvhsAabb) -> f32 {
    let root = total.half_area();
    let overlap = boxes.iter().map(ObvhsAabb::half_area).sum::<f32>() / root;
    let log2 = (usize::BITS - boxes.len().max(1).leading_zeros()) as f32;
    if overlap > 0.0 && overlap.is_finite() {
        (8.0 * log2 / overlap).min(1.0)
    } else {
        1.0
    }
}

/// The deepest a binary tree over `n` primitives may become through
/// reinsertion: `4·⌈log₂ n⌉ + 8`, twice to three times what PLOC builds.
pub(crate) fn depth_limit(n: usize) -> usize {
    4 * (usize::BITS - n.max(1).leading_zeros()) as usize + 8
}

/// obvhs's SAH reinsertion, kept only if the tree stays within `limit`
/// levels. Reinsertion lowers the SAH cost of a fan of triangles around
/// one vertex (every box holds that vertex) by nesting them: a 10^5-triangle
/// polygon fan went from 26 levels to 387, and a stack of pending nodes as
/// deep on every pick.
fn reinsert_within(
    bvh: &mut Bvh2,
    reinsertion: &mut ReinsertionOptimizer,
    batch_ratio: f32,
    limit: usize,
) {
    let before = bvh.clone();
    reinsertion.run(bvh, batch_ratio, None);
    if depth(bvh) > limit {
        *bvh = before;
    }
}

/// The depth of the tree (root = 1).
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
