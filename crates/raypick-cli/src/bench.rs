//! `raypick bench`: the bench of [`raypick_eval::bench`] on the scene
//! ladder and the shared real models, printed as a table (or JSON lines)
//! and written to `--out-dir` as `bench.md` and `bench.svg`; with
//! `--presets`, the builder presets against pick time instead
//! (`presets.md`, `presets.svg`).

use std::io::Write;
use std::path::PathBuf;

use clap::Args;
use raypick_eval::bench::{run as measure, BenchConfig};
use raypick_eval::preset_bench::{run as measure_presets, PresetConfig};

use crate::out_dir::{self, OutDir};
use crate::report::{measured, write_table, RungProgress};

/// `raypick bench` arguments.
#[derive(Args)]
pub struct BenchArgs {
    /// A reduced ladder and fewer picks: under a minute.
    #[arg(long)]
    quick: bool,
    /// Also the shared real models (teapot, bunny, 202k dragon from the
    /// models folder, one mesh each), always measured without --quick.
    #[arg(long)]
    models: bool,
    /// Instead of the methods: every BVH builder preset's build time, bytes
    /// and bare pick on a ladder rung and the shared models, with Embree's
    /// and tinybvh's builds as reference points (presets.md, presets.svg).
    #[arg(long, conflicts_with = "models")]
    presets: bool,
    /// One JSON object per (rung, method) instead of the table.
    #[arg(long)]
    json: bool,
    /// Where the table (bench.md) and the chart (bench.svg) go; made if needed.
    #[arg(long, default_value = out_dir::DEFAULT, value_name = "DIR")]
    out_dir: PathBuf,
}

/// Runs `bench`.
pub fn run(args: &BenchArgs, out: &mut impl Write) -> Result<(), String> {
    let mut dir = OutDir::prepare(&args.out_dir)?;
    if args.presets {
        return presets(args, out, dir);
    }
    let config = BenchConfig {
        quick: args.quick,
        models: args.models || !args.quick,
    };
    let mut progress = RungProgress::new(config.scenes(), "bench");
    let report = measured(args.json, out, |on_row| {
        measure(&config, |row| {
            progress.row(row.instances, row.triangles, row.method);
            on_row(row);
        })
    })??;
    progress.finish();
    write_table(args.json, out, &report.table(), &mut dir, "bench.md")?;
    let chart = dir.path("bench.svg");
    report.write_chart(&chart)?;
    dir.wrote(chart);
    dir.report(args.json, out)
}

/// Runs `bench --presets`.
fn presets(args: &BenchArgs, out: &mut impl Write, mut dir: OutDir) -> Result<(), String> {
    let config = PresetConfig::new(args.quick);
    let scenes = 1 + raypick_eval::models::SHARED_MESHES.len();
    let mut progress = RungProgress::new(scenes, "bench --presets");
    let report = measured(args.json, out, |on_row| {
        measure_presets(&config, |row| {
            progress.row(1, row.triangles, &row.preset);
            on_row(row);
        })
    })??;
    progress.finish();
    write_table(args.json, out, &report.table(), &mut dir, "presets.md")?;
    let chart = dir.path("presets.svg");
    report.write_chart(&chart)?;
    dir.wrote(chart);
    dir.report(args.json, out)
}
