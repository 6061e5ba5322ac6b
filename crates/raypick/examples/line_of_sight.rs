//! Line of sight between points of a scene (`Scene::line_of_sight`, and the
//! batch `Scene::lines_of_sight`): which points on a ring around the
//! built-in three teapots see each other across the middle.
//! `cargo run -p raypick --example line_of_sight`

use raypick::glam::Vec3;
use raypick::{default_scene, RayCastSettings};

fn main() {
    let scene = default_scene();
    let bounds = scene.world_bounds();
    let centre = (bounds.min + bounds.max) * 0.5;
    let radius = (bounds.max - bounds.min).length() * 0.6;
    let ring: Vec<Vec3> = (0..16)
        .map(|k| {
            let a = k as f32 / 16.0 * std::f32::consts::TAU;
            centre + Vec3::new(radius * a.cos(), 0.0, radius * a.sin())
        })
        .collect();
    let pairs: Vec<(Vec3, Vec3)> = ring
        .iter()
        .flat_map(|&a| ring.iter().map(move |&b| (a, b)))
        .collect();
    let clear = scene.lines_of_sight(&pairs, &RayCastSettings::default());
    println!(
        "sight lines between 16 points on a ring around the teapots ('.' clear, 'x' blocked):"
    );
    for (k, row) in clear.chunks(16).enumerate() {
        let line: String = row.iter().map(|&c| if c { '.' } else { 'x' }).collect();
        println!("{k:2} {line}");
    }
    println!(
        "{} of {} pairs clear",
        clear.iter().filter(|&&c| c).count(),
        clear.len()
    );
}
