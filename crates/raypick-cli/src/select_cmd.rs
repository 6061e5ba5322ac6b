//! `raypick select`: marquee or lasso selection through a camera.

use std::io::Write;

use clap::{ArgGroup, Args, ValueEnum};
use glam::Vec2;
use raypick::{Region, SelectMode, SelectSettings};

use crate::args::SceneArg;
use crate::pick::CameraArgs;

/// `--mode`.
#[derive(Clone, Copy, ValueEnum)]
pub enum ModeArg {
    /// Some part of the instance projects into the region (hidden parts too).
    Touching,
    /// Every part in front of the near plane projects inside the region.
    Enclosed,
    /// The ray through some pixel centre inside the region hits it first.
    Visible,
}

impl From<ModeArg> for SelectMode {
    fn from(m: ModeArg) -> Self {
        match m {
            ModeArg::Touching => SelectMode::Touching,
            ModeArg::Enclosed => SelectMode::Enclosed,
            ModeArg::Visible => SelectMode::Visible,
        }
    }
}

/// `raypick select` arguments.
#[derive(Args)]
#[command(group(ArgGroup::new("region").required(true).args(["rect", "lasso"])))]
pub struct SelectArgs {
    #[command(flatten)]
    scene: SceneArg,
    /// Marquee rectangle corners in pixels (y down).
    #[arg(long, value_parser = parse_rect, value_name = "X0,Y0,X1,Y1", allow_hyphen_values = true)]
    rect: Option<(Vec2, Vec2)>,
    /// Lasso polygon in pixels, closed back to its first point (concave allowed).
    #[arg(long, value_parser = parse_lasso, value_name = "X,Y;X,Y;...", allow_hyphen_values = true)]
    lasso: Option<Lasso>,
    #[command(flatten)]
    camera: CameraArgs,
    /// Which instances the region selects.
    #[arg(long, value_enum, default_value = "touching")]
    mode: ModeArg,
    /// One JSON line: `{"mode":"touching","instances":[...]}`, ids ascending.
    #[arg(long)]
    json: bool,
}

fn parse_numbers(s: &str, sep: char) -> Result<Vec<f32>, String> {
    s.split(sep)
        .map(|p| {
            p.trim()
                .parse::<f32>()
                .ok()
                .filter(|v| v.is_finite())
                .ok_or_else(|| format!("'{}' is not a finite number", p.trim()))
        })
        .collect()
}

/// Parses `X0,Y0,X1,Y1`.
fn parse_rect(s: &str) -> Result<(Vec2, Vec2), String> {
    match parse_numbers(s, ',')?.as_slice() {
        &[x0, y0, x1, y1] => Ok((Vec2::new(x0, y0), Vec2::new(x1, y1))),
        _ => Err(format!("expected X0,Y0,X1,Y1, got '{s}'")),
    }
}

/// A lasso's points (one argument, not a list of arguments).
#[derive(Clone)]
struct Lasso(Vec<Vec2>);

/// Parses `X,Y;X,Y;...` (at least one point).
fn parse_lasso(s: &str) -> Result<Lasso, String> {
    s.split(';')
        .filter(|p| !p.trim().is_empty())
        .map(|p| match parse_numbers(p, ',')?.as_slice() {
            &[x, y] => Ok(Vec2::new(x, y)),
            _ => Err(format!("expected X,Y in the lasso, got '{p}'")),
        })
        .collect::<Result<Vec<_>, _>>()
        .and_then(|v| {
            if v.is_empty() {
                Err("the lasso has no points".into())
            } else {
                Ok(Lasso(v))
            }
        })
}

/// The JSON line, fields in this order.
#[derive(serde::Serialize)]
struct SelectLine<'a> {
    mode: &'static str,
    instances: &'a [u32],
}

/// Runs `select`.
pub fn run(args: &SelectArgs, out: &mut impl Write) -> Result<(), String> {
    let scene = args.scene.load()?;
    let camera = args.camera.camera(&scene)?;
    let (w, h) = args.camera.size;
    let region = match (&args.rect, &args.lasso) {
        (Some((a, b)), _) => Region::rect(*a, *b),
        (None, Some(Lasso(points))) => Region::lasso(points),
        (None, None) => return Err("give --rect or --lasso".into()),
    }
    .map_err(|e| e.to_string())?;
    let mode = SelectMode::from(args.mode);
    let settings = SelectSettings::default().with_mode(mode);
    let ids: Vec<u32> = scene
        .select(&camera, w, h, &region, &settings)
        .into_iter()
        .map(|id| id.0)
        .collect();
    let io = super::io_error;
    if args.json {
        let line = SelectLine {
            mode: mode.name(),
            instances: &ids,
        };
        let line = serde_json::to_string(&line).map_err(|e| e.to_string())?;
        writeln!(out, "{line}").map_err(io)
    } else {
        let list: Vec<String> = ids.iter().map(u32::to_string).collect();
        writeln!(out, "{} ({}): {}", mode.name(), ids.len(), list.join(" ")).map_err(io)
    }
}
