//! The 2D visibility map (`Grid2::visibility_from`) against per-cell brute
//! force: for each target cell, an f64 slab test of the segment from the
//! viewer to the target's centre against every other filled cell, in world
//! coordinates; the target is hidden when some filled cell overlaps the
//! segment over a positive length.
//!
//! Exact cases (power-of-two cells, integer origins up to 2^20, viewers on
//! a 1/8 lattice: at cell centres, on faces, on corners, outside the grid):
//! both computations are exact, every cell must agree. General cases
//! (proptest: any cell size and viewer): overlaps shorter than 1e-9 of the
//! segment are rounding-sized and leave that target undecided; at most 5 %
//! of targets may be undecided, the rest must agree.

use glam::Vec3;
use proptest::prelude::*;
use raypick::field::{Grid2, Lattice2};

/// `Some(visible)` from brute force, or `None` when an overlap is within
/// `tol` (relative to the segment) of zero length.
fn brute(grid: &Grid2, viewer: Vec3, target: [u32; 2], tol: f64) -> Option<bool> {
    let l = grid.lattice();
    let (o, s, dims) = (l.origin(), l.cell_size(), l.dims());
    let v = [viewer.x as f64, viewer.z as f64];
    let c = [
        o[0] + (target[0] as f64 + 0.5) * s[0],
        o[1] + (target[1] as f64 + 0.5) * s[1],
    ];
    let d = [c[0] - v[0], c[1] - v[1]];
    let mut undecided = false;
    for j in 0..dims[1] {
        for i in 0..dims[0] {
            if [i, j] == target || !grid.is_filled([i, j]) {
                continue;
            }
            let (mut t0, mut t1) = (0.0f64, 1.0f64);
            let mut inside = true;
            for a in 0..2 {
                let k = [i, j][a] as f64;
                let (lo, hi) = (o[a] + k * s[a], o[a] + (k + 1.0) * s[a]);
                if d[a] == 0.0 {
                    inside &= lo <= v[a] && v[a] < hi;
                } else {
                    let (ta, tb) = ((lo - v[a]) / d[a], (hi - v[a]) / d[a]);
                    t0 = t0.max(ta.min(tb));
                    t1 = t1.min(ta.max(tb));
                }
            }
            if inside && t1 - t0 > tol {
                return Some(false);
            }
            if inside && (t1 - t0).abs() <= tol && tol > 0.0 {
                undecided = true;
            }
        }
    }
    (!undecided).then_some(true)
}

fn grid_from(l: Lattice2, fill: &[bool]) -> Grid2 {
    let cells = (0..l.cell_count()).map(|i| fill[i % fill.len()]).collect();
    Grid2::from_cells(l, cells).unwrap()
}

#[test]
fn exact_viewers_on_centres_faces_and_corners() {
    let mut seed = 11u64;
    let mut bit = || {
        seed = seed
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        (seed >> 33) % 4 == 0
    };
    for origin in [[0.0, 0.0], [-3.0, 5.0], [1_048_576.0, -1_048_576.0]] {
        for size in [[1.0, 1.0], [0.5, 2.0]] {
            let l = Lattice2::new(origin, size, [9, 7]).unwrap();
            let fill: Vec<bool> = (0..63).map(|_| bit()).collect();
            let g = grid_from(l, &fill);
            for vx in (-8..=80).step_by(5) {
                for vz in (-8..=60).step_by(7) {
                    let viewer = Vec3::new(
                        (origin[0] + vx as f64 * size[0] / 8.0) as f32,
                        3.0,
                        (origin[1] + vz as f64 * size[1] / 8.0) as f32,
                    );
                    let map = g.visibility_from(viewer);
                    for j in 0..7 {
                        for i in 0..9 {
                            let want = brute(&g, viewer, [i, j], 0.0).unwrap();
                            assert_eq!(
                                map.is_visible([i, j]),
                                want,
                                "origin {origin:?} size {size:?} viewer {viewer} cell {i},{j}"
                            );
                        }
                    }
                }
            }
        }
    }
}

#[test]
fn named_cases() {
    let l = Lattice2::new([0.0, 0.0], [1.0, 1.0], [5, 5]).unwrap();
    let mut g = Grid2::empty(l);
    // Two walls touching at a corner: the diagonal passes between them.
    g.set([1, 2], true);
    g.set([2, 1], true);
    let viewer = Vec3::new(0.5, 0.0, 0.5);
    let map = g.visibility_from(viewer);
    assert!(map.is_visible([3, 3]), "the corner gap lets sight through");
    // A wall is seen, what is behind it is not.
    g.set([2, 0], true);
    let map = g.visibility_from(viewer);
    assert!(map.is_visible([2, 0]) && !map.is_visible([3, 0]) && !map.is_visible([4, 0]));
    // Everything is visible on an empty map, nothing from a NaN viewer.
    assert_eq!(Grid2::empty(l).visibility_from(viewer).count(), 25);
    assert_eq!(g.visibility_from(Vec3::NAN).count(), 0);
    // A viewer inside a filled cell sees only that cell.
    let mut boxed = Grid2::empty(l);
    boxed.set([0, 0], true);
    let map = boxed.visibility_from(viewer);
    assert_eq!((map.count(), map.is_visible([0, 0])), (1, true));
    assert!(!map.is_visible([5, 0]));
}

proptest! {
    #[test]
    fn matches_brute_force(
        dims in prop::array::uniform2(1u32..10),
        size in prop::array::uniform2(0.1f64..2.0),
        origin in prop::array::uniform2(-100.0f64..100.0),
        at in prop::array::uniform2(-0.3f64..1.3),
        fill in prop::collection::vec(prop::bool::weighted(0.3), 1..100),
    ) {
        let l = Lattice2::new(origin, size, dims).unwrap();
        let g = grid_from(l, &fill);
        let viewer = Vec3::new(
            (origin[0] + at[0] * size[0] * dims[0] as f64) as f32,
            0.0,
            (origin[1] + at[1] * size[1] * dims[1] as f64) as f32,
        );
        let map = g.visibility_from(viewer);
        let (mut undecided, mut total) = (0, 0);
        for j in 0..dims[1] {
            for i in 0..dims[0] {
                total += 1;
                match brute(&g, viewer, [i, j], 1e-9) {
                    Some(want) => prop_assert_eq!(map.is_visible([i, j]), want, "cell {},{}", i, j),
                    None => undecided += 1,
                }
            }
        }
        prop_assert!(undecided * 20 <= total.max(20), "{} of {} undecided", undecided, total);
    }
}
