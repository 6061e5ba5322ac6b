//! The one seeded generator of the evaluation code, the tests and the
//! benchmark workloads: splitmix64 (Steele, Lea, Flood, "Fast splittable
//! pseudorandom number generators", OOPSLA 2014), tiny and deterministic,
//! good enough for sample points, rays and transforms. Not for anything
//! that needs statistical quality beyond that.

use glam::{Affine3A, DVec3, Quat, Vec3};

/// splitmix64 state. `Rng(seed)` and `Rng::new(seed)` are the same.
#[derive(Debug, Clone)]
pub struct Rng(pub u64);

impl Rng {
    /// A generator from `seed`.
    pub fn new(seed: u64) -> Self {
        Self(seed)
    }

    /// The next 64 random bits.
    pub fn next_u64(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^ (z >> 31)
    }

    /// Uniform in `[0, 1)` with 24 random bits.
    pub fn f32(&mut self) -> f32 {
        (self.next_u64() >> 40) as f32 / (1u64 << 24) as f32
    }

    /// Uniform in `[0, 1)` with 53 random bits.
    pub fn f64(&mut self) -> f64 {
        (self.next_u64() >> 11) as f64 / (1u64 << 53) as f64
    }

    /// Uniform in `[lo, hi)`.
    pub fn range(&mut self, lo: f32, hi: f32) -> f32 {
        lo + (hi - lo) * self.f32()
    }

    /// Uniform in `0..n` (0 for `n = 0`).
    pub fn below(&mut self, n: usize) -> usize {
        (self.next_u64() % n.max(1) as u64) as usize
    }

    /// Uniform in the cube `[lo, hi)³`.
    pub fn vec3(&mut self, lo: f32, hi: f32) -> Vec3 {
        Vec3::new(self.range(lo, hi), self.range(lo, hi), self.range(lo, hi))
    }

    /// Uniform on the unit sphere, in f32 (rejection from the cube; vectors
    /// shorter than `√1e-3` are rejected too).
    pub fn unit_vec3(&mut self) -> Vec3 {
        loop {
            let v = self.vec3(-1.0, 1.0);
            if v.length_squared() > 1e-3 && v.length_squared() <= 1.0 {
                return v.normalize();
            }
        }
    }

    /// Uniform in the box `c ± h`, in f64.
    pub fn in_box(&mut self, c: DVec3, h: DVec3) -> DVec3 {
        c + h * DVec3::new(
            2.0 * self.f64() - 1.0,
            2.0 * self.f64() - 1.0,
            2.0 * self.f64() - 1.0,
        )
    }

    /// Uniform on the unit sphere, in f64 (rejection from the cube; vectors
    /// shorter than 1e-3 are rejected too, so the normalisation is well
    /// conditioned).
    pub fn unit(&mut self) -> DVec3 {
        loop {
            let v = self.in_box(DVec3::ZERO, DVec3::ONE);
            let l2 = v.length_squared();
            if l2 > 1e-6 && l2 <= 1.0 {
                return v / l2.sqrt();
            }
        }
    }

    /// A rotation about a random axis by a random angle.
    pub fn quat(&mut self) -> Quat {
        Quat::from_axis_angle(self.unit_vec3(), self.range(0.0, std::f32::consts::TAU))
    }

    /// A general affine transform: rotation, non-uniform scale in `[0.2, 3)`
    /// (mirrored in x three times in ten), shear up to 0.5 (half the time),
    /// translation within `spread`.
    pub fn transform(&mut self, spread: f32) -> Affine3A {
        let mut scale = self.vec3(0.2, 3.0);
        if self.f32() < 0.3 {
            scale.x = -scale.x;
        }
        let shear = if self.f32() < 0.5 {
            Affine3A::from_cols_array(&[
                1.0,
                self.range(-0.5, 0.5),
                0.0,
                0.0,
                1.0,
                self.range(-0.5, 0.5),
                self.range(-0.5, 0.5),
                0.0,
                1.0,
                0.0,
                0.0,
                0.0,
            ])
        } else {
            Affine3A::IDENTITY
        };
        Affine3A::from_scale_rotation_translation(scale, self.quat(), self.vec3(-spread, spread))
            * shear
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn deterministic_and_in_range() {
        let (mut a, mut b) = (Rng::new(1), Rng::new(1));
        for _ in 0..1000 {
            let x = a.f32();
            assert_eq!(x, b.f32());
            assert!((0.0..1.0).contains(&x));
            let y = a.f64();
            assert_eq!(y, b.f64());
            assert!((0.0..1.0).contains(&y));
            assert!(a.below(7) < 7 && b.below(7) < 7);
            let u = a.unit();
            assert_eq!(u, b.unit());
            assert!((u.length() - 1.0).abs() < 1e-12);
        }
    }
}
