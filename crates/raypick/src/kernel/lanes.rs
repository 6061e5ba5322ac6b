//! The lane types the packet triangle kernels run on: glam's [`Vec4`] (four
//! triangles, SSE) and, on x86-64, `F32x8` (eight triangles, two packets at
//! once, AVX). Both give every lane the same IEEE operation, so a kernel
//! written once over [`Lanes`] gives the same bits at either width.

use std::ops::{Add, BitAnd, BitOr, Div, Mul, Not, Sub};

use glam::{BVec4A, Vec4};

/// A vector of `f32` lanes with lane-wise arithmetic and comparisons.
/// Comparisons give a [`Lanes::Mask`]; `cmpne` is true for NaN (unordered),
/// the others false (ordered), as SSE's and glam's are.
pub(crate) trait Lanes:
    Copy + Add<Output = Self> + Sub<Output = Self> + Mul<Output = Self> + Div<Output = Self>
{
    /// Lane-wise booleans.
    type Mask: Copy
        + BitAnd<Output = Self::Mask>
        + BitOr<Output = Self::Mask>
        + Not<Output = Self::Mask>;
    /// `x` in every lane.
    fn splat(x: f32) -> Self;
    /// Four lanes repeated to fill the width (a ray's splatted component).
    fn repeat(v: Vec4) -> Self;
    /// `|x|` lane by lane.
    fn abs(self) -> Self;
    /// `self == other` lane by lane.
    fn cmpeq(self, other: Self) -> Self::Mask;
    /// `self != other` lane by lane (true for NaN).
    fn cmpne(self, other: Self) -> Self::Mask;
    /// `self < other` lane by lane.
    fn cmplt(self, other: Self) -> Self::Mask;
    /// `self <= other` lane by lane.
    fn cmple(self, other: Self) -> Self::Mask;
    /// `self > other` lane by lane.
    fn cmpgt(self, other: Self) -> Self::Mask;
    /// `self >= other` lane by lane.
    fn cmpge(self, other: Self) -> Self::Mask;
    /// Bit `i` set when lane `i` of `mask` is true.
    fn bitmask(mask: Self::Mask) -> u32;
    /// Lane `i`.
    fn lane(self, i: usize) -> f32;
    /// Sets lane `i` to `x`.
    fn set_lane(&mut self, i: usize, x: f32);
}

/// The comparisons of [`Lanes`] as glam's own, for [`Vec4`].
macro_rules! glam_comparisons {
    ($($name:ident),*) => {$(
        #[inline(always)]
        fn $name(self, other: Self) -> BVec4A {
            Vec4::$name(self, other)
        }
    )*};
}

impl Lanes for Vec4 {
    type Mask = BVec4A;
    #[inline(always)]
    fn splat(x: f32) -> Self {
        Vec4::splat(x)
    }
    #[inline(always)]
    fn repeat(v: Vec4) -> Self {
        v
    }
    #[inline(always)]
    fn abs(self) -> Self {
        Vec4::abs(self)
    }
    glam_comparisons!(cmpeq, cmpne, cmplt, cmple, cmpgt, cmpge);
    #[inline(always)]
    fn bitmask(mask: BVec4A) -> u32 {
        mask.bitmask()
    }
    #[inline(always)]
    fn lane(self, i: usize) -> f32 {
        self[i]
    }
    #[inline(always)]
    fn set_lane(&mut self, i: usize, x: f32) {
        self[i] = x;
    }
}

#[cfg(target_arch = "x86_64")]
pub(crate) use avx::F32x8;

/// Eight lanes in one AVX register. Used only by code generic over
/// [`Isa`](crate::isa::Isa) in its AVX2 instance (which runs only on a CPU
/// with AVX2), and by tests on such a CPU: that is what makes the
/// intrinsics below safe. Every function is `#[inline(always)]`, so that in
/// the AVX2 instance the intrinsics inline into AVX2 code.
#[cfg(target_arch = "x86_64")]
mod avx {
    use std::arch::x86_64::*;
    use std::ops::{Add, BitAnd, BitOr, Div, Mul, Not, Sub};

    use glam::Vec4;

    use super::Lanes;

    /// Eight `f32` lanes; lanes 0–3 and 4–7 are the two halves
    /// ([`F32x8::from_halves`]).
    #[derive(Clone, Copy, Debug)]
    pub(crate) struct F32x8(__m256);

    /// Eight lane-wise booleans (all bits set or clear per lane).
    #[derive(Clone, Copy, Debug)]
    pub(crate) struct Mask8(__m256);

    impl F32x8 {
        /// `lo` in lanes 0–3, `hi` in lanes 4–7.
        #[inline(always)]
        pub(crate) fn from_halves(lo: Vec4, hi: Vec4) -> Self {
            // SAFETY (here and below): only reached on a CPU with AVX (see
            // the module docs).
            Self(unsafe { _mm256_set_m128(hi.into(), lo.into()) })
        }

        #[inline(always)]
        fn to_array(self) -> [f32; 8] {
            let mut out = [0.0; 8];
            // SAFETY: AVX as above; `out` holds eight f32 (unaligned store).
            unsafe { _mm256_storeu_ps(out.as_mut_ptr(), self.0) };
            out
        }

        #[inline(always)]
        fn cmp<const PREDICATE: i32>(self, other: Self) -> Mask8 {
            // SAFETY: AVX as above.
            Mask8(unsafe { _mm256_cmp_ps::<PREDICATE>(self.0, other.0) })
        }
    }

    macro_rules! binary {
        ($ty:ident, $trait:ident, $method:ident, $intrinsic:ident) => {
            impl $trait for $ty {
                type Output = $ty;
                #[inline(always)]
                fn $method(self, other: $ty) -> $ty {
                    // SAFETY: AVX as above.
                    $ty(unsafe { $intrinsic(self.0, other.0) })
                }
            }
        };
    }
    binary!(F32x8, Add, add, _mm256_add_ps);
    binary!(F32x8, Sub, sub, _mm256_sub_ps);
    binary!(F32x8, Mul, mul, _mm256_mul_ps);
    binary!(F32x8, Div, div, _mm256_div_ps);
    binary!(Mask8, BitAnd, bitand, _mm256_and_ps);
    binary!(Mask8, BitOr, bitor, _mm256_or_ps);

    impl Not for Mask8 {
        type Output = Mask8;
        #[inline(always)]
        fn not(self) -> Mask8 {
            // SAFETY: AVX as above.
            Mask8(unsafe { _mm256_xor_ps(self.0, _mm256_castsi256_ps(_mm256_set1_epi32(-1))) })
        }
    }

    /// The comparisons of [`Lanes`], each with its `vcmpps` predicate: those
    /// of SSE's `cmpeqps`, `cmpneqps`, `cmpltps`, `cmpleps` (and of glam's
    /// comparisons built on them), ordered except not-equal.
    macro_rules! avx_comparisons {
        ($($name:ident => $predicate:ident),*) => {$(
            #[inline(always)]
            fn $name(self, other: Self) -> Mask8 {
                self.cmp::<$predicate>(other)
            }
        )*};
    }

    impl Lanes for F32x8 {
        type Mask = Mask8;
        #[inline(always)]
        fn splat(x: f32) -> Self {
            // SAFETY: AVX as above.
            Self(unsafe { _mm256_set1_ps(x) })
        }
        #[inline(always)]
        fn repeat(v: Vec4) -> Self {
            Self::from_halves(v, v)
        }
        #[inline(always)]
        fn abs(self) -> Self {
            // SAFETY: AVX as above.
            Self(unsafe { _mm256_andnot_ps(_mm256_set1_ps(-0.0), self.0) })
        }
        avx_comparisons!(
            cmpeq => _CMP_EQ_OQ,
            cmpne => _CMP_NEQ_UQ,
            cmplt => _CMP_LT_OS,
            cmple => _CMP_LE_OS,
            cmpgt => _CMP_GT_OS,
            cmpge => _CMP_GE_OS
        );
        #[inline(always)]
        fn bitmask(mask: Mask8) -> u32 {
            // SAFETY: AVX as above.
            unsafe { _mm256_movemask_ps(mask.0) as u32 }
        }
        #[inline(always)]
        fn lane(self, i: usize) -> f32 {
            self.to_array()[i]
        }
        #[inline(always)]
        fn set_lane(&mut self, i: usize, x: f32) {
            let mut lanes = self.to_array();
            lanes[i] = x;
            // SAFETY: AVX as above; `lanes` holds eight f32.
            self.0 = unsafe { _mm256_loadu_ps(lanes.as_ptr()) };
        }
    }
}

#[cfg(all(test, target_arch = "x86_64"))]
mod tests {
    use super::avx::Mask8;
    use super::*;

    /// Every operation of [`F32x8`] gives, half by half, the bits of glam's
    /// [`Vec4`] (the kernels' 4-lane type, and SSE): operands with NaN, ±0,
    /// ±inf, subnormals and ordinary values, every pair of them. Guards the
    /// comparison predicates (NaN is where ordered and unordered differ),
    /// the half order and the lane access.
    #[test]
    fn eight_lanes_equal_two_vec4s_lane_by_lane_including_nan() {
        // Only a CPU with AVX2 runs eight lanes.
        if !crate::isa::cpu_has_avx2() {
            return;
        }
        let values = [
            0.0,
            -0.0,
            1.0,
            -2.5,
            f32::NAN,
            f32::INFINITY,
            f32::NEG_INFINITY,
            1e-40,
            3.0e38,
        ];
        let vec4 =
            |i: usize| Vec4::from_array([0, 1, 2, 3].map(|k| values[(i + k) % values.len()]));
        let bits = |v: Vec4| v.to_array().map(f32::to_bits);
        for i in 0..values.len() {
            for j in 0..values.len() {
                let (a_lo, a_hi, b_lo, b_hi) = (vec4(i), vec4(i + 4), vec4(j), vec4(j + 2));
                let (a, b) = (
                    F32x8::from_halves(a_lo, a_hi),
                    F32x8::from_halves(b_lo, b_hi),
                );
                let split = |x: F32x8| {
                    let l = [0, 1, 2, 3, 4, 5, 6, 7].map(|k| x.lane(k));
                    (Vec4::from_slice(&l[..4]), Vec4::from_slice(&l[4..]))
                };
                let ops: [(&str, F32x8, Vec4, Vec4); 5] = [
                    ("add", a + b, a_lo + b_lo, a_hi + b_hi),
                    ("sub", a - b, a_lo - b_lo, a_hi - b_hi),
                    ("mul", a * b, a_lo * b_lo, a_hi * b_hi),
                    ("div", a / b, a_lo / b_lo, a_hi / b_hi),
                    ("abs", a.abs(), a_lo.abs(), a_hi.abs()),
                ];
                for (name, wide, lo, hi) in ops {
                    let (w_lo, w_hi) = split(wide);
                    assert_eq!(
                        (bits(w_lo), bits(w_hi)),
                        (bits(lo), bits(hi)),
                        "{name} {i} {j}"
                    );
                }
                let masks: [(&str, Mask8, BVec4A, BVec4A); 6] = [
                    ("eq", a.cmpeq(b), a_lo.cmpeq(b_lo), a_hi.cmpeq(b_hi)),
                    ("ne", a.cmpne(b), a_lo.cmpne(b_lo), a_hi.cmpne(b_hi)),
                    ("lt", a.cmplt(b), a_lo.cmplt(b_lo), a_hi.cmplt(b_hi)),
                    ("le", a.cmple(b), a_lo.cmple(b_lo), a_hi.cmple(b_hi)),
                    ("gt", a.cmpgt(b), a_lo.cmpgt(b_lo), a_hi.cmpgt(b_hi)),
                    ("ge", a.cmpge(b), a_lo.cmpge(b_lo), a_hi.cmpge(b_hi)),
                ];
                for (name, wide, lo, hi) in masks {
                    let expected = lo.bitmask() | hi.bitmask() << 4;
                    assert_eq!(F32x8::bitmask(wide), expected, "{name} {i} {j}");
                    let (lt, gt) = (F32x8::bitmask(a.cmplt(b)), F32x8::bitmask(a.cmpgt(b)));
                    assert_eq!(F32x8::bitmask(!wide), !expected & 0xff, "not {name}");
                    assert_eq!(
                        F32x8::bitmask(wide & a.cmplt(b)),
                        expected & lt,
                        "and {name}"
                    );
                    assert_eq!(
                        F32x8::bitmask(wide | a.cmpgt(b)),
                        expected | gt,
                        "or {name}"
                    );
                }
                let mut set = a;
                set.set_lane(5, 7.0);
                assert_eq!(split(set).1[1], 7.0);
                assert_eq!(bits(split(set).0), bits(a_lo));
            }
        }
    }
}
