//! Instructions per ray on a ray set: run with N=0 and N=20000 under callgrind.
use raypick::RayCastSettings;
use raypick_eval::workload::{grid_scene, RaySet};
fn main() {
    let a: Vec<String> = std::env::args().collect();
    let n: usize = a[1].parse().unwrap();
    let set = match a[2].as_str() {
        "aimed" => RaySet::Aimed,
        "framing" => RaySet::Framing,
        _ => RaySet::Incoherent,
    };
    let tris: usize = a.get(3).map_or(1000, |s| s.parse().unwrap());
    let w = grid_scene(1, tris, 1);
    let rays = set.rays(&w, 20000, 2);
    let s = RayCastSettings::default();
    let mut hits = 0;
    for r in rays.iter().take(n) {
        hits += std::hint::black_box(w.scene.cast_ray_bare(r, &s)).is_some() as usize;
    }
    println!("{hits}");
}
