//! Editor selection on the built-in scene: cycle through the teapots under
//! one pixel by clicking again, select by marquee and lasso in the three
//! modes, snap the cursor to the nearest visible vertex and edge, and pick
//! a line within a few pixels.
//!
//! Run: `cargo run --example select`

use glam::{Affine3A, Vec2, Vec3};
use raypick::select::{Feature, Occlusion, PrimitiveHit, Snap, SnapSettings};
use raypick::{
    default_scene, Camera, Mesh, Model, Projection, RayCastSettings, Region, SelectCycle,
    SelectMode, SelectSettings,
};

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let scene = default_scene(); // three Utah teapots in a row along x
    let (width, height) = (800, 600);
    // Looking along the row, so the teapots overlap on screen.
    let camera = Camera::look_at(
        Vec3::new(12.0, 0.9, 0.3),
        Vec3::new(0.0, 0.6, 0.0),
        Vec3::Y,
        Projection::Perspective { fov_y: 0.8 },
    )?;

    // Click-cycling: each click at the same spot (within 3 pixels) steps to
    // the next instance under it, nearest first, and wraps around.
    let mut cycle = SelectCycle::new(3.0);
    let settings = RayCastSettings::default();
    for click in 0..4 {
        let jitter = click as f32 * 0.5; // a hand is never quite still
        match cycle.click(
            &scene,
            &camera,
            400.0 + jitter,
            300.0,
            width,
            height,
            &settings,
        ) {
            Some(hit) => println!(
                "click {click}: instance {} at t = {:.3}",
                hit.instance.0, hit.t
            ),
            None => println!("click {click}: nothing"),
        }
    }
    println!("cycle order: {:?}", cycle.order());

    // Marquee and lasso: touching, enclosed and visible.
    let marquee = Region::rect(Vec2::new(300.0, 200.0), Vec2::new(500.0, 400.0))?;
    let lasso = Region::lasso(&[
        Vec2::new(250.0, 150.0),
        Vec2::new(550.0, 150.0),
        Vec2::new(400.0, 300.0), // a notch: the lasso is concave
        Vec2::new(550.0, 450.0),
        Vec2::new(250.0, 450.0),
    ])?;
    for (name, region) in [("marquee", &marquee), ("lasso", &lasso)] {
        for mode in [
            SelectMode::Touching,
            SelectMode::Enclosed,
            SelectMode::Visible,
        ] {
            let s = SelectSettings::default().with_mode(mode);
            let ids = scene.select(&camera, width, height, region, &s);
            println!("{name} {}: {:?}", mode.name(), ids);
        }
    }
    let middle = scene.select_triangles(
        &camera,
        width,
        height,
        &marquee,
        raypick::InstanceId(2),
        &SelectSettings::default().with_mode(SelectMode::Visible),
    );
    println!(
        "visible triangles of the nearest teapot in the marquee: {}",
        middle.len()
    );

    // Snapping: the nearest vertex and edge within 10 pixels, visible only
    // by default, or through everything.
    let snap = SnapSettings::default().with_radius(10.0);
    for (what, s) in [
        ("vertex", snap),
        ("edge", snap.with_to(Snap::Edge)),
        ("vertex through", snap.with_occlusion(Occlusion::Through)),
    ] {
        match scene.snap(&camera, 410.0, 310.0, width, height, &s) {
            Some(hit) => {
                let feature = match hit.feature {
                    Feature::Vertex(v) => format!("vertex {v}"),
                    Feature::Edge([a, b]) => format!("edge {a}-{b}"),
                    Feature::Face(t) => format!("face {t}"),
                };
                println!(
                    "snap {what}: instance {} {feature} at {:.4} ({:.2} px away)",
                    hit.instance.0, hit.point, hit.pixel_distance
                );
            }
            None => println!("snap {what}: nothing within 10 px"),
        }
    }

    // Lines and points are scene content too (glTF LINES/POINTS, OBJ l/p):
    // a gizmo axis across the row above the teapots and a marker at its
    // end, picked within 8 pixels of the cursor, hidden by what is in front.
    let mut scene = scene;
    let gizmo = Mesh::from_primitives(
        vec![Vec3::new(-6.0, 2.2, 0.0), Vec3::new(6.0, 2.2, 0.0)],
        Vec::new(),
        vec![[0, 1]],
        vec![1],
    )?;
    let gizmo = scene.add_model(Model::new(gizmo));
    scene.add_instance(gizmo, Affine3A::IDENTITY)?;
    let lines = SnapSettings::default().with_radius(8.0);
    let middle = Vec3::new(0.0, 2.2, 0.0);
    if let Some(at) = camera.project(middle, width, height) {
        match scene.pick_primitive(
            &camera,
            at.x + 3.0,
            at.y + 3.0,
            width,
            height,
            &lines,
            &settings,
        ) {
            Some(PrimitiveHit::Line(h)) => println!(
                "line: instance {} segment {} at param {:.3}, {:.4} ({:.2} px away)",
                h.instance.0, h.segment, h.param, h.point, h.pixel_distance
            ),
            Some(PrimitiveHit::Point(h)) => {
                println!("point: instance {} point {}", h.instance.0, h.point_index)
            }
            Some(PrimitiveHit::Triangle(h)) => println!("triangle of instance {}", h.instance.0),
            None => println!("nothing near the gizmo"),
        }
    }
    Ok(())
}
