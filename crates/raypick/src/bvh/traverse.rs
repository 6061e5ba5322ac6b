//! The nearest-first walk of a wide tree, with child prefetching.

use std::mem::MaybeUninit;
use std::ops::ControlFlow;

#[cfg(target_arch = "x86_64")]
use super::slab::BoxRays8;
use super::slab::{BoxRay, BoxRays, ChildBoxes};
use super::wide::{Bvh, Node};
use crate::isa::{self, Isa, PerIsa};

/// Asks the cache for the `lines` 64-byte lines from `start` without
/// waiting: the traversal names every child it will visit before it visits
/// the first, so their loads overlap instead of queueing. A fixed count of
/// lines from a pointer, with no bounds check, so that the hint costs a few
/// instructions. A hint: no effect on results whatever the address (a
/// pointer past the end is never dereferenced), and a no-op off x86-64.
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

/// The size from which a tree's traversal prefetches: about one core's L2
/// (2 MB). Below it the tree stays in cache and the hints only cost
/// instructions (ARCHITECTURE.md gives the sizes that settled it).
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

impl<const C: usize> Bvh<C> {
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
    /// even `C` when queries run in AVX2 ([`crate::isa`]), else in `Vec4`s
    /// ([`BoxRays`]): the same verdicts and entries, so the same visits in
    /// the same order. The closures are compiled for AVX2 only where they
    /// are inlined; the queries use [`Bvh::traverse_in`] from inside their
    /// own dispatch instead.
    #[cfg_attr(
        not(test),
        allow(dead_code, reason = "for walks outside a query's dispatch")
    )]
    #[inline(always)]
    pub(crate) fn traverse(
        &self,
        ray: &BoxRay,
        t_min: f32,
        t_max: &mut f32,
        prefetch_leaf: impl Fn(u32),
        leaf: impl FnMut(u32, u32, &mut f32) -> ControlFlow<()>,
    ) -> ControlFlow<()> {
        struct Traverse<'a, const C: usize, P, L> {
            bvh: &'a Bvh<C>,
            ray: &'a BoxRay,
            t_min: f32,
            t_max: &'a mut f32,
            prefetch_leaf: P,
            leaf: L,
        }
        impl<const C: usize, P, L> PerIsa for Traverse<'_, C, P, L>
        where
            P: Fn(u32),
            L: FnMut(u32, u32, &mut f32) -> ControlFlow<()>,
        {
            type Output = ControlFlow<()>;
            #[inline(always)]
            fn run<I: Isa>(self) -> ControlFlow<()> {
                let t = self;
                t.bvh
                    .traverse_in::<I>(t.ray, t.t_min, t.t_max, t.prefetch_leaf, t.leaf)
            }
        }
        isa::dispatch(Traverse {
            bvh: self,
            ray,
            t_min,
            t_max,
            prefetch_leaf,
            leaf,
        })
    }

    /// [`Bvh::traverse`] in instruction set `I`, for code already running
    /// in it (inlined, so that it is compiled for `I`).
    #[inline(always)]
    pub(crate) fn traverse_in<I: Isa>(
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
        if I::WIDE && C % 2 == 0 {
            return self.walk::<BoxRays8>(ray, t_min, t_max, prefetch_leaf, leaf);
        }
        self.walk::<BoxRays>(ray, t_min, t_max, prefetch_leaf, leaf)
    }

    /// The walk of [`Bvh::traverse`] over a tree of at least one node, with
    /// the slab test `L`.
    #[inline(always)]
    pub(super) fn walk<L: ChildBoxes>(
        &self,
        ray: &BoxRay,
        t_min: f32,
        t_max: &mut f32,
        prefetch_leaf: impl Fn(u32),
        mut leaf: impl FnMut(u32, u32, &mut f32) -> ControlFlow<()>,
    ) -> ControlFlow<()> {
        let nodes = &self.nodes;
        let ray = L::new(ray, t_min);
        // Left uninitialised (zeroing it costs more than a node test per
        // traversal). Bound: `stack_bound ≤ INLINE`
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
