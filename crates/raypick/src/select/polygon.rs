//! Predicates on pixel-space polygons in f64, for closed sets (a boundary
//! point is inside): the exact tests behind `Touching` and `Enclosed` and
//! the snap distances. Pure functions.

use glam::DVec2;

/// Twice the signed area of `a, b, c`: positive counter-clockwise in a
/// y-up frame (clockwise on a y-down image).
#[inline]
pub(crate) fn orient(a: DVec2, b: DVec2, c: DVec2) -> f64 {
    (b - a).perp_dot(c - a)
}

/// Whether `p` lies on the closed segment `ab` (a point when `a == b`).
#[inline]
pub(crate) fn on_segment(p: DVec2, a: DVec2, b: DVec2) -> bool {
    orient(a, b, p) == 0.0 && p.cmpge(a.min(b)).all() && p.cmple(a.max(b)).all()
}

/// Whether the closed segments `ab` and `cd` share a point.
pub(crate) fn segments_meet(a: DVec2, b: DVec2, c: DVec2, d: DVec2) -> bool {
    let (d1, d2) = (orient(a, b, c), orient(a, b, d));
    let (d3, d4) = (orient(c, d, a), orient(c, d, b));
    if ((d1 > 0.0 && d2 < 0.0) || (d1 < 0.0 && d2 > 0.0))
        && ((d3 > 0.0 && d4 < 0.0) || (d3 < 0.0 && d4 > 0.0))
    {
        return true;
    }
    on_segment(c, a, b) || on_segment(d, a, b) || on_segment(a, c, d) || on_segment(b, c, d)
}

/// Whether the segments `ab` and `cd` cross at one point interior to both.
fn segments_cross(a: DVec2, b: DVec2, c: DVec2, d: DVec2) -> bool {
    let (d1, d2) = (orient(a, b, c), orient(a, b, d));
    let (d3, d4) = (orient(c, d, a), orient(c, d, b));
    d1 * d2 < 0.0 && d3 * d4 < 0.0
}

/// The edges of a closed polygon, the last back to the first (one
/// degenerate edge for a single point).
pub(crate) fn edges(poly: &[DVec2]) -> impl Iterator<Item = (DVec2, DVec2)> + '_ {
    (0..poly.len()).map(move |i| (poly[i], poly[(i + 1) % poly.len()]))
}

/// Whether `p` is in the closed polygon `poly` under the even-odd rule
/// (a self-intersecting lasso's doubly covered parts are outside, as in
/// SVG's `evenodd` fill), its boundary included.
pub(crate) fn in_polygon(p: DVec2, poly: &[DVec2]) -> bool {
    let mut inside = false;
    for (a, b) in edges(poly) {
        if on_segment(p, a, b) {
            return true;
        }
        if (a.y > p.y) != (b.y > p.y) {
            let x = a.x + (p.y - a.y) / (b.y - a.y) * (b.x - a.x);
            if p.x < x {
                inside = !inside;
            }
        }
    }
    inside
}

/// Twice the signed area of a polygon.
fn area2(poly: &[DVec2]) -> f64 {
    edges(poly).map(|(a, b)| a.perp_dot(b)).sum()
}

/// Whether `p` is in the closed convex polygon `convex` (either winding;
/// a degenerate one is its edges).
pub(crate) fn in_convex(p: DVec2, convex: &[DVec2]) -> bool {
    let sign = area2(convex).signum();
    if area2(convex) == 0.0 {
        return edges(convex).any(|(a, b)| on_segment(p, a, b));
    }
    edges(convex).all(|(a, b)| orient(a, b, p) * sign >= 0.0)
}

/// Whether `p` is strictly inside the convex polygon `convex` (never for
/// a degenerate one).
fn strictly_in_convex(p: DVec2, convex: &[DVec2]) -> bool {
    let sign = area2(convex).signum();
    sign != 0.0 && edges(convex).all(|(a, b)| orient(a, b, p) * sign > 0.0)
}

/// Whether the closed convex polygon `convex` and the closed polygon
/// `region` share a point: a vertex of either lies in the other, or two
/// edges meet (if neither boundary meets the other, one lies inside the
/// other, and then its vertices do).
pub(crate) fn overlaps(convex: &[DVec2], region: &[DVec2]) -> bool {
    convex.iter().any(|&p| in_polygon(p, region))
        || region.iter().any(|&p| in_convex(p, convex))
        || edges(convex).any(|(a, b)| edges(region).any(|(c, d)| segments_meet(a, b, c, d)))
}

/// Whether the closed convex polygon `convex` lies inside the closed
/// polygon `region`: its vertices are in it, no edge of one crosses an
/// edge of the other, and no vertex of the region (a notch of a concave
/// lasso) lies strictly inside it.
pub(crate) fn contains(region: &[DVec2], convex: &[DVec2]) -> bool {
    convex.iter().all(|&p| in_polygon(p, region))
        && !region.iter().any(|&p| strictly_in_convex(p, convex))
        && !edges(convex).any(|(a, b)| edges(region).any(|(c, d)| segments_cross(a, b, c, d)))
}

/// Whether the closed segment `ab` lies inside the closed polygon
/// `region` (even-odd rule): its ends are in it, and so is each piece of
/// it between the points where the region's boundary meets it (the
/// region's vertices on it and the proper crossings of its edges). A
/// piece is either along a region edge (on the boundary, so inside) or
/// meets the boundary at its ends only, so that its midpoint decides for
/// all of it. Neither a crossing (two edges crossing at one point on the
/// segment flip the inside twice) nor the absence of one (a segment
/// passing through two vertices over a notch's opening) decides alone.
pub(crate) fn segment_inside(region: &[DVec2], a: DVec2, b: DVec2) -> bool {
    if !(in_polygon(a, region) && in_polygon(b, region)) {
        return false;
    }
    let ab = b - a;
    if ab == DVec2::ZERO {
        return true;
    }
    let mut cuts = vec![(0.0, a), (1.0, b)];
    cuts.extend(
        region
            .iter()
            .filter(|&&v| on_segment(v, a, b))
            .map(|&v| ((v - a).dot(ab) / ab.length_squared(), v)),
    );
    for (c, d) in edges(region) {
        if segments_cross(a, b, c, d) {
            let (oa, ob) = (orient(c, d, a), orient(c, d, b));
            let s = oa / (oa - ob);
            cuts.push((s, a + ab * s));
        }
    }
    cuts.sort_by(|p, q| p.0.total_cmp(&q.0));
    cuts.windows(2).all(|w| {
        let (p, q) = (w[0].1, w[1].1);
        p == q
            || edges(region).any(|(c, d)| on_segment(p, c, d) && on_segment(q, c, d))
            || in_polygon((p + q) * 0.5, region)
    })
}

/// The closest point to `p` on the closed segment `ab`.
pub(crate) fn closest_on_segment(p: DVec2, a: DVec2, b: DVec2) -> DVec2 {
    let ab = b - a;
    let len2 = ab.length_squared();
    if len2 == 0.0 {
        return a;
    }
    a + ab * ((p - a).dot(ab) / len2).clamp(0.0, 1.0)
}

/// The closest point to `p` of the closed convex polygon `convex`: `p`
/// itself inside it, else the nearest point of its boundary.
pub(crate) fn closest_in_convex(p: DVec2, convex: &[DVec2]) -> DVec2 {
    if in_convex(p, convex) {
        return p;
    }
    edges(convex)
        .map(|(a, b)| closest_on_segment(p, a, b))
        .min_by(|a, b| a.distance_squared(p).total_cmp(&b.distance_squared(p)))
        .unwrap_or(p)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn v(x: f64, y: f64) -> DVec2 {
        DVec2::new(x, y)
    }

    #[test]
    fn a_concave_lasso_leaves_its_notch_out() {
        // A "U": the notch x ∈ (1, 2), y < 2 is outside.
        let u = [
            v(0., 0.),
            v(3., 0.),
            v(3., 3.),
            v(2., 3.),
            v(2., 1.),
            v(1., 1.),
            v(1., 3.),
            v(0., 3.),
        ];
        assert!(in_polygon(v(0.5, 2.0), &u));
        assert!(!in_polygon(v(1.5, 2.0), &u));
        assert!(in_polygon(v(1.5, 1.0), &u), "boundary is inside");
        // A triangle in the notch touches nothing; one across it touches
        // but is not contained; one in a leg is contained.
        let notch = [v(1.2, 1.5), v(1.8, 1.5), v(1.5, 2.5)];
        assert!(!overlaps(&notch, &u));
        let across = [v(0.5, 2.0), v(2.5, 2.0), v(1.5, 2.5)];
        assert!(overlaps(&across, &u) && !contains(&u, &across));
        let leg = [v(0.2, 2.0), v(0.8, 2.0), v(0.5, 2.5)];
        assert!(contains(&u, &leg));
        // A triangle around the notch's tip (a region vertex inside it,
        // all its own vertices in the region) is not contained.
        let around = [v(0.5, 0.5), v(2.5, 0.5), v(1.0, 2.9)];
        assert!(around.iter().all(|&p| in_polygon(p, &u)));
        assert!(!contains(&u, &around));
    }

    #[test]
    fn a_segment_is_inside_by_its_pieces_not_by_crossings_alone() {
        // A square with a notch open at the top, its tip at (2, 2).
        let notch = [
            v(0., 0.),
            v(4., 0.),
            v(4., 4.),
            v(3., 4.),
            v(2., 2.),
            v(1., 4.),
            v(0., 4.),
        ];
        // Along the top through both of the notch's top corners: no edge
        // crosses it, both ends are on the boundary, but it spans the
        // notch's opening.
        assert!(!segment_inside(&notch, v(0.5, 4.0), v(3.5, 4.0)));
        // Along a top edge only: on the boundary, inside.
        assert!(segment_inside(&notch, v(0.5, 4.0), v(1.0, 4.0)));
        // Through the tip only, touching the boundary there: inside.
        assert!(segment_inside(&notch, v(1.0, 1.0), v(3.0, 3.0)));
        // Across the notch: not inside.
        assert!(!segment_inside(&notch, v(0.5, 3.0), v(3.5, 3.0)));
        // A bow tie whose two lobes meet at (2, 2): the segment from one
        // lobe to the other through the pinch crosses two edges there and
        // stays inside; one ending outside the lobes is not inside.
        let bow = [v(0., 0.), v(4., 4.), v(4., 0.), v(0., 4.)];
        assert!(segment_inside(&bow, v(1.0, 2.0), v(3.0, 2.0)));
        assert!(!segment_inside(&bow, v(1.0, 2.0), v(2.0, 3.0)));
        // Zero length: the point test.
        assert!(segment_inside(&notch, v(2.0, 1.0), v(2.0, 1.0)));
        assert!(!segment_inside(&notch, v(2.0, 3.0), v(2.0, 3.0)));
    }

    #[test]
    fn degenerate_regions_and_triangles_are_closed_sets() {
        let point = [v(1.0, 1.0)];
        let tri = [v(0., 0.), v(2., 0.), v(0., 2.)];
        assert!(overlaps(&tri, &point));
        assert!(!overlaps(&tri, &[v(1.1, 1.1)]));
        let segment = [v(-1.0, 1.0), v(3.0, 1.0)];
        assert!(overlaps(&tri, &segment));
        // A triangle seen edge-on is a segment.
        let flat = [v(0., 0.), v(1., 1.), v(2., 2.)];
        assert!(overlaps(&flat, &[v(1., 0.), v(1., 3.)]));
        assert!(!in_convex(v(3., 3.), &flat));
        assert!(in_convex(v(2., 2.), &flat));
    }
}
