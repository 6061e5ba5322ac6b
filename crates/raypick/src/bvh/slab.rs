//! Slab tests: one box against a prepared ray, and all of a wide node's
//! children at once (four lanes in `Vec4`s, eight in AVX).

use glam::{BVec3A, Vec3A, Vec4};
#[cfg(test)]
use obvhs::aabb::Aabb as ObvhsAabb;

use super::wide::Node;

/// A ray prepared for slab tests: reciprocal direction (IEEE: `1/±0 = ±∞`),
/// the same scaled by [`EXIT_SLACK`] for exit distances, and, per axis,
/// whether the direction is negative (sign bit, so `−0` counts as
/// negative, consistently with its `−∞` reciprocal).
#[derive(Clone, Copy, Debug)]
pub(crate) struct BoxRay {
    origin: Vec3A,
    inv_dir: Vec3A,
    inv_dir_exit: Vec3A,
    negative: BVec3A,
}

/// pbrt's `1 + 2·γ(3)`, `γ(n) = nε/(1 − nε)`, `ε = 2⁻²⁴`: exit distances of a
/// slab test are scaled by it so that rounding can never cull a box the ray
/// truly meets. pbrt scales the rounded `(bound − o)·(1/d)`; we scale the
/// reciprocal once per ray, `(bound − o)·fl(fl(1/d)·S)`. Both round four
/// times, so both carry at most `(1 − ε)⁴` against `S ≈ 1 + 6ε`: the exit is
/// never below the true one (`(1 + 6ε)(1 − 4ε) > 1`). Infinite and NaN
/// components stay as they were (`±∞·S = ±∞`).
const EXIT_SLACK: f32 = 1.0 + 2.0 * (3.0 * f32::EPSILON * 0.5) / (1.0 - 3.0 * f32::EPSILON * 0.5);

impl BoxRay {
    pub(crate) fn new(origin: Vec3A, direction: Vec3A) -> Self {
        let bits = |x: f32| x.is_sign_negative();
        let inv_dir = Vec3A::ONE / direction;
        Self {
            origin,
            inv_dir,
            inv_dir_exit: inv_dir * EXIT_SLACK,
            negative: BVec3A::new(bits(direction.x), bits(direction.y), bits(direction.z)),
        }
    }

    /// The entry distance when the ray meets `b` within `[t_min, t_max]`:
    /// the scalar slab test, the oracle of the 4-wide one
    /// ([`BoxRays::entries`]) in the tests.
    ///
    /// NaN (from `0·∞` when the origin lies on a slab plane of a zero
    /// direction component) is ignored lane by lane: `x.max(t_min)` and
    /// `x.min(t_max)` return the splat operand for a NaN `x` (SSE `maxps`
    /// semantics, and `f32::max` on other targets), so such a slab does not
    /// constrain the interval, which is right: the origin is on its face.
    #[cfg(test)]
    pub(crate) fn entry(&self, b: &ObvhsAabb, t_min: f32, t_max: f32) -> Option<f32> {
        let near = Vec3A::select(self.negative, b.max, b.min);
        let far = Vec3A::select(self.negative, b.min, b.max);
        let t_near = (near - self.origin) * self.inv_dir;
        let t_far = (far - self.origin) * self.inv_dir_exit;
        let entry = t_near.max(Vec3A::splat(t_min)).max_element();
        let exit = t_far.min(Vec3A::splat(t_max)).min_element();
        (entry <= exit).then_some(entry)
    }
}

/// A [`BoxRay`] splatted for four boxes at once.
pub(super) struct BoxRays {
    /// Per axis, the origin's component in every lane.
    origin: [Vec4; 3],
    /// Per axis, the IEEE reciprocal of the direction's component.
    inv_dir: [Vec4; 3],
    /// Per axis, the same scaled by [`EXIT_SLACK`].
    inv_dir_exit: [Vec4; 3],
    /// Per axis, whether the direction is negative: `bounds[axis][negative]`
    /// is then the near plane (a `bool` index, so no bounds check).
    negative: [bool; 3],
    /// The range's start in every lane.
    t_min: Vec4,
}

/// The slab test of all of a node's children at once, as the walk asks it:
/// one implementation per instruction set, the same verdicts and entry
/// values from each (tested against the scalar `BoxRay::entry`).
pub(super) trait ChildBoxes {
    /// The ray splatted for the lanes, from `t_min`.
    fn new(ray: &BoxRay, t_min: f32) -> Self;
    /// The entry distances of the node's children, four to a `Vec4`, and
    /// the mask of the lanes the ray enters within `[t_min, t_max]` (bit
    /// `l` for lane `l`).
    fn entries<const C: usize>(&self, node: &Node<C>, t_max: f32) -> ([Vec4; C], u32);
}

impl ChildBoxes for BoxRays {
    /// Splats each component of `ray` across four lanes (exact copies: the
    /// lane test rounds exactly like the scalar one).
    #[inline(always)]
    fn new(ray: &BoxRay, t_min: f32) -> Self {
        let n = ray.negative;
        Self {
            origin: [0, 1, 2].map(|a| Vec4::splat(ray.origin[a])),
            inv_dir: [0, 1, 2].map(|a| Vec4::splat(ray.inv_dir[a])),
            inv_dir_exit: [0, 1, 2].map(|a| Vec4::splat(ray.inv_dir_exit[a])),
            negative: [n.test(0), n.test(1), n.test(2)],
            t_min: Vec4::splat(t_min),
        }
    }

    /// Lane by lane the same test as `BoxRay::entry` (the same rounded
    /// operations, so the same verdicts and entry values; only the sign of a
    /// zero entry may differ, as `max(−0, +0)` depends on operand order):
    /// the entry distances of the node's children, four to a `Vec4`, and the
    /// mask of the lanes the ray enters within `[t_min, t_max]` (bit `l`
    /// for lane `l`).
    ///
    /// Numerics, per axis `a` and lane:
    /// - `(plane − o)·(1/d)`: IEEE reciprocal, `1/±0 = ±∞`, so an
    ///   axis-parallel ray gets `±∞` outside the slab and is culled exactly.
    /// - NaN (`0·∞`: origin on a plane of a zero direction component) is
    ///   ignored: each `max`/`min` puts the possibly-NaN operand first, and
    ///   SSE `maxps`/`minps` (and glam's scalar fallback) return the second
    ///   operand, which is never NaN (it starts as the `t_min`/`t_max`
    ///   splat). The origin is then on the slab's face, so the slab must not
    ///   constrain the interval.
    /// - The exit goes through the reciprocal scaled by `EXIT_SLACK`
    ///   (`1 + 2γ(3)`) so that the four roundings (reciprocal, scaling,
    ///   subtraction, product) can never cull a box the ray truly meets:
    ///   conservative, as pbrt proves for its order of the same operations.
    /// - A missing child (`min = +∞, max = −∞`) gets a near distance of `+∞`
    ///   and a far one of `−∞` on every axis whatever the sign of `d` (the
    ///   difference with a finite origin stays infinite, never `0·∞`), so
    ///   `entry ≤ exit` fails for any `t_min`, `t_max`.
    /// - Ties are kept: `entry ≤ exit` admits a box whose entry equals
    ///   `t_max`.
    #[inline(always)]
    fn entries<const C: usize>(&self, node: &Node<C>, t_max: f32) -> ([Vec4; C], u32) {
        let mut entries = [self.t_min; C];
        let mut mask = 0;
        for (k, entry) in entries.iter_mut().enumerate() {
            let mut exit = Vec4::splat(t_max);
            for a in 0..3 {
                let neg = self.negative[a];
                let near = node.bounds[a][neg as usize][k];
                let far = node.bounds[a][!neg as usize][k];
                let t_near = (near - self.origin[a]) * self.inv_dir[a];
                let t_far = (far - self.origin[a]) * self.inv_dir_exit[a];
                *entry = t_near.max(*entry);
                exit = t_far.min(exit);
            }
            mask |= entry.cmple(exit).bitmask() << (4 * k);
        }
        (entries, mask)
    }
}

/// The same slab test eight lanes at a time in AVX's 256-bit registers:
/// the same operations in the same order as [`BoxRays::entries`], so the
/// same roundings, verdicts and entry values (AVX's `vmaxps`/`vminps`
/// return their second operand on NaN exactly as SSE's do). For even `C`
/// only: the walk chooses it only then, and only in its AVX2 instance
/// ([`crate::isa`]), which runs only on a CPU with AVX2.
#[cfg(target_arch = "x86_64")]
pub(super) struct BoxRays8 {
    origin: [std::arch::x86_64::__m256; 3],
    inv_dir: [std::arch::x86_64::__m256; 3],
    inv_dir_exit: [std::arch::x86_64::__m256; 3],
    negative: [bool; 3],
    t_min: std::arch::x86_64::__m256,
}

#[cfg(target_arch = "x86_64")]
impl ChildBoxes for BoxRays8 {
    #[inline(always)]
    fn new(ray: &BoxRay, t_min: f32) -> Self {
        use std::arch::x86_64::_mm256_set1_ps;
        // No closures (nor `array::map`) here or below: a closure not
        // inlined is a function of its own, compiled without AVX, into
        // which the intrinsics would not inline.
        #[inline(always)]
        fn splat(v: Vec3A) -> [std::arch::x86_64::__m256; 3] {
            let [x, y, z] = v.to_array();
            // SAFETY: only reached on a CPU with AVX (see the type's docs).
            unsafe { [_mm256_set1_ps(x), _mm256_set1_ps(y), _mm256_set1_ps(z)] }
        }
        let n = ray.negative;
        Self {
            origin: splat(ray.origin),
            inv_dir: splat(ray.inv_dir),
            inv_dir_exit: splat(ray.inv_dir_exit),
            negative: [n.test(0), n.test(1), n.test(2)],
            // SAFETY: as above.
            t_min: unsafe { _mm256_set1_ps(t_min) },
        }
    }

    #[inline(always)]
    fn entries<const C: usize>(&self, node: &Node<C>, t_max: f32) -> ([Vec4; C], u32) {
        use std::arch::x86_64::*;
        let mut entries = [Vec4::ZERO; C];
        let mut mask = 0;
        for pair in 0..C / 2 {
            // SAFETY: AVX as above; lanes `8·pair..8·pair + 8` of each plane
            // are two adjacent `Vec4`s of the node, read unaligned-safe.
            unsafe {
                let mut entry = self.t_min;
                let mut exit = _mm256_set1_ps(t_max);
                for a in 0..3 {
                    let neg = self.negative[a] as usize;
                    let near = _mm256_loadu_ps(node.bounds[a][neg][2 * pair..].as_ptr().cast());
                    let far = _mm256_loadu_ps(node.bounds[a][1 - neg][2 * pair..].as_ptr().cast());
                    let t_near =
                        _mm256_mul_ps(_mm256_sub_ps(near, self.origin[a]), self.inv_dir[a]);
                    let t_far =
                        _mm256_mul_ps(_mm256_sub_ps(far, self.origin[a]), self.inv_dir_exit[a]);
                    entry = _mm256_max_ps(t_near, entry);
                    exit = _mm256_min_ps(t_far, exit);
                }
                let hit = _mm256_movemask_ps(_mm256_cmp_ps::<_CMP_LE_OQ>(entry, exit)) as u32;
                mask |= hit << (8 * pair);
                _mm256_storeu_ps(entries[2 * pair..].as_mut_ptr().cast(), entry);
            }
        }
        (entries, mask)
    }
}
