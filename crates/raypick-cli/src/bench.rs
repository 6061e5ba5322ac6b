//! `raypick bench`: the bench of [`raypick_eval::bench`] on the scene
//! ladder, printed as a table (or JSON lines) and written to `--out-dir` as
//! `bench.md` and `bench.svg`.

use std::io::Write;

use clap::Args;
use raypick_eval::bench::{run as measure, BenchConfig};

use crate::report::{measured, write_table};

/// `raypick bench` arguments.
#[derive(Args)]
pub struct BenchArgs {
    /// A reduced ladder and fewer picks: under a minute.
    #[arg(long)]
    quick: bool,
    /// One JSON object per (rung, method) instead of the table.
    #[arg(long)]
    json: bool,
    /// Where the table (bench.md) and the chart (bench.svg) go.
    #[arg(long, default_value = "docs")]
    out_dir: std::path::PathBuf,
}

/// Runs `bench`.
pub fn run(args: &BenchArgs, out: &mut impl Write) -> Result<(), String> {
    let report = measured(args.json, out, |on_row| {
        measure(&BenchConfig { quick: args.quick }, on_row)
    })?;
    write_table(args.json, out, &report.table(), &args.out_dir, "bench.md")?;
    report.write_chart(&args.out_dir.join("bench.svg"))
}
