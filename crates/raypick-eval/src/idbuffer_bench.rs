//! The ID buffer's passes against ray picking on the bench ladder (the
//! scenes of [`crate::workload::grid_scene`] at the sizes `raypick bench`
//! measures), in the same run: one pick at a pixel (the ray through it
//! against the 1×1 pass), with and without the full record, and a whole
//! 800×600 frame (a ray through every pixel centre against the frame
//! pass), with the memory each holds and how often the two picks agree.
//! Behind `raypick idbuffer --bench`.

use std::hint::black_box;
use std::time::Instant;

use glam::Vec2;
use raypick::idbuffer::IdBufferSettings;
use raypick::{Camera, RayCastSettings, Scene};
use serde::Serialize;

use crate::bench::{repeated_latencies, FULL, QUICK};
use crate::idbuffer::{explain, Cause};
use crate::workload::{camera_rays, grid_scene};

/// The frame measured.
pub const FRAME: (u32, u32) = (800, 600);

/// Which ladder [`run`] measures.
#[derive(Clone, Copy, Debug, Default)]
pub struct IdBenchConfig {
    /// A reduced ladder and fewer picks and frames: under a minute.
    pub quick: bool,
}

impl IdBenchConfig {
    /// The rungs [`run`] measures, in order: (instances, triangles per
    /// model).
    pub fn ladder(&self) -> &'static [(usize, usize)] {
        if self.quick {
            &QUICK
        } else {
            &FULL
        }
    }
}

/// One measured (rung, method).
#[derive(Clone, Debug, Serialize)]
pub struct IdBenchRow {
    /// Instances in the rung's scene.
    pub instances: usize,
    /// Triangles of its one model.
    pub triangles: usize,
    /// `ray-pick`, `ray-pick-bare`, `id-1x1`, `id-1x1-bare`, `ray-frame`,
    /// `id-frame`.
    pub method: &'static str,
    /// What one timing covers: `pick` or `frame` (800×600).
    pub unit: &'static str,
    /// Median ns per pick or frame (picks net of the harness's own cost).
    pub median_ns: f64,
    /// 99th percentile ns per pick; for frames the slowest run.
    pub p99_ns: f64,
    /// Picks or frames timed.
    pub runs: usize,
    /// Bytes the method holds beyond the scene: for picks by rays, the
    /// model's BVH and packets; for frames of the ID buffer, the buffer.
    pub bytes: usize,
    /// For the 1×1 pass: the picks whose (instance, triangle) is not the
    /// ray pick's, explained ([`explain`]).
    pub differences: Option<Differences>,
}

/// Picks where the 1×1 pass and the ray pick differ, by cause.
#[derive(Clone, Copy, Debug, Default, Serialize)]
pub struct Differences {
    /// Picks compared.
    pub picks: usize,
    /// Differences within rounding distance of an edge.
    pub edges: usize,
    /// Differences at depth ties.
    pub depth_ties: usize,
    /// Differences not explained (a defect).
    pub unexplained: usize,
}

/// What [`run`] measured.
#[derive(Clone, Debug, Default)]
pub struct IdBenchReport {
    /// In measurement order.
    pub rows: Vec<IdBenchRow>,
}

/// Pixel positions of the bench's camera rays (they start at the eye, so
/// any point on one projects to its pixel) that fall inside the frame.
fn pixels(scene: &Scene, camera: &Camera, n: usize) -> Vec<Vec2> {
    let (w, h) = FRAME;
    camera_rays(scene, camera, n, 2)
        .iter()
        .filter_map(|r| camera.project(r.at(1.0), w, h))
        .filter(|p| p.x >= 0.0 && p.y >= 0.0 && p.x < w as f32 && p.y < h as f32)
        .collect()
}

/// A pick at a pixel position, timed by the bench.
type Pick<'a> = dyn Fn(&Vec2) -> bool + 'a;

/// ns `f` takes once.
fn time_ns(f: impl FnOnce()) -> f64 {
    let start = Instant::now();
    f();
    start.elapsed().as_nanos() as f64
}

/// Measures every rung, calling `on_row` as each row is measured.
pub fn run(config: &IdBenchConfig, mut on_row: impl FnMut(&IdBenchRow)) -> IdBenchReport {
    let ladder = config.ladder();
    let (picks, warmup, frames) = if config.quick {
        (300, 50, 2)
    } else {
        (2000, 200, 3)
    };
    let (w, h) = FRAME;
    let mut report = IdBenchReport::default();
    for &(instances, triangles) in ladder {
        let work = grid_scene(instances, triangles, 1);
        let (scene, camera) = (&work.scene, &work.camera);
        let model = &scene.models()[0];
        let tris = model.mesh().triangles().len();
        let at = pixels(scene, camera, picks);
        let rays = RayCastSettings::default();
        let ids = IdBufferSettings::default();
        let bare_ids = ids.with_barycentrics(false);
        let ray_at = |p: &Vec2| camera.ray_through_pixel(p.x, p.y, w, h);
        let empty = |_: &Vec2| false;
        let ray_pick = |p: &Vec2| black_box(scene.cast_ray(&ray_at(p), &rays)).is_some();
        let ray_bare = |p: &Vec2| black_box(scene.cast_ray_bare(&ray_at(p), &rays)).is_some();
        let id_pick = |p: &Vec2| {
            let hit = scene
                .pick_id(camera, p.x, p.y, w, h, &ids)
                .and_then(|px| px.ray_hit(scene, &ray_at(p)))
                .and_then(|r| scene.complete_hit(&r));
            black_box(hit).is_some()
        };
        let id_bare =
            |p: &Vec2| black_box(scene.pick_id(camera, p.x, p.y, w, h, &bare_ids)).is_some();
        let methods: [(&'static str, &Pick); 5] = [
            ("", &empty),
            ("ray-pick", &ray_pick),
            ("ray-pick-bare", &ray_bare),
            ("id-1x1", &id_pick),
            ("id-1x1-bare", &id_bare),
        ];
        let fns: Vec<&Pick> = methods.iter().map(|m| m.1).collect();
        let latencies = repeated_latencies(&fns, &at, warmup);
        let harness = latencies[0].0;
        // The two picks compared, every difference explained.
        let mut differ = Differences {
            picks: at.len(),
            ..Differences::default()
        };
        for p in &at {
            let ray = scene
                .cast_ray_bare(&ray_at(p), &rays)
                .map(|h| (h.instance, h.triangle));
            let id = scene
                .pick_id(camera, p.x, p.y, w, h, &bare_ids)
                .map(|px| (px.instance, px.triangle));
            if ray != id {
                match explain(scene, camera, FRAME, p.as_dvec2(), [ray, id], &rays) {
                    Cause::Edge { .. } => differ.edges += 1,
                    Cause::DepthTie { .. } => differ.depth_ties += 1,
                    Cause::Unexplained => differ.unexplained += 1,
                }
            }
        }
        let mut push = |row: IdBenchRow| {
            on_row(&row);
            report.rows.push(row);
        };
        for ((name, _), (median, p99, n, _)) in methods.iter().zip(&latencies).skip(1) {
            push(IdBenchRow {
                instances,
                triangles: tris,
                method: name,
                unit: "pick",
                median_ns: (median - harness).max(0.0),
                p99_ns: (p99 - harness).max(0.0),
                runs: *n,
                bytes: if name.starts_with("ray") {
                    model.bvh_bytes()
                } else {
                    0
                },
                differences: name.starts_with("id").then_some(differ),
            });
        }
        // Frames, alternating: a ray through every pixel centre, and the
        // frame pass with barycentrics.
        let ray_frame = || {
            for y in 0..h {
                for x in 0..w {
                    let ray = camera.ray_through_pixel(x as f32 + 0.5, y as f32 + 0.5, w, h);
                    black_box(scene.cast_ray_bare(&ray, &rays));
                }
            }
        };
        let mut bytes = 0;
        let (mut ray_ns, mut id_ns) = (Vec::new(), Vec::new());
        for _ in 0..frames {
            ray_ns.push(time_ns(ray_frame));
            id_ns.push(time_ns(|| {
                bytes = black_box(scene.render_ids(camera, w, h, &ids)).bytes()
            }));
        }
        for (name, mut ns, bytes) in [
            ("ray-frame", ray_ns, model.bvh_bytes()),
            ("id-frame", id_ns, bytes),
        ] {
            ns.sort_by(f64::total_cmp);
            push(IdBenchRow {
                instances,
                triangles: tris,
                method: name,
                unit: "frame",
                median_ns: ns[(ns.len() - 1) / 2],
                p99_ns: ns[ns.len() - 1],
                runs: ns.len(),
                bytes,
                differences: None,
            });
        }
    }
    report
}

impl IdBenchReport {
    /// The Markdown table: every row, with each pick's and frame's ratio
    /// to the ray method in the same run.
    pub fn table(&self) -> String {
        let mut s = String::from(
            "| instances | triangles/model | method | per | median | p99 / slowest | × ray | bytes | differ from the ray (edge / tie / unexplained) |\n|---:|---:|---|---|---:|---:|---:|---:|---|\n",
        );
        let time = |ns: f64| {
            if ns >= 1e6 {
                format!("{:.1} ms", ns / 1e6)
            } else if ns >= 1e4 {
                format!("{:.1} µs", ns / 1e3)
            } else {
                format!("{ns:.0} ns")
            }
        };
        for r in &self.rows {
            let base_name = match r.method {
                "id-1x1" => "ray-pick",
                "id-1x1-bare" => "ray-pick-bare",
                "id-frame" => "ray-frame",
                other => other,
            };
            let base = self
                .rows
                .iter()
                .find(|b| {
                    b.instances == r.instances
                        && b.triangles == r.triangles
                        && b.method == base_name
                })
                .map_or(f64::NAN, |b| b.median_ns);
            s += &format!(
                "| {} | {} | {} | {} | {} | {} | {:.2} | {} | {} |\n",
                r.instances,
                r.triangles,
                r.method,
                r.unit,
                time(r.median_ns),
                time(r.p99_ns),
                r.median_ns / base,
                if r.bytes > 0 {
                    r.bytes.to_string()
                } else {
                    "-".into()
                },
                r.differences.map_or("-".into(), |d| format!(
                    "{} of {} ({} / {} / {})",
                    d.edges + d.depth_ties + d.unexplained,
                    d.picks,
                    d.edges,
                    d.depth_ties,
                    d.unexplained
                )),
            );
        }
        s += &format!(
            "\nFrames are {}×{}, one thread; a ray frame casts the bare pick through every pixel centre. Picks are at the pixel positions of the bench's camera rays, net of the harness's own cost.\n",
            FRAME.0, FRAME.1
        );
        s
    }
}
