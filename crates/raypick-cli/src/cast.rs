//! `raypick cast`: many world-space rays from a file or standard input.

use std::io::{BufRead, BufReader, Read, Write};
use std::path::PathBuf;

use clap::Args;
use glam::Vec3;
use raypick::{Ray, RayCastSettings};

use crate::args::{KernelArg, SceneArg};
use crate::json::{describe, to_line, AllHitsLine, HitLine};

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
    /// `{"ray":i,"hit":true,"hits":[...]}` (JSON) or one indented line per hit.
    #[arg(long)]
    all: bool,
    /// Triangle kernel.
    #[arg(long, value_enum, default_value = "watertight")]
    kernel: KernelArg,
}

/// Longest line of a ray file, in bytes (eight numbers need under 200).
const MAX_LINE: usize = 4096;

/// One parsed input line.
struct RayLine {
    ray: Ray,
    t_min: f32,
    t_max: f32,
}

/// Parses one line of the ray file: `None` for a blank line or a `#`
/// comment.
fn parse_line(line: &str) -> Result<Option<RayLine>, String> {
    let line = line.trim();
    if line.is_empty() || line.starts_with('#') {
        return Ok(None);
    }
    let values: Vec<f32> = line
        .split_whitespace()
        .map(|f| {
            f.parse::<f32>()
                .map_err(|_| format!("'{f}' is not a number"))
        })
        .collect::<Result<_, _>>()?;
    let (t_min, t_max) = match values.len() {
        6 => (0.0, f32::INFINITY),
        8 => (values[6], values[7]),
        n => {
            return Err(format!(
                "expected 6 or 8 numbers (ox oy oz dx dy dz [t_min t_max]), got {n}"
            ))
        }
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
    let mut input: Box<dyn BufRead> = if args.rays.as_os_str() == "-" {
        Box::new(BufReader::new(std::io::stdin()))
    } else {
        let file = std::fs::File::open(&args.rays)
            .map_err(|e| format!("--rays {}: {e}", args.rays.display()))?;
        Box::new(BufReader::new(file))
    };
    let io = super::io_error;
    let name = if args.rays.as_os_str() == "-" {
        "standard input".to_string()
    } else {
        args.rays.display().to_string()
    };
    let mut index = 0;
    let mut bytes = Vec::new();
    for number in 1.. {
        let at = |e: String| format!("--rays {name}, line {number}: {e}");
        bytes.clear();
        // A line is read only up to MAX_LINE bytes: a file without line
        // breaks (`/dev/zero`) is refused, not read into memory.
        let read = (&mut input)
            .take(MAX_LINE as u64 + 1)
            .read_until(b'\n', &mut bytes)
            .map_err(|e| at(e.to_string()))?;
        if read == 0 {
            break;
        }
        if bytes.len() > MAX_LINE {
            return Err(at(format!("longer than {MAX_LINE} bytes")));
        }
        let line = std::str::from_utf8(&bytes).map_err(|_| at("not UTF-8 text".into()))?;
        let Some(parsed) = parse_line(line).map_err(at)? else {
            continue;
        };
        let settings = RayCastSettings::default()
            .with_kernel(args.kernel.into())
            .with_t_min(parsed.t_min)
            .with_t_max(parsed.t_max);
        if args.all {
            let hits = scene.cast_ray_all(&parsed.ray, &settings);
            if args.json {
                let line = to_line(&AllHitsLine::new(index, &hits, &scene))?;
                writeln!(out, "{line}").map_err(io)?;
            } else {
                writeln!(out, "ray {index}: {} hits", hits.len()).map_err(io)?;
                for h in &hits {
                    writeln!(out, "  {}", describe(h, &scene).replace('\n', "\n  ")).map_err(io)?;
                }
            }
        } else {
            let hit = scene.cast_ray(&parsed.ray, &settings);
            if args.json {
                let line = to_line(&HitLine::new(index, hit.as_ref(), &scene))?;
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
