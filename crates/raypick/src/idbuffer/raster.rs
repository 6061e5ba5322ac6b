//! One triangle's coverage of pixel samples: homogeneous edge functions
//! (Olano and Greer, "Triangle Scan Conversion using 2D Homogeneous
//! Coordinates", 1997) with the top-left fill rule, the near plane tested
//! per sample, and the perspective-correct weights of the covered point.
//! Pure functions of the triangle's [`Corner`]s.
//!
//! Homogeneous edge functions need no division by `w` and no clipping at
//! the eye plane: a triangle that crosses it (or reaches behind the eye) is
//! drawn exactly where the part in front of the eye covers a sample, and the
//! weights they give are already perspective-correct.

use glam::{DVec2, DVec3};

use super::screen::{cross, det3, Corner};
use super::Rect;

/// A triangle's three corners, by reference (a frame pass shares each
/// vertex's corner among its triangles).
pub(crate) type Corners<'a> = [&'a Corner; 3];

/// A triangle ready to test samples.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) struct Setup {
    /// Edge function `k` (opposite corner `k`) as `(a, b, c)`: at pixel
    /// position `(x, y)` it is `a·x + b·y + c`, scaled so that the inside
    /// is positive. For corners `(i, j)` it is `±cross(h_i, h_j)`, so the
    /// triangle across a shared edge has exactly its negation.
    edges: [DVec3; 3],
    /// Whether edge `k` owns the samples exactly on it (top-left rule).
    owns: [bool; 3],
    depth: [f64; 3],
    forward: [f64; 3],
    /// Whether the triangle's front (world winding) faces the camera.
    pub front: bool,
}

/// A covered sample.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) struct Fragment {
    /// Perspective-correct barycentric weights of the corners: the covered
    /// point is `Σ weights[k] · P_k`.
    pub weights: [f64; 3],
    /// Its depth along the sample's ray (nearer is smaller).
    pub depth: f64,
}

impl Setup {
    /// The setup of the triangle with `corners`, `None` when it has no area
    /// as seen from the camera (edge-on, degenerate, or not finite) or when
    /// `cull` and it faces away (`front_sign`: the determinant's sign for a
    /// front face).
    #[inline]
    pub fn new(corners: Corners, front_sign: f64, cull: bool) -> Option<Self> {
        let [h0, h1, h2] = corners.map(|c| c.h);
        let det = det3(h0, h1, h2);
        if det == 0.0 || !det.is_finite() {
            return None;
        }
        let front = det.signum() == front_sign;
        if cull && !front {
            return None;
        }
        let s = det.signum();
        let edges = [cross(h1, h2) * s, cross(h2, h0) * s, cross(h0, h1) * s];
        Some(Self {
            edges,
            owns: edges.map(owns_its_samples),
            depth: corners.map(|c| c.depth),
            forward: corners.map(|c| c.forward),
            front,
        })
    }

    /// The triangle at pixel position `(x, y)`, when it covers it in front of
    /// the near plane (view depth `near`).
    #[inline]
    pub fn sample(&self, x: f64, y: f64, near: f64) -> Option<Fragment> {
        let e = self.edges.map(|e| e.x * x + e.y * y + e.z);
        for (e, owns) in e.iter().zip(self.owns) {
            if !(*e > 0.0 || (*e == 0.0 && owns)) {
                return None;
            }
        }
        // All ≥ 0: the sum is positive unless all are zero (a degenerate
        // sample), and then the point is not in front.
        let sum = e[0] + e[1] + e[2];
        if sum <= 0.0 {
            return None;
        }
        let weights = e.map(|e| e / sum);
        let mix = |v: [f64; 3]| weights[0] * v[0] + weights[1] * v[1] + weights[2] * v[2];
        if mix(self.forward) < near {
            return None;
        }
        Some(Fragment {
            weights,
            depth: mix(self.depth),
        })
    }
}

/// The top-left rule: an edge owns the samples exactly on it when the
/// inside lies to its right (`a > 0`, a left edge) or, for a horizontal
/// edge, below it (`a = 0, b > 0`, a top edge; `y` grows downward). It is
/// the verdict at the sample moved by `(δ, δ²)` for an infinitely small
/// `δ`, so of two triangles sharing an edge (whose functions are exact
/// negations) exactly one owns it, and at a shared vertex exactly one
/// triangle of the fan does.
fn owns_its_samples(e: DVec3) -> bool {
    e.x > 0.0 || (e.x == 0.0 && e.y > 0.0)
}

/// How far beyond its computed bounds a triangle may reach on screen, in
/// pixels, for a bound of magnitude `v`: the division `x·w / w` and the
/// clipping interpolation round by a few ulps, and a sample exactly on the
/// bound must not be skipped before its edge functions decide.
fn slack(v: f64) -> f64 {
    // An unbounded side stays unbounded (∞ − ∞ would be NaN).
    if v.is_finite() {
        1e-12 * (1.0 + v.abs())
    } else {
        0.0
    }
}

/// The samples (pixel centres) of `scissor` that the triangle's part in
/// front of the near plane may cover ([`screen_box`]); `None` when no
/// sample can be covered.
pub(crate) fn sample_bounds(corners: Corners, near: f64, scissor: Rect) -> Option<Rect> {
    let (lo, hi) = screen_box(corners, near)?;
    samples_in(lo, hi, scissor)
}

/// The screen box of the triangle's part in front of the near plane: its
/// corners' box, or when it reaches behind the near plane the box of the
/// part clipped to it; unbounded (±∞) when that part reaches the eye plane;
/// `None` when nothing is in front.
pub(crate) fn screen_box(corners: Corners, near: f64) -> Option<(DVec2, DVec2)> {
    if corners.iter().all(|c| c.in_front(near)) {
        let p = corners.map(|c| c.pixel);
        Some((p[0].min(p[1]).min(p[2]), p[0].max(p[1]).max(p[2])))
    } else {
        clipped_box(corners, near)
    }
}

/// `[lo, hi]` grown by [`slack`].
fn grown(lo: DVec2, hi: DVec2) -> (DVec2, DVec2) {
    (lo - lo.abs().map(slack), hi + hi.abs().map(slack))
}

/// Whether the screen box `[lo, hi]` grown by [`slack`] holds `p`.
pub(crate) fn box_holds(lo: DVec2, hi: DVec2, p: DVec2) -> bool {
    let (lo, hi) = grown(lo, hi);
    p.cmpge(lo).all() && p.cmple(hi).all()
}

/// The samples (pixel centres) of `scissor` in the screen box `[lo, hi]`
/// grown by [`slack`]; `None` for none.
pub(crate) fn samples_in(lo: DVec2, hi: DVec2, scissor: Rect) -> Option<Rect> {
    let (lo, hi) = grown(lo, hi);
    // Sample k (centre k + 0.5) lies in [lo, hi] for ceil(lo − 0.5) ≤ k ≤
    // floor(hi − 0.5). Clamped into the scissor's range first (≥ 0; a NaN
    // bound clamps to the scissor's side, unbounded), where truncation is
    // floor: no libm call
    // on x86-64 without SSE4.1, where ceil and floor are (they were a
    // third of a frame's instructions).
    let first = |v: f64, min: u32, max: u32| {
        let v = (v - 0.5).max(min as f64).min(max as f64);
        let t = v as u32;
        t + ((t as f64) < v) as u32
    };
    let end = |v: f64, min: u32, max: u32| {
        let v = (v - 0.5).min(max as f64 - 1.0).max(min as f64 - 1.0);
        (v + 1.0) as u32
    };
    let r = Rect {
        x0: first(lo.x, scissor.x0, scissor.x1),
        x1: end(hi.x, scissor.x0, scissor.x1),
        y0: first(lo.y, scissor.y0, scissor.y1),
        y1: end(hi.y, scissor.y0, scissor.y1),
    };
    (!r.is_empty()).then_some(r)
}

/// The screen box of the triangle clipped to the near plane (Sutherland–
/// Hodgman against `forward ≥ near`); `None` when nothing is in front of
/// it, unbounded (±∞) when a clipped corner is not in front of the eye
/// (`near = 0` at a perspective camera: the part in front reaches the eye
/// plane).
fn clipped_box(corners: Corners, near: f64) -> Option<(DVec2, DVec2)> {
    let mut lo = DVec2::INFINITY;
    let mut hi = DVec2::NEG_INFINITY;
    let mut any = false;
    let mut add = |h: DVec3| {
        any = true;
        if h.z > 0.0 {
            let p = DVec2::new(h.x / h.z, h.y / h.z);
            lo = lo.min(p);
            hi = hi.max(p);
        } else {
            lo = DVec2::NEG_INFINITY;
            hi = DVec2::INFINITY;
        }
    };
    for k in 0..3 {
        let (a, b) = (corners[k], corners[(k + 1) % 3]);
        let (ina, inb) = (a.forward >= near, b.forward >= near);
        if ina {
            add(a.h);
        }
        if ina != inb {
            // The same point whichever triangle clips this edge: computed
            // from the corners in a fixed order.
            let (p, q) = if (a.h.x, a.h.y, a.h.z) < (b.h.x, b.h.y, b.h.z) {
                (a, b)
            } else {
                (b, a)
            };
            let t = (near - p.forward) / (q.forward - p.forward);
            add(p.h + (q.h - p.h) * t);
        }
    }
    any.then_some((lo, hi))
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A corner of an orthographic (w = 1) image at pixel `(x, y)`, depth
    /// `depth`.
    fn flat(x: f64, y: f64, depth: f64) -> Corner {
        Corner {
            h: DVec3::new(x, y, 1.0),
            pixel: DVec2::new(x, y),
            depth,
            forward: depth,
        }
    }

    fn covers(corners: [Corner; 3], x: f64, y: f64) -> bool {
        Setup::new(corners.each_ref(), 1.0, false)
            .and_then(|s| s.sample(x, y, 0.0))
            .is_some()
    }

    #[test]
    fn a_sample_on_a_shared_edge_or_vertex_is_drawn_by_exactly_one_triangle() {
        // Oracle: counting. A square of 4×4 pixels cut into triangles in
        // every way through its corners and centre, every pixel centre
        // and every vertex placed exactly on samples: each sample inside
        // the square is covered once, those outside never.
        let p = |x: f64, y: f64| flat(x, y, 1.0);
        let (a, b, c, d, m) = (
            p(0.5, 0.5),
            p(4.5, 0.5),
            p(4.5, 4.5),
            p(0.5, 4.5),
            p(2.5, 2.5),
        );
        let fans: [Vec<[Corner; 3]>; 4] = [
            vec![[a, b, c], [a, c, d]],
            vec![[a, b, d], [b, c, d]],
            vec![[a, b, m], [b, c, m], [c, d, m], [d, a, m]],
            // The other winding: back faces are drawn too.
            vec![[a, c, b], [a, d, c]],
        ];
        for (f, fan) in fans.iter().enumerate() {
            for y in 0..6 {
                for x in 0..6 {
                    let (sx, sy) = (x as f64 + 0.5, y as f64 + 0.5);
                    let n = fan.iter().filter(|t| covers(**t, sx, sy)).count();
                    let inside = (0.5..=4.5).contains(&sx) && (0.5..=4.5).contains(&sy);
                    // The square's own outer edges follow the rule too:
                    // right and bottom edges are not owned.
                    let owned = inside && sx < 4.5 && sy < 4.5;
                    assert_eq!(n, owned as usize, "fan {f} sample ({sx}, {sy})");
                }
            }
        }
    }

    #[test]
    fn the_weights_reproduce_the_sample_and_sum_to_one() {
        let t = [
            flat(0.5, 0.5, 1.0),
            flat(10.0, 2.0, 2.0),
            flat(3.0, 9.0, 4.0),
        ];
        let s = Setup::new(t.each_ref(), 1.0, false).unwrap();
        let f = s.sample(4.5, 3.5, 0.0).unwrap();
        let p = t[0].pixel * f.weights[0] + t[1].pixel * f.weights[1] + t[2].pixel * f.weights[2];
        assert!(p.distance(DVec2::new(4.5, 3.5)) < 1e-12);
        assert!((f.weights.iter().sum::<f64>() - 1.0).abs() < 1e-15);
        let depth = f.weights[0] * 1.0 + f.weights[1] * 2.0 + f.weights[2] * 4.0;
        assert!((f.depth - depth).abs() < 1e-12);
    }

    #[test]
    fn a_sample_range_holds_exactly_the_centres_inside_the_grown_box() {
        // Oracle: every centre of the scissor tested against the box.
        let mut rng = raypick_eval::rng::Rng::new(5);
        let scissor = Rect::new(3, 2, 40, 30);
        let special = [
            f64::NAN,
            f64::INFINITY,
            f64::NEG_INFINITY,
            -7.5,
            3.5,
            39.5,
            40.5,
        ];
        for case in 0..4000 {
            let mut v = || match rng.below(4) {
                0 => special[rng.below(special.len())],
                1 => rng.below(50) as f64 - 5.0 + 0.5,
                _ => rng.f64() * 60.0 - 10.0,
            };
            let (lo, hi) = (DVec2::new(v(), v()), DVec2::new(v(), v()));
            let r = samples_in(lo, hi, scissor);
            // A NaN bound bounds nothing (conservative: the edge functions
            // decide).
            let unbounded =
                |v: DVec2, inf: f64| DVec2::select(v.is_nan_mask(), DVec2::splat(inf), v);
            let (glo, ghi) = grown(
                unbounded(lo, f64::NEG_INFINITY),
                unbounded(hi, f64::INFINITY),
            );
            for y in scissor.y0..scissor.y1 {
                for x in scissor.x0..scissor.x1 {
                    let c = DVec2::new(x as f64 + 0.5, y as f64 + 0.5);
                    let inside = c.cmpge(glo).all() && c.cmple(ghi).all();
                    let listed = r.is_some_and(|r| r.contains(x, y));
                    assert_eq!(listed, inside, "case {case}: {lo} {hi} ({x}, {y}) {r:?}");
                }
            }
        }
    }

    #[test]
    fn culling_drops_only_back_faces() {
        let (a, b, c) = (
            flat(0.0, 0.0, 1.0),
            flat(8.0, 0.0, 1.0),
            flat(0.0, 8.0, 1.0),
        );
        let front = Setup::new([&a, &b, &c], 1.0, true).unwrap();
        assert!(front.front);
        assert!(Setup::new([&a, &c, &b], 1.0, true).is_none());
        assert!(!Setup::new([&a, &c, &b], 1.0, false).unwrap().front);
        // Degenerate: no setup.
        assert!(Setup::new([&a, &b, &flat(4.0, 0.0, 1.0)], 1.0, false).is_none());
    }

    #[test]
    fn samples_before_the_near_plane_are_not_drawn() {
        // Depth (= view depth here) 0 at the left, 10 at the right.
        let t = [
            flat(0.0, 0.0, 0.0),
            flat(10.0, 0.0, 10.0),
            flat(0.0, 10.0, 0.0),
        ];
        let s = Setup::new(t.each_ref(), 1.0, false).unwrap();
        assert!(s.sample(2.5, 2.5, 3.0).is_none());
        assert!(s.sample(3.5, 2.5, 3.0).is_some());
        // The bounds are clipped there too: x from 3 to 10.
        let r = sample_bounds(t.each_ref(), 3.0, Rect::new(0, 0, 20, 20)).unwrap();
        assert_eq!((r.x0, r.x1, r.y0, r.y1), (3, 10, 0, 7));
    }

    #[test]
    fn a_triangle_through_the_eye_plane_is_bounded_by_the_scissor_only() {
        // One corner behind the eye (w < 0): the part in front is
        // unbounded on screen.
        let behind = Corner {
            h: DVec3::new(1.0, 1.0, -1.0),
            pixel: DVec2::NAN,
            depth: -1.0,
            forward: -1.0,
        };
        let t = [flat(5.0, 5.0, 1.0), flat(6.0, 5.0, 1.0), behind];
        let scissor = Rect::new(2, 3, 40, 30);
        assert_eq!(sample_bounds(t.each_ref(), 0.0, scissor), Some(scissor));
        assert_eq!(sample_bounds([&behind; 3], 0.0, scissor), None);
    }
}
