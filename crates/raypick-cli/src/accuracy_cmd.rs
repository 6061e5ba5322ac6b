//! `raypick accuracy` without `--tangents`: the speed-versus-accuracy
//! experiment of [`raypick_eval::accuracy`] (every picking method against an
//! f64 reference far from the origin), its table and its two charts.

use std::io::Write;

use raypick_eval::accuracy::{run_with_progress, write_charts, AccuracyConfig, Method};

use crate::json::to_line;
use crate::out_dir::OutDir;
use crate::progress;
use crate::AccuracyArgs;

/// Runs the experiment: prints the table (or one JSON line per row with
/// `--json`) and writes `accuracy.svg` and `precision.svg` to `--out-dir`.
pub fn run(args: &AccuracyArgs, out: &mut impl Write) -> Result<(), String> {
    let mut dir = OutDir::prepare(&args.out_dir)?;
    let defaults = AccuracyConfig::default();
    let config = if args.quick {
        // A fifth of the rays and three timed passes: seconds, not minutes.
        AccuracyConfig {
            rays: defaults.rays / 5,
            aimed_rays: defaults.aimed_rays / 5,
            repeats: 3,
            ..defaults
        }
    } else {
        defaults
    };
    let bar = progress::bar(
        (config.distances.len() * Method::all().len()) as u64,
        "accuracy",
    );
    let table = run_with_progress(&config, |done, _| bar.set_position(done as u64))
        .map_err(|e| e.to_string())?;
    bar.finish_and_clear();
    let io = super::io_error;
    if args.json {
        for row in &table.rows {
            writeln!(out, "{}", to_line(row)?).map_err(io)?;
        }
    } else {
        write!(out, "{table}").map_err(io)?;
    }
    let (accuracy, precision) = (dir.path("accuracy.svg"), dir.path("precision.svg"));
    write_charts(&table, &accuracy, &precision).map_err(|e| e.to_string())?;
    dir.wrote(accuracy);
    dir.wrote(precision);
    dir.report(args.json, out)
}
