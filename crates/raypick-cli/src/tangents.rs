//! `raypick accuracy --tangents`: the tangent experiment of
//! [`raypick_eval::tangent_experiment`], printed as tables (or JSON lines)
//! and charted to `--out-dir` as `tangents.svg`.

use std::io::Write;

use raypick_eval::tangent_experiment::{chart, planned_rows, run as measure, summary, table};

use crate::out_dir::OutDir;
use crate::progress;
use crate::report::measured;
use crate::AccuracyArgs;

/// Runs `accuracy --tangents`.
pub fn run(args: &AccuracyArgs, out: &mut impl Write) -> Result<(), String> {
    let mut dir = OutDir::prepare(&args.out_dir)?;
    let bar = progress::bar(planned_rows(args.quick) as u64, "tangents");
    let rows = measured(args.json, out, |on_row| {
        measure(args.quick, |row| {
            bar.inc(1);
            on_row(row);
        })
    })?;
    bar.finish_and_clear();
    if !args.json {
        let io = crate::io_error;
        write!(out, "{}", table(&rows)).map_err(io)?;
        write!(out, "{}", summary(&rows)).map_err(io)?;
    }
    let path = dir.path("tangents.svg");
    chart(&rows, &path)?;
    dir.wrote(path);
    dir.report(args.json, out)
}
