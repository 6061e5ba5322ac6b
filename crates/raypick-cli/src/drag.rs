//! `raypick drag`: pick at one pixel, turn the picked instance trackball-style
//! by the drag to another pixel, and print its transform before and after.

use std::io::Write;

use clap::Args;
use glam::Vec2;
use raypick::{RayCastSettings, Trackball};
use serde::Serialize;

use crate::args::{parse_pair, SceneArg};
use crate::json::{to_line, HitObject};
use crate::pick::CameraArgs;

/// `raypick drag` arguments.
#[derive(Args)]
pub struct DragArgs {
    #[command(flatten)]
    scene: SceneArg,
    /// Where the mouse went down (pixel centres at +0.5, y down).
    #[arg(long, allow_hyphen_values = true, value_parser = parse_pair, value_name = "X,Y")]
    pixel: (f32, f32),
    /// Where the mouse went up.
    #[arg(long, allow_hyphen_values = true, value_parser = parse_pair, value_name = "X2,Y2")]
    to: (f32, f32),
    #[command(flatten)]
    camera: CameraArgs,
    /// One JSON line: `{"hit":true,` the picked hit's fields `,"before":[12],"after":[12]}`
    /// (column-major 3×4), or `{"hit":false}`.
    #[arg(long)]
    json: bool,
}

/// What `drag --json` prints: `{"hit":false}` on a miss; on a hit, the
/// hit picked (before the drag) and the instance's `world_from_local`
/// before and after, column-major 3×4.
#[derive(Serialize)]
struct DragLine {
    hit: bool,
    #[serde(flatten, skip_serializing_if = "Option::is_none")]
    pick: Option<HitObject>,
    #[serde(skip_serializing_if = "Option::is_none")]
    before: Option<[f32; 12]>,
    #[serde(skip_serializing_if = "Option::is_none")]
    after: Option<[f32; 12]>,
}

/// Runs `drag`.
pub fn run(args: &DragArgs, out: &mut impl Write) -> Result<(), String> {
    // The mouse goes down on the image; it may come up outside it.
    let from = Vec2::from(args.camera.pixel_on_image("--pixel", args.pixel)?);
    let to = Vec2::from(args.to);
    let mut scene = args.scene.load()?;
    let camera = args.camera.camera(&scene)?;
    let (w, h) = args.camera.size;
    let ray = camera.ray_through_pixel(from.x, from.y, w, h);
    let io = super::io_error;
    let Some(hit) = scene.cast_ray(&ray, &RayCastSettings::default()) else {
        return if args.json {
            let miss = DragLine {
                hit: false,
                pick: None,
                before: None,
                after: None,
            };
            writeln!(out, "{}", to_line(&miss)?).map_err(io)
        } else {
            writeln!(
                out,
                "miss: nothing under pixel ({}, {}); nothing changed",
                from.x, from.y
            )
            .map_err(io)
        };
    };
    let picked = HitObject::new(&hit, &scene);
    let before = scene
        .instance(hit.instance)
        .map(|i| i.world_from_local)
        .ok_or("picked instance vanished")?
        .to_cols_array();
    let after = scene
        .drag_instance(hit.instance, &Trackball::new(camera, h), from, to)
        .map_err(|e| e.to_string())?
        .to_cols_array();
    if args.json {
        let line = DragLine {
            hit: true,
            pick: Some(picked),
            before: Some(before),
            after: Some(after),
        };
        writeln!(out, "{}", to_line(&line)?).map_err(io)
    } else {
        writeln!(
            out,
            "instance {} (triangle {})\n  before {before:?}\n  after  {after:?}",
            hit.instance.0, hit.triangle
        )
        .map_err(io)
    }
}
