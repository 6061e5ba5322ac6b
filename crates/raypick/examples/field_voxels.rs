//! A voxel world rendered by `Grid3::first_filled`: one camera ray per
//! pixel, coloured by the face the ray enters through.
//! `cargo run -p raypick --example field_voxels [OUT.ppm]`

use raypick::field::{Grid3, Lattice3};
use raypick::glam::Vec3;
use raypick::{Camera, Projection};

#[path = "support/pnm.rs"]
mod pnm;

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let n = 32u32;
    let lattice = Lattice3::new([-16.0, 0.0, -16.0], [1.0; 3], [n, n, n])?;
    let mut grid = Grid3::empty(lattice);
    // Rolling hills of voxels and a floating ring.
    for x in 0..n {
        for z in 0..n {
            let (fx, fz) = (x as f32 * 0.3, z as f32 * 0.25);
            let top = (4.0 + 3.0 * fx.sin() * fz.cos()) as u32;
            for y in 0..top {
                grid.set([x, y, z], true);
            }
        }
    }
    for a in 0..64 {
        let angle = a as f32 / 64.0 * std::f32::consts::TAU;
        let (x, z) = (16.0 + 9.0 * angle.cos(), 16.0 + 9.0 * angle.sin());
        grid.set([x as u32, 14, z as u32], true);
    }
    let camera = Camera::look_at(
        Vec3::new(30.0, 28.0, 40.0),
        Vec3::new(0.0, 5.0, 0.0),
        Vec3::Y,
        Projection::Perspective { fov_y: 0.9 },
    )?;
    let (w, h) = (320u32, 240u32);
    let mut pixels = Vec::with_capacity((w * h * 3) as usize);
    for y in 0..h {
        for x in 0..w {
            let ray = camera.ray_through_pixel(x as f32 + 0.5, y as f32 + 0.5, w, h);
            let rgb = match grid.first_filled(&ray, 0.0, f32::INFINITY) {
                Some(hit) => match hit.face.map(|f| f.axis) {
                    Some(0) => [170, 120, 70],
                    Some(1) => [90, 190, 80],
                    Some(_) => [130, 90, 50],
                    None => [255, 0, 0],
                },
                None => [150, 190, 240],
            };
            pixels.extend_from_slice(&rgb);
        }
    }
    pnm::write(
        &pnm::out_path("raypick-voxels.ppm"),
        w as usize,
        h as usize,
        3,
        &pixels,
    )?;
    Ok(())
}
