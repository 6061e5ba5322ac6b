//! A Comanche-style terrain: a heightmap cast per pixel
//! (`Heightmap::cast`, exact on its triangles, the max-height pyramid
//! skipping the sky), shaded by the hit normal and fogged by distance.
//! `cargo run -p raypick --example field_heightmap [OUT.ppm]`

use raypick::field::Heightmap;
use raypick::glam::{DVec3, Vec3};
use raypick::{Camera, Projection};

#[path = "support/pnm.rs"]
mod pnm;

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let n = 257u32;
    let mut heights = Vec::with_capacity((n * n) as usize);
    for j in 0..n {
        for i in 0..n {
            let (x, z) = (i as f32 / 32.0, j as f32 / 32.0);
            let ridges = (x * 1.3).sin() * (z * 0.9).cos() + 0.4 * (x * 3.1 + z * 2.3).sin();
            heights.push(12.0 * ridges + 3.0 * (x * 7.0).cos() * (z * 6.0).sin());
        }
    }
    let map = Heightmap::new(DVec3::new(-128.0, 0.0, -128.0), [1.0, 1.0], n, n, heights)?;
    let camera = Camera::look_at(
        Vec3::new(-110.0, 30.0, -110.0),
        Vec3::new(0.0, 0.0, 0.0),
        Vec3::Y,
        Projection::Perspective { fov_y: 0.8 },
    )?;
    let sun = Vec3::new(0.4, 0.8, 0.3).normalize();
    let (w, h) = (320u32, 200u32);
    let mut pixels = Vec::with_capacity((w * h * 3) as usize);
    for y in 0..h {
        for x in 0..w {
            let ray = camera.ray_through_pixel(x as f32 + 0.5, y as f32 + 0.5, w, h);
            let sky = [140.0, 180.0, 230.0];
            let rgb = match map.cast(&ray, 0.0, f32::INFINITY) {
                Some(hit) => {
                    let light = 0.25 + 0.75 * hit.normal.dot(sun).max(0.0);
                    let base = if hit.point.y > 8.0 {
                        [230.0, 230.0, 230.0]
                    } else {
                        [80.0, 150.0, 60.0]
                    };
                    let fog =
                        (1.0 - (-(hit.t * ray.direction.length()) / 250.0).exp()).clamp(0.0, 1.0);
                    [0, 1, 2].map(|c| (base[c] * light * (1.0 - fog) + sky[c] * fog) as u8)
                }
                None => sky.map(|c| c as u8),
            };
            pixels.extend_from_slice(&rgb);
        }
    }
    pnm::write(
        &pnm::out_path("raypick-heightmap.ppm"),
        w as usize,
        h as usize,
        3,
        &pixels,
    )?;
    Ok(())
}
