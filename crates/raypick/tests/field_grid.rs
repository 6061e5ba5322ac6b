//! Grid traversal (`raypick::field::grid`) against brute force over every
//! cell: an f64 slab test per cell in world coordinates (cell box
//! `origin + k·size`), the half-open rule on axes the ray does not move
//! along, cells kept when the ray spends a positive `t` length inside,
//! sorted by entry `t`.
//!
//! Exact cases: lattices with integer origins (up to 2^23 from the world
//! origin) and power-of-two cells, rays with dyadic origins, where both the
//! oracle's world-space arithmetic and the walk's relative arithmetic are
//! exact, so cells, entry and exit `t` and faces must agree bit for bit:
//! rays along cell faces, through edges and corners, axis-aligned, starting
//! on boundaries, inside and outside, cut by `t_max` inside a cell.
//!
//! General cases (proptest): any origin (also 1e6 away), any cell size, any
//! direction with components randomly zeroed. Rounding may differ there
//! between the two formulas, so cells the oracle crosses over less than
//! 1e-9 of the ray's `t` span may be missing or extra; every other cell must
//! be in both lists, in order, with `t` within 1e-9 of that span.

use glam::{DVec3, Vec3};
use proptest::prelude::*;
use raypick::field::{Crossing, FieldError, Grid2, Grid3, Lattice2, Lattice3, Side};
use raypick::Ray;

/// The oracle's crossing: cell, entry and exit t (f64), entry face axis and
/// side (or none when started inside).
type Oracle = (Vec<u32>, f64, f64, Option<(usize, Side)>);

/// Brute force: every cell of an `n`-dimensional lattice, slab test in f64.
fn brute(
    origin: &[f64],
    size: &[f64],
    dims: &[u32],
    o: &[f64],
    d: &[f64],
    t_min: f64,
    t_max: f64,
) -> Vec<Oracle> {
    let n = dims.len();
    let total: u32 = dims.iter().product();
    let mut out = Vec::new();
    for index in 0..total {
        let mut cell = vec![0u32; n];
        let mut rest = index;
        for a in 0..n {
            cell[a] = rest % dims[a];
            rest /= dims[a];
        }
        let (mut t0, mut t1) = (t_min, t_max);
        let mut face = None;
        let mut inside = true;
        for a in 0..n {
            let lo = origin[a] + cell[a] as f64 * size[a];
            let hi = origin[a] + (cell[a] + 1) as f64 * size[a];
            if d[a] == 0.0 {
                inside &= lo <= o[a] && o[a] < hi;
                continue;
            }
            let (ta, tb) = ((lo - o[a]) / d[a], (hi - o[a]) / d[a]);
            let (enter, exit, side) = if d[a] > 0.0 {
                (ta, tb, Side::Min)
            } else {
                (tb, ta, Side::Max)
            };
            if enter > t0 {
                t0 = enter;
                face = Some((a, side));
            } else if enter == t0 && face.is_none() && t0 > t_min {
                face = Some((a, side));
            }
            t1 = t1.min(exit);
        }
        // A face at t_min itself (the ray starts on it) counts as entered.
        if face.is_none() {
            for a in 0..n {
                let lo = origin[a] + cell[a] as f64 * size[a];
                let hi = origin[a] + (cell[a] + 1) as f64 * size[a];
                let (ta, tb) = ((lo - o[a]) / d[a], (hi - o[a]) / d[a]);
                if d[a] > 0.0 && ta == t0 {
                    face = Some((a, Side::Min));
                    break;
                }
                if d[a] < 0.0 && tb == t0 {
                    face = Some((a, Side::Max));
                    break;
                }
            }
        }
        // Ties between axes: the lowest axis whose entry plane is at t0.
        if let Some((fa, _)) = face {
            for a in 0..fa {
                if d[a] == 0.0 {
                    continue;
                }
                let lo = origin[a] + cell[a] as f64 * size[a];
                let hi = origin[a] + (cell[a] + 1) as f64 * size[a];
                let enter = if d[a] > 0.0 {
                    (lo - o[a]) / d[a]
                } else {
                    (hi - o[a]) / d[a]
                };
                if enter == t0 {
                    face = Some((a, if d[a] > 0.0 { Side::Min } else { Side::Max }));
                    break;
                }
            }
        }
        if inside && t1 > t0 {
            out.push((cell, t0, t1, face));
        }
    }
    out.sort_by(|a, b| a.1.total_cmp(&b.1));
    out
}

fn walk2(lattice: &Lattice2, ray: &Ray, t_min: f32, t_max: f32) -> Vec<Crossing<2>> {
    lattice.cells(ray, t_min, t_max).collect()
}

fn oracle2(lattice: &Lattice2, ray: &Ray, t_min: f32, t_max: f32) -> Vec<Oracle> {
    let (o, d) = (ray.origin.as_dvec3(), ray.direction.as_dvec3());
    brute(
        &lattice.origin(),
        &lattice.cell_size(),
        &lattice.dims(),
        &[o.x, o.z],
        &[d.x, d.z],
        t_min as f64,
        t_max as f64,
    )
}

fn oracle3(lattice: &Lattice3, ray: &Ray, t_min: f32, t_max: f32) -> Vec<Oracle> {
    let (o, d) = (ray.origin.as_dvec3(), ray.direction.as_dvec3());
    brute(
        &lattice.origin(),
        &lattice.cell_size(),
        &lattice.dims(),
        &o.to_array(),
        &d.to_array(),
        t_min as f64,
        t_max as f64,
    )
}

/// Bit-for-bit agreement (the t's as the walk rounds them to f32).
fn assert_exact<const N: usize>(walk: &[Crossing<N>], oracle: &[Oracle], what: &str) {
    let got: Vec<_> = walk
        .iter()
        .map(|c| {
            (
                c.cell.to_vec(),
                c.t_enter,
                c.t_exit,
                c.face.map(|f| (f.axis, f.side)),
            )
        })
        .collect();
    let want: Vec<_> = oracle
        .iter()
        .map(|(c, t0, t1, f)| (c.clone(), *t0 as f32, *t1 as f32, *f))
        .collect();
    assert_eq!(got, want, "{what}");
}

/// Agreement up to rounding: cells shorter than `tol` may differ.
fn assert_close<const N: usize>(walk: &[Crossing<N>], oracle: &[Oracle], tol: f64, what: &str) {
    let long_walk: Vec<_> = walk
        .iter()
        .filter(|c| (c.t_exit as f64 - c.t_enter as f64) > 4.0 * tol)
        .collect();
    let long_oracle: Vec<_> = oracle.iter().filter(|c| c.2 - c.1 > 4.0 * tol).collect();
    // Every long cell of one list is in the other, in order.
    let mut k = 0;
    for w in &long_walk {
        while k < oracle.len() && oracle[k].0 != w.cell.to_vec() {
            k += 1;
        }
        assert!(
            k < oracle.len(),
            "{what}: walk cell {:?} not in the oracle {:?}",
            w.cell,
            oracle
        );
        let (_, t0, t1, _) = &oracle[k];
        // The walk reports f32 t: half an f32 ulp more.
        let ulp = |t: f64| t.abs() * f32::EPSILON as f64;
        assert!(
            (w.t_enter as f64 - t0).abs() <= tol + ulp(*t0)
                && (w.t_exit as f64 - t1).abs() <= tol + ulp(*t1),
            "{what}: cell {:?} t {}..{} vs oracle {t0}..{t1}",
            w.cell,
            w.t_enter,
            w.t_exit
        );
    }
    let mut k = 0;
    for (c, ..) in &long_oracle {
        while k < walk.len() && walk[k].cell.to_vec() != *c {
            k += 1;
        }
        assert!(
            k < walk.len(),
            "{what}: oracle cell {c:?} missing from the walk {walk:?}"
        );
    }
    // Consecutive crossings tile the interval.
    for pair in walk.windows(2) {
        assert!(
            pair[0].t_exit <= pair[1].t_enter,
            "{what}: out of order {pair:?}"
        );
    }
}

fn ray(o: [f32; 3], d: [f32; 3]) -> Ray {
    Ray::new(Vec3::from(o), Vec3::from(d))
}

/// Exact 3D cases on a lattice far away with power-of-two cells.
#[test]
fn exact_edge_cases_3d() {
    for base in [0.0, -3.0, 1024.0, 8_388_608.0] {
        for size in [1.0, 0.5, 4.0] {
            let l = Lattice3::new(
                [base, base - 2.0, base + 1.0],
                [size, size * 2.0, size],
                [5, 4, 3],
            )
            .unwrap();
            let b = base as f32;
            let s = size as f32;
            let (oy, oz) = (b - 2.0, b + 1.0);
            let cases = [
                // Axis-aligned along x, inside a row of cells.
                (
                    ray([b - 1.0, oy + 0.5 * s, oz + 0.25 * s], [1.0, 0.0, 0.0]),
                    0.0,
                    f32::INFINITY,
                ),
                // Along a cell face (y on a boundary), and along an edge.
                (
                    ray([b - 1.0, oy + 2.0 * s, oz + 0.5 * s], [2.0, 0.0, 0.0]),
                    0.0,
                    f32::INFINITY,
                ),
                (
                    ray([b - 1.0, oy + 2.0 * s, oz + s], [1.0, 0.0, 0.0]),
                    0.0,
                    f32::INFINITY,
                ),
                // On the grid's far face: outside by the half-open rule.
                (
                    ray([b - 1.0, oy + 8.0 * s, oz + 0.5 * s], [1.0, 0.0, 0.0]),
                    0.0,
                    f32::INFINITY,
                ),
                // Through corners: the cube diagonal of cells (x, y steps of s, 2s).
                (
                    ray([b - s, oy - 2.0 * s, oz - s], [1.0, 2.0, 1.0]),
                    0.0,
                    f32::INFINITY,
                ),
                (
                    ray(
                        [b + 5.0 * s, oy + 8.0 * s, oz + 3.0 * s],
                        [-1.0, -2.0, -1.0],
                    ),
                    0.0,
                    f32::INFINITY,
                ),
                // Through an edge in 2 of 3 axes.
                (
                    ray([b, oy, oz + 0.5 * s], [1.0, 2.0, 0.0]),
                    0.0,
                    f32::INFINITY,
                ),
                // Starting on a boundary inside the grid, going both ways.
                (
                    ray([b + 2.0 * s, oy + s, oz + 0.5 * s], [1.0, 0.25, 0.0]),
                    0.0,
                    f32::INFINITY,
                ),
                (
                    ray([b + 2.0 * s, oy + s, oz + 0.5 * s], [-1.0, 0.25, 0.0]),
                    0.0,
                    f32::INFINITY,
                ),
                // Starting inside a cell, cut by t_max inside another.
                (
                    ray([b + 0.5 * s, oy + 0.5 * s, oz + 0.5 * s], [1.0, 1.0, 0.5]),
                    0.0,
                    1.75 * s,
                ),
                // t_min beyond the start.
                (
                    ray([b - 4.0 * s, oy + 0.5 * s, oz + 0.5 * s], [1.0, 0.0, 0.0]),
                    5.5 * s,
                    7.0 * s,
                ),
                // Missing the grid, parallel to it.
                (
                    ray([b - 1.0, oy - 1.0, oz + 0.5 * s], [1.0, 0.0, 0.0]),
                    0.0,
                    f32::INFINITY,
                ),
                // Pointing away.
                (
                    ray([b - 1.0, oy + 0.5 * s, oz + 0.5 * s], [-1.0, 0.0, 0.0]),
                    0.0,
                    f32::INFINITY,
                ),
                // Negative direction, oblique.
                (
                    ray(
                        [b + 6.0 * s, oy + 7.0 * s, oz + 2.5 * s],
                        [-3.0, -2.0, -0.5],
                    ),
                    0.0,
                    f32::INFINITY,
                ),
            ];
            for (i, (r, t0, t1)) in cases.iter().enumerate() {
                let what = format!("base {base} size {size} case {i}");
                assert_exact(
                    &l.cells(r, *t0, *t1).collect::<Vec<_>>(),
                    &oracle3(&l, r, *t0, *t1),
                    &what,
                );
            }
        }
    }
}

#[test]
fn exact_edge_cases_2d() {
    let l = Lattice2::new([-2.0, 3.0], [0.5, 0.25], [6, 8]).unwrap();
    let cases = [
        // Along z on an x boundary, in the xz plane (y ignored).
        ray([-1.0, 7.0, 0.0], [0.0, 1.0, 1.0]),
        // Through every corner of a diagonal.
        ray([-2.5, 0.0, 2.75], [0.5, 0.0, 0.25]),
        ray([1.0, 0.0, 5.0], [-0.5, 3.0, -0.25]),
        // From inside, starting on a corner.
        ray([-1.0, 0.0, 4.0], [1.0, 0.0, -0.5]),
        // Along the far z face: outside.
        ray([-2.0, 0.0, 5.0], [1.0, 0.0, 0.0]),
        // Along the near z face: inside.
        ray([-3.0, 0.0, 3.0], [1.0, 0.0, 0.0]),
    ];
    for (i, r) in cases.iter().enumerate() {
        assert_exact(
            &walk2(&l, r, 0.0, f32::INFINITY),
            &oracle2(&l, r, 0.0, f32::INFINITY),
            &format!("case {i}"),
        );
    }
    // The corner diagonal crosses only the diagonal cells.
    let cells: Vec<_> = l
        .cells(&cases[1], 0.0, f32::INFINITY)
        .map(|c| c.cell)
        .collect();
    assert_eq!(cells, (0..6).map(|k| [k, k]).collect::<Vec<_>>());
}

#[test]
fn first_filled_cell_face_and_t() {
    let l = Lattice3::new([10.0, 0.0, 0.0], [1.0, 1.0, 1.0], [4, 4, 4]).unwrap();
    let mut g = Grid3::empty(l);
    assert!(g.set([2, 1, 1], true));
    assert!(!g.set([4, 0, 0], true));
    let r = ray([9.0, 1.5, 1.5], [2.0, 0.0, 0.0]);
    let hit = g.first_filled(&r, 0.0, f32::INFINITY).unwrap();
    assert_eq!((hit.cell, hit.t_enter, hit.t_exit), ([2, 1, 1], 1.5, 2.0));
    assert_eq!(hit.face.map(|f| (f.axis, f.side)), Some((0, Side::Min)));
    assert_eq!(hit.face.unwrap().normal(3), Vec3::new(-1.0, 0.0, 0.0));
    // Starting inside the filled cell: t_min, no face.
    let inside = ray([12.5, 1.5, 1.5], [-1.0, 0.0, 0.0]);
    let hit = g.first_filled(&inside, 0.0, f32::INFINITY).unwrap();
    assert_eq!((hit.t_enter, hit.face), (0.0, None));
    // t_max before the cell: no hit.
    assert!(g.first_filled(&r, 0.0, 1.25).is_none());
    // 2D: the map in xz; a camera ray with a y component keeps its t.
    let mut map = Grid2::empty(Lattice2::new([0.0, 0.0], [1.0, 1.0], [3, 3]).unwrap());
    map.set([1, 2], true);
    let hit = map
        .first_filled(&ray([1.5, 5.0, 0.5], [0.0, -1.0, 1.0]), 0.0, f32::INFINITY)
        .unwrap();
    assert_eq!((hit.cell, hit.t_enter), ([1, 2], 1.5));
    assert_eq!(hit.face.unwrap().normal(2), Vec3::new(0.0, 0.0, -1.0));
}

#[test]
fn bad_input_and_bad_rays() {
    assert_eq!(
        Lattice3::new([0.0; 3], [1.0, 0.0, 1.0], [1; 3]),
        Err(FieldError::BadCellSize { axis: 1, size: 0.0 })
    );
    assert_eq!(
        Lattice2::new([f64::NAN, 0.0], [1.0; 2], [1; 2]),
        Err(FieldError::NonFiniteOrigin)
    );
    assert_eq!(
        Lattice2::new([0.0; 2], [1.0; 2], [3, 0]),
        Err(FieldError::EmptyAxis { axis: 1 })
    );
    assert!(matches!(
        Lattice3::new([0.0; 3], [1.0; 3], [1 << 20, 1 << 20, 2]),
        Err(FieldError::TooLarge { .. })
    ));
    let l = Lattice3::new([0.0; 3], [1.0; 3], [2; 3]).unwrap();
    assert!(matches!(
        Grid3::from_cells(l, vec![true; 7]),
        Err(FieldError::LengthMismatch {
            expected: 8,
            got: 7
        })
    ));
    for r in [
        ray([0.5; 3], [0.0; 3]),
        ray([0.5; 3], [f32::NAN, 1.0, 0.0]),
        ray([f32::INFINITY, 0.5, 0.5], [1.0, 0.0, 0.0]),
    ] {
        assert_eq!(l.cells(&r, 0.0, f32::INFINITY).count(), 0);
    }
    assert_eq!(l.cells(&ray([0.5; 3], [1.0; 3]), f32::NAN, 1.0).count(), 0);
    // A vertical ray crosses nothing on a 2D map (no motion in its plane).
    let map = Lattice2::new([0.0; 2], [1.0; 2], [2; 2]).unwrap();
    assert_eq!(
        map.cells(&ray([0.5, 3.0, 0.5], [0.0, -1.0, 0.0]), 0.0, f32::INFINITY)
            .count(),
        0
    );
}

/// A direction component: zero with probability 1/4.
fn component() -> impl Strategy<Value = f32> {
    prop_oneof![1 => Just(0.0f32), 3 => -1.0f32..1.0]
}

/// Far-away lattices, 3D, any direction.
fn general3() -> impl Strategy<Value = (Lattice3, Ray, f32)> {
    (
        prop::array::uniform3(1u32..7),
        prop::array::uniform3(0.01f64..3.0),
        prop_oneof![Just(0.0f64), Just(1.0e3), Just(1.0e6)],
        prop::array::uniform3(-1.0f64..1.0),
        prop::array::uniform3(-0.5f64..1.5),
        prop::array::uniform3(component()),
        0.0f32..3.0,
    )
        .prop_map(|(dims, size, far, jitter, start, d, t_cut)| {
            let origin = [far + jitter[0], -far + jitter[1], far * 0.5 + jitter[2]];
            let l = Lattice3::new(origin, size, dims).unwrap();
            let o = DVec3::new(
                origin[0] + start[0] * size[0] * dims[0] as f64,
                origin[1] + start[1] * size[1] * dims[1] as f64,
                origin[2] + start[2] * size[2] * dims[2] as f64,
            );
            let d = if d == [0.0; 3] { [1.0, 0.0, 0.0] } else { d };
            (l, Ray::new(o.as_vec3(), Vec3::from(d) * 4.0), t_cut)
        })
}

/// Rays aimed at lattice corners from lattice corners (every crossing is at
/// an edge or corner in exact arithmetic), on dyadic lattices: exact.
fn corner_rays() -> impl Strategy<Value = (Lattice3, Ray)> {
    (
        prop::array::uniform3(1u32..6),
        prop::array::uniform3(-2i32..2),
        prop::array::uniform3(-8i32..8),
        prop::array::uniform3(-8i32..8),
        prop_oneof![Just(0.0f64), Just(65_536.0)],
    )
        .prop_map(|(dims, log_size, from, to, far)| {
            let size = log_size.map(|e| 2f64.powi(e));
            let origin = [far, far - 7.0, 3.0];
            let l = Lattice3::new(origin, size, dims).unwrap();
            let p = |c: [i32; 3]| {
                Vec3::new(
                    (origin[0] + c[0] as f64 * size[0]) as f32,
                    (origin[1] + c[1] as f64 * size[1]) as f32,
                    (origin[2] + c[2] as f64 * size[2]) as f32,
                )
            };
            let to = if to == from {
                [from[0] + 1, from[1], from[2]]
            } else {
                to
            };
            (l, Ray::new(p(from), p(to) - p(from)))
        })
}

proptest! {
    #[test]
    fn walk_matches_brute_force_3d((l, r, t_cut) in general3()) {
        let t_max = if t_cut > 2.5 { f32::INFINITY } else { t_cut };
        let walk: Vec<_> = l.cells(&r, 0.0, t_max).collect();
        let oracle = oracle3(&l, &r, 0.0, t_max);
        // The t span of the ray over the grid sets the rounding scale.
        let span = oracle.iter().map(|c| c.2.abs()).fold(1.0, f64::max);
        // Relative position error of the f32 ray origin in f64 is none; the
        // two formulas round (o − origin) and the boundary differently, by
        // about ulp(|origin|)/|d|.
        let scale = l.origin().iter().fold(1.0f64, |m, o| m.max(o.abs()));
        let tol = 1e-9 * span + 4.0 * f64::EPSILON * scale / r.direction.abs().max_element() as f64;
        assert_close(&walk, &oracle, tol, "general 3d");
    }

    #[test]
    fn corner_rays_are_exact((l, r) in corner_rays()) {
        let walk: Vec<_> = l.cells(&r, 0.0, f32::INFINITY).collect();
        assert_exact(&walk, &oracle3(&l, &r, 0.0, f32::INFINITY), "corner ray");
        // Every second-order corner crossing skips the cells touched at a point.
        for pair in walk.windows(2) {
            prop_assert_eq!(pair[0].t_exit, pair[1].t_enter);
        }
    }

    #[test]
    fn first_filled_is_the_first_filled_crossing((l, r, _t) in general3(), fill in prop::collection::vec(any::<bool>(), 216)) {
        let cells: Vec<bool> = (0..l.cell_count()).map(|i| fill[i % fill.len()] && i % 3 == 0).collect();
        let g = Grid3::from_cells(l, cells).unwrap();
        let hit = g.first_filled(&r, 0.0, f32::INFINITY);
        let first = l.cells(&r, 0.0, f32::INFINITY).find(|c| g.is_filled(c.cell));
        prop_assert_eq!(hit, first);
        // And against the oracle's list: the first filled long cell.
        let oracle = oracle3(&l, &r, 0.0, f32::INFINITY);
        if let (Some(h), Some(o)) = (hit, oracle.iter().find(|c| g.is_filled([c.0[0], c.0[1], c.0[2]]))) {
            let span = oracle.iter().map(|c| c.2.abs()).fold(1.0, f64::max);
            let scale = l.origin().iter().fold(1.0f64, |m, o| m.max(o.abs()));
            let tol = 1e-9 * span + 4.0 * f64::EPSILON * scale / r.direction.abs().max_element() as f64;
            if o.2 - o.1 > 4.0 * tol {
                prop_assert!((h.t_enter as f64 - o.1).abs() <= tol + o.1.abs() * f32::EPSILON as f64, "{:?} vs {:?}", h, o);
            }
        } else {
            // Both none, or only short (rounding-sized) crossings differ.
            prop_assert!(oracle.iter().filter(|c| g.is_filled([c.0[0], c.0[1], c.0[2]])).all(|c| c.2 - c.1 < 1e-6));
        }
    }

    #[test]
    fn walk_matches_brute_force_2d(
        dims in prop::array::uniform2(1u32..9),
        size in prop::array::uniform2(0.05f64..2.0),
        far in prop_oneof![Just(0.0f64), Just(1.0e5)],
        start in prop::array::uniform2(-0.5f64..1.5),
        d in prop::array::uniform3(component()),
    ) {
        let origin = [far + 0.3, -far];
        let l = Lattice2::new(origin, size, dims).unwrap();
        let o = Vec3::new(
            (origin[0] + start[0] * size[0] * dims[0] as f64) as f32,
            0.0,
            (origin[1] + start[1] * size[1] * dims[1] as f64) as f32,
        );
        let r = Ray::new(o, Vec3::from(d));
        let walk = walk2(&l, &r, 0.0, f32::INFINITY);
        let oracle = oracle2(&l, &r, 0.0, f32::INFINITY);
        if d[0] == 0.0 && d[2] == 0.0 {
            // No motion in the map's plane: nothing is crossed.
            prop_assert!(walk.is_empty());
        } else {
            let span = oracle.iter().map(|c| c.2.abs()).fold(1.0, f64::max);
            let scale = far.max(1.0);
            let tol = 1e-9 * span + 4.0 * f64::EPSILON * scale / r.direction.abs().max_element() as f64;
            assert_close(&walk, &oracle, tol, "general 2d");
        }
    }
}
