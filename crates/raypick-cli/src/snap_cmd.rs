//! `raypick snap`: the vertex, edge or face nearest a pixel.

use std::io::Write;

use clap::{Args, ValueEnum};
use raypick::select::{Feature, Occlusion, Snap, SnapPrimitive, SnapSettings};

use crate::args::{parse_pair, SceneArg};
use crate::pick::CameraArgs;

/// `--to`.
#[derive(Clone, Copy, ValueEnum)]
pub enum SnapArg {
    /// A mesh vertex: a triangle's corner, a line segment's end, a point.
    Vertex,
    /// A triangle edge or a line segment.
    Edge,
    /// A triangle.
    Face,
}

impl From<SnapArg> for Snap {
    fn from(s: SnapArg) -> Self {
        match s {
            SnapArg::Vertex => Snap::Vertex,
            SnapArg::Edge => Snap::Edge,
            SnapArg::Face => Snap::Face,
        }
    }
}

/// `raypick snap` arguments.
#[derive(Args)]
pub struct SnapArgs {
    #[command(flatten)]
    scene: SceneArg,
    /// Cursor position in pixels (pixel centres at +0.5, y down).
    #[arg(long, value_parser = parse_pair, value_name = "X,Y")]
    pixel: (f32, f32),
    /// Largest distance from the cursor, pixels.
    #[arg(long, default_value_t = 8.0, value_name = "PX")]
    radius: f32,
    /// What to snap to.
    #[arg(long, value_enum, default_value = "vertex")]
    to: SnapArg,
    /// Also features hidden behind other geometry.
    #[arg(long)]
    through: bool,
    #[command(flatten)]
    camera: CameraArgs,
    /// One JSON line: `{"hit":true,"kind":"vertex","instance":..,"vertex":..,"point":[..],"pixel_distance":..}`
    /// (an edge gives `"edge":[a,b]`, a face `"triangle":t`; a line segment's
    /// feature adds `"segment":k`, a point's `"point_index":k`), or
    /// `{"hit":false}`.
    #[arg(long)]
    json: bool,
}

/// Runs `snap`.
pub fn run(args: &SnapArgs, out: &mut impl Write) -> Result<(), String> {
    if !(args.radius >= 0.0 && args.radius.is_finite()) {
        return Err(format!(
            "--radius must be a finite number ≥ 0, got {}",
            args.radius
        ));
    }
    let scene = args.scene.load()?;
    let camera = args.camera.camera(&scene)?;
    let (w, h) = args.camera.size;
    let (x, y) = args.pixel;
    let occlusion = if args.through {
        Occlusion::Through
    } else {
        Occlusion::Visible
    };
    let settings = SnapSettings::default()
        .with_to(args.to.into())
        .with_radius(args.radius)
        .with_occlusion(occlusion);
    let hit = scene.snap(&camera, x, y, w, h, &settings);
    let io = super::io_error;
    let Some(hit) = hit else {
        return if args.json {
            writeln!(out, "{}", serde_json::json!({ "hit": false })).map_err(io)
        } else {
            writeln!(out, "nothing within {} px", args.radius).map_err(io)
        };
    };
    let (kind, vertex, edge, triangle) = match hit.feature {
        Feature::Vertex(v) => ("vertex", Some(v), None, None),
        Feature::Edge(e) => ("edge", None, Some(e), None),
        Feature::Face(t) => ("face", None, None, Some(t)),
    };
    if args.json {
        let line = SnapLine {
            hit: true,
            kind,
            instance: hit.instance.0,
            vertex,
            edge,
            triangle,
            segment: match hit.primitive {
                SnapPrimitive::Line(k) => Some(k),
                _ => None,
            },
            point_index: match hit.primitive {
                SnapPrimitive::Point(k) => Some(k),
                _ => None,
            },
            point: hit.point.to_array(),
            pixel_distance: hit.pixel_distance,
        };
        let line = serde_json::to_string(&line).map_err(|e| e.to_string())?;
        writeln!(out, "{line}").map_err(io)
    } else {
        let what = match hit.feature {
            Feature::Vertex(v) => format!("vertex {v}"),
            Feature::Edge([a, b]) => format!("edge {a}-{b}"),
            Feature::Face(t) => format!("triangle {t}"),
        };
        let what = match hit.primitive {
            SnapPrimitive::Triangles => what,
            SnapPrimitive::Line(k) => format!("{what} (line segment {k})"),
            SnapPrimitive::Point(k) => format!("{what} (point {k})"),
        };
        writeln!(
            out,
            "{what} of instance {} at {:?}, {:.3} px from the cursor",
            hit.instance.0,
            hit.point.to_array(),
            hit.pixel_distance
        )
        .map_err(io)
    }
}

/// The JSON line of a snap, fields in this order (the feature's own key
/// only).
#[derive(serde::Serialize)]
struct SnapLine {
    hit: bool,
    kind: &'static str,
    instance: u32,
    #[serde(skip_serializing_if = "Option::is_none")]
    vertex: Option<u32>,
    #[serde(skip_serializing_if = "Option::is_none")]
    edge: Option<[u32; 2]>,
    #[serde(skip_serializing_if = "Option::is_none")]
    triangle: Option<u32>,
    #[serde(skip_serializing_if = "Option::is_none")]
    segment: Option<u32>,
    #[serde(skip_serializing_if = "Option::is_none")]
    point_index: Option<u32>,
    point: [f32; 3],
    pixel_distance: f32,
}
