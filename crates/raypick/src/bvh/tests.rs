use std::ops::ControlFlow;

use glam::Vec3A;
use obvhs::{aabb::Aabb as ObvhsAabb, bvh2::Bvh2, triangle::Triangle};

use super::build::*;
use super::slab::*;
use super::wide::*;
#[cfg(target_arch = "x86_64")]
use crate::isa::cpu_has_avx2;

fn unit_box() -> ObvhsAabb {
    ObvhsAabb::new(Vec3A::ZERO, Vec3A::ONE)
}

#[test]
fn axis_aligned_rays_on_and_inside_faces_enter() {
    // Regression (a trap of obvhs 0.4): obvhs clamps 1/0 to 2^23 and culled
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
fn random_box(rng: &mut raypick_eval::rng::Rng) -> ObvhsAabb {
    let mut coord = || (rng.f32() * 8.0).floor() - 4.0;
    let a = Vec3A::new(coord(), coord(), coord());
    let b = Vec3A::new(coord(), coord(), coord());
    ObvhsAabb::new(a.min(b), a.max(b))
}

/// A ray from a random point around the soups' cube, in a direction
/// with some components exactly `±0`.
fn random_ray(rng: &mut raypick_eval::rng::Rng) -> BoxRay {
    let o = Vec3A::new(rng.f32(), rng.f32(), rng.f32()) * 30.0 - 10.0;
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
fn random_direction(rng: &mut raypick_eval::rng::Rng) -> Vec3A {
    let mut c = || match (rng.f32() * 5.0) as u32 {
        0 => 0.0,
        1 => -0.0,
        _ => rng.f32() * 2.0 - 1.0,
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
    let mut rng = raypick_eval::rng::Rng::new(17);
    let mut culled = Vec::new();
    for case in 0..200_000 {
        let lo = Vec3A::new(rng.f32(), rng.f32(), rng.f32()) * 200.0 - 100.0;
        let size = Vec3A::new(rng.f32(), rng.f32(), rng.f32()) * 3.0 + 0.01;
        let b = ObvhsAabb::new(lo, lo + size);
        // A boundary point: each axis at the min, the max or inside,
        // at least one of them on a plane.
        let pick = |i: usize, r: f32| match (r * 3.0) as u32 {
            0 => b.min[i],
            1 => b.max[i],
            _ => b.min[i] + size[i] * 0.5,
        };
        let mut target = Vec3A::new(pick(0, rng.f32()), pick(1, rng.f32()), pick(2, rng.f32()));
        let on = (rng.f32() * 3.0) as usize;
        target[on] = if rng.f32() < 0.5 {
            b.min[on]
        } else {
            b.max[on]
        };
        let origin = target + (Vec3A::new(rng.f32(), rng.f32(), rng.f32()) - 0.5) * 1e4;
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
    let mut rng = raypick_eval::rng::Rng::new(11);
    let (mut entered, mut missed, mut zero_lanes) = (0, 0, 0);
    for _ in 0..20_000 / C {
        let boxes: Vec<ObvhsAabb> = (0..4 * C).map(|_| random_box(&mut rng)).collect();
        let mut node = Node::<C>::EMPTY;
        for (lane, b) in boxes.iter().enumerate() {
            node.set_lane(lane, b, 0, 1);
        }
        let o = Vec3A::new(
            (rng.f32() * 12.0).floor() - 6.0,
            (rng.f32() * 12.0).floor() - 6.0,
            rng.f32() * 12.0 - 6.0,
        );
        // Aimed at the boxes' region, with some components zeroed.
        let aim = Vec3A::new(rng.f32(), rng.f32(), rng.f32()) * 6.0 - 3.0;
        let zeros = random_direction(&mut rng); // keeps its ±0 components
        let d = Vec3A::select(zeros.cmpeq(Vec3A::ZERO), zeros, aim - o);
        let d = if d == Vec3A::ZERO { Vec3A::X } else { d };
        zero_lanes += d.cmpeq(Vec3A::ZERO).bitmask().count_ones();
        let ray = BoxRay::new(o, d);
        let t_min = [0.0, -f32::INFINITY, 0.5][(rng.f32() * 3.0) as usize];
        let t_max = [f32::INFINITY, 3.0, t_min][(rng.f32() * 3.0) as usize];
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
    if cpu_has_avx2() {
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
                            if cpu_has_avx2() {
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
    let mut rng = raypick_eval::rng::Rng::new(n as u64);
    let mut p = || Vec3A::new(rng.f32(), rng.f32(), rng.f32()) * 10.0;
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
    let mut rng = raypick_eval::rng::Rng::new(5);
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
        let mut rng = raypick_eval::rng::Rng::new(9);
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
    if !cpu_has_avx2() {
        return;
    }
    let (_, bvh2) = soup(3000, BvhPreset::Medium);
    let wide = Bvh8::collapse(&bvh2, 12);
    let mut rng = raypick_eval::rng::Rng::new(21);
    let (mut visits, mut rays_in) = (0, 0);
    for i in 0..2_000 {
        // Aimed into the soup's cube, so that most rays enter.
        let mut point = || Vec3A::new(rng.f32(), rng.f32(), rng.f32());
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
                wide.walk::<BoxRays8>(&ray, 0.0, &mut t_max, |_| {}, leaf)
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
