//! `raypick idbuffer`: the ID buffer of a view as a false-colour PNG (a
//! colour per instance or per triangle), with what it shows; with
//! `--bench`, the ID buffer's passes measured against ray picking on the
//! bench ladder (`idbuffer_bench.md` in `--out-dir`).

use std::io::Write;
use std::path::PathBuf;
use std::time::Instant;

use clap::{Args, ValueEnum};
use raypick::idbuffer::{IdBuffer, IdBufferSettings};
use raypick::{Backfaces, Scoped};
use raypick_eval::idbuffer_bench::{run as measure, IdBenchConfig};
use serde::Serialize;

use crate::args::{parse_non_negative, SceneArg};
use crate::json::to_line;
use crate::out_dir::{self, OutDir};
use crate::pick::CameraArgs;
use crate::png_out::{Panel, PngOut};
use crate::report::{measured, write_table, RungProgress};

/// `raypick idbuffer` arguments.
#[derive(Args)]
pub struct IdBufferArgs {
    #[command(flatten)]
    scene: SceneArg,
    #[command(flatten)]
    camera: CameraArgs,
    /// Output PNG file.
    #[arg(long, default_value = "ids.png", value_name = "FILE.png")]
    out: PathBuf,
    /// What gets its own colour.
    #[arg(long, value_enum, default_value = "triangle")]
    color_by: ColorBy,
    /// Near plane: view depth in world units (0: everything in front of the eye).
    #[arg(long, allow_hyphen_values = true, value_parser = parse_non_negative, default_value = "0", value_name = "DEPTH")]
    near: f32,
    /// Draw only front faces (of the world-space winding).
    #[arg(long)]
    cull: bool,
    /// A JSON object instead of the summary line.
    #[arg(long)]
    json: bool,
    /// Instead of drawing: measure the 1×1 pass and the 800×600 frame against ray picking on
    /// the bench ladder, print the table and write it to idbuffer_bench.md in --out-dir.
    #[arg(long)]
    bench: bool,
    /// With --bench: a reduced ladder, under a minute.
    #[arg(long, requires = "bench")]
    quick: bool,
    /// With --bench: where the table goes; made if needed.
    #[arg(long, default_value = out_dir::DEFAULT, value_name = "DIR", requires = "bench")]
    out_dir: PathBuf,
}

/// `--color-by`.
#[derive(Clone, Copy, PartialEq, Eq, ValueEnum)]
enum ColorBy {
    /// One colour per instance.
    Instance,
    /// One colour per triangle of each instance.
    Triangle,
}

/// Background colour of the false-colour image.
const BACKGROUND: [u8; 3] = [16, 16, 20];

/// A well-spread bright colour for a 64-bit key (splitmix64, each channel
/// in 64..=255).
fn false_color(key: u64) -> [u8; 3] {
    let mut z = key.wrapping_add(0x9E37_79B9_7F4A_7C15);
    z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
    z ^= z >> 31;
    [0, 8, 16].map(|s| 64 + ((z >> s) as u8 % 192))
}

/// RGB8 pixels of `buffer`, row-major from the top.
fn false_colors(buffer: &IdBuffer, by: ColorBy) -> Vec<u8> {
    let mut pixels = Vec::with_capacity(buffer.width() as usize * buffer.height() as usize * 3);
    for y in 0..buffer.height() {
        for x in 0..buffer.width() {
            let rgb = buffer.get(x, y).map_or(BACKGROUND, |p| {
                let key = match by {
                    ColorBy::Instance => p.instance.0 as u64,
                    ColorBy::Triangle => ((p.instance.0 as u64) << 32) | p.triangle as u64,
                };
                false_color(key)
            });
            pixels.extend_from_slice(&rgb);
        }
    }
    pixels
}

/// What `--json` prints.
#[derive(Serialize)]
struct Summary<'a> {
    width: u32,
    height: u32,
    /// Pixels that show something.
    covered: usize,
    /// Instances shown, ascending.
    instances: Vec<u32>,
    /// Time to draw the buffer, ms.
    ms: f64,
    /// Bytes of the buffer (ids, depths, barycentrics).
    bytes: usize,
    out: &'a str,
}

/// Runs `idbuffer`.
pub fn run(args: &IdBufferArgs, out: &mut impl Write) -> Result<(), String> {
    let io = crate::io_error;
    if args.bench {
        return bench(args, out);
    }
    let png = PngOut::create("--out", &args.out)?;
    let scene = args.scene.load()?;
    let camera = args.camera.camera(&scene)?;
    let (w, h) = args.camera.size;
    let backfaces = if args.cull {
        Backfaces::Cull
    } else {
        Backfaces::Include
    };
    let settings = IdBufferSettings::default()
        .with_near(args.near)
        .with_backfaces(backfaces);
    let start = Instant::now();
    let buffer = scene.render_ids(&camera, w, h, &settings);
    let ms = start.elapsed().as_secs_f64() * 1e3;
    let panel = Panel {
        pixels: false_colors(&buffer, args.color_by),
        label: String::new(),
    };
    png.write((w, h), 1, &[panel])?;
    let summary = Summary {
        width: w,
        height: h,
        covered: buffer.covered(),
        instances: buffer.instances().iter().map(|i| i.0).collect(),
        ms,
        bytes: buffer.bytes(),
        out: &args.out.to_string_lossy(),
    };
    if args.json {
        writeln!(out, "{}", to_line(&summary)?).map_err(io)
    } else {
        writeln!(
            out,
            "wrote {}: {w}×{h}, {} pixels show {} instances, drawn in {ms:.1} ms ({} bytes)",
            args.out.display(),
            summary.covered,
            summary.instances.len(),
            summary.bytes
        )
        .map_err(io)
    }
}

/// `--bench`.
fn bench(args: &IdBufferArgs, out: &mut impl Write) -> Result<(), String> {
    let mut dir = OutDir::prepare(&args.out_dir)?;
    let config = IdBenchConfig { quick: args.quick };
    let mut progress = RungProgress::new(config.ladder().len(), "idbuffer bench");
    let report = measured(args.json, out, |on_row| {
        measure(&config, |row| {
            progress.row(row.instances, row.triangles, row.method);
            on_row(row);
        })
    })?;
    progress.finish();
    write_table(
        args.json,
        out,
        &report.table(),
        &mut dir,
        "idbuffer_bench.md",
    )?;
    dir.report(args.json, out)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn false_colours_are_bright_and_tell_neighbouring_keys_apart() {
        let colors: Vec<[u8; 3]> = (0..1000).map(false_color).collect();
        assert!(colors.iter().all(|c| c.iter().all(|&v| v >= 64)));
        assert!(colors.windows(2).all(|w| w[0] != w[1]));
        assert!(colors.iter().all(|&c| c != BACKGROUND));
    }
}
