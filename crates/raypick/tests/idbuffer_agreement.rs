//! The ID buffer against ray picking over whole 800×600 frames: the
//! default scene and real models, perspective and orthographic, close and
//! far. Oracle: the ray pick through every pixel centre
//! ([`raypick_eval::idbuffer::compare`]); every pixel where the two differ
//! must lie within rounding distance of an edge (shown by rays a tiny
//! offset either side answering differently) or be a depth tie, and the
//! counts are printed.

use glam::Vec3;
use raypick::{default_scene, Camera, Projection, Scene};
use raypick_eval::idbuffer::{agreement, Agreement};
use raypick_eval::models::load_model;

/// Cameras around `scene`'s bounds: a close perspective view filling the
/// frame, a wide one, an orthographic front view (axis-aligned rays) and an
/// oblique orthographic one.
fn cameras(scene: &Scene) -> Vec<(&'static str, Camera)> {
    let b = scene.world_bounds();
    let (c, r) = (b.center(), (b.max - b.min).length() * 0.5);
    let persp = Projection::Perspective { fov_y: 0.8 };
    vec![
        (
            "close",
            Camera::look_at(c + Vec3::new(0.3, 0.4, 1.0) * r * 1.2, c, Vec3::Y, persp).unwrap(),
        ),
        (
            "wide",
            Camera::look_at(c + Vec3::new(-0.5, 0.6, 1.0) * r * 2.5, c, Vec3::Y, persp).unwrap(),
        ),
        (
            "ortho front",
            Camera::look_at(
                c + Vec3::Z * r * 3.0,
                c,
                Vec3::Y,
                Projection::Orthographic { height: r * 1.6 },
            )
            .unwrap(),
        ),
        (
            "ortho oblique",
            Camera::look_at(
                c + Vec3::new(1.0, 0.8, 0.6) * r * 3.0,
                c,
                Vec3::Y,
                Projection::Orthographic { height: r * 2.0 },
            )
            .unwrap(),
        ),
    ]
}

fn check(name: &str, scene: &Scene) -> Vec<Agreement> {
    let mut all = Vec::new();
    for (view, camera) in cameras(scene) {
        let a = agreement(scene, &camera, 800, 600);
        eprintln!(
            "{name} {view}: {} covered by rays, {} by the buffer; {} differ: {} at edges \
             (farthest {:.1e} px), {} depth ties (largest {:.1e}), {} unexplained",
            a.ray_covered,
            a.buffer_covered,
            a.disagreements.len(),
            a.edges(),
            a.max_edge_distance(),
            a.depth_ties(),
            a.max_tie(),
            a.unexplained()
        );
        for d in a
            .disagreements
            .iter()
            .filter(|d| matches!(d.cause, raypick_eval::idbuffer::Cause::Unexplained))
        {
            eprintln!("  unexplained {d:?}");
        }
        assert_eq!(a.unexplained(), 0, "{name} {view}");
        // The frame is not empty: the comparison has something to compare.
        assert!(a.ray_covered > 10_000, "{name} {view}: {}", a.ray_covered);
        all.push(a);
    }
    all
}

#[test]
fn the_default_scene_agrees_with_rays_except_within_rounding_of_edges() {
    check("default scene", &default_scene());
}

#[test]
fn real_models_agree_with_rays_except_within_rounding_of_edges() {
    for file in [
        "obj/stanford_bunny/stanford-bunny.obj",
        "obj/teapot_uv/teapot.obj",
        "gltf/NegativeScaleTest/NegativeScaleTest.glb",
        "obj/stanford_dragon/dragon_vrip_res2.obj",
    ] {
        let Some(loaded) = load_model(file) else {
            return;
        };
        check(file, &loaded.scene);
    }
}
