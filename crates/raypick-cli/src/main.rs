//! `raypick`: the command line over the raypick library and its evaluation
//! crate. Each subcommand is a small module; this one parses, dispatches and
//! turns every error into one line and exit code 1 (2 for bad arguments).

mod accuracy_cmd;
mod args;
mod bench;
mod cast;

mod crosscheck_cmd;
mod drag;
mod idbuffer_cmd;
mod json;
mod pick;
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
#[command(name = "raypick", version, about)]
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
    /// Measure every method on the scene ladder; write docs/bench.md and docs/bench.svg.
    Bench(bench::BenchArgs),
    /// Speed against accuracy of every picking method far from the origin (docs/accuracy.svg,
    /// docs/precision.svg); with --tangents, tangent generators against exact answers
    /// (docs/tangents.svg).
    Accuracy(AccuracyArgs),
    /// Draw the scene's ID buffer (instance and triangle per pixel) as a false-colour PNG; with
    /// --bench, measure its passes against ray picking (docs/idbuffer_bench.md).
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
    /// Where the charts go.
    #[arg(long, default_value = "docs")]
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

/// Runs the command line; never panics on bad input.
fn main() -> ExitCode {
    let cli = match Cli::try_parse() {
        Ok(cli) => cli,
        Err(e) if e.use_stderr() => {
            let message = e.to_string();
            let first = message.lines().next().unwrap_or("invalid arguments");
            eprintln!("raypick: {}", first.trim_start_matches("error: "));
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
