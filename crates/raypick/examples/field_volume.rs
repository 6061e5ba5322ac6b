//! Volume visualisation by absorption: the transmittance `exp(−∫σ ds)` of
//! each camera ray through a smoke ball on a 3D density grid
//! (`Volume::transmittance`), written as a grey image (white = clear).
//! `cargo run -p raypick --example field_volume [OUT.pgm]`

use raypick::field::{Lattice3, Volume};
use raypick::glam::Vec3;
use raypick::{Camera, Projection};

#[path = "support/pnm.rs"]
mod pnm;

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let lattice = Lattice3::new([-1.0; 3], [2.0 / 48.0; 3], [48; 3])?;
    let smoke = Volume::from_fn(lattice, |p| {
        let r = p.length() as f32;
        let swirl = (6.0 * p.x as f32).sin() * (5.0 * p.y as f32).cos() * (4.0 * p.z as f32).sin();
        (3.0 * (1.0 - r).max(0.0) * (1.0 + 0.6 * swirl)).max(0.0)
    })?;
    let camera = Camera::look_at(
        Vec3::new(1.5, 1.0, 3.0),
        Vec3::ZERO,
        Vec3::Y,
        Projection::Perspective { fov_y: 0.7 },
    )?;
    let (w, h) = (256u32, 256u32);
    let mut pixels = Vec::with_capacity((w * h) as usize);
    for y in 0..h {
        for x in 0..w {
            let ray = camera.ray_through_pixel(x as f32 + 0.5, y as f32 + 0.5, w, h);
            let transmittance = smoke.transmittance(&ray, 0.0, f32::INFINITY);
            pixels.push((255.0 * transmittance) as u8);
        }
    }
    pnm::write(
        &pnm::out_path("raypick-volume.pgm"),
        w as usize,
        h as usize,
        1,
        &pixels,
    )?;
    Ok(())
}
