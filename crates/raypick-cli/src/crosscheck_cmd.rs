//! `raypick crosscheck`: the same rays through raypick and Embree, compared
//! (feature `embree`). Exit 1 on any non-tie disagreement.

use std::io::Write;

use clap::Args;

use crate::args::{parse_whole, SceneArg};

/// Most rays per class: enough for any figure, little enough to finish.
const MAX_RAYS: u64 = 1_000_000;

fn parse_rays(s: &str) -> Result<usize, String> {
    parse_whole(s, 1, MAX_RAYS).map(|n| n as usize)
}

fn parse_seed(s: &str) -> Result<u64, String> {
    parse_whole(s, 0, u64::MAX)
}

/// `raypick crosscheck` arguments.
#[derive(Args)]
pub struct CrosscheckArgs {
    #[command(flatten)]
    scene: SceneArg,
    /// Rays per class (random, camera, orthographic, edge-aimed, vertex-aimed).
    #[arg(long, allow_hyphen_values = true, value_parser = parse_rays, default_value = "2000", value_name = "N")]
    rays: usize,
    /// Seed of the ray generator.
    #[arg(long, allow_hyphen_values = true, value_parser = parse_seed, default_value = "1")]
    seed: u64,
    /// One JSON object per (class, kernel).
    #[arg(long)]
    json: bool,
}

/// One line of `crosscheck --json`: one (ray class, kernel) of the report.
#[cfg(feature = "embree")]
#[derive(serde::Serialize)]
struct CrosscheckLine {
    class: &'static str,
    kernel: &'static str,
    rays: usize,
    agree: usize,
    ties: usize,
    disagreements: usize,
    imprecise: usize,
    raypick_leaks: usize,
    embree_leaks: usize,
    max_rel_t: f64,
    max_du: f64,
    max_dv: f64,
}

/// Runs `crosscheck`.
#[cfg(feature = "embree")]
pub fn run(args: &CrosscheckArgs, out: &mut impl Write) -> Result<(), String> {
    use raypick_eval::crosscheck::{crosscheck_with_progress, RayClass};
    use raypick_eval::embree::{EmbreeQuality, EmbreeScene};
    let scene = args.scene.load()?;
    let embree = EmbreeScene::try_new(&scene, EmbreeQuality::Medium)
        .map_err(|e| format!("Embree cannot build the scene: {e}"))?;
    let rays = (args.rays * RayClass::ALL.len()) as u64;
    let bar = crate::progress::bar(rays, "crosscheck rays");
    let report = crosscheck_with_progress(&scene, &embree, args.rays, args.seed, |done, _| {
        bar.set_position(done as u64)
    });
    bar.finish_and_clear();
    let io = super::io_error;
    if args.json {
        for r in &report.rows {
            let line = CrosscheckLine {
                class: r.class.name(),
                kernel: r.kernel_name(),
                rays: r.rays,
                agree: r.agree,
                ties: r.ties,
                disagreements: r.disagreements.len(),
                imprecise: r.imprecise.len(),
                raypick_leaks: r.raypick_leaks,
                embree_leaks: r.embree_leaks,
                max_rel_t: r.max_rel_t,
                max_du: r.max_du,
                max_dv: r.max_dv,
            };
            writeln!(out, "{}", crate::json::to_line(&line)?).map_err(io)?;
        }
    } else {
        write!(out, "{report}").map_err(io)?;
    }
    if report.passed() {
        Ok(())
    } else {
        Err(format!(
            "{} disagreements and {} imprecise hits (not ties)",
            report.disagreements(),
            report.imprecise()
        ))
    }
}

/// Runs `crosscheck`: this build has no Embree.
#[cfg(not(feature = "embree"))]
pub fn run(_: &CrosscheckArgs, _: &mut impl Write) -> Result<(), String> {
    Err("this raypick was built without Embree: rebuild with `--features embree` (needs libembree-dev)".into())
}
