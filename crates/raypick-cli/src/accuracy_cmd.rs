//! `raypick accuracy` without `--tangents`: the speed-versus-accuracy
//! experiment of [`raypick::accuracy`] (every picking method against an f64
//! reference far from the origin), its table and its two charts.

use std::io::Write;

use raypick_eval::accuracy::{run as run_experiment, write_charts, AccuracyConfig};

use crate::json::to_line;
use crate::AccuracyArgs;

/// Runs the experiment: prints the table (or one JSON line per row with
/// `--json`) and writes `accuracy.svg` and `precision.svg` to `--out-dir`.
pub fn run(args: &AccuracyArgs, out: &mut impl Write) -> Result<(), String> {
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
    let table = run_experiment(&config).map_err(|e| e.to_string())?;
    let io = super::io_error;
    if args.json {
        for row in &table.rows {
            writeln!(out, "{}", to_line(row)?).map_err(io)?;
        }
    } else {
        write!(out, "{table}").map_err(io)?;
    }
    std::fs::create_dir_all(&args.out_dir)
        .map_err(|e| format!("{}: {e}", args.out_dir.display()))?;
    write_charts(
        &table,
        &args.out_dir.join("accuracy.svg"),
        &args.out_dir.join("precision.svg"),
    )
    .map_err(|e| e.to_string())
}
