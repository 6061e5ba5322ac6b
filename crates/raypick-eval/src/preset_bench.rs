//! The bench behind `raypick bench --presets`: what each BVH builder
//! preset ([`BvhPreset`]) costs to build and what it gives back in pick
//! time. Per scene (a ladder rung and the shared real models, each one mesh
//! at the identity) and per preset: the model's build time (median of
//! [`PresetConfig::build_runs`] builds; one thread unless raypick's
//! `parallel` feature is on), its BVH and triangle bytes per triangle, and
//! the bare pick's batch ns per ray on aimed and incoherent rays, every
//! preset timed in the same rounds ([`repeated_latencies`]). Embree's
//! medium build (flat) and tinybvh's build, with the features, are measured
//! in the same rounds as reference points.

use std::hint::black_box;
use std::path::Path;
use std::sync::Arc;

use raypick::shapes::teapot_mesh;
use raypick::{BvhPreset, Mesh, Ray, RayCastSettings};
use serde::Serialize;

use crate::bench::{repeated_latencies, PROFILE};
use crate::chart::{log_log, Labels, Series};
use crate::models::shared_meshes;
use crate::workload::{model_scene, teapot_subdivisions_for, RaySet, Workload};

/// The ray sets measured: hits and mostly misses.
const SETS: [RaySet; 2] = [RaySet::Aimed, RaySet::Incoherent];

/// The ladder rung measured beside the shared models: the procedural
/// teapot of about 10^5 triangles, one instance at the identity.
pub const LADDER_RUNG: (&str, usize) = ("ladder-1e5", 100_000);

/// One measured (scene, engine and preset, ray set).
#[derive(Serialize, Clone, Debug)]
pub struct PresetRow {
    /// The scene: [`LADDER_RUNG`]'s name or a shared model's.
    pub scene: &'static str,
    /// Its triangles.
    pub triangles: usize,
    /// `raypick`, or a reference: `embree-flat`, `tinybvh`.
    pub engine: &'static str,
    /// The builder: raypick's preset (`Fastest` … `VerySlow`); `Medium` for
    /// Embree's medium quality; `BinnedSah` for tinybvh's default build.
    pub preset: String,
    /// The ray set ([`RaySet::name`]).
    pub rays: &'static str,
    /// The fraction of the set's rays that hit (raypick's default preset).
    pub hit_fraction: f64,
    /// ns per ray of the bare pick over the whole set, median over rounds,
    /// net of an empty pick's.
    pub batch_ns: f64,
    /// Build time, ms: raypick's the median of the builds timed, the
    /// references' one build.
    pub build_ms: f64,
    /// BVH and triangle bytes per triangle (`NaN` where the engine does
    /// not say).
    pub bytes_per_triangle: f64,
    /// Whether raypick was built with its `parallel` feature (obvhs's
    /// parallel build); otherwise raypick's builds ran on one thread.
    pub parallel: bool,
    /// The Cargo profile of the build measured.
    pub profile: &'static str,
    /// The instruction set raypick's queries ran in.
    pub isa: &'static str,
}

/// How much [`run`] measures.
#[derive(Clone, Copy, Debug)]
pub struct PresetConfig {
    /// Rays per set.
    pub picks: usize,
    /// Builds timed per (scene, preset); the median is reported.
    pub build_runs: usize,
}

impl PresetConfig {
    /// The full measurement (3,000 rays a set, 3 builds) or, with `quick`,
    /// a first look (500 rays, one build).
    pub fn new(quick: bool) -> Self {
        Self {
            picks: if quick { 500 } else { 3000 },
            build_runs: if quick { 1 } else { 3 },
        }
    }
}

/// A picker measured in the rounds: the row fields it brings and its pick.
struct Picker<'a> {
    engine: &'static str,
    preset: String,
    build_ms: f64,
    bytes_per_triangle: f64,
    pick: Box<dyn Fn(&Ray) -> bool + 'a>,
}

/// Every preset (and the references) on [`LADDER_RUNG`] and the shared
/// models, calling `on_row` as each row is
/// measured. An error where the models folder is required and absent or a
/// model does not load.
pub fn run(
    config: &PresetConfig,
    mut on_row: impl FnMut(&PresetRow),
) -> Result<PresetReport, String> {
    let (name, triangles) = LADDER_RUNG;
    let mut scenes = vec![(name, teapot_mesh(teapot_subdivisions_for(triangles)))];
    scenes.extend(shared_meshes()?);
    let mut report = PresetReport::default();
    for (name, mesh) in scenes {
        measure_scene(name, mesh, config, &mut |row| {
            on_row(row);
            report.rows.push(row.clone());
        });
    }
    Ok(report)
}

/// The presets and references on one mesh.
fn measure_scene(
    scene: &'static str,
    mesh: Mesh,
    config: &PresetConfig,
    on_row: &mut dyn FnMut(&PresetRow),
) {
    let mesh = Arc::new(mesh);
    let triangles = mesh.triangles().len();
    let workloads: Vec<(BvhPreset, Workload, f64)> = BvhPreset::ALL
        .iter()
        .map(|&preset| {
            let w = model_scene(mesh.clone(), preset);
            let mut ms: Vec<f64> = std::iter::once(w.model_build)
                .chain(
                    (1..config.build_runs).map(|_| model_scene(mesh.clone(), preset).model_build),
                )
                .map(|d| d.as_secs_f64() * 1e3)
                .collect();
            ms.sort_by(f64::total_cmp);
            (preset, w, ms[ms.len() / 2])
        })
        .collect();
    let reference = &workloads
        .iter()
        .find(|(p, _, _)| *p == BvhPreset::default())
        .expect("the default preset is among them")
        .1;
    let settings = &RayCastSettings::default();
    let mut pickers: Vec<Picker> = workloads
        .iter()
        .map(|(preset, w, build_ms)| Picker {
            engine: "raypick",
            preset: format!("{preset:?}"),
            build_ms: *build_ms,
            bytes_per_triangle: w.scene.models()[0].bvh_bytes() as f64 / triangles as f64,
            pick: Box::new(move |r: &Ray| black_box(w.scene.cast_ray_bare(r, settings)).is_some()),
        })
        .collect();
    pickers.extend(references(reference, triangles));
    for set in SETS {
        let rays = set.rays(reference, config.picks, 2);
        let hits = rays
            .iter()
            .filter(|r| reference.scene.cast_ray_bare(r, settings).is_some())
            .count();
        let empty = |_: &Ray| false;
        let picks: Vec<&dyn Fn(&Ray) -> bool> = std::iter::once(&empty as &dyn Fn(&Ray) -> bool)
            .chain(pickers.iter().map(|p| &*p.pick))
            .collect();
        let measured = repeated_latencies(&picks, &rays, config.picks.min(500));
        let harness = measured[0].3;
        for (p, m) in pickers.iter().zip(&measured[1..]) {
            on_row(&PresetRow {
                scene,
                triangles,
                engine: p.engine,
                preset: p.preset.clone(),
                rays: set.name(),
                hit_fraction: hits as f64 / rays.len().max(1) as f64,
                batch_ns: (m.3 - harness).max(0.0),
                build_ms: p.build_ms,
                bytes_per_triangle: p.bytes_per_triangle,
                parallel: cfg!(feature = "parallel"),
                profile: PROFILE,
                isa: raypick::query::InstructionSet::current().name(),
            });
        }
    }
}

/// Embree's medium build, flat (one geometry, as a user picking one mesh
/// builds it), on as many threads as raypick's build ([`build_threads`]),
/// and tinybvh's default build (one thread), with their features; none
/// without.
#[allow(unused_variables, unused_mut)]
fn references(w: &Workload, triangles: usize) -> Vec<Picker<'_>> {
    let mut refs = Vec::new();
    #[cfg(feature = "embree")]
    if let Ok(embree) = crate::embree::EmbreeScene::try_new_on_threads(
        &w.scene,
        crate::embree::EmbreeQuality::Medium,
        crate::embree::EmbreeLayout::Flat,
        build_threads(),
    ) {
        let b = embree.build_time();
        refs.push(Picker {
            engine: "embree-flat",
            preset: "Medium".into(),
            build_ms: (b.models + b.top).as_secs_f64() * 1e3,
            bytes_per_triangle: embree
                .bytes()
                .map_or(f64::NAN, |b| b as f64 / triangles as f64),
            pick: Box::new(move |r: &Ray| {
                black_box(embree.cast_ray(r, 0.0, f32::INFINITY)).is_some()
            }),
        });
    }
    #[cfg(feature = "tinybvh")]
    if let Ok(tiny) = crate::tinybvh::TinyBvhScene::try_new(&w.scene) {
        refs.push(Picker {
            engine: "tinybvh",
            preset: "BinnedSah".into(),
            build_ms: tiny.build_time().as_secs_f64() * 1e3,
            bytes_per_triangle: tiny.bytes() as f64 / triangles as f64,
            pick: Box::new(move |r: &Ray| black_box(tiny.cast_ray(r, f32::INFINITY)).is_some()),
        });
    }
    refs
}

/// The threads Embree builds on: one, like raypick's build, unless
/// raypick's `parallel` feature is on (then all, 0).
#[cfg(feature = "embree")]
pub fn build_threads() -> u32 {
    if cfg!(feature = "parallel") {
        0
    } else {
        1
    }
}

/// What [`run`] measured.
#[derive(Clone, Debug, Default)]
pub struct PresetReport {
    /// One row per (scene, engine and preset, ray set), in measurement order.
    pub rows: Vec<PresetRow>,
}

impl PresetReport {
    /// The Markdown table: per scene and ray set, each preset's build,
    /// bytes and pick, and its build and pick as multiples of the default
    /// preset's (measured in the same rounds).
    pub fn table(&self) -> String {
        let mut s = format!("{}\n\n", crate::bench::measured_build());
        s += &format!(
            "raypick's and Embree's builds {}; tinybvh's on one thread. Pick: bare closest hit, batch ns per ray, median of the rounds.\n\n",
            if cfg!(feature = "parallel") {
                "on every core (raypick's `parallel` feature: obvhs's parallel build)"
            } else {
                "on one thread"
            }
        );
        s += "| scene | triangles | rays (hit %) | engine | preset | build ms | bytes/tri | batch ns/ray | build × default | pick × default |\n|---|---:|---|---|---|---:|---:|---:|---:|---:|\n";
        let default = format!("{:?}", BvhPreset::default());
        for r in &self.rows {
            let base = self.rows.iter().find(|b| {
                b.scene == r.scene
                    && b.rays == r.rays
                    && b.engine == "raypick"
                    && b.preset == default
            });
            let ratio = |f: fn(&PresetRow) -> f64| {
                base.map_or("-".into(), |b| format!("{:.2}", f(r) / f(b)))
            };
            s += &format!(
                "| {} | {} | {} ({:.0} %) | {} | {} | {:.1} | {:.1} | {:.0} | {} | {} |\n",
                r.scene,
                r.triangles,
                r.rays,
                100.0 * r.hit_fraction,
                r.engine,
                r.preset,
                r.build_ms,
                r.bytes_per_triangle,
                r.batch_ns,
                ratio(|r| r.build_ms),
                ratio(|r| r.batch_ns),
            );
        }
        s
    }

    /// Pick ns against build ms, log–log, one panel per ray set: a line
    /// through the presets per scene (each point labelled with its
    /// preset), and the references as single labelled points. SVG.
    pub fn write_chart(&self, path: &Path) -> Result<(), String> {
        use plotters::prelude::*;
        let err = |e: &dyn std::fmt::Display| format!("{}: {e}", path.display());
        let root = SVGBackend::new(path, (1400, 650)).into_drawing_area();
        root.fill(&WHITE).map_err(|e| err(&e))?;
        let panels = root.split_evenly((1, SETS.len()));
        for (set, panel) in SETS.iter().zip(&panels) {
            let caption = format!("bare pick ({} rays) vs build, per preset", set.name());
            let labels = Labels {
                caption: &caption,
                x_desc: "build ms (log)",
                y_desc: "batch ns per ray (log)",
                legend: plotters::chart::SeriesLabelPosition::UpperRight,
            };
            log_log(panel, &labels, &self.series(set.name())).map_err(|e| err(&e))?;
        }
        root.present().map_err(|e| err(&e))
    }

    /// The chart's series for one ray set: per scene, raypick's presets in
    /// build order, then each reference point alone.
    fn series(&self, rays: &str) -> Vec<Series> {
        let rows = || self.rows.iter().filter(move |r| r.rays == rays);
        let mut scenes: Vec<&str> = rows().map(|r| r.scene).collect();
        scenes.dedup();
        let mut series = Vec::new();
        for scene in &scenes {
            let presets: Vec<&PresetRow> = rows()
                .filter(|r| r.scene == *scene && r.engine == "raypick")
                .collect();
            let mut line = Series::new(
                format!("raypick {scene}"),
                presets.iter().map(|r| (r.build_ms, r.batch_ns)).collect(),
            );
            line.labels = presets.iter().map(|r| r.preset.clone()).collect();
            series.push(line);
        }
        for r in rows().filter(|r| r.engine != "raypick") {
            let mut point = Series::new(
                format!("{} {}", r.engine, r.scene),
                vec![(r.build_ms, r.batch_ns)],
            );
            point.labels = vec![r.engine.to_string()];
            series.push(point);
        }
        series
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use glam::Vec3;

    /// A small mesh through the whole measurement: a row per preset (and
    /// reference) per ray set, the default preset's ratios exactly 1, every
    /// figure finite and positive where it must be, the chart's series one
    /// line per scene with a label per preset, and the chart written.
    #[test]
    fn every_preset_gives_a_row_per_ray_set_and_a_point_on_the_chart() {
        let config = PresetConfig {
            picks: 60,
            build_runs: 2,
        };
        let mut rows = Vec::new();
        measure_scene(
            "sphere",
            crate::meshes::icosphere(3, 1.0, Vec3::new(0.0, 2.0, 0.0)),
            &config,
            &mut |r| rows.push(r.clone()),
        );
        let refs = usize::from(cfg!(feature = "embree")) + usize::from(cfg!(feature = "tinybvh"));
        assert_eq!(rows.len(), SETS.len() * (BvhPreset::ALL.len() + refs));
        for set in SETS {
            for preset in BvhPreset::ALL {
                let name = format!("{preset:?}");
                let row = rows
                    .iter()
                    .find(|r| r.rays == set.name() && r.engine == "raypick" && r.preset == name)
                    .unwrap_or_else(|| panic!("{name} {set:?}"));
                assert_eq!((row.scene, row.triangles), ("sphere", 1280));
                assert!(row.build_ms > 0.0 && row.batch_ns.is_finite(), "{row:?}");
                assert!(row.bytes_per_triangle > 30.0, "{row:?}");
            }
        }
        assert!(rows
            .iter()
            .filter(|r| r.rays == "aimed")
            .all(|r| r.hit_fraction == 1.0));
        let report = PresetReport { rows };
        let table = report.table();
        let default = format!("| raypick | {:?} |", BvhPreset::default());
        let line = table
            .lines()
            .find(|l| l.contains(&default))
            .expect("the default's row");
        assert!(line.ends_with("| 1.00 | 1.00 |"), "{line}");
        let series = report.series("incoherent");
        assert_eq!(series.len(), 1 + refs);
        assert_eq!(series[0].points.len(), BvhPreset::ALL.len());
        assert_eq!(series[0].labels.len(), BvhPreset::ALL.len());
        let dir = std::env::temp_dir().join(format!("raypick-presets-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let svg = dir.join("presets.svg");
        report.write_chart(&svg).unwrap();
        assert!(std::fs::read_to_string(&svg).unwrap().contains("<svg"));
        std::fs::remove_dir_all(&dir).unwrap();
    }
}
