//! Single-ray closest-hit latency, raypick (both kernels) against Embree, on
//! camera rays at an 81,920-triangle icosphere. An ad-hoc measurement for
//! the bench, not a benchmark: run it in release mode,
//!
//! ```text
//! cargo run --release --features embree --example embree_vs_raypick
//! ```

#[cfg(feature = "embree")]
#[path = "../tests/common/mod.rs"]
mod common;

#[cfg(feature = "embree")]
fn main() {
    use std::hint::black_box;
    use std::time::Instant;

    use glam::{Affine3A, Vec3};
    use raypick::embree::EmbreeScene;
    use raypick::{Camera, Kernel, Model, Projection, Ray, RayCastSettings, Scene};

    let start = Instant::now();
    let mut scene = Scene::new();
    let model = scene.add_model(Model::new(common::icosphere(6, 1.0, Vec3::ZERO)));
    scene.add_instance(model, Affine3A::IDENTITY).unwrap();
    scene.commit();
    let raypick_build = start.elapsed();
    let embree = EmbreeScene::from_scene(&scene);
    let build = embree.build_time();

    // A 256 × 256 grid from 3 radii away: the sphere fills most of the view.
    let camera = Camera::look_at(
        Vec3::new(0.4, 0.3, 3.0),
        Vec3::ZERO,
        Vec3::Y,
        Projection::Perspective { fov_y: 0.8 },
    )
    .unwrap();
    let (w, h) = (256, 256);
    let rays: Vec<Ray> = (0..w * h)
        .map(|k| camera.ray_through_pixel((k % w) as f32 + 0.5, (k / w) as f32 + 0.5, w, h))
        .collect();

    let per_ray_ns = |f: &dyn Fn(&Ray) -> bool| -> (f64, usize) {
        let hits = rays.iter().filter(|r| f(r)).count(); // warm-up
        let mut passes: Vec<f64> = (0..7)
            .map(|_| {
                let t = Instant::now();
                for r in &rays {
                    black_box(f(black_box(r)));
                }
                t.elapsed().as_nanos() as f64 / rays.len() as f64
            })
            .collect();
        passes.sort_by(f64::total_cmp);
        (passes[passes.len() / 2], hits)
    };
    let wt = RayCastSettings::default().with_kernel(Kernel::Watertight);
    let mt = RayCastSettings::default().with_kernel(Kernel::MollerTrumbore);
    let (e_ns, e_hits) = per_ray_ns(&|r| embree.cast_ray(r, 0.0, f32::INFINITY).is_some());
    let (wt_ns, wt_hits) = per_ray_ns(&|r| scene.cast_ray(r, &wt).is_some());
    let (mt_ns, mt_hits) = per_ray_ns(&|r| scene.cast_ray(r, &mt).is_some());

    let tris = embree.model_triangles();
    println!(
        "icosphere: {tris} triangles; {} camera rays ({w}×{h}), median of 7 passes",
        rays.len()
    );
    println!(
        "build: raypick {:.1} ms (BVH {:.1} B/tri incl. leaf triangles), Embree {:.1} ms ({} B/tri device memory incl. its buffer copies)",
        raypick_build.as_secs_f64() * 1e3,
        scene.models()[0].bvh_bytes() as f64 / tris as f64,
        (build.models + build.top).as_secs_f64() * 1e3,
        embree.bytes().map_or("?".into(), |b| format!("{:.1}", b as f64 / tris as f64)),
    );
    println!(
        "{:<22} {:>9} {:>7} {:>10}",
        "method", "ns/ray", "hits", "vs Embree"
    );
    for (name, ns, hits) in [
        ("embree (robust)", e_ns, e_hits),
        ("raypick watertight", wt_ns, wt_hits),
        ("raypick mt", mt_ns, mt_hits),
    ] {
        println!("{name:<22} {ns:>9.1} {hits:>7} {:>9.2}×", ns / e_ns);
    }
}

#[cfg(not(feature = "embree"))]
fn main() {
    eprintln!("this example needs the Embree backend: --features embree");
}
