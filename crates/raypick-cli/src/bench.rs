//! `raypick bench`: the bench of [`raypick_eval::bench`] on the scene
//! ladder, printed as a table (or JSON lines) and written to `--out-dir` as
//! `bench.md` and `bench.svg`.

use std::io::Write;

use clap::Args;
use raypick_eval::bench::{run as measure, BenchConfig};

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
    let io = crate::io_error;
    let mut written = Ok(());
    let report = measure(&BenchConfig { quick: args.quick }, |row| {
        if args.json && written.is_ok() {
            written = serde_json::to_string(row)
                .map_err(|e| e.to_string())
                .and_then(|line| writeln!(out, "{line}").map_err(io));
        }
    });
    written?;
    let table = report.table();
    if !args.json {
        write!(out, "{table}").map_err(io)?;
    }
    std::fs::create_dir_all(&args.out_dir)
        .map_err(|e| format!("{}: {e}", args.out_dir.display()))?;
    let md = args.out_dir.join("bench.md");
    std::fs::write(&md, &table).map_err(|e| format!("{}: {e}", md.display()))?;
    report.write_chart(&args.out_dir.join("bench.svg"))
}
