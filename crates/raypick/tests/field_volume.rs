//! Volume optical depth and transmittance (`raypick::field::Volume`) against
//! analytic integrals:
//! - a constant field: `τ = σ · |d| · (length of [t_min, t_max] inside the
//!   box)`, the box clipped by an f64 slab test;
//! - linear fields `σ = a + b·x` and the trilinear field
//!   `σ = (1 + x/X)(1 + y/Y)(1 + z/Z)`, both reproduced exactly by trilinear
//!   interpolation: along the ray `σ(t)` is a polynomial of degree ≤ 3, whose
//!   integral the test expands and integrates in closed form;
//! - a smooth field `σ = 1 + ½ sin(k·x)`, sampled at the nodes: the error
//!   must fall as `h²` (the interpolation's order; the step rule adds
//!   none), checked by the ratio of summed errors between grids of 8, 16, 32
//!   and 64 cells per axis.
//!
//! Random lattices near the origin and 1e5 away, rays from inside and
//! outside, axis-aligned and along cell faces.

use glam::{DVec3, Vec3};
use proptest::prelude::*;
use raypick::field::{FieldError, Lattice3, Volume};
use raypick::Ray;

/// `[t0, t1]` of the ray inside the box, clipped to `[t_min, t_max]`
/// (closed box, f64 slabs).
fn inside(l: &Lattice3, o: DVec3, d: DVec3, t_min: f64, t_max: f64) -> Option<(f64, f64)> {
    let lo = DVec3::from(l.origin());
    let hi = lo + DVec3::from(l.cell_size()) * DVec3::from(l.dims().map(|n| n as f64));
    let (mut t0, mut t1) = (t_min, t_max);
    for a in 0..3 {
        if d[a] == 0.0 {
            if o[a] < lo[a] || o[a] > hi[a] {
                return None;
            }
            continue;
        }
        let (ta, tb) = ((lo[a] - o[a]) / d[a], (hi[a] - o[a]) / d[a]);
        t0 = t0.max(ta.min(tb));
        t1 = t1.min(ta.max(tb));
    }
    (t1 > t0).then_some((t0, t1))
}

/// The integral over `[t0, t1]` of `Π (a_k + b_k t)`.
fn integrate_product(factors: &[(f64, f64)], t0: f64, t1: f64) -> f64 {
    let mut poly = vec![1.0];
    for &(a, b) in factors {
        let mut next = vec![0.0; poly.len() + 1];
        for (i, c) in poly.iter().enumerate() {
            next[i] += c * a;
            next[i + 1] += c * b;
        }
        poly = next;
    }
    poly.iter()
        .enumerate()
        .map(|(i, c)| c * (t1.powi(i as i32 + 1) - t0.powi(i as i32 + 1)) / (i + 1) as f64)
        .sum()
}

fn lattice() -> impl Strategy<Value = Lattice3> {
    (
        prop::array::uniform3(1u32..7),
        prop::array::uniform3(0.1f64..2.0),
        prop_oneof![Just(0.0), Just(1.0e5)],
    )
        .prop_map(|(dims, size, far)| Lattice3::new([far, -far, 0.5], size, dims).unwrap())
}

/// A ray from inside or outside the lattice, components sometimes zero.
fn ray_for(l: &Lattice3, start: [f64; 3], d: [f32; 3]) -> Ray {
    let lo = DVec3::from(l.origin());
    let ext = DVec3::from(l.cell_size()) * DVec3::from(l.dims().map(|n| n as f64));
    let o = lo + ext * DVec3::from(start);
    let d = if d == [0.0; 3] { [0.0, 0.0, 1.0] } else { d };
    Ray::new(o.as_vec3(), Vec3::from(d))
}

fn component() -> impl Strategy<Value = f32> {
    prop_oneof![1 => Just(0.0f32), 3 => -2.0f32..2.0]
}

proptest! {
    #[test]
    fn constant_field_is_exact(l in lattice(), sigma in 0.0f32..4.0, start in prop::array::uniform3(-0.5f64..1.5),
                               d in prop::array::uniform3(component()), t_max in 0.1f32..10.0) {
        let v = Volume::from_fn(l, |_| sigma).unwrap();
        let r = ray_for(&l, start, d);
        let (o, dd) = (r.origin.as_dvec3(), r.direction.as_dvec3());
        let want = inside(&l, o, dd, 0.0, t_max as f64).map_or(0.0, |(t0, t1)| sigma as f64 * (t1 - t0) * dd.length());
        let got = v.optical_depth(&r, 0.0, t_max);
        // Rounding only: the walk and the oracle clip the box in f64 with
        // origins up to 1e5 (ulp 1.5e-11), and rays along a face may count or not.
        let on_face = (0..3).any(|a| dd[a] == 0.0);
        let tol = 1e-9 * (1.0 + want) + 1e-10 * l.origin()[0].abs();
        if !on_face {
            prop_assert!((got - want).abs() <= tol, "got {got} want {want}");
        } else {
            prop_assert!((got - want).abs() <= tol || got == 0.0, "got {got} want {want}");
        }
        prop_assert!((v.transmittance(&r, 0.0, t_max) - (-got).exp()).abs() <= 1e-15);
    }

    #[test]
    fn linear_and_trilinear_fields_are_exact(l in lattice(), a in 0.5f64..2.0, b in prop::array::uniform3(-0.2f64..0.2),
                                             start in prop::array::uniform3(-0.5f64..1.5),
                                             d in prop::array::uniform3(-2.0f32..2.0)) {
        let lo = DVec3::from(l.origin());
        let ext = DVec3::from(l.cell_size()) * DVec3::from(l.dims().map(|n| n as f64));
        let b = DVec3::from(b) / ext;
        // Positive over the box: a ≥ 0.5, |b·(x − lo)| ≤ 0.6.
        let linear = |p: DVec3| a + b.dot(p - lo);
        let product = |p: DVec3| {
            let q = (p - lo) / ext;
            (1.0 + q.x) * (1.0 + q.y) * (1.0 + q.z)
        };
        let r = ray_for(&l, start, d);
        let (o, dd) = (r.origin.as_dvec3(), r.direction.as_dvec3());
        let Some((t0, t1)) = inside(&l, o, dd, 0.0, f64::INFINITY) else {
            return Ok(());
        };
        // σ(o + t d) as factors a_k + b_k t, relative to lo.
        let rel = o - lo;
        let lin_want = integrate_product(&[(a + b.dot(rel), b.dot(dd))], t0, t1) * dd.length();
        let factors: Vec<_> = (0..3).map(|k| (1.0 + rel[k] / ext[k], dd[k] / ext[k])).collect();
        let prod_want = integrate_product(&factors, t0, t1) * dd.length();
        for (name, v, want) in [
            ("linear", Volume::from_fn(l, |p| linear(p) as f32).unwrap(), lin_want),
            ("trilinear", Volume::from_fn(l, |p| product(p) as f32).unwrap(), prod_want),
        ] {
            let got = v.optical_depth(&r, 0.0, f32::INFINITY);
            // The node values are rounded to f32 (relative 6e-8).
            prop_assert!((got - want).abs() <= 2e-7 * want + 1e-9, "{name}: got {got} want {want}");
        }
    }
}

/// `1 + ½ sin(k·x)` and its integral along a ray, in closed form.
fn smooth_case(n: u32) -> (Volume, Vec<(Ray, f64)>) {
    let k = DVec3::new(2.0, -3.0, 1.5);
    let sigma = |p: DVec3| 1.0 + 0.5 * (k.dot(p)).sin();
    let l = Lattice3::new([0.0; 3], [2.0 / n as f64; 3], [n; 3]).unwrap();
    let v = Volume::from_fn(l, |p| sigma(p) as f32).unwrap();
    let mut rays = Vec::new();
    let mut s = 1u64;
    let mut rnd = || {
        s = s
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        (s >> 11) as f64 / (1u64 << 53) as f64
    };
    for _ in 0..64 {
        let o = DVec3::new(rnd(), rnd(), rnd()) * 2.0;
        let to = DVec3::new(rnd(), rnd(), rnd()) * 2.0;
        let r = Ray::new(o.as_vec3(), (to - o).as_vec3());
        let (o, d) = (r.origin.as_dvec3(), r.direction.as_dvec3());
        // ∫_0^1 (1 + ½ sin(k·o + t k·d)) |d| dt.
        let (p, q) = (k.dot(o), k.dot(d));
        let integral = if q.abs() > 1e-12 {
            1.0 + 0.5 * (p.cos() - (p + q).cos()) / q
        } else {
            1.0 + 0.5 * p.sin()
        };
        rays.push((r, integral * d.length()));
    }
    (v, rays)
}

#[test]
fn smooth_field_converges_at_second_order() {
    let errors: Vec<f64> = [8, 16, 32, 64]
        .into_iter()
        .map(|n| {
            let (v, rays) = smooth_case(n);
            rays.iter()
                .map(|(r, want)| (v.optical_depth(r, 0.0, 1.0) - want).abs())
                .sum()
        })
        .collect();
    let orders: Vec<f64> = errors.windows(2).map(|e| (e[0] / e[1]).log2()).collect();
    println!("summed errors {errors:?}, orders {orders:?}");
    for order in orders {
        assert!(
            (1.8..=2.2).contains(&order),
            "order {order} (errors {errors:?})"
        );
    }
}

#[test]
fn edges_and_bad_input() {
    let l = Lattice3::new([0.0; 3], [1.0; 3], [2, 2, 2]).unwrap();
    let v = Volume::from_fn(l, |_| 1.0).unwrap();
    // Axis-aligned through the middle, from outside: two cells of σ = 1.
    let r = Ray::new(Vec3::new(-1.0, 1.0, 1.0), Vec3::new(0.5, 0.0, 0.0));
    assert!((v.optical_depth(&r, 0.0, f32::INFINITY) - 2.0).abs() < 1e-15);
    // Starting inside, cut by t_max.
    let r = Ray::new(Vec3::new(0.5, 0.5, 0.5), Vec3::new(1.0, 0.0, 0.0));
    assert!((v.optical_depth(&r, 0.0, 1.0) - 1.0).abs() < 1e-15);
    // Missing, zero and NaN directions: nothing absorbed.
    for r in [
        Ray::new(Vec3::new(-1.0, 5.0, 1.0), Vec3::X),
        Ray::new(Vec3::ONE, Vec3::ZERO),
        Ray::new(Vec3::ONE, Vec3::new(f32::NAN, 0.0, 0.0)),
    ] {
        assert_eq!(v.optical_depth(&r, 0.0, f32::INFINITY), 0.0);
        assert_eq!(v.transmittance(&r, 0.0, f32::INFINITY), 1.0);
    }
    assert_eq!(v.density_at(DVec3::new(2.0, 2.0, 2.0)), 1.0);
    assert_eq!(v.density_at(DVec3::new(2.5, 1.0, 1.0)), 0.0);
    assert!(matches!(
        Volume::new(l, vec![1.0; 26]),
        Err(FieldError::LengthMismatch {
            expected: 27,
            got: 26
        })
    ));
    let mut bad = vec![1.0; 27];
    bad[5] = -0.5;
    assert_eq!(
        Volume::new(l, bad),
        Err(FieldError::BadValue {
            index: 5,
            value: -0.5
        })
    );
    let mut bad = vec![1.0; 27];
    bad[3] = f32::NAN;
    assert!(matches!(
        Volume::new(l, bad),
        Err(FieldError::BadValue { index: 3, .. })
    ));
}
