//! The one seeded generator the library uses (jittered test surfaces,
//! accuracy and cross-check rays, benchmark workloads): splitmix64 (Steele,
//! Lea, Flood 2014), tiny, deterministic, good enough for sample points.
//! Not for anything that needs statistical quality beyond that.

use glam::DVec3;

/// splitmix64 state.
#[derive(Debug, Clone)]
pub(crate) struct SplitMix64(u64);

impl SplitMix64 {
    pub(crate) fn new(seed: u64) -> Self {
        Self(seed)
    }

    pub(crate) fn next_u64(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^ (z >> 31)
    }

    /// Uniform in `[0, 1)` with 24 random bits.
    pub(crate) fn next_f32(&mut self) -> f32 {
        (self.next_u64() >> 40) as f32 / (1u64 << 24) as f32
    }

    /// Uniform in `[0, 1)` with 53 random bits.
    pub(crate) fn f64(&mut self) -> f64 {
        (self.next_u64() >> 11) as f64 / (1u64 << 53) as f64
    }

    /// Uniform in `0..n` (0 for `n = 0`).
    pub(crate) fn below(&mut self, n: usize) -> usize {
        (self.next_u64() % n.max(1) as u64) as usize
    }

    /// Uniform in the cube `c ± h`.
    pub(crate) fn in_box(&mut self, c: DVec3, h: DVec3) -> DVec3 {
        c + h * DVec3::new(
            2.0 * self.f64() - 1.0,
            2.0 * self.f64() - 1.0,
            2.0 * self.f64() - 1.0,
        )
    }

    /// Uniform on the unit sphere (rejection from the cube; vectors shorter
    /// than 1e-3 are rejected too, so the normalisation is well conditioned).
    pub(crate) fn unit(&mut self) -> DVec3 {
        loop {
            let v = self.in_box(DVec3::ZERO, DVec3::ONE);
            let l2 = v.length_squared();
            if l2 > 1e-6 && l2 <= 1.0 {
                return v / l2.sqrt();
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn deterministic_and_in_range() {
        let (mut a, mut b) = (SplitMix64::new(1), SplitMix64::new(1));
        for _ in 0..1000 {
            let x = a.next_f32();
            assert_eq!(x, b.next_f32());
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
