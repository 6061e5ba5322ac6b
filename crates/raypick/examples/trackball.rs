//! Pick an object under the mouse, drag it with the trackball, and show how
//! the picked point moved on screen.
//!
//! Run: `cargo run --example trackball`

use glam::{Vec2, Vec3};
use raypick::{default_scene, Camera, Projection, RayCastSettings, Trackball, TrackballDrag};

fn main() -> Result<(), Box<dyn std::error::Error>> {
    // The built-in scene: three Utah teapots sharing one model.
    let mut scene = default_scene();

    let (width, height) = (800, 600);
    let camera = Camera::look_at(
        Vec3::new(1.0, 3.0, 11.0),
        Vec3::new(0.0, 0.7, 0.0),
        Vec3::Y,
        Projection::Perspective { fov_y: 0.8 },
    )?;
    let trackball = Trackball::new(camera, height);

    // Mouse down: pick.
    let down = Vec2::new(420.0, 290.0);
    let ray = camera.ray_through_pixel(down.x, down.y, width, height);
    let Some(hit) = scene.cast_ray(&ray, &RayCastSettings::default()) else {
        println!("nothing under pixel {down}");
        return Ok(());
    };
    println!(
        "picked instance {:?}, triangle {} at pixel ({:.1}, {:.1}), world point {:.3}",
        hit.instance, hit.triangle, down.x, down.y, hit.point
    );

    // Mouse moves: one gesture of several small drags, 60 px right and 20 px
    // up in all, composed as one unit quaternion.
    let start = scene
        .instance(hit.instance)
        .ok_or("picked instance vanished")?
        .world_from_local;
    let mut gesture = TrackballDrag::new(start);
    let mut mouse = down;
    for _ in 0..4 {
        let next = mouse + Vec2::new(15.0, -5.0);
        scene.set_transform(hit.instance, gesture.update(&trackball, mouse, next))?;
        mouse = next;
    }
    let (axis, angle) = gesture.rotation().to_axis_angle();
    println!(
        "dragged to ({:.1}, {:.1}): turned {:.1}° about world axis {:.3}",
        mouse.x,
        mouse.y,
        angle.to_degrees(),
        axis
    );

    // Where did the picked point go?
    let now = scene
        .instance(hit.instance)
        .ok_or("picked instance vanished")?
        .world_from_local;
    let point = now.transform_point3(hit.local_point);
    let seen = camera
        .project(point, width, height)
        .ok_or("behind the camera")?;
    let moved = seen - down;
    println!(
        "the picked point moved on screen from ({:.1}, {:.1}) to ({:.1}, {:.1}): \
         ({:+.1}, {:+.1}) px, {:.1}° from the drag direction",
        down.x,
        down.y,
        seen.x,
        seen.y,
        moved.x,
        moved.y,
        moved.angle_to(mouse - down).to_degrees().abs()
    );
    println!(
        "the object's origin stayed at {:.3} (translation untouched: {})",
        now.translation,
        now.translation == start.translation
    );

    // Picking there finds the same triangle again.
    let ray = camera.ray_through_pixel(seen.x, seen.y, width, height);
    match scene.cast_ray(&ray, &RayCastSettings::default()) {
        Some(again) => println!(
            "re-pick at the moved point: instance {:?}, triangle {} (same: {})",
            again.instance,
            again.triangle,
            again.instance == hit.instance && again.triangle == hit.triangle
        ),
        None => println!("re-pick at the moved point missed"),
    }
    Ok(())
}
