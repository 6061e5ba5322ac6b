use glam::{Vec3, Vec3A};

use super::*;

fn tri() -> [Vec3A; 3] {
    [
        Vec3A::new(0.0, 0.0, 0.0),
        Vec3A::new(1.0, 0.0, 0.0),
        Vec3A::new(0.0, 1.0, 0.0),
    ]
}

fn both(o: Vec3A, d: Vec3A, t: [Vec3A; 3]) -> [Option<TriangleHit>; 2] {
    [
        moller_trumbore(o, d, t, 0.0, f32::INFINITY),
        watertight(&ShearedRay::new(o, d), t, 0.0, f32::INFINITY),
    ]
}

#[test]
fn barycentrics_follow_the_embree_convention_and_t_is_in_direction_units() {
    // Oracle: the point (0.25, 0.5, 0) is 0.25·v1 + 0.5·v2 by hand.
    for hit in both(
        Vec3A::new(0.25, 0.5, 2.0),
        Vec3A::new(0.0, 0.0, -4.0),
        tri(),
    ) {
        let h = hit.expect("hit");
        assert!((h.t - 0.5).abs() < 1e-6);
        assert!((h.u - 0.25).abs() < 1e-6 && (h.v - 0.5).abs() < 1e-6);
        assert!(h.front_face);
    }
    for hit in both(
        Vec3A::new(0.25, 0.5, -2.0),
        Vec3A::new(0.0, 0.0, 1.0),
        tri(),
    ) {
        assert!(!hit.expect("back hit").front_face);
    }
}

#[test]
fn front_face_agrees_between_kernels_for_every_dominant_axis_and_sign() {
    let mut s = 5u64;
    let mut next = || {
        s = s
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        ((s >> 40) as f32 / (1u64 << 24) as f32) * 2.0 - 1.0
    };
    let mut checked = 0;
    for _ in 0..20000 {
        let t = [0; 3].map(|_| Vec3A::new(next(), next(), next()));
        let o = Vec3A::new(next(), next(), next()) * 3.0;
        let target = t[0] * 0.3 + t[1] * 0.3 + t[2] * 0.4;
        let d = target - o;
        // Well-conditioned only: the ray at least ~6° off the plane.
        let n = (t[1] - t[0]).cross(t[2] - t[0]);
        if n.dot(d).abs() < 0.1 * n.length() * d.length() {
            continue;
        }
        let [mt, wt] = both(o, d, t);
        if let (Some(a), Some(b)) = (mt, wt) {
            assert_eq!(a.front_face, b.front_face);
            assert!(
                (a.t - b.t).abs() < 1e-4 && (a.u - b.u).abs() < 1e-3,
                "{a:?} {b:?}"
            );
            checked += 1;
        }
    }
    assert!(checked > 10000, "{checked}");
}

#[test]
fn edges_and_vertices_are_inclusive_in_the_watertight_kernel() {
    let t = tri();
    for p in [
        Vec3A::new(0.5, 0.0, 0.0),
        Vec3A::new(0.0, 0.0, 0.0),
        Vec3A::new(0.5, 0.5, 0.0),
    ] {
        let o = p + Vec3A::Z;
        assert!(
            watertight(&ShearedRay::new(o, -Vec3A::Z), t, 0.0, 2.0).is_some(),
            "{p}"
        );
    }
}

#[test]
fn tiny_triangles_hit_there_is_no_absolute_epsilon() {
    // Regression: MT with det < 1e-6 rejected every triangle of a mesh of radius 2e-3.
    let t = tri().map(|v| v * 1e-4);
    for hit in both(Vec3A::new(2e-5, 2e-5, 1e-3), -Vec3A::Z, t) {
        assert!(hit.is_some());
    }
}

#[test]
fn degenerate_parallel_and_range_cases_miss() {
    let line = [Vec3A::ZERO, Vec3A::X, Vec3A::X * 2.0];
    assert_eq!(
        both(Vec3A::new(0.5, 0.0, 1.0), -Vec3A::Z, line),
        [None, None]
    );
    // Parallel to the plane.
    assert_eq!(
        both(Vec3A::new(-1.0, 0.2, 0.0), Vec3A::X, tri()),
        [None, None]
    );
    // Range: t = 1 excluded by t_max = 0.99, included by t_max = 1.
    let o = Vec3A::new(0.2, 0.2, 1.0);
    assert!(moller_trumbore(o, -Vec3A::Z, tri(), 0.0, 0.99).is_none());
    assert!(watertight(&ShearedRay::new(o, -Vec3A::Z), tri(), 0.0, 0.99).is_none());
    assert!(watertight(&ShearedRay::new(o, -Vec3A::Z), tri(), 0.0, 1.0).is_some());
    assert!(watertight(&ShearedRay::new(o, -Vec3A::Z), tri(), 1.01, 9.0).is_none());
}

/// f64 Möller–Trumbore on f32 inputs, edges inclusive.
fn hits_f64(o: Vec3A, d: Vec3A, t: [Vec3A; 3]) -> bool {
    let [o, d] = [o, d].map(|v| glam::DVec3::from(glam::Vec3::from(v)));
    let [v0, v1, v2] = t.map(|v| glam::DVec3::from(glam::Vec3::from(v)));
    let (e1, e2) = (v1 - v0, v2 - v0);
    let p = d.cross(e2);
    let det = e1.dot(p);
    let s = o - v0;
    let q = s.cross(e1);
    let (u, v) = (s.dot(p) / det, d.dot(q) / det);
    det != 0.0 && u >= 0.0 && v >= 0.0 && u + v <= 1.0 && e2.dot(q) / det >= 0.0
}

#[test]
fn watertight_never_leaks_on_a_shared_edge_where_mt_can() {
    // Oracle: a ray aimed at a point of the shared edge must hit one of
    // the two triangles of a quad. Counted for MT, asserted for watertight.
    let mut s = 99u64;
    let mut next = || {
        s = s
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        (s >> 40) as f32 / (1u64 << 24) as f32
    };
    let (mut mt_leaks, mut checked, n) = (0, 0, 20000);
    for _ in 0..n {
        let base = Vec3A::new(next(), next(), next()) * 1e3;
        let a = base + Vec3A::new(next(), next(), next());
        let b = base + Vec3A::new(next(), next(), next());
        let c = base + Vec3A::new(next(), next(), next()) + Vec3A::X;
        let d = base + Vec3A::new(next(), next(), next()) - Vec3A::X;
        let (t1, t2) = ([a, b, c], [b, a, d]);
        // Away from the ends: near a vertex, two triangles do not cover the
        // neighbourhood (a closed mesh's other triangles would).
        let on_edge = a + (b - a) * (0.05 + 0.9 * next());
        let o = on_edge + Vec3A::new(next() - 0.5, next() - 0.5, 1.0 + next()) * 4.0;
        let dir = on_edge - o;
        // Oracle, in f64 on the same f32 inputs: the ray truly passes
        // through the pair, and seen from `o` the pair does not fold over
        // the edge (c and d on opposite sides of the plane through `o` and
        // the edge, as on a closed surface; at a fold the edge is a
        // silhouette and a grazing miss is right).
        let [a64, b64, c64, d64, o64] =
            [a, b, c, d, o].map(|v| glam::DVec3::from(glam::Vec3::from(v)));
        let side = (b64 - a64).cross(o64 - a64);
        let folded = side.dot(c64 - a64).signum() == side.dot(d64 - a64).signum();
        if folded || !(hits_f64(o, dir, t1) || hits_f64(o, dir, t2)) {
            continue;
        }
        checked += 1;
        let sr = ShearedRay::new(o, dir);
        let w = watertight(&sr, t1, 0.0, f32::INFINITY).or(watertight(&sr, t2, 0.0, f32::INFINITY));
        assert!(w.is_some(), "watertight leaked at {on_edge}");
        let m = moller_trumbore(o, dir, t1, 0.0, f32::INFINITY).or(moller_trumbore(
            o,
            dir,
            t2,
            0.0,
            f32::INFINITY,
        ));
        mt_leaks += m.is_none() as usize;
    }
    assert!(checked > n / 2, "{checked}");
    eprintln!("shared-edge leaks: Möller–Trumbore {mt_leaks} of {checked}, watertight 0");
}

/// The packet kernels must give, lane by lane, exactly the scalar
/// kernels' answers, at four lanes and (with AVX) at eight, two packets
/// at once (the model traversal runs only the packet kernels, so every
/// watertightness and accuracy property of the scalar kernels depends
/// on this). Rays are random, aimed at a lane's shared edges and
/// vertices (the exact-zero f64 path), axis-aligned (zero direction
/// components) and far from the origin.
#[test]
fn packet_kernels_equal_the_scalar_kernels_lane_by_lane() {
    let mut rng = raypick_eval::rng::Rng::new(44);
    let point = |rng: &mut raypick_eval::rng::Rng, scale: f32| {
        Vec3::new(rng.f32(), rng.f32(), rng.f32()) * 2.0 * scale - scale
    };
    let (mut hits, mut exact_zero_lanes) = (0, 0);
    for case in 0..40_000 {
        let (scale, offset) = match case % 4 {
            0 => (1.0, Vec3::ZERO),
            1 => (1e-3, Vec3::ZERO),
            2 => (10.0, Vec3::splat(1e5)),
            _ => (1.0, Vec3::new(0.0, 3.0, 0.0)),
        };
        // Lanes 0 and 1 share an edge; lane 2 shares a vertex with them.
        let shared = [point(&mut rng, scale), point(&mut rng, scale)];
        let tris: Vec<[Vec3; 3]> = (0..4)
            .map(|lane| match lane {
                0 => [shared[0], shared[1], point(&mut rng, scale)],
                1 => [shared[1], shared[0], point(&mut rng, scale)],
                2 => [shared[0], point(&mut rng, scale), point(&mut rng, scale)],
                _ => [0; 3].map(|_| point(&mut rng, scale)),
            })
            .map(|t| t.map(|p| p + offset))
            .collect();
        let packet = TrianglePacket::new((0..).zip(tris.iter().copied()));
        let origin = point(&mut rng, 4.0 * scale) + offset;
        let target = match case % 3 {
            0 => shared[0] + offset,
            1 => shared[0].lerp(shared[1], rng.f32()) + offset,
            _ => point(&mut rng, scale) + offset,
        };
        let mut direction = target - origin;
        if case % 7 == 0 {
            direction[case % 3] = 0.0;
        }
        if direction == Vec3::ZERO {
            continue;
        }
        let (o, d) = (Vec3A::from(origin), Vec3A::from(direction));
        let (t_min, t_max) = if case % 5 == 0 {
            (0.5, 1.0)
        } else {
            (0.0, f32::INFINITY)
        };
        let sheared = ShearedRay::new(o, d);
        let lanes = ShearedLanes::new(o, d);
        let ray_lanes = RayLanes::new(o, d);
        let wt4 = watertight_packet(&lanes, &packet, t_min, t_max);
        let mt4 = moller_trumbore_packet(&ray_lanes, &packet, t_min, t_max);
        // Eight lanes run only on a CPU with AVX2.
        #[cfg(target_arch = "x86_64")]
        let eight = crate::isa::cpu_has_avx2().then(|| {
            // The second packet: the same triangles in the opposite lane
            // order, so that each is tested in both halves of the eight
            // lanes.
            let pair = [
                packet,
                TrianglePacket::new((10..).zip(tris.iter().rev().copied())),
            ];
            let wt8 = watertight_packet(&lanes, &pair, t_min, t_max);
            let mt8 = moller_trumbore_packet(&ray_lanes, &pair, t_min, t_max);
            (pair, wt8, mt8)
        });
        for (lane, tri) in tris.iter().enumerate() {
            assert_eq!(packet.triangle(lane), *tri);
            assert_eq!(packet.id(lane), lane as u32);
            let c = tri.map(Vec3A::from);
            let a = sheared.shear * (c[0] - o);
            let b = sheared.shear * (c[1] - o);
            let e = sheared.shear * (c[2] - o);
            if a.x * e.y == a.y * e.x || b.x * a.y == b.y * a.x || e.x * b.y == e.y * b.x {
                exact_zero_lanes += 1;
            }
            for (scalar, packed) in [
                (watertight(&sheared, c, t_min, t_max), wt4),
                (moller_trumbore(o, d, c, t_min, t_max), mt4),
            ] {
                let packed_hit = (packed.mask & (1 << lane) != 0).then(|| packed.hit(lane));
                assert_eq!(scalar, packed_hit, "case {case} lane {lane}");
                hits += scalar.is_some() as usize;
            }
            #[cfg(target_arch = "x86_64")]
            for (lane8, id) in [(lane, lane), (7 - lane, 13 - lane)] {
                let Some((pair, wt8, mt8)) = eight else {
                    break;
                };
                assert_eq!(pair.triangle(lane8), *tri);
                assert_eq!(pair.id(lane8), id as u32);
                for (scalar, packed) in [
                    (watertight(&sheared, c, t_min, t_max), wt8),
                    (moller_trumbore(o, d, c, t_min, t_max), mt8),
                ] {
                    let packed_hit = (packed.mask & (1 << lane8) != 0).then(|| packed.hit(lane8));
                    assert_eq!(scalar, packed_hit, "case {case} lane {lane8} of eight");
                }
            }
        }
    }
    assert!(hits > 20_000, "{hits}");
    assert!(exact_zero_lanes > 1_000, "{exact_zero_lanes}");
}
