//! `raypick accuracy --tangents`: the tangent experiment of
//! [`raypick_eval::tangent_experiment`], printed as tables (or JSON lines)
//! and charted to `--out-dir` as `tangents.svg`.

use std::io::Write;

use raypick_eval::tangent_experiment::{chart, run as measure, summary, table};

use crate::json::to_line;
use crate::AccuracyArgs;

/// Runs `accuracy --tangents`.
pub fn run(args: &AccuracyArgs, out: &mut impl Write) -> Result<(), String> {
    let io = crate::io_error;
    let mut written = Ok(());
    let rows = measure(args.quick, |row| {
        if args.json && written.is_ok() {
            written = to_line(row).and_then(|line| writeln!(out, "{line}").map_err(io));
        }
    });
    written?;
    if !args.json {
        write!(out, "{}", table(&rows)).map_err(io)?;
        write!(out, "{}", summary(&rows)).map_err(io)?;
    }
    std::fs::create_dir_all(&args.out_dir)
        .map_err(|e| format!("{}: {e}", args.out_dir.display()))?;
    chart(&rows, &args.out_dir.join("tangents.svg"))
}
