//! The bench behind `raypick bench`: every method on the same rays, side by side in one
//! process, over the scene ladder. Times are medians and p99 of single
//! picks after a warm-up, for the fast methods the medians over rounds
//! ([`repeated_latencies`]), net of the harness's own cost per timed pick
//! (an empty pick measured in the same rounds); ratios are against raypick
//! in the same run.

use std::hint::black_box;
use std::path::Path;
use std::time::Instant;

use raypick::{Kernel, Ray, RayCastSettings};
use serde::Serialize;

use crate::chart::{log_log, Labels, Series};
use crate::models::{shared_meshes, SHARED_MESHES};
use crate::view_space::{pick_view_space, ViewSpaceFlavour};
use crate::workload::{grid_scene, model_scene, RaySet, Workload};

/// One measured (rung, method).
#[derive(Serialize, Clone, Debug)]
pub struct Row {
    /// What was measured: `ladder` for a rung of the procedural teapot
    /// ladder, else the shared model's name ([`SHARED_MESHES`]: `teapot`,
    /// `bunny`, `dragon`; one instance, the identity transform).
    pub scene: &'static str,
    /// Instances in the rung's scene.
    pub instances: usize,
    /// Triangles of its one model.
    pub triangles: usize,
    /// The method measured (`raypick-watertight`, `embree`, ...).
    pub method: &'static str,
    /// The ray set measured ([`RaySet::name`]: `aimed`, `framing`,
    /// `incoherent`).
    pub rays: &'static str,
    /// The fraction of the set's rays that hit something (raypick's answer).
    pub hit_fraction: f64,
    /// Median latency of one pick, ns.
    pub median_ns: f64,
    /// 99th percentile latency, ns.
    pub p99_ns: f64,
    /// ns per ray of a whole pass over the set timed as one (no clock read
    /// per pick), median over rounds, net of the empty pick's: what the
    /// ratios between fast methods use. `NaN` for the brute-force methods.
    pub batch_ns: f64,
    /// BVH build time (model and top level), ms.
    pub build_ms: f64,
    /// BVH and triangle bytes per model triangle (0 for none).
    pub bytes_per_triangle: f64,
    /// Picks timed.
    pub picks: usize,
    /// What the harness itself costs per timed pick (the clock read and the
    /// call), measured as an empty pick in the same rounds and already
    /// subtracted from `median_ns` and `p99_ns`.
    pub harness_ns: f64,
    /// The Cargo profile of the build measured ([`PROFILE`]).
    pub profile: &'static str,
    /// The instruction set raypick's queries ran in (`avx2` or `baseline`).
    pub isa: &'static str,
}

/// The Cargo profile this bench was built in. Figures are meant for the
/// `lto` profile (fat LTO, one codegen unit); `release` is lighter to build
/// and a few per cent slower.
pub const PROFILE: &str = env!("RAYPICK_PROFILE");

/// What a report measured: the build's profile and the queries'
/// instruction set, as the tables' first line says it.
pub fn measured_build() -> String {
    format!(
        "Profile `{PROFILE}`{}, raypick in {} (`RAYPICK_ISA=baseline` forces the baseline).",
        if PROFILE == "lto" {
            ""
        } else {
            " (not `lto`, which the published figures use)"
        },
        raypick::query::InstructionSet::current().name()
    )
}

/// The ladder plus (100, 1e3), so that 1e2 and 1e5 instances of the
/// same model can be compared.
pub(crate) const FULL: [(usize, usize); 7] = [
    (1, 1_000),
    (1, 100_000),
    (1, 1_000_000),
    (100, 1_000),
    (100, 10_000),
    (10_000, 10_000),
    (100_000, 1_000),
];
pub(crate) const QUICK: [(usize, usize); 4] =
    [(1, 1_000), (1, 100_000), (100, 10_000), (10_000, 1_000)];

/// A method under test: a name and a pick. Each pick passes its whole
/// answer through `black_box` before testing it for a hit: the build inlines
/// across crates (fat LTO), and a pick reduced to `is_some()` would let the
/// compiler drop the record it never reads.
struct Method<'a> {
    name: &'static str,
    pick: Box<dyn Fn(&Ray) -> bool + 'a>,
    build_ms: f64,
    bytes_per_triangle: f64,
    /// Cost grows with the scene (view space): measure fewer picks.
    brute_force: bool,
}

/// Median and p99 of single-pick latencies over `rays` (after a warm-up),
/// stopping early once `budget_s` is spent (the brute-force methods, whose
/// picks take milliseconds).
fn latency<T>(
    pick: &dyn Fn(&T) -> bool,
    rays: &[T],
    warmup: usize,
    budget_s: f64,
) -> (f64, f64, usize) {
    for r in rays.iter().cycle().take(warmup) {
        black_box(pick(r));
    }
    let start = Instant::now();
    let mut ns = Vec::with_capacity(rays.len());
    for r in rays {
        let t = Instant::now();
        black_box(pick(r));
        ns.push(t.elapsed().as_nanos() as f64);
        if start.elapsed().as_secs_f64() > budget_s && ns.len() >= 3 {
            break;
        }
    }
    ns.sort_by(f64::total_cmp);
    let at = |q: f64| ns[((ns.len() - 1) as f64 * q).round() as usize];
    (at(0.5), at(0.99), ns.len())
}

/// How many times [`repeated_latencies`] measures every fast method (a
/// round of one method takes a few milliseconds).
const ROUNDS: usize = 15;

/// ns per ray of one pass over `rays` timed as a whole (one clock read
/// before and one after): the cost of a pick without the clock's own cost
/// and granularity, which dominate picks of a few tens of ns.
fn batch_ns<T>(pick: &dyn Fn(&T) -> bool, rays: &[T]) -> f64 {
    let start = Instant::now();
    for r in rays {
        black_box(pick(r));
    }
    start.elapsed().as_nanos() as f64 / rays.len().max(1) as f64
}

/// Median and p99 of single-pick latencies of every method in `picks`, all
/// over the same `rays`, and the ns per ray of a whole pass
/// ([`batch_ns`]): `ROUNDS` rounds, each running every method over all the
/// rays (after its warm-up) in an order that rotates from round to round;
/// per method the median over its rounds of each figure.
/// A round takes milliseconds, so a burst of load from other jobs on this
/// shared machine spoils a round of one method or two, and the median over
/// rounds drops it instead of reporting it as that method's speed.
pub(crate) fn repeated_latencies<T>(
    picks: &[&dyn Fn(&T) -> bool],
    rays: &[T],
    warmup: usize,
) -> Vec<(f64, f64, usize, f64)> {
    let mut rounds = vec![Vec::with_capacity(ROUNDS); picks.len()];
    for round in 0..ROUNDS {
        for i in 0..picks.len() {
            let m = (i + round) % picks.len();
            let (median, p99, n) = latency(picks[m], rays, warmup, f64::INFINITY);
            rounds[m].push((median, p99, n, batch_ns(picks[m], rays)));
        }
    }
    let median = |mut v: Vec<f64>| {
        v.sort_by(f64::total_cmp);
        v[v.len() / 2]
    };
    rounds
        .into_iter()
        .map(|r| {
            let picks = r.iter().map(|x| x.2).sum();
            (
                median(r.iter().map(|x| x.0).collect()),
                median(r.iter().map(|x| x.1).collect()),
                picks,
                median(r.iter().map(|x| x.3).collect()),
            )
        })
        .collect()
}

fn methods(w: &Workload) -> Vec<Method<'_>> {
    let model = &w.scene.models()[0];
    let tris = model.mesh().triangles().len() as f64;
    let build_ms = (w.model_build + w.top_build).as_secs_f64() * 1e3;
    let bytes = model.bvh_bytes() as f64 / tris;
    let engine = |name, kernel| Method {
        name,
        pick: Box::new(move |r: &Ray| {
            black_box(
                w.scene
                    .cast_ray(r, &RayCastSettings::default().with_kernel(kernel)),
            )
            .is_some()
        }),
        build_ms,
        bytes_per_triangle: bytes,
        brute_force: false,
    };
    // The same closest hit without the surface record: like with Embree's
    // bare answer.
    let bare = Method {
        name: "raypick-bare",
        pick: Box::new(move |r: &Ray| {
            black_box(w.scene.cast_ray_bare(r, &RayCastSettings::default())).is_some()
        }),
        build_ms,
        bytes_per_triangle: bytes,
        brute_force: false,
    };
    let view = |name, flavour| Method {
        name,
        pick: Box::new(move |r: &Ray| {
            black_box(pick_view_space(&w.scene, &w.camera, r, flavour)).is_some()
        }),
        build_ms: 0.0,
        bytes_per_triangle: 0.0,
        brute_force: true,
    };
    #[allow(unused_mut)]
    let mut methods = vec![
        engine("raypick-mt", Kernel::MollerTrumbore),
        engine("raypick-watertight", Kernel::Watertight),
        bare,
        view("view-naive", ViewSpaceFlavour::Naive),
        view("view-relative", ViewSpaceFlavour::CameraRelative),
    ];
    #[cfg(feature = "embree")]
    {
        use crate::embree::EmbreeLayout;
        // One-instance scenes are also measured flat, as an Embree user
        // picking one mesh builds them.
        let mut layouts = vec![(EmbreeLayout::Instanced, ["embree", "embree-hit"])];
        if w.scene.instances().count() == 1 {
            layouts.push((EmbreeLayout::Flat, ["embree-flat", "embree-flat-hit"]));
        }
        for (layout, names) in layouts {
            methods.extend(embree_methods(w, layout, names, tris));
        }
    }
    // tinybvh is a single-mesh reference: one-instance scenes only.
    #[cfg(feature = "tinybvh")]
    if w.scene.instances().count() == 1 {
        methods.extend(tinybvh_methods(w, tris));
    }
    methods
}

/// tinybvh's own answer (its best layout on this CPU, over the scene
/// flattened to world space: ids, `t`, `u`, `v`, no normal, so a little
/// less than raypick's bare `RayHit`), and that answer completed into our
/// full `Hit` (the normal from its world-space triangle, then the record
/// raypick completes). None when tinybvh cannot build the scene or this CPU
/// runs none of its layouts.
#[cfg(feature = "tinybvh")]
fn tinybvh_methods(w: &Workload, tris: f64) -> Vec<Method<'_>> {
    let Ok(tiny) = crate::tinybvh::TinyBvhScene::try_new(&w.scene) else {
        return Vec::new();
    };
    let build_ms = tiny.build_time().as_secs_f64() * 1e3;
    let bytes_per_triangle = tiny.bytes() as f64 / tris;
    let tiny = std::rc::Rc::new(tiny);
    let bare = tiny.clone();
    vec![
        Method {
            name: "tinybvh",
            pick: Box::new(move |r: &Ray| black_box(bare.cast_ray(r, f32::INFINITY)).is_some()),
            build_ms,
            bytes_per_triangle,
            brute_force: false,
        },
        Method {
            name: "tinybvh-hit",
            pick: Box::new(move |r: &Ray| {
                black_box(tiny.cast_ray_hit(&w.scene, r, f32::INFINITY)).is_some()
            }),
            build_ms,
            bytes_per_triangle,
            brute_force: false,
        },
    ]
}

/// Embree's bare answer and that answer completed into the same `Hit` as
/// ours (point, normals, UV, frame): like with like. None when Embree
/// cannot build the scene.
#[cfg(feature = "embree")]
fn embree_methods<'a>(
    w: &'a Workload,
    layout: crate::embree::EmbreeLayout,
    [bare_name, hit_name]: [&'static str; 2],
    tris: f64,
) -> Vec<Method<'a>> {
    let Ok(embree) = crate::embree::EmbreeScene::try_new_with(
        &w.scene,
        crate::embree::EmbreeQuality::Medium,
        layout,
    ) else {
        return Vec::new();
    };
    let b = embree.build_time();
    let build_ms = (b.models + b.top).as_secs_f64() * 1e3;
    let bytes_per_triangle = embree.bytes().map_or(f64::NAN, |b| b as f64 / tris);
    let embree = std::rc::Rc::new(embree);
    let bare = embree.clone();
    vec![
        Method {
            name: bare_name,
            pick: Box::new(move |r: &Ray| {
                black_box(bare.cast_ray(r, 0.0, f32::INFINITY)).is_some()
            }),
            build_ms,
            bytes_per_triangle,
            brute_force: false,
        },
        Method {
            name: hit_name,
            pick: Box::new(move |r: &Ray| {
                black_box(embree.cast_ray_hit(&w.scene, r, 0.0, f32::INFINITY)).is_some()
            }),
            build_ms,
            bytes_per_triangle,
            brute_force: false,
        },
    ]
}

/// Which ladder [`run`] measures.
#[derive(Clone, Copy, Debug, Default)]
pub struct BenchConfig {
    /// A reduced ladder and fewer picks: seconds instead of minutes.
    pub quick: bool,
    /// After the ladder, the shared real models ([`SHARED_MESHES`]), each
    /// as one mesh in a scene of one instance with the identity transform,
    /// with [`MODEL_PICKS`] rays per set whether `quick` or not.
    pub models: bool,
}

/// Rays per set on the shared models (about two seconds a model).
pub const MODEL_PICKS: usize = 3000;

impl BenchConfig {
    /// The rungs [`run`] measures, in order: (instances, triangles per
    /// model).
    pub fn ladder(&self) -> &'static [(usize, usize)] {
        if self.quick {
            &QUICK
        } else {
            &FULL
        }
    }

    /// How many scenes [`run`] measures: the ladder's rungs and the shared
    /// models (whether or not their folder turns out to be there).
    pub fn scenes(&self) -> usize {
        self.ladder().len() + if self.models { SHARED_MESHES.len() } else { 0 }
    }
}

/// Rays per second of one rung's batch.
#[derive(Clone, Copy, Debug, Serialize)]
pub struct Throughput {
    /// What was measured ([`Row::scene`]).
    pub scene: &'static str,
    /// Instances in the rung's scene.
    pub instances: usize,
    /// Triangles of its one model.
    pub triangles: usize,
    /// Rays per second on one thread.
    pub one_thread: f64,
    /// Rays per second on all threads.
    pub all_threads: f64,
    /// How many threads that was.
    pub threads: usize,
}

/// What [`run`] measured: every (rung, method) and each rung's throughput.
#[derive(Clone, Debug, Default)]
pub struct BenchReport {
    /// One row per (rung, method), in measurement order.
    pub rows: Vec<Row>,
    /// One per rung.
    pub throughput: Vec<Throughput>,
}

/// Measures every method on the ladder and then, with `models`, on the
/// shared real models, calling `on_row` as each row is measured (for JSON
/// lines and progress). Where the models folder is absent the models are
/// skipped with a notice; an error where it is required
/// (`RAYPICK_REQUIRE_MODELS=1`) or a model does not load.
pub fn run(config: &BenchConfig, mut on_row: impl FnMut(&Row)) -> Result<BenchReport, String> {
    let (picks, warmup) = if config.quick {
        (500, 100)
    } else {
        (3000, 500)
    };
    // Loaded first, so that a missing or broken models folder is reported
    // before minutes of the ladder.
    let models = if config.models {
        shared_meshes()?
    } else {
        Vec::new()
    };
    let mut report = BenchReport::default();
    for &(instances, triangles) in config.ladder() {
        let w = grid_scene(instances, triangles, 1);
        measure_scene(&w, "ladder", picks, warmup, &mut report, &mut on_row);
    }
    for (name, mesh) in models {
        let w = model_scene(mesh, raypick::BvhPreset::default());
        measure_scene(&w, name, MODEL_PICKS, 500, &mut report, &mut on_row);
    }
    Ok(report)
}

/// Every method on every ray set of `w` (`picks` rays a set, `warmup`
/// picks before each timed pass), and its throughput, added to `report`
/// under the scene name `scene`.
fn measure_scene(
    w: &Workload,
    scene: &'static str,
    picks: usize,
    warmup: usize,
    report: &mut BenchReport,
    on_row: &mut impl FnMut(&Row),
) {
    let instances = w.scene.instances().count();
    let tris = w.scene.models()[0].mesh().triangles().len();
    let methods = methods(w);
    for set in RaySet::ALL {
        let rays = set.rays(w, picks, 2);
        let settings = RayCastSettings::default();
        let hits = rays
            .iter()
            .filter(|r| w.scene.cast_ray_bare(r, &settings).is_some())
            .count();
        // First an empty pick: what the timing itself costs (a clock
        // read and the call through `dyn Fn`, about 20 ns here),
        // measured in the same rounds as the methods and subtracted
        // from each.
        let empty = |_: &Ray| false;
        let fast: Vec<&dyn Fn(&Ray) -> bool> = std::iter::once(&empty as &dyn Fn(&Ray) -> bool)
            .chain(methods.iter().filter(|m| !m.brute_force).map(|m| &*m.pick))
            .collect();
        let mut fast_latencies = repeated_latencies(&fast, &rays, warmup).into_iter();
        let (harness_ns, _, _, harness_batch) = fast_latencies.next().expect("the empty pick");
        for m in &methods {
            // The brute-force baselines take milliseconds a pick: only
            // on the aimed rays they were built to compare.
            let (median_ns, p99_ns, n, batch) = match (m.brute_force, set) {
                (false, _) => fast_latencies.next().expect("one per fast method"),
                (true, RaySet::Aimed) => {
                    let (median, p99, n) = latency(&*m.pick, &rays, 1, 2.0);
                    (median, p99, n, f64::NAN)
                }
                (true, _) => continue,
            };
            let row = Row {
                scene,
                instances,
                triangles: tris,
                method: m.name,
                rays: set.name(),
                hit_fraction: hits as f64 / rays.len().max(1) as f64,
                median_ns: (median_ns - harness_ns).max(0.0),
                p99_ns: (p99_ns - harness_ns).max(0.0),
                // NaN (not measured) stays NaN: `f64::max` would make it 0.
                batch_ns: if batch.is_nan() {
                    batch
                } else {
                    (batch - harness_batch).max(0.0)
                },
                build_ms: m.build_ms,
                bytes_per_triangle: m.bytes_per_triangle,
                picks: n,
                harness_ns,
                profile: PROFILE,
                isa: raypick::query::InstructionSet::current().name(),
            };
            on_row(&row);
            report.rows.push(row);
        }
    }
    let rays = RaySet::Aimed.rays(w, picks, 2);
    let (one_thread, all_threads, threads) = batch_throughput(w, &rays);
    report.throughput.push(Throughput {
        scene,
        instances,
        triangles: tris,
        one_thread,
        all_threads,
        threads,
    });
}

impl BenchReport {
    /// The Markdown tables: every row, the ratios per rung, the throughput.
    pub fn table(&self) -> String {
        render_table(&self.rows, &self.throughput)
    }

    /// Latency against instanced triangles on the ladder, log–log, one line
    /// per method, as SVG.
    pub fn write_chart(&self, path: &Path) -> Result<(), String> {
        draw_chart(&self.rows, path)
    }
}

/// Rays per second casting every ray, one thread and all threads.
fn batch_throughput(w: &Workload, rays: &[Ray]) -> (f64, f64, usize) {
    let settings = RayCastSettings::default();
    let cast = |rays: &[Ray]| {
        for r in rays {
            black_box(w.scene.cast_ray(r, &settings));
        }
    };
    // Enough repetitions for about 0.2 s on one thread, so thread start-up
    // does not dominate the all-threads figure.
    let start = Instant::now();
    cast(rays);
    let once = start.elapsed().as_secs_f64().max(1e-9);
    let reps = ((0.2 / once).ceil() as usize).clamp(1, 1000);
    let batch: Vec<Ray> = rays
        .iter()
        .copied()
        .cycle()
        .take(rays.len() * reps)
        .collect();
    let start = Instant::now();
    cast(&batch);
    let one = batch.len() as f64 / start.elapsed().as_secs_f64();
    let threads = std::thread::available_parallelism().map_or(1, |n| n.get());
    let start = Instant::now();
    std::thread::scope(|s| {
        for chunk in batch.chunks(batch.len().div_ceil(threads)) {
            s.spawn(move || cast(chunk));
        }
    });
    let all = batch.len() as f64 / start.elapsed().as_secs_f64();
    (one, all, threads)
}

fn render_table(rows: &[Row], throughput: &[Throughput]) -> String {
    let mut s = format!("{}\n\n", measured_build());
    s += "| scene | instances | triangles/model | rays (hit %) | method | median ns | p99 ns | batch ns/ray | × raypick-watertight | build ms | BVH+tri bytes/tri |\n|---|---:|---:|---|---|---:|---:|---:|---:|---:|---:|\n";
    for r in rows {
        let base = rows
            .iter()
            .find(|b| {
                b.scene == r.scene
                    && b.instances == r.instances
                    && b.triangles == r.triangles
                    && b.rays == r.rays
                    && b.method == "raypick-watertight"
            })
            .map_or(f64::NAN, |b| b.median_ns);
        s += &format!(
            "| {} | {} | {} | {} ({:.0} %) | {} | {:.0} | {:.0} | {} | {:.2} | {:.1} | {} |\n",
            r.scene,
            r.instances,
            r.triangles,
            r.rays,
            100.0 * r.hit_fraction,
            r.method,
            r.median_ns,
            r.p99_ns,
            if r.batch_ns.is_nan() {
                "-".into()
            } else {
                format!("{:.0}", r.batch_ns)
            },
            r.median_ns / base,
            r.build_ms,
            if r.bytes_per_triangle > 0.0 {
                format!("{:.1}", r.bytes_per_triangle)
            } else {
                "-".into()
            }
        );
    }
    let harness = rows.iter().map(|r| r.harness_ns);
    let (lo, hi) = (
        harness.clone().fold(f64::INFINITY, f64::min),
        harness.fold(0.0, f64::max),
    );
    s += &format!(
        "\nLatencies are net of the harness's own cost per timed pick (a clock read and a call; an empty pick in the same rounds): {lo:.0}–{hi:.0} ns over the rungs.\n"
    );
    s += "\nThe view-space speedups are ratios of single-pick medians; the Embree ratios are of batch ns per ray, against Embree's faster layout per rung (flat or instanced): under 1, raypick is faster.\n";
    // tinybvh's columns only where it was measured (feature `tinybvh`).
    let tiny = rows.iter().any(|r| r.method == "tinybvh");
    #[cfg(feature = "tinybvh")]
    if tiny {
        s += &tinybvh_note();
    }
    s += "\n| scene | instances | triangles/model | instanced triangles | rays | speedup over view-relative | speedup over view-naive | raypick-bare / embree | raypick-watertight / embree-hit |";
    s += if tiny {
        " raypick-bare / tinybvh | raypick-watertight / tinybvh-hit |\n|---|---:|---:|---:|---|---:|---:|---:|---:|---:|---:|\n"
    } else {
        "\n|---|---:|---:|---:|---|---:|---:|---:|---:|\n"
    };
    let mut rungs: Vec<(&str, usize, usize, &str)> = rows
        .iter()
        .map(|r| (r.scene, r.instances, r.triangles, r.rays))
        .collect();
    rungs.dedup();
    for (scene, i, t, rays) in rungs {
        let row = |m: &str| {
            rows.iter().find(|r| {
                r.scene == scene
                    && r.instances == i
                    && r.triangles == t
                    && r.rays == rays
                    && r.method == m
            })
        };
        let median = |m: &str| row(m).map(|r| r.median_ns);
        let batch = |m: &str| row(m).map(|r| r.batch_ns);
        let faster = |a: Option<f64>, b: Option<f64>| match (a, b) {
            (Some(a), Some(b)) => Some(a.min(b)),
            (a, b) => a.or(b),
        };
        let ratio = |a: Option<f64>, b: Option<f64>| match (a, b) {
            (Some(a), Some(b)) => format!("{:.2}", a / b),
            _ => "-".into(),
        };
        let base = median("raypick-watertight");
        s += &format!(
            "| {scene} | {i} | {t} | {} | {rays} | {} | {} | {} | {} |",
            i * t,
            ratio(median("view-relative"), base),
            ratio(median("view-naive"), base),
            ratio(
                batch("raypick-bare"),
                faster(batch("embree"), batch("embree-flat"))
            ),
            ratio(
                batch("raypick-watertight"),
                faster(batch("embree-hit"), batch("embree-flat-hit"))
            )
        );
        if tiny {
            s += &format!(
                " {} | {} |",
                ratio(batch("raypick-bare"), batch("tinybvh")),
                ratio(batch("raypick-watertight"), batch("tinybvh-hit"))
            );
        }
        s += "\n";
    }
    s += "\n| scene | instances | triangles/model | rays/s, 1 thread | rays/s, all threads | threads |\n|---|---:|---:|---:|---:|---:|\n";
    for t in throughput {
        s += &format!(
            "| {} | {} | {} | {:.0} | {:.0} | {} |\n",
            t.scene, t.instances, t.triangles, t.one_thread, t.all_threads, t.threads
        );
    }
    s
}

/// What the tinybvh rows measured: the layout this CPU ran.
#[cfg(feature = "tinybvh")]
fn tinybvh_note() -> String {
    let layout = crate::tinybvh::TinyBvhLayout::best().map_or("no layout".into(), |l| {
        format!("{} ({})", l.name(), l.isa())
    });
    format!(
        "\ntinybvh 1.6.7 ran {layout} on the one-instance scenes, over the mesh moved to world space (one-thread build; bytes are its node and leaf data); its ratios are of batch ns per ray, measured in the same rounds.\n"
    )
}

/// Latency against instanced triangles on the ladder, log–log, one line
/// per method.
fn draw_chart(rows: &[Row], path: &Path) -> Result<(), String> {
    use plotters::prelude::*;
    let err = |e: &dyn std::fmt::Display| format!("{}: {e}", path.display());
    let root = SVGBackend::new(path, (900, 600)).into_drawing_area();
    root.fill(&WHITE).map_err(|e| err(&e))?;
    let mut names: Vec<&str> = rows.iter().map(|r| r.method).collect();
    names.sort();
    names.dedup();
    let series: Vec<Series> = names
        .iter()
        .map(|name| {
            let mut points: Vec<(f64, f64)> = rows
                .iter()
                .filter(|r| {
                    r.method == *name && r.scene == "ladder" && r.rays == RaySet::Aimed.name()
                })
                .map(|r| ((r.instances * r.triangles) as f64, r.median_ns))
                .collect();
            points.sort_by(|a, b| a.0.total_cmp(&b.0));
            Series::new(*name, points)
        })
        .collect();
    let labels = Labels {
        caption: "pick latency (median, aimed rays) vs instanced triangles",
        x_desc: "instances × triangles per model",
        y_desc: "ns per pick",
        legend: plotters::chart::SeriesLabelPosition::UpperLeft,
    };
    log_log(&root, &labels, &series).map_err(|e| err(&e))?;
    root.present().map_err(|e| err(&e))
}

#[cfg(test)]
mod tests {
    use super::*;
    use glam::Vec3;

    /// A shared model's rows: every fast method on every ray set, the
    /// brute-force ones on aimed rays only, all under the model's name with
    /// its one instance and triangle count, the aimed rays all hitting (a
    /// convex mesh seen from outside), and the ratio table naming it.
    #[test]
    fn a_model_scene_gives_a_row_per_method_and_ray_set() {
        let mesh = crate::meshes::icosphere(2, 1.0, Vec3::new(5.0, 0.0, -1.0));
        let triangles = mesh.triangles().len();
        let w = model_scene(mesh, raypick::BvhPreset::default());
        let mut report = BenchReport::default();
        let mut seen = 0;
        measure_scene(&w, "sphere", 40, 5, &mut report, &mut |_| seen += 1);
        assert_eq!(seen, report.rows.len());
        let fast = methods(&w).iter().filter(|m| !m.brute_force).count();
        assert_eq!(report.rows.len(), 3 * fast + 2);
        for r in &report.rows {
            assert_eq!(
                (r.scene, r.instances, r.triangles),
                ("sphere", 1, triangles)
            );
            let brute = r.method.starts_with("view-");
            assert_eq!(r.batch_ns.is_nan(), brute, "{r:?}");
            assert!(!brute || r.rays == "aimed", "{r:?}");
            assert!(r.median_ns.is_finite() && r.build_ms >= 0.0, "{r:?}");
            if r.rays == "aimed" {
                assert_eq!(r.hit_fraction, 1.0, "{r:?}");
            }
        }
        for set in RaySet::ALL {
            assert!(report
                .rows
                .iter()
                .any(|r| r.rays == set.name() && r.method == "raypick-bare"));
        }
        assert_eq!(report.throughput.len(), 1);
        assert_eq!(report.throughput[0].scene, "sphere");
        let table = report.table();
        assert!(table.contains("| sphere | 1 |"), "{table}");
    }
}
