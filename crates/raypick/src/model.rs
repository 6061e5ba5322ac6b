//! A model: one mesh, its BVH and its bounding sphere, shared by every
//! instance that uses it. All of it is in model (local) space.

use std::ops::ControlFlow;
use std::sync::{Arc, OnceLock};

use glam::{Vec3, Vec3A, Vec4};
use obvhs::triangle::Triangle;

use crate::bounds::{Aabb, BoundingSphere};
use crate::bvh::{self, BoxRay, Bvh8, BvhPreset, BvhStats, Cull};
use crate::isa::{Isa, PerIsa};
use crate::kernel::{
    self, Packed, PacketHits, RayLanes, ShearedLanes, TriangleHit, TrianglePacket,
};
use crate::mesh::Mesh;
use crate::tangent::TangentMethod;

/// A mesh ready for queries: the mesh behind an `Arc` (never copied per
/// instance), its box and padded bounding sphere, and its BVHs, built
/// on first need: by the first ray that reaches the model, by
/// [`Model::build`], or by [`Scene::commit`](crate::Scene::commit). A scene
/// of many models loads without building any BVH, and its first pick pays
/// only for the models its ray reaches.
pub struct Model {
    mesh: Arc<Mesh>,
    preset: BvhPreset,
    accel: OnceLock<Accel>,
    aabb: Aabb,
    sphere: BoundingSphere,
    /// How tangents are generated when the mesh has UVs but none supplied.
    tangent_method: TangentMethod,
    /// Generated on first need (the first hit that asks for a frame).
    generated_tangents: OnceLock<Option<Vec<Vec4>>>,
    /// The BVH over the mesh's line segments and points, built on the
    /// first line pick that reaches the model.
    wires: OnceLock<Wires>,
}

/// A 8-wide BVH over a mesh's line segments and points: primitive `k` is
/// segment `k` for `k < lines`, else point `k − lines`; `order` maps the
/// BVH's leaf slots to them. Built from each primitive's box (a segment as
/// the degenerate triangle `(a, b, b)`, a point as `(p, p, p)`).
struct Wires {
    bvh: Bvh8,
    order: Vec<u32>,
}

/// A line segment or a point of a mesh, by its index in
/// [`Mesh::lines`] or [`Mesh::points`].
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub(crate) enum Wire {
    Line(u32),
    Point(u32),
}

impl Wires {
    fn build(mesh: &Mesh) -> Self {
        let p = mesh.positions();
        let tris: Vec<Triangle> = mesh
            .lines()
            .iter()
            .map(|&[a, b]| [a, b, b])
            .chain(mesh.points().iter().map(|&v| [v, v, v]))
            .map(|c| {
                let [v0, v1, v2] = c.map(|i| Vec3A::from(p[i as usize]));
                Triangle { v0, v1, v2 }
            })
            .collect();
        // Medium never pre-splits, so every primitive sits in one leaf.
        let bvh2 = bvh::build_triangles(&tris, BvhPreset::Medium);
        Self {
            bvh: Bvh8::collapse(&bvh2, 0),
            order: bvh2.primitive_indices,
        }
    }
}

/// What a model's queries walk: an 8-wide BVH over its triangles (built by
/// obvhs as a BVH2, then collapsed) and the triangle corners laid out in
/// BVH leaf order, four to a packet, for the packet kernels (four lanes, or
/// in AVX2 eight: a leaf's packets two at a time).
struct Accel {
    bvh: Bvh8,
    /// Triangle corners and mesh triangle ids in leaf order, four slots to
    /// a packet: slot `i` is lane `i % 4` of packet `i / 4`. Packets run
    /// across leaf boundaries (no padding, so no memory beyond 40 B per
    /// triangle): a leaf's test masks the lanes outside its slot range.
    /// The leaves are laid out in [`packing_order`], so that a leaf touches
    /// `⌈count/4⌉` packets.
    packets: Vec<TrianglePacket>,
}

impl Accel {
    /// The BVH and packets of `mesh` with `preset`.
    fn build(mesh: &Mesh, preset: BvhPreset) -> Self {
        let tris: Vec<Triangle> = (0..mesh.triangles().len())
            .map(|i| {
                let [v0, v1, v2] = mesh.triangle_positions(i).map(Vec3A::from);
                Triangle { v0, v1, v2 }
            })
            .collect();
        let bvh2 = bvh::build_triangles(&tris, preset);
        // The BVH2's nodes are dropped after the collapse: only its leaf
        // order (`primitive_indices`) is kept, as the packets' ids.
        let mut bvh = Bvh8::collapse(&bvh2, MERGED_LEAF_SLOTS);
        let slots = packed_slots(&mut bvh, &bvh2.primitive_indices);
        let packets: Vec<TrianglePacket> = slots
            .chunks(4)
            .map(|slots| {
                TrianglePacket::new(
                    slots
                        .iter()
                        .map(|&i| (i, mesh.triangle_positions(i as usize))),
                )
            })
            .collect();
        let leaf_bytes = std::mem::size_of_val(packets.as_slice());
        let bvh = bvh.prefetch_when(leaf_bytes);
        Self { bvh, packets }
    }
}

/// A triangle hit inside one model: the cheap kernel record, the mesh's own
/// triangle index (the BVH's reordering already resolved) and the triangle's
/// model-space corners, so that the winner's full record needs no second,
/// cache-missing look-up of the mesh's positions.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) struct ModelHit {
    pub triangle: u32,
    pub corners: [Vec3; 3],
    pub hit: TriangleHit,
}

/// A ray in model space, prepared for the chosen packet kernel.
pub(crate) enum LocalRay {
    MollerTrumbore(RayLanes),
    Watertight(ShearedLanes),
}

impl LocalRay {
    #[inline(always)]
    fn hits<P: Packed>(&self, packet: &P, t_min: f32, t_max: f32) -> PacketHits<P::Lanes> {
        match self {
            Self::MollerTrumbore(ray) => kernel::moller_trumbore_packet(ray, packet, t_min, t_max),
            Self::Watertight(ray) => kernel::watertight_packet(ray, packet, t_min, t_max),
        }
    }
}

/// Prefetches the cache line of `data[index]`, if there is `data`.
#[inline(always)]
fn prefetch_element<T>(data: Option<&[T]>, index: usize) -> usize {
    let Some(data) = data else {
        return 0;
    };
    // Prefetching never faults, so an index out of range costs nothing.
    bvh::prefetch(data.as_ptr().wrapping_add(index), 1);
    1
}

/// The most slots a small subtree may cover to become one leaf in the
/// collapse ([`Bvh::collapse`]): three packets. Testing a few more
/// triangles costs less than visiting a node of two or three small leaves;
/// 12 had the fewest simulated L2 misses per pick (ARCHITECTURE.md).
///
/// [`Bvh::collapse`]: crate::bvh::Bvh::collapse
const MERGED_LEAF_SLOTS: u32 = 12;

/// How far ahead of its turn [`packing_order`] may place a leaf.
const PACKING_WINDOW: usize = 8;

/// The leaf ranges `(first, count)` in the order their slots are laid out,
/// one after another, in the packets. A leaf starting at lane `l` of a
/// packet takes `⌈(l + count)/4⌉` packet tests, at least `⌈count/4⌉`; laid
/// out in the BVH2's order, leaves (5 triangles on average) took 2 packet
/// tests each. So each leaf is chosen among the next [`PACKING_WINDOW`]
/// (near the BVH2's order, which keeps neighbouring leaves near in memory)
/// to need no packet beyond `⌈count/4⌉`, then to end its packet, then
/// earliest.
fn packing_order(mut leaves: Vec<(u32, u32)>) -> Vec<(u32, u32)> {
    leaves.sort_unstable();
    let mut pending: std::collections::VecDeque<(u32, u32)> = leaves.into();
    let mut order = Vec::with_capacity(pending.len());
    let mut lane = 0;
    while !pending.is_empty() {
        let cost = |count: u32| {
            let extra = (lane + count).div_ceil(4) - count.div_ceil(4);
            (extra, (lane + count) % 4 != 0)
        };
        let (best, _) = pending
            .iter()
            .take(PACKING_WINDOW)
            .enumerate()
            .min_by_key(|&(i, &(_, count))| (cost(count), i))
            .expect("pending is not empty");
        let leaf = pending.remove(best).expect("in range");
        lane = (lane + leaf.1) % 4;
        order.push(leaf);
    }
    order
}

/// The slots of `slots` (mesh triangles) laid out leaf by leaf in
/// [`packing_order`], and `bvh`'s leaves pointed at their new ranges.
fn packed_slots(bvh: &mut Bvh8, slots: &[u32]) -> Vec<u32> {
    let mut new_first = vec![0; slots.len()];
    let mut packed = Vec::with_capacity(slots.len());
    for (first, count) in packing_order(bvh.leaf_ranges().collect()) {
        new_first[first as usize] = packed.len() as u32;
        packed.extend_from_slice(&slots[first as usize..(first + count) as usize]);
    }
    bvh.remap_leaves(|first, count| (new_first[first as usize], count));
    packed
}

impl std::fmt::Debug for Model {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Model")
            .field("triangles", &self.mesh.triangles().len())
            .field("bvh8_nodes", &self.accel.get().map(|a| a.bvh.len()))
            .field("sphere", &self.sphere)
            .finish()
    }
}

impl Model {
    /// A model of `mesh` whose BVH is built with the default preset on
    /// first need.
    pub fn new(mesh: impl Into<Arc<Mesh>>) -> Self {
        Self::with_preset(mesh, BvhPreset::default())
    }

    /// A model of `mesh` whose BVH is built with `preset` on first need
    /// (the first ray that reaches it, [`Model::build`] or
    /// [`Scene::commit`](crate::Scene::commit)). Only the box and the
    /// bounding sphere are computed here.
    pub fn with_preset(mesh: impl Into<Arc<Mesh>>, preset: BvhPreset) -> Self {
        let mesh = mesh.into();
        let aabb = Aabb::from_points(mesh.positions().iter().copied());
        let sphere = BoundingSphere::from_points(mesh.positions());
        Self {
            preset,
            accel: OnceLock::new(),
            aabb,
            sphere,
            mesh,
            tangent_method: TangentMethod::default(),
            generated_tangents: OnceLock::new(),
            wires: OnceLock::new(),
        }
    }

    /// Builds the BVH now if it is not built yet, so that no query pays for
    /// it. Safe to call from several threads: one builds, the others wait.
    pub fn build(&self) {
        self.accel();
    }

    /// Whether the BVH has been built.
    pub fn is_built(&self) -> bool {
        self.accel.get().is_some()
    }

    /// The BVH and packets, built on first call.
    #[inline(always)]
    fn accel(&self) -> &Accel {
        self.accel
            .get_or_init(|| Accel::build(&self.mesh, self.preset))
    }

    /// Chooses how tangents are generated for a mesh with UVs and no
    /// supplied tangents (default [`TangentMethod::MikkTSpace`], the glTF
    /// recommendation; [`TangentMethod::Lengyel`] is 14–27× cheaper).
    pub fn with_tangent_method(self, method: TangentMethod) -> Self {
        Self {
            tangent_method: method,
            generated_tangents: OnceLock::new(),
            ..self
        }
    }

    /// The tangents hit frames use: the mesh's own, or generated from its UVs
    /// on first call and cached; `None` for a mesh with neither. Call it once
    /// after loading to keep generation off the first pick.
    pub fn tangents(&self) -> Option<&[Vec4]> {
        self.mesh.tangents().or_else(|| {
            self.generated_tangents
                .get_or_init(|| self.mesh.generate_tangents(self.tangent_method))
                .as_deref()
        })
    }

    /// Starts loading what the full record of a hit on mesh `triangle`
    /// reads ([`Scene::cast_ray`]'s world point, UV and frame): the
    /// triangle's index entry now, and each corner's normal, UV and tangent
    /// as prefetches, so that these loads overlap the rest of the traversal
    /// instead of following it one after the other (ARCHITECTURE.md gives
    /// the gain on large models). Tangents not yet
    /// generated are not generated here. An index out of range does nothing.
    /// Returns the number of attribute lines asked for (for the tests).
    ///
    /// [`Scene::cast_ray`]: crate::Scene::cast_ray
    #[inline(always)]
    pub(crate) fn prefetch_record(&self, triangle: u32) -> usize {
        let Some(corners) = self.mesh.triangles().get(triangle as usize) else {
            return 0;
        };
        let tangents = self
            .mesh
            .tangents()
            .or_else(|| self.generated_tangents.get()?.as_deref());
        let mut lines = 0;
        for &vertex in corners {
            let vertex = vertex as usize;
            lines += prefetch_element(self.mesh.normals(), vertex);
            lines += prefetch_element(self.mesh.uvs(), vertex);
            lines += prefetch_element(tangents, vertex);
        }
        lines
    }

    /// The shape of the model's BVH (depth, nodes, leaves), building it
    /// first if it is not built.
    pub fn bvh_stats(&self) -> BvhStats {
        self.accel().bvh.stats()
    }

    /// The mesh.
    pub fn mesh(&self) -> &Arc<Mesh> {
        &self.mesh
    }

    /// Model-space bounding box of the vertices.
    pub fn aabb(&self) -> Aabb {
        self.aabb
    }

    /// Model-space bounding sphere (contains every vertex in f32).
    pub fn bounding_sphere(&self) -> BoundingSphere {
        self.sphere
    }

    /// Bytes held by the BVH and the leaf-ordered triangle data (the mesh
    /// itself not counted), building them first if they are not built.
    pub fn bvh_bytes(&self) -> usize {
        use std::mem::size_of_val;
        let accel = self.accel();
        accel.bvh.bytes() + size_of_val(accel.packets.as_slice())
    }

    /// Visits the mesh triangle of every leaf slot whose leaf box the local
    /// ray enters within `[t_min, t_max]`, leaves nearest first, without
    /// testing the triangles (the ID buffer's 1×1 pass draws them instead);
    /// `visit` may shrink `t_max`. A triangle split across leaves (the
    /// `Slow` presets) is visited once per leaf.
    pub(crate) fn for_each_leaf_triangle(
        &self,
        box_ray: &BoxRay,
        t_min: f32,
        t_max: &mut f32,
        mut visit: impl FnMut(u32, &mut f32),
    ) {
        let Accel { bvh, packets } = self.accel();
        let _ = bvh.traverse(
            box_ray,
            t_min,
            t_max,
            |_| {},
            |first, count, t_max| {
                for slot in first as usize..(first + count) as usize {
                    visit(packets[slot / 4].id(slot % 4), t_max);
                }
                ControlFlow::Continue(())
            },
        );
    }

    /// Visits the mesh triangle of every leaf slot whose leaf box, and
    /// every ancestor's, `keep` accepts (model-space boxes): region
    /// selection and snapping cull by a frustum this way. `visit` may
    /// break. A triangle split across leaves (the `Slow` presets) is
    /// visited once per leaf. Nothing for a mesh without triangles (its BVH
    /// is not built for it).
    pub(crate) fn for_each_triangle_where(
        &self,
        mut keep: impl FnMut(&Aabb) -> bool,
        mut visit: impl FnMut(u32) -> ControlFlow<()>,
    ) -> ControlFlow<()> {
        if self.mesh.triangles().is_empty() {
            return ControlFlow::Continue(());
        }
        let Accel { bvh, packets } = self.accel();
        let classify = |b: &Aabb| if keep(b) { Cull::Partial } else { Cull::Out };
        bvh.for_each_leaf_where(classify, |first, count, _| {
            for slot in first as usize..(first + count) as usize {
                visit(packets[slot / 4].id(slot % 4))?;
            }
            ControlFlow::Continue(())
        })
    }

    /// Visits every line segment and point of the mesh whose BVH leaf box,
    /// and every ancestor's, `keep` accepts (model-space boxes), each once;
    /// `visit` may break. Nothing for a mesh without lines or points (no
    /// BVH is built for it).
    pub(crate) fn for_each_wire_where(
        &self,
        mut keep: impl FnMut(&Aabb) -> bool,
        mut visit: impl FnMut(Wire) -> ControlFlow<()>,
    ) -> ControlFlow<()> {
        let lines = self.mesh.lines().len() as u32;
        if lines == 0 && self.mesh.points().is_empty() {
            return ControlFlow::Continue(());
        }
        let Wires { bvh, order } = self.wires.get_or_init(|| Wires::build(&self.mesh));
        let classify = |b: &Aabb| if keep(b) { Cull::Partial } else { Cull::Out };
        bvh.for_each_leaf_where(classify, |first, count, _| {
            for &k in &order[first as usize..(first + count) as usize] {
                visit(if k < lines {
                    Wire::Line(k)
                } else {
                    Wire::Point(k - lines)
                })?;
            }
            ControlFlow::Continue(())
        })
    }

    /// Visits every triangle the local ray meets in `[t_min, t_max]`, leaves
    /// nearest first; `visit` may shrink `t_max` or break. In instruction
    /// set `I` (inlined into its caller, as everything below, except each
    /// leaf's test, a call of its own).
    #[inline(always)]
    pub(crate) fn for_each_hit<I: Isa>(
        &self,
        ray: &LocalRay,
        box_ray: &BoxRay,
        t_min: f32,
        t_max: &mut f32,
        mut visit: impl FnMut(ModelHit, &mut f32) -> ControlFlow<()>,
    ) -> ControlFlow<()> {
        let Accel { bvh, packets } = self.accel();
        // A leaf's first packet and the next lines: a whole packet, and the
        // start of the next for leaves of more than four.
        bvh.traverse_in::<I>(
            box_ray,
            t_min,
            t_max,
            #[inline(always)]
            |first| bvh::prefetch(packets.as_ptr().wrapping_add(first as usize / 4), 4),
            #[inline(always)]
            |first, count, t_max| {
                I::call(Leaf {
                    packets,
                    ray,
                    slots: first as usize..(first + count) as usize,
                    t_min,
                    t_max,
                    visit: &mut visit,
                })
            },
        )
    }
}

/// A leaf's test: its packets against the local ray, each hit visited.
/// A call of its own ([`Isa::call`]), so that the packet kernels have the
/// registers to themselves rather than share them with the walk.
struct Leaf<'a, V> {
    packets: &'a [TrianglePacket],
    ray: &'a LocalRay,
    /// The leaf's slots.
    slots: std::ops::Range<usize>,
    t_min: f32,
    t_max: &'a mut f32,
    visit: &'a mut V,
}

impl<V: FnMut(ModelHit, &mut f32) -> ControlFlow<()>> PerIsa for Leaf<'_, V> {
    type Output = ControlFlow<()>;
    #[inline(always)]
    fn run<I: Isa>(self) -> ControlFlow<()> {
        let Leaf {
            packets,
            ray,
            slots,
            t_min,
            t_max,
            visit,
        } = self;
        let (first, end) = (slots.start, slots.end);
        let first_packet = first / 4;
        let last = end.div_ceil(4);
        // In AVX2, the leaf's packets two at a time (eight lanes), then the
        // one left over.
        #[cfg(target_arch = "x86_64")]
        let first_packet = {
            let mut packet = first_packet;
            while I::WIDE && packet + 2 <= last {
                let pair: &[TrianglePacket; 2] =
                    packets[packet..packet + 2].try_into().expect("two packets");
                let base = 4 * packet;
                let hits = ray.hits(pair, t_min, *t_max);
                visit_hits(pair, hits, in_leaf(first, end, base, 8), t_max, visit)?;
                packet += 2;
            }
            packet
        };
        for (i, one) in packets[first_packet..last].iter().enumerate() {
            let base = 4 * (first_packet + i);
            let hits = ray.hits(one, t_min, *t_max);
            visit_hits(one, hits, in_leaf(first, end, base, 4), t_max, visit)?;
        }
        ControlFlow::Continue(())
    }
}

/// The lanes of a packet test of `width` lanes from slot `base` that lie
/// inside the leaf's slots `first..end`.
#[inline(always)]
fn in_leaf(first: usize, end: usize, base: usize, width: usize) -> u32 {
    let lo = first.saturating_sub(base);
    let hi = (end - base).min(width);
    (1u32 << hi) - (1u32 << lo)
}

/// Visits the kernel's `hits` on `packet` in the lanes of `in_leaf`, lane
/// by lane, skipping those that an earlier visit has put beyond `t_max`.
#[inline(always)]
fn visit_hits<P: Packed>(
    packet: &P,
    hits: PacketHits<P::Lanes>,
    in_leaf: u32,
    t_max: &mut f32,
    visit: &mut impl FnMut(ModelHit, &mut f32) -> ControlFlow<()>,
) -> ControlFlow<()> {
    let mut mask = hits.mask & in_leaf;
    while mask != 0 {
        let lane = mask.trailing_zeros() as usize;
        mask &= mask - 1;
        let hit = hits.hit(lane);
        // An earlier lane may have brought `t_max` nearer.
        if hit.t > *t_max {
            continue;
        }
        visit(
            ModelHit {
                triangle: packet.id(lane),
                corners: packet.triangle(lane),
                hit,
            },
            t_max,
        )?;
    }
    ControlFlow::Continue(())
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::shapes::teapot_mesh;
    use raypick_eval::rng::Rng;

    /// Packet tests a leaf layout costs: a leaf of `count` slots from slot
    /// `first` touches packets `first / 4 ..= (first + count − 1) / 4`.
    fn packets_touched(ranges: impl Iterator<Item = (u32, u32)>) -> u32 {
        ranges
            .map(|(first, count)| (first + count - 1) / 4 - first / 4 + 1)
            .sum()
    }

    /// Contiguous leaves of the given sizes, from slot 0.
    fn leaves_of(sizes: &[u32]) -> Vec<(u32, u32)> {
        let mut first = 0;
        sizes
            .iter()
            .map(|&c| {
                first += c;
                (first - c, c)
            })
            .collect()
    }

    /// Lays `order` out one after another, as `packed_slots` does.
    fn laid_out(order: &[(u32, u32)]) -> Vec<(u32, u32)> {
        let sizes: Vec<u32> = order.iter().map(|l| l.1).collect();
        leaves_of(&sizes)
    }

    #[test]
    fn packing_order_is_a_permutation_that_never_costs_more_packets() {
        let mut rng = Rng::new(7);
        for case in 0..500 {
            let sizes: Vec<u32> = (0..1 + rng.below(60))
                .map(|_| 1 + rng.below(8) as u32)
                .collect();
            let leaves = leaves_of(&sizes);
            let order = packing_order(leaves.clone());
            let mut sorted = order.clone();
            sorted.sort_unstable();
            assert_eq!(sorted, leaves, "case {case}: not a permutation");
            let before = packets_touched(leaves.iter().copied());
            let after = packets_touched(laid_out(&order).into_iter());
            assert!(after <= before, "case {case}: {after} > {before}");
        }
    }

    #[test]
    fn packing_order_reaches_the_fewest_packets_when_sizes_complete_each_other() {
        // In order: 5 from lane 0 (2 packets), 5 from lane 1 (2), 3 from
        // lane 2 (2), 3 from lane 1 (1) = 7. Packed: 5, 3, 5, 3 = 2+1+2+1.
        let leaves = leaves_of(&[5, 5, 3, 3]);
        assert_eq!(packets_touched(leaves.iter().copied()), 7);
        let order = packing_order(leaves);
        assert_eq!(packets_touched(laid_out(&order).into_iter()), 6);
    }

    #[test]
    fn a_model_s_leaves_cover_its_slots_once_and_touch_few_packets() {
        let model = Model::new(teapot_mesh(8));
        let mut ranges: Vec<(u32, u32)> = model.accel().bvh.leaf_ranges().collect();
        let fewest: u32 = ranges.iter().map(|l| l.1.div_ceil(4)).sum();
        let touched = packets_touched(ranges.iter().copied());
        ranges.sort_unstable();
        let mut next = 0;
        for (first, count) in ranges {
            assert_eq!(first, next, "slots skipped or shared");
            next += count;
        }
        assert_eq!(next as usize, model.mesh.triangles().len());
        // Measured: 1,290 packets, 1.8 % over the fewest (1,267); the leaves
        // in BVH2 order touched 1,695 (34 % over).
        assert!(
            (touched as f64) < 1.05 * fewest as f64,
            "{touched} packets touched, fewest {fewest}"
        );
        eprintln!("teapot(8): {touched} packets touched, fewest {fewest}");
    }

    #[test]
    fn prefetching_a_record_takes_any_triangle_index_and_any_attributes() {
        // Guards `prefetch_record`'s look-ups: an index past the mesh (a
        // removed or edited model's stale hit) asks for nothing, a mesh
        // without normals, UVs or tangents asks for nothing, and generated
        // tangents are asked for only once they exist (prefetching must not
        // generate them).
        let bare =
            Mesh::new(vec![Vec3::ZERO, Vec3::X, Vec3::Y], vec![[0, 1, 2]]).expect("one triangle");
        let bare = Model::new(bare);
        let full = teapot_mesh(4);
        let without_tangents = Mesh::new(full.positions().to_vec(), full.triangles().to_vec())
            .and_then(|m| m.with_normals(full.normals().expect("normals").to_vec()))
            .and_then(|m| m.with_uvs(full.uvs().expect("uvs").to_vec()))
            .expect("the teapot without its tangents");
        let generated = Model::new(without_tangents);
        let full = Model::new(full);
        let n = full.mesh.triangles().len() as u32;
        for stale in [n, u32::MAX] {
            for model in [&bare, &full, &generated] {
                assert_eq!(model.prefetch_record(stale), 0, "triangle {stale}");
            }
        }
        assert_eq!(bare.prefetch_record(0), 0, "no attributes");
        // Three corners, each its normal, UV and tangent.
        assert_eq!(full.prefetch_record(0), 9);
        assert_eq!(full.prefetch_record(n - 1), 9);
        // Normals and UVs only, until the tangents are generated.
        assert_eq!(generated.prefetch_record(1), 6);
        assert!(generated.generated_tangents.get().is_none());
        generated.tangents();
        assert_eq!(generated.prefetch_record(1), 9);
    }
}
