//! `raypick`: the command line over the raypick library and its evaluation
//! crate. Each subcommand is a small module; this one parses, dispatches and
//! turns every error into one line naming the flag or file at fault, exit
//! code 1 (2 for bad arguments; `raypick` alone prints the usage, exit 2).

mod accuracy_cmd;
mod args;
mod bench;
mod cast;
mod crosscheck_cmd;
mod drag;
mod idbuffer_cmd;
mod json;
mod lines_json;
mod out_dir;
mod pick;
mod png_out;
mod progress;
mod render;
mod report;
mod scene_cmd;
mod select_cmd;
mod snap_cmd;
mod tangents;

use std::io::Write;
use std::process::ExitCode;

use clap::{Parser, Subcommand};

/// Ray-cast picking and scene queries.
#[derive(Parser)]
#[command(name = "raypick", version, about, arg_required_else_help = true)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    /// Cast the ray through a pixel and print the hit.
    Pick(pick::PickArgs),
    /// Read world-space rays (`ox oy oz dx dy dz [t_min t_max]` per line) and
    /// print one line per ray.
    Cast(cast::CastArgs),
    /// Print the scene's instances, sources, transforms, triangle counts and bounds.
    Scene(scene_cmd::SceneArgs),
    /// Pick at a pixel and turn the picked instance by a drag to another pixel.
    Drag(drag::DragArgs),
    /// Compare raypick with Intel Embree on random, camera, edge- and vertex-aimed rays (feature `embree`).
    Crosscheck(crosscheck_cmd::CrosscheckArgs),
    /// Measure every method on the scene ladder; write bench.md and bench.svg to --out-dir.
    Bench(bench::BenchArgs),
    /// Speed against accuracy of every picking method far from the origin (accuracy.svg,
    /// precision.svg in --out-dir); with --tangents, tangent generators against exact answers
    /// (tangents.svg).
    Accuracy(AccuracyArgs),
    /// Draw the scene's ID buffer (instance and triangle per pixel) as a false-colour PNG; with
    /// --bench, measure its passes against ray picking (idbuffer_bench.md in --out-dir).
    Idbuffer(idbuffer_cmd::IdBufferArgs),
    /// Ray-cast a picture of the scene (Lambert, fixed light) to a PNG; --figure4 draws the
    /// teapot bump-mapped through every tangent method.
    Render(render::RenderArgs),
    /// Select the instances a marquee rectangle or lasso touches, encloses or shows.
    Select(select_cmd::SelectArgs),
    /// Snap a pixel to the nearest visible (or --through any) vertex, edge or face.
    Snap(snap_cmd::SnapArgs),
}

/// `raypick accuracy` arguments (both experiments).
#[derive(clap::Args)]
pub struct AccuracyArgs {
    /// Measure tangent generators on analytic surfaces instead of picking methods.
    #[arg(long)]
    tangents: bool,
    /// Fewer rays, passes or resolutions: seconds instead of minutes.
    #[arg(long)]
    quick: bool,
    /// One JSON object per row instead of the table.
    #[arg(long)]
    json: bool,
    /// Where the charts go; made if needed.
    #[arg(long, default_value = out_dir::DEFAULT, value_name = "DIR")]
    out_dir: std::path::PathBuf,
}

/// The message of a closed output pipe (`raypick scene | head`): not an error.
const BROKEN_PIPE: &str = "output closed";

/// An output error as a message; a closed pipe becomes [`BROKEN_PIPE`].
fn io_error(e: std::io::Error) -> String {
    if e.kind() == std::io::ErrorKind::BrokenPipe {
        BROKEN_PIPE.into()
    } else {
        e.to_string()
    }
}

/// A clap error on one line: its message and the details clap puts on the
/// lines below (the missing arguments, a tip), without the usage.
fn one_line(message: &str) -> String {
    let mut line = String::new();
    for part in message
        .lines()
        .map(str::trim)
        .take_while(|l| !l.starts_with("Usage:") && !l.starts_with("For more information"))
        .filter(|l| !l.is_empty())
    {
        if !line.is_empty() {
            line += if line.ends_with(':') { " " } else { "; " };
        }
        line += part.trim_start_matches("error: ");
    }
    line
}

/// Runs the command line; never panics on bad input.
fn main() -> ExitCode {
    let cli = match Cli::try_parse() {
        Ok(cli) => cli,
        Err(e) if e.kind() == clap::error::ErrorKind::DisplayHelpOnMissingArgumentOrSubcommand => {
            // `raypick` alone: the usage, on standard error, as a mistake.
            eprint!("{}", e.render());
            return ExitCode::from(2);
        }
        Err(e) if e.use_stderr() => {
            eprintln!("raypick: {}", one_line(&e.render().to_string()));
            return ExitCode::from(2);
        }
        Err(e) => {
            // --help and --version.
            let _ = e.print();
            return ExitCode::SUCCESS;
        }
    };
    let stdout = std::io::stdout();
    let mut out = stdout.lock();
    let result = match cli.command {
        Command::Pick(a) => pick::run(&a, &mut out),
        Command::Cast(a) => cast::run(&a, &mut out),
        Command::Scene(a) => scene_cmd::run(&a, &mut out),
        Command::Bench(a) => bench::run(&a, &mut out),
        Command::Drag(a) => drag::run(&a, &mut out),
        Command::Crosscheck(a) => crosscheck_cmd::run(&a, &mut out),
        Command::Accuracy(a) if a.tangents => tangents::run(&a, &mut out),
        Command::Accuracy(a) => accuracy_cmd::run(&a, &mut out),
        Command::Render(a) => render::run(&a, &mut out),
        Command::Idbuffer(a) => idbuffer_cmd::run(&a, &mut out),
        Command::Select(a) => select_cmd::run(&a, &mut out),
        Command::Snap(a) => snap_cmd::run(&a, &mut out),
    };
    let result = result.and_then(|()| out.flush().map_err(io_error));
    match result {
        Ok(()) => ExitCode::SUCCESS,
        Err(message) if message == BROKEN_PIPE => ExitCode::SUCCESS,
        Err(message) => {
            eprintln!("raypick: {message}");
            ExitCode::FAILURE
        }
    }
}
