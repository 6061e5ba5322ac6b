//! `raypick cast`: many world-space rays from a file or standard input.

use std::io::{BufRead, BufReader, Write};
use std::path::PathBuf;

use clap::Args;
use glam::Vec3;
use raypick::{Ray, RayCastSettings};

use crate::args::{KernelArg, SceneArg};
use crate::json::{describe, HitLine};

/// `raypick cast` arguments.
#[derive(Args)]
pub struct CastArgs {
    #[command(flatten)]
    scene: SceneArg,
    /// Ray file, or `-` for standard input: `ox oy oz dx dy dz [t_min t_max]` per line.
    #[arg(long, value_name = "FILE|-")]
    rays: PathBuf,
    /// One JSON object per line.
    #[arg(long)]
    json: bool,
    /// Every hit along each ray, sorted by (t, instance, triangle), as
    /// `{"ray":i,"hits":[...]}` (JSON) or one indented line per hit.
    #[arg(long)]
    all: bool,
    /// Triangle kernel.
    #[arg(long, value_enum, default_value = "watertight")]
    kernel: KernelArg,
}

/// One parsed input line.
struct RayLine {
    ray: Ray,
    t_min: f32,
    t_max: f32,
}

fn parse_line(line: &str, number: usize) -> Result<Option<RayLine>, String> {
    let line = line.trim();
    if line.is_empty() || line.starts_with('#') {
        return Ok(None);
    }
    let values: Vec<f32> = line
        .split_whitespace()
        .map(|f| {
            f.parse::<f32>()
                .map_err(|_| format!("line {number}: '{f}' is not a number"))
        })
        .collect::<Result<_, _>>()?;
    let (t_min, t_max) = match values.len() {
        6 => (0.0, f32::INFINITY),
        8 => (values[6], values[7]),
        n => return Err(format!("line {number}: expected 6 or 8 numbers, got {n}")),
    };
    Ok(Some(RayLine {
        ray: Ray::new(
            Vec3::new(values[0], values[1], values[2]),
            Vec3::new(values[3], values[4], values[5]),
        ),
        t_min,
        t_max,
    }))
}

/// Runs `cast`.
pub fn run(args: &CastArgs, out: &mut impl Write) -> Result<(), String> {
    let scene = args.scene.load()?;
    let input: Box<dyn BufRead> = if args.rays.as_os_str() == "-" {
        Box::new(BufReader::new(std::io::stdin()))
    } else {
        let file =
            std::fs::File::open(&args.rays).map_err(|e| format!("{}: {e}", args.rays.display()))?;
        Box::new(BufReader::new(file))
    };
    let io = super::io_error;
    let mut index = 0;
    for (number, line) in input.lines().enumerate() {
        let line = line.map_err(io)?;
        let Some(parsed) = parse_line(&line, number + 1)? else {
            continue;
        };
        let settings = RayCastSettings::default()
            .with_kernel(args.kernel.into())
            .with_t_min(parsed.t_min)
            .with_t_max(parsed.t_max);
        if args.all {
            let hits = scene.cast_ray_all(&parsed.ray, &settings);
            if args.json {
                let lines: Vec<HitLine> = hits
                    .iter()
                    .map(|h| HitLine::new(index, Some(h), &scene))
                    .collect();
                let v = serde_json::json!({ "ray": index, "hits": lines });
                writeln!(out, "{v}").map_err(io)?;
            } else {
                writeln!(out, "ray {index}: {} hits", hits.len()).map_err(io)?;
                for h in &hits {
                    writeln!(out, "  {}", describe(h, &scene).replace('\n', "\n  ")).map_err(io)?;
                }
            }
        } else {
            let hit = scene.cast_ray(&parsed.ray, &settings);
            if args.json {
                let line = serde_json::to_string(&HitLine::new(index, hit.as_ref(), &scene))
                    .map_err(|e| e.to_string())?;
                writeln!(out, "{line}").map_err(io)?;
            } else {
                match &hit {
                    Some(h) => writeln!(
                        out,
                        "ray {index}: {}",
                        describe(h, &scene).replace('\n', "\n  ")
                    )
                    .map_err(io)?,
                    None => writeln!(out, "ray {index}: miss").map_err(io)?,
                }
            }
        }
        index += 1;
    }
    Ok(())
}
