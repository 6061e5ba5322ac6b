//! Axis-aligned boxes and bounding spheres, both built to contain their
//! points *after* rounding to f32.

use glam::{Affine3A, DVec3, Vec3, Vec3A};

/// The largest coordinate magnitude, `2^40 ≈ 1.1·10^12`, a mesh position
/// (model space) or an instance's world bounds may have. Differences of
/// two coordinates are then at most `2^41`, and the triple products the
/// triangle kernels form from three of them at most `2^123`, below
/// `f32::MAX ≈ 2^128`; squared box and sphere extents stay below `2^84`.
/// Past it the derived bounds, spheres and edge products overflow to
/// infinity or NaN, and every ray would miss.
pub const COORDINATE_LIMIT: f32 = 1_099_511_627_776.0;

/// `true` when every coordinate of `p` is finite and within
/// [`COORDINATE_LIMIT`].
pub(crate) fn within_limit(p: Vec3) -> bool {
    p.abs().cmple(Vec3::splat(COORDINATE_LIMIT)).all()
}

/// An axis-aligned box `[min, max]` (inclusive), in whatever space its
/// points were given.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Aabb {
    /// Smallest corner.
    pub min: Vec3,
    /// Largest corner.
    pub max: Vec3,
}

impl Aabb {
    /// The empty box (`min = +∞`, `max = −∞`); the identity of [`Aabb::union`].
    pub const EMPTY: Self = Self {
        min: Vec3::INFINITY,
        max: Vec3::NEG_INFINITY,
    };

    /// The tight box around `points` ([`Aabb::EMPTY`] for none).
    pub fn from_points(points: impl IntoIterator<Item = Vec3>) -> Self {
        points.into_iter().fold(Self::EMPTY, |b, p| Self {
            min: b.min.min(p),
            max: b.max.max(p),
        })
    }

    /// The smallest box holding both.
    pub fn union(self, other: Self) -> Self {
        Self {
            min: self.min.min(other.min),
            max: self.max.max(other.max),
        }
    }

    /// Centre of the box.
    pub fn center(self) -> Vec3 {
        (self.min + self.max) * 0.5
    }

    /// `true` when `min ≤ max` on every axis.
    pub fn is_valid(self) -> bool {
        self.min.cmple(self.max).all()
    }

    /// A box that contains the image of this one under `world_from_local`,
    /// padded outward by a few ulps of its magnitude so that every
    /// transformed point, rounded to f32, lies inside.
    pub fn transformed(self, world_from_local: &Affine3A) -> Self {
        // Arvo's method: centre moves as a point, half-extent by |linear|.
        let center = world_from_local.transform_point3(self.center());
        let half = (self.max - self.min) * 0.5;
        let m = world_from_local.matrix3;
        let abs_half = m.x_axis.abs() * half.x + m.y_axis.abs() * half.y + m.z_axis.abs() * half.z;
        let abs_half = Vec3::from(abs_half);
        Self {
            min: center - abs_half,
            max: center + abs_half,
        }
        .padded()
    }

    /// This box grown by `8 ε` of its largest coordinate magnitude on each
    /// side. ε policy: the centre and half-extent above are each rounded a
    /// few times (≤ 4 ulps of the largest magnitude); 8 ε covers them.
    pub fn padded(self) -> Self {
        let scale = self.min.abs().max(self.max.abs()).max_element();
        let pad = Vec3::splat(scale * 8.0 * f32::EPSILON);
        Self {
            min: self.min - pad,
            max: self.max + pad,
        }
    }
}

/// A bounding sphere, padded so that every point it was built from passes
/// the f32 containment test `|p − c|² ≤ r²`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct BoundingSphere {
    /// Centre.
    pub center: Vec3,
    /// Radius (≥ 0).
    pub radius: f32,
}

impl BoundingSphere {
    /// The sphere centred on the box centre of `points` with the largest
    /// distance as radius (within 1.09 of the minimal, Welzl, sphere on real
    /// meshes, where Ritter's reached 1.36 and centroid-based 1.88), computed in f64 and padded by `r·4ε + 4ε·max|c|` so the
    /// rounding of centre and radius to f32 cannot exclude a point.
    pub fn from_points(points: &[Vec3]) -> Self {
        let center = Aabb::from_points(points.iter().copied()).center();
        let c64 = center.as_dvec3();
        let r64 = points
            .iter()
            .map(|p| p.as_dvec3().distance(c64))
            .fold(0.0_f64, f64::max);
        let eps = f32::EPSILON as f64;
        let radius = r64 * (1.0 + 4.0 * eps) + 4.0 * eps * c64.abs().max_element();
        Self {
            center,
            radius: radius as f32,
        }
    }

    /// The image of this sphere under `world_from_local`: the centre moves
    /// as a point, the radius scales by an upper bound of the linear part's
    /// largest singular value (√ of the Gershgorin bound on `AᵀA`, exact for
    /// `R·S`), padded by a few ulps.
    pub fn transformed(self, world_from_local: &Affine3A) -> Self {
        let m = world_from_local.matrix3.as_dmat3();
        let ata = m.transpose() * m;
        let rows = [ata.row(0), ata.row(1), ata.row(2)];
        let bound = rows
            .iter()
            .map(|r| r.abs().element_sum())
            .fold(0.0, f64::max);
        let center = world_from_local.transform_point3(self.center);
        let eps = f32::EPSILON as f64;
        let radius = self.radius as f64 * bound.sqrt() * (1.0 + 8.0 * eps)
            + 8.0 * eps * center.as_dvec3().abs().max_element();
        Self {
            center,
            radius: radius as f32,
        }
    }

    /// Whether the ray `origin + t·direction` can meet the ball for some
    /// `t ∈ [t_min, t_max]`. Conservative: it never rejects a ray that meets
    /// the sphere (a false reject is a missed pick); it may accept a few that
    /// graze it.
    ///
    /// Uses the stable form of Haines, Günther and Akenine-Möller, "Precision
    /// Improvements for Ray/Sphere Intersection" (Ray Tracing Gems ch. 7):
    /// the discriminant is `r² − |f − (f·d/d·d) d|²`, the squared distance
    /// from the centre to the line, which does not cancel catastrophically
    /// when the sphere is far away.
    #[inline(always)]
    pub fn intersects_ray(&self, origin: Vec3A, direction: Vec3A, t_min: f32, t_max: f32) -> bool {
        // Most candidates are hit squarely or missed by far: the same test
        // in f32 decides those without the f64 one.
        self.clear_verdict_f32(origin, direction, t_min, t_max)
            .unwrap_or_else(|| self.intersects_ray_f64(origin, direction, t_min, t_max))
    }

    /// The verdict that may reject, in f64, exact enough far from the
    /// origin. Out of line: the f32 verdict decides most candidates, and
    /// inlined, this one's set-up would be hoisted ahead of it onto every
    /// ray.
    #[cold]
    #[inline(never)]
    fn intersects_ray_f64(&self, origin: Vec3A, direction: Vec3A, t_min: f32, t_max: f32) -> bool {
        let o = DVec3::from(Vec3::from(origin));
        let d = DVec3::from(Vec3::from(direction));
        let f = o - self.center.as_dvec3();
        let a = d.length_squared();
        if a.is_nan() || a <= 0.0 {
            return false;
        }
        let r = self.radius as f64;
        let b = -f.dot(d); // half of the usual b, negated
        let closest = f + (b / a) * d; // f − (f·d / d·d) d
        let disc = r * r - closest.length_squared();
        // Reject only on a clearly negative discriminant: 1e-12 relative.
        if disc < -1e-12 * r * r {
            return false;
        }
        let disc = disc.max(0.0);
        let q = b + b.signum() * (a * disc).sqrt();
        let c = f.length_squared() - r * r;
        let (t0, t1) = if q == 0.0 {
            // b == 0 and disc == 0: tangent at t = 0 or origin at centre.
            let h = (disc / a).sqrt();
            (-h, h)
        } else {
            let (x, y) = (c / q, q / a);
            (x.min(y), x.max(y))
        };
        // Slack of 1e-9 relative in t: conservative against the rounding above.
        let slack = 1e-9 * (t0.abs().max(t1.abs()) + 1.0);
        t1 + slack >= t_min as f64 && t0 - slack <= t_max as f64
    }

    /// The stable form in f32, where its verdict is clear: `Some(true)`
    /// when the ray passes within `0.87·r` of the centre
    /// (`r² − |closest|² > r²/4`) along a chord that overlaps
    /// `[t_min, t_max]`; `Some(false)`
    /// when the line passes farther than `r` from the centre by more than
    /// f32's rounding can explain; `None` otherwise, and for a NaN anywhere
    /// (a zero or non-finite direction), where the f64 test decides.
    ///
    /// Rounding: `f = o − c` is rounded once per component (error ≤ ε·|f|),
    /// `|tc·d| ≤ |f|`, and the products and sums add a few ε·|f| more, so
    /// the computed `|closest|` is within about 12 ε·|f| of the true one.
    /// The reject asks for `|closest|² > r²·(1 + 4k) + 4k·|f|²` with
    /// `k = 2⁻¹⁶` (over 100× that bound), which implies a true distance
    /// above `r` and so never rejects a ray the f64 test would keep.
    #[inline(always)]
    fn clear_verdict_f32(&self, o: Vec3A, d: Vec3A, t_min: f32, t_max: f32) -> Option<bool> {
        const K: f32 = 1.0 / 65536.0;
        let f = o - Vec3A::from(self.center);
        let a = d.length_squared();
        let tc = -f.dot(d) / a;
        let r2 = self.radius * self.radius;
        let closest2 = (f + tc * d).length_squared();
        // The reject first: most candidates a ray meets are clear misses,
        // and it needs neither the chord's division nor its square root.
        let far = r2 * (1.0 + 4.0 * K) + 4.0 * K * f.length_squared();
        // `far` is finite for every finite input the scene accepts; an
        // infinite or NaN one fails the comparison and defers to f64.
        if closest2 > far && far.is_finite() {
            return Some(false);
        }
        let disc = r2 - closest2;
        let h = (disc / a).sqrt();
        (disc > 0.25 * r2 && tc + h >= t_min && tc - h <= t_max).then_some(true)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use glam::{Quat, Vec3A};
    use raypick_eval::rng::Rng;

    #[test]
    fn sphere_contains_every_point_in_f32_far_from_origin() {
        let mut s = Rng::new(7);
        for &offset in &[0.0, 1e3, 1e5, 1e7] {
            let points: Vec<Vec3> = (0..2000)
                .map(|_| Vec3::new(s.f32(), s.f32(), s.f32()) * 2.0 - 1.0 + Vec3::splat(offset))
                .collect();
            let sphere = BoundingSphere::from_points(&points);
            for p in &points {
                assert!((*p - sphere.center).length_squared() <= sphere.radius * sphere.radius);
            }
        }
    }

    #[test]
    fn cube_corners_sphere_is_tight() {
        let corners: Vec<Vec3> = (0..8)
            .map(|i| Vec3::new((i & 1) as f32, ((i >> 1) & 1) as f32, ((i >> 2) & 1) as f32))
            .collect();
        let s = BoundingSphere::from_points(&corners);
        let minimal = 3f32.sqrt() / 2.0;
        assert!(s.radius >= minimal && s.radius < minimal * 1.0001);
    }

    /// A wrong accept of the f32 pre-test costs a traversal, not a pick
    /// (its rejects are checked in the next test); what can go wrong is
    /// that it accepts rays that miss or almost never accepts (dead
    /// weight). Near the origin, where f32 is
    /// well conditioned, every accept must be an f64 accept, and it must take
    /// most of the rays that pass through the inner part of the sphere.
    #[test]
    fn f32_pre_test_accepts_only_true_hits_and_most_square_ones() {
        let mut state = Rng::new(17);
        let (mut fast, mut square) = (0, 0);
        for _ in 0..50_000 {
            let mut r = || state.f32() * 2.0 - 1.0;
            let sphere = BoundingSphere {
                center: Vec3::new(r(), r(), r()) * 10.0,
                radius: 0.1 + 5.0 * r().abs(),
            };
            let o = Vec3A::new(r(), r(), r()) * 20.0;
            let aim = Vec3A::from(sphere.center) + Vec3A::new(r(), r(), r()) * sphere.radius;
            let d = (aim - o) * (0.5 + r().abs());
            let (t_min, t_max) = [(0.0, f32::INFINITY), (0.0, 0.7), (0.9, 1.3)]
                [((state.f32() * 3.0) as usize).min(2)];
            let accepted = sphere.clear_verdict_f32(o, d, t_min, t_max) == Some(true);
            let truth = sphere.intersects_ray_f64(o, d, t_min, t_max);
            assert!(!accepted || truth, "{sphere:?} {o} {d} [{t_min}, {t_max}]");
            fast += accepted as usize;
            // Through the inner half of the radius, in range: should be fast.
            let f = (o - Vec3A::from(sphere.center)).as_dvec3();
            let dd = d.as_dvec3();
            let tc = -f.dot(dd) / dd.length_squared();
            let miss = (f + tc * dd).length();
            let h = ((sphere.radius as f64).powi(2) - miss * miss)
                .max(0.0)
                .sqrt()
                / dd.length();
            if miss < 0.6 * sphere.radius as f64 && tc + h > t_min as f64 && tc - h < t_max as f64 {
                square += 1;
            }
        }
        assert!(
            square > 5_000 && fast * 10 >= square * 9,
            "{fast} fast of {square}"
        );
    }

    #[test]
    fn the_f32_verdict_never_contradicts_the_f64_test() {
        // Oracle: the f64 stable form. Rays aimed at, around and far from
        // spheres near and far from the origin, radii from 1e-3 to 1e3,
        // grazing rays within rounding of the rim included.
        let mut s = Rng::new(41);
        let (mut decided, mut rejected) = (0, 0);
        for i in 0..200_000 {
            let offset = [0.0, 1e3, 1e5, 1e7][i % 4];
            let radius = 10f32.powf(s.f32() * 6.0 - 3.0);
            let center = Vec3::new(s.f32(), s.f32(), s.f32()) * 10.0 + Vec3::splat(offset);
            let sphere = BoundingSphere { center, radius };
            let origin =
                center + Vec3::new(s.f32() - 0.5, s.f32() - 0.5, s.f32() - 0.5) * radius * 40.0;
            // Aim at a point at a random distance from the centre, up to
            // twice the radius, some exactly at the rim.
            let mut off =
                Vec3::new(s.f32() - 0.5, s.f32() - 0.5, s.f32() - 0.5).normalize_or_zero();
            off *= radius * if i % 7 == 0 { 1.0 } else { 2.0 * s.f32() };
            let direction = (center + off - origin) * (0.1 + 5.0 * s.f32());
            let (o, d) = (Vec3A::from(origin), Vec3A::from(direction));
            let (t_min, t_max) = if i % 3 == 0 {
                (0.0, f32::INFINITY)
            } else {
                (s.f32(), 1.0 + s.f32())
            };
            let exact = sphere.intersects_ray_f64(o, d, t_min, t_max);
            if let Some(verdict) = sphere.clear_verdict_f32(o, d, t_min, t_max) {
                decided += 1;
                rejected += !verdict as usize;
                assert!(
                    verdict || !exact,
                    "f32 rejected what f64 keeps: {sphere:?} {o:?} {d:?} [{t_min}, {t_max}]"
                );
            }
        }
        // The reject must do its job: most rays aimed beyond the rim.
        assert!(
            rejected > 50_000 && decided > 100_000,
            "{rejected} rejected, {decided} decided"
        );
    }

    #[test]
    fn stable_ray_sphere_never_misses_far_spheres() {
        // Oracle: a ray aimed at a point inside the ball must hit it (RTG ch. 7
        // measured 22 % misses for the classic form at L/r = 1e4).
        let mut s = Rng::new(11);
        for &dist in &[1e1f32, 1e3, 1e4, 1e5] {
            let sphere = BoundingSphere {
                center: Vec3::new(dist, 0.0, 0.0),
                radius: 1.0,
            };
            for _ in 0..2000 {
                let target =
                    sphere.center + (Vec3::new(s.f32(), s.f32(), s.f32()) * 2.0 - 1.0) * 0.57;
                let d = Vec3A::from(target);
                assert!(
                    sphere.intersects_ray(Vec3A::ZERO, d, 0.0, f32::INFINITY),
                    "{dist}"
                );
            }
            // And a clear miss is rejected.
            assert!(!sphere.intersects_ray(Vec3A::ZERO, Vec3A::Y, 0.0, f32::INFINITY));
            // Behind the origin, or beyond t_max: rejected.
            assert!(!sphere.intersects_ray(Vec3A::ZERO, -Vec3A::X, 0.0, f32::INFINITY));
            assert!(!sphere.intersects_ray(Vec3A::ZERO, Vec3A::X, 0.0, 0.5 * (dist - 1.0)));
        }
    }

    #[test]
    fn transformed_sphere_and_box_contain_transformed_points() {
        let mut s = Rng::new(3);
        for _ in 0..200 {
            let scale = Vec3::new(s.f32() * 10.0 + 0.01, s.f32() * 3.0 + 0.1, -(s.f32() + 0.2));
            let rot = Quat::from_euler(glam::EulerRot::XYZ, s.f32() * 6.0, s.f32(), s.f32() * 3.0);
            let shear = Affine3A::from_cols_array(&[
                1.0, 0.3, 0.0, 0.0, 1.0, 0.0, 0.5, 0.0, 1.0, 0.0, 0.0, 0.0,
            ]);
            let m =
                Affine3A::from_scale_rotation_translation(scale, rot, Vec3::splat(s.f32() * 1e4))
                    * shear;
            let points: Vec<Vec3> = (0..100)
                .map(|_| Vec3::new(s.f32(), s.f32(), s.f32()) * 4.0 - 2.0)
                .collect();
            let sphere = BoundingSphere::from_points(&points).transformed(&m);
            let aabb = Aabb::from_points(points.iter().copied()).transformed(&m);
            for p in &points {
                let w = m.transform_point3(*p);
                assert!((w - sphere.center).length() <= sphere.radius);
                assert!(w.cmpge(aabb.min).all() && w.cmple(aabb.max).all());
            }
        }
    }
}
