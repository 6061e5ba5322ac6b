//! The world-space ray every query takes.

use glam::{Vec3, Vec3A};

/// A world-space ray `origin + t·direction`. The direction need not be
/// unit: `t` is in units of it, in world and in model space alike.
#[derive(Clone, Copy, Debug, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct Ray {
    /// Origin.
    pub origin: Vec3,
    /// Direction (non-zero, finite; not re-normalised anywhere).
    pub direction: Vec3,
}

impl Ray {
    /// A ray from `origin` along `direction`.
    pub fn new(origin: Vec3, direction: Vec3) -> Self {
        Self { origin, direction }
    }

    /// The point at parameter `t`.
    pub fn at(&self, t: f32) -> Vec3 {
        self.origin + self.direction * t
    }

    /// `true` for a finite origin and a finite, non-zero direction. Queries
    /// return no hit for any other ray.
    #[inline(always)]
    pub fn is_valid(&self) -> bool {
        // `0·x` is ±0 for every finite `x` and NaN for ±∞ and NaN, so one
        // comparison of the sum with zero tests all six components.
        let (o, d) = (Vec3A::from(self.origin), Vec3A::from(self.direction));
        (o * 0.0 + d * 0.0).cmpeq(Vec3A::ZERO).all() && d.cmpne(Vec3A::ZERO).any()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// `is_valid`'s one-comparison form against the component-wise
    /// definition: each of the six components in turn set to ±∞, NaN, the
    /// largest finite value, −0 or a subnormal, and the zero direction.
    #[test]
    fn validity_matches_the_componentwise_definition() {
        let specials = [
            f32::INFINITY,
            f32::NEG_INFINITY,
            f32::NAN,
            f32::MAX,
            -f32::MAX,
            -0.0,
            f32::MIN_POSITIVE / 2.0,
        ];
        let base = Ray::new(Vec3::new(1.0, -2.0, 3.0), Vec3::new(0.5, 0.25, -1.0));
        let mut checked = 0;
        for component in 0..6 {
            for &x in &specials {
                let mut ray = base;
                if component < 3 {
                    ray.origin[component] = x;
                } else {
                    ray.direction[component - 3] = x;
                }
                let expected = ray.origin.is_finite()
                    && ray.direction.is_finite()
                    && ray.direction != Vec3::ZERO;
                assert_eq!(ray.is_valid(), expected, "{ray:?}");
                checked += 1;
            }
        }
        assert_eq!(checked, 42);
        for direction in [Vec3::ZERO, Vec3::splat(-0.0)] {
            assert!(!Ray::new(Vec3::ONE, direction).is_valid());
        }
        assert!(Ray::new(Vec3::ZERO, Vec3::new(0.0, 0.0, f32::MIN_POSITIVE / 2.0)).is_valid());
    }
}
