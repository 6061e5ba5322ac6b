//! `raypick scene`: what a scene holds.

use std::io::Write;

use clap::Args;
use raypick::{Aabb, Mesh, Source};
use serde::Serialize;

use crate::args::SceneArg;
use crate::json::to_line;

/// `raypick scene` arguments.
#[derive(Args)]
pub struct SceneArgs {
    #[command(flatten)]
    scene: SceneArg,
    /// One JSON object per instance, then one summary object.
    #[arg(long)]
    json: bool,
}

#[derive(Serialize)]
struct InstanceLine {
    instance: u32,
    model: u32,
    source: Source,
    /// Column-major 3×4 `world_from_local`.
    world_from_local: [f32; 12],
    triangles: usize,
    lines: usize,
    points: usize,
    mirrored: bool,
    bounds_min: Option<[f32; 3]>,
    bounds_max: Option<[f32; 3]>,
}

#[derive(Serialize)]
struct Summary {
    notes: Vec<String>,
    models: usize,
    instances: usize,
    unique_triangles: usize,
    instanced_triangles: usize,
    unique_lines: usize,
    unique_points: usize,
    bounds_min: Option<[f32; 3]>,
    bounds_max: Option<[f32; 3]>,
}

/// The corners of `b`, or `None` for bounds that are empty or not finite
/// (JSON `null`, never a NaN).
fn corners(b: Aabb) -> (Option<[f32; 3]>, Option<[f32; 3]>) {
    if b.is_valid() && b.min.is_finite() && b.max.is_finite() {
        (Some(b.min.to_array()), Some(b.max.to_array()))
    } else {
        (None, None)
    }
}

/// Bounds as the text output shows them.
fn bounds_text(min: Option<[f32; 3]>, max: Option<[f32; 3]>) -> String {
    match (min, max) {
        (Some(min), Some(max)) => format!("{min:?} .. {max:?}"),
        _ => "none".into(),
    }
}

/// Runs `scene`.
pub fn run(args: &SceneArgs, out: &mut impl Write) -> Result<(), String> {
    let (scene, notes) = args.scene.load_with_notes()?;
    let io = super::io_error;
    let count = |model, f: fn(&Mesh) -> usize| scene.model(model).map_or(0, |m| f(m.mesh()));
    let over_models = |f: fn(&Mesh) -> usize| scene.models().iter().map(|m| f(m.mesh())).sum();
    let lines: Vec<InstanceLine> = scene
        .instances()
        .map(|(id, inst)| {
            let (bounds_min, bounds_max) =
                corners(scene.instance_bounds(id).unwrap_or(Aabb::EMPTY));
            InstanceLine {
                instance: id.0,
                model: inst.model.0,
                source: inst.source,
                world_from_local: inst.world_from_local.to_cols_array(),
                triangles: count(inst.model, |m| m.triangles().len()),
                lines: count(inst.model, |m| m.lines().len()),
                points: count(inst.model, |m| m.points().len()),
                mirrored: inst.is_mirrored(),
                bounds_min,
                bounds_max,
            }
        })
        .collect();
    let (bounds_min, bounds_max) = corners(scene.world_bounds());
    let summary = Summary {
        notes,
        models: scene.models().len(),
        instances: lines.len(),
        unique_triangles: over_models(|m| m.triangles().len()),
        instanced_triangles: scene.instanced_triangles(),
        unique_lines: over_models(|m| m.lines().len()),
        unique_points: over_models(|m| m.points().len()),
        bounds_min,
        bounds_max,
    };
    if args.json {
        for l in &lines {
            writeln!(out, "{}", to_line(l)?).map_err(io)?;
        }
        writeln!(out, "{}", to_line(&summary)?).map_err(io)?;
        return Ok(());
    }
    writeln!(
        out,
        "{} models, {} instances, {} unique triangles, {} instanced, {} unique line segments, {} points; bounds {}",
        summary.models,
        summary.instances,
        summary.unique_triangles,
        summary.instanced_triangles,
        summary.unique_lines,
        summary.unique_points,
        bounds_text(summary.bounds_min, summary.bounds_max)
    )
    .map_err(io)?;
    for note in &summary.notes {
        writeln!(out, "note: {note}").map_err(io)?;
    }
    for l in &lines {
        let m = &l.world_from_local;
        writeln!(
            out,
            "instance {:>4}  model {:>3}  {:<24} {:>8} tris{}{}  translation [{}, {}, {}]  bounds {}",
            l.instance,
            l.model,
            l.source.to_string(),
            l.triangles,
            match (l.lines, l.points) {
                (0, 0) => String::new(),
                (s, p) => format!(" {s} segments {p} points"),
            },
            if l.mirrored { "  mirrored" } else { "" },
            m[9],
            m[10],
            m[11],
            bounds_text(l.bounds_min, l.bounds_max)
        )
        .map_err(io)?;
    }
    Ok(())
}
