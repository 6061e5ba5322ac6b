//! A Wolfenstein-style ray caster on a 2D grid: one ray per screen column
//! through `Grid2::first_filled`, walls shaded by the face they are hit on
//! and by distance. `cargo run -p raypick --example field_raycaster [OUT.pgm]`

use raypick::field::{Grid2, Lattice2};
use raypick::glam::Vec3;
use raypick::Ray;

#[path = "support/pnm.rs"]
mod pnm;

const MAP: [&str; 10] = [
    "##########",
    "#........#",
    "#..##....#",
    "#..#.....#",
    "#........#",
    "#.....##.#",
    "#......#.#",
    "#.##.....#",
    "#........#",
    "##########",
];

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let lattice = Lattice2::new([0.0, 0.0], [1.0, 1.0], [10, 10])?;
    let cells = MAP
        .iter()
        .rev()
        .flat_map(|row| row.bytes().map(|b| b == b'#'))
        .collect::<Vec<_>>();
    // Rows of MAP are z from 9 down to 0; x left to right.
    let map = Grid2::from_cells(lattice, cells)?;
    let (w, h) = (320usize, 200usize);
    let eye = Vec3::new(5.5, 0.5, 1.5);
    let forward = Vec3::new(0.3, 0.0, 1.0).normalize();
    let right = Vec3::new(forward.z, 0.0, -forward.x) * 0.66;
    let mut pixels = vec![0u8; w * h];
    for x in 0..w {
        // direction = forward + s·right: t is the distance along `forward`,
        // the fish-eye-free depth the classic ray caster wants.
        let s = 2.0 * (x as f32 + 0.5) / w as f32 - 1.0;
        let ray = Ray::new(eye, forward - right * s);
        let Some(hit) = map.first_filled(&ray, 0.0, f32::INFINITY) else {
            continue;
        };
        let wall = (h as f32 / hit.t_enter.max(1e-3)).min(h as f32) as usize;
        let shade = if hit.face.is_some_and(|f| f.axis == 0) {
            200.0
        } else {
            140.0
        };
        let grey = (shade / (1.0 + 0.1 * hit.t_enter)) as u8;
        for y in 0..h {
            let in_wall = y + wall / 2 >= h / 2 && y < h / 2 + wall / 2;
            pixels[y * w + x] = if in_wall {
                grey
            } else if y > h / 2 {
                60
            } else {
                20
            };
        }
    }
    pnm::write(&pnm::out_path("raypick-raycaster.pgm"), w, h, 1, &pixels)?;
    Ok(())
}
