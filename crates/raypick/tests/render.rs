//! Normal mapping at a hit, against an analytic height field; and the
//! `raypick render` command line.
//!
//! Oracle: a plane `z = 0` carrying the height field
//! `H(x, y) = A·sin(2π·3x/L)·sin(2π·2y/L)` through a bump map. The perturbed
//! normal at a hit must equal the analytic normal of the displaced surface,
//! `normalize(−∂H/∂x, −∂H/∂y, 1)`, moved to world space by the instance
//! (rotations, uniform scale, mirrors: orthogonal maps, under which
//! tangent-space normal mapping is exact), computed here in f64 without the
//! code under test.

use std::f64::consts::TAU;

use glam::{DMat3, DVec3, Vec2, Vec3};
use raypick::normal_map::{HeightMap, NormalMapConvention};
use raypick::{Mesh, Model, Ray, RayCastSettings, Scene, TangentMethod};
use raypick_eval::rng::Rng;

/// Side of the plane, world units before the instance transform.
const L: f64 = 2.0;
/// Amplitude of the height field.
const A: f64 = 0.04;
/// Texels per side of the bump map.
const TEXELS: usize = 512;

fn height(u: f64, v: f64) -> f64 {
    A * (TAU * 3.0 * u).sin() * (TAU * 2.0 * v).sin()
}

/// `(∂H/∂x, ∂H/∂y)` at texture coordinate `(u, v)`, `x = u·L`, `y = v·L`.
fn slope(u: f64, v: f64) -> (f64, f64) {
    let dx = A * TAU * 3.0 * (TAU * 3.0 * u).cos() * (TAU * 2.0 * v).sin() / L;
    let dy = A * TAU * 2.0 * (TAU * 3.0 * u).sin() * (TAU * 2.0 * v).cos() / L;
    (dx, dy)
}

fn plane() -> Mesh {
    let l = L as f32;
    let positions = vec![
        Vec3::ZERO,
        Vec3::new(l, 0.0, 0.0),
        Vec3::new(l, l, 0.0),
        Vec3::new(0.0, l, 0.0),
    ];
    let uvs = positions.iter().map(|p| p.truncate() / l).collect();
    Mesh::new(positions, vec![[0, 1, 2], [0, 2, 3]])
        .and_then(|m| m.with_normals(vec![Vec3::Z; 4]))
        .and_then(|m| m.with_uvs(uvs))
        .expect("valid plane")
}

#[test]
fn perturbed_normal_at_a_hit_is_the_height_fields_normal() {
    let texel = 1.0 / TEXELS as f64;
    let bump = HeightMap::from_fn(TEXELS, TEXELS, |i, j| {
        height((i as f64 + 0.5) * texel, (j as f64 + 0.5) * texel) as f32
    })
    .expect("finite heights");
    // Heights are in world units per texel step of L/TEXELS: this strength
    // turns a per-texel difference into a slope per world unit.
    let strength = (TEXELS as f64 / L) as f32;
    let mut rng = Rng(41);
    let mut worst = 0.0f64;
    for case in 0..8 {
        let convention = if case % 2 == 0 {
            NormalMapConvention::GreenUp
        } else {
            NormalMapConvention::GreenDown
        };
        let map = bump.to_normal_map(strength, convention);
        let mirrored = case % 4 >= 2;
        let mut linear = glam::Mat3::from_quat(rng.quat()) * rng.range(0.5, 2.0);
        if mirrored {
            linear.x_axis = -linear.x_axis;
        }
        let transform = glam::Affine3A::from_mat3_translation(linear, rng.vec3(-5.0, 5.0));
        let method = [TangentMethod::MikkTSpace, TangentMethod::Lengyel][case % 2];
        let mut scene = Scene::new();
        let model = scene.add_model(Model::new(plane()).with_tangent_method(method));
        scene.add_instance(model, transform).expect("invertible");
        let normal_matrix: DMat3 = linear.as_dmat3().inverse().transpose();
        for _ in 0..200 {
            // Away from the plane's border, where a ray could slip past.
            let uv = Vec2::new(rng.range(0.01, 0.99), rng.range(0.01, 0.99));
            let local = (uv * L as f32).extend(0.0);
            let above = transform.transform_point3(local + Vec3::Z);
            let target = transform.transform_point3(local);
            let hit = scene
                .cast_ray(
                    &Ray::new(above, target - above),
                    &RayCastSettings::default(),
                )
                .expect("the ray hits the plane");
            let got = hit.perturbed_normal(&map).expect("the plane has UVs");
            // The normal map's texel i holds the forward difference between
            // texel centres i and i + 1, i.e. the slope half a texel further
            // on (in u for x, in v for y): evaluate the field there.
            let (u, v) = (f64::from(uv.x), f64::from(uv.y));
            let (dx, _) = slope(u + 0.5 * texel, v);
            let (_, dy) = slope(u, v + 0.5 * texel);
            let local_n = DVec3::new(-dx, -dy, 1.0).normalize();
            let expected = (normal_matrix * local_n).normalize();
            let angle = got
                .as_dvec3()
                .dot(expected)
                .clamp(-1.0, 1.0)
                .acos()
                .to_degrees();
            worst = worst.max(angle);
        }
    }
    // Error budget: bilinear interpolation of the normals and the central
    // difference of the heights, both O(texel²·|H'''|) ≈ 1e-4 rad here, plus
    // f32 rounding. A wrong sign of either slope would be ≥ 2·atan(0.04·6π/2)
    // ≈ 40° at the steepest points (measured: 28° worst with the sign of
    // ∂H/∂y flipped, 0.021° as is).
    assert!(worst < 0.05, "worst {worst}°");
    eprintln!("worst angle to the analytic normal: {worst:.4}°");
}
