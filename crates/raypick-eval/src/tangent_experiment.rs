//! The tangent experiment behind `raypick accuracy --tangents`: every
//! tangent method against exact answers on analytic surfaces
//! ([`crate::surfaces`]) and on the built-in teapot's Bezier patches
//! ([`raypick::shapes::eval_patch`]), at resolutions each twice as fine; a
//! Markdown table, the convergence per halving, the targets, and
//! `tangents.svg` (error against resolution, log–log, one line per method,
//! one panel per surface).

use crate::surfaces::{
    collapsed_uv_strip, jittered_torus, mirrored_uv_torus, torus, torus_sheared_uv, uv_sphere,
    Surface, SurfaceMesh,
};
use crate::tangent_accuracy::{
    tangent_accuracy, tangent_accuracy_with, TangentAccuracy, TangentErrorStats,
};
use glam::Vec3;
use raypick::shapes::{eval_patch, tessellate_teapot};
use raypick::TangentMethod;
use serde::Serialize;

use crate::chart::{log_log, Labels, Series};

/// Random interior points per triangle on the analytic surfaces.
const POINTS_PER_TRIANGLE: usize = 4;
/// Seed of the jitter and of the sample points.
const SEED: u64 = 0x7A46_0003;
/// Errors below this are drawn at it: a log axis cannot show an exact 0°
/// (MikkTSpace is exact by symmetry on the regular tori).
const CHART_FLOOR_DEG: f64 = 1e-4;

/// The surfaces measured. `failure`: a mesh built to break methods (mirror
/// lines, collapsed UVs), whose default-method NaN and wrong-handedness
/// counts are targets.
#[derive(Clone, Copy, PartialEq)]
enum Case {
    Sphere,
    Torus,
    ShearedTorus,
    JitteredTorus,
    MirroredTorus,
    CollapsedStrip,
    Teapot,
}

impl Case {
    const ALL: [Case; 7] = [
        Case::Sphere,
        Case::Torus,
        Case::ShearedTorus,
        Case::JitteredTorus,
        Case::MirroredTorus,
        Case::CollapsedStrip,
        Case::Teapot,
    ];

    fn name(self) -> &'static str {
        match self {
            Case::Sphere => "UV sphere",
            Case::Torus => "torus",
            Case::ShearedTorus => "sheared-UV torus",
            Case::JitteredTorus => "jittered torus",
            Case::MirroredTorus => "mirrored-UV torus",
            Case::CollapsedStrip => "collapsed-UV strip",
            Case::Teapot => "teapot patches",
        }
    }

    fn x_desc(self) -> &'static str {
        match self {
            Case::Teapot => "quads per patch side",
            _ => "cells along u",
        }
    }

    fn failure(self) -> bool {
        matches!(
            self,
            Case::Sphere | Case::MirroredTorus | Case::CollapsedStrip
        )
    }

    /// The resolution ladder: `k` doubles each step (cells along `v`, or
    /// quads per patch side for the teapot).
    fn ladder(self, quick: bool) -> &'static [usize] {
        match (self, quick) {
            (Case::Teapot, false) => &[4, 8, 16, 32],
            (Case::Teapot, true) => &[4, 8, 16],
            (_, false) => &[8, 16, 32, 64],
            (_, true) => &[8, 16, 32],
        }
    }
}

/// One rung of a ladder: the mesh, its label, its cells along the finer
/// direction, and for the teapot the patch of each vertex.
struct Rung {
    mesh: SurfaceMesh,
    label: String,
    cells: usize,
    patches: Option<Vec<u16>>,
}

impl Case {
    /// The mesh at rung `k` (cells along `v`, `2k` along `u`; `3k` cells for
    /// the strip; `k × k` quads per patch for the teapot).
    fn rung(self, k: usize) -> Rung {
        let grid = |mesh: SurfaceMesh| Rung {
            mesh,
            label: format!("{}×{k}", 2 * k),
            cells: 2 * k,
            patches: None,
        };
        match self {
            Case::Sphere => grid(uv_sphere(2 * k, k)),
            Case::Torus => grid(torus(2 * k, k, 1.0, 0.4)),
            Case::ShearedTorus => grid(torus_sheared_uv(2 * k, k, 1.0, 0.4, 0.5)),
            Case::JitteredTorus => grid(jittered_torus(2 * k, k, SEED)),
            Case::MirroredTorus => grid(mirrored_uv_torus(2 * k, k)),
            Case::CollapsedStrip => Rung {
                mesh: collapsed_uv_strip(3 * k),
                label: format!("{}×1", 3 * k),
                cells: 3 * k,
                patches: None,
            },
            Case::Teapot => {
                let (mesh, patches) = teapot_surface(k);
                Rung {
                    mesh,
                    label: format!("n = {k}"),
                    cells: k,
                    patches: Some(patches),
                }
            }
        }
    }
}

/// The teapot tessellated with `n × n` quads per patch, with the exact
/// per-vertex answers of [`raypick::TeapotMesh`] (`normalize(∂P/∂s)`,
/// `w = +1`: the patch frame is right-handed everywhere), and the patch of
/// each vertex. Vertices on a collapsed patch edge (knob apex, bottom
/// centre), where `∂P/∂s = 0` and only a limit direction exists, are not
/// interior.
///
/// `surface` is a placeholder: [`SurfaceMesh::eval`] is never called on this
/// mesh ([`measure`] gives [`tangent_accuracy_with`] the patches' own
/// [`eval_patch`] as the exact answer).
fn teapot_surface(n: usize) -> (SurfaceMesh, Vec<u16>) {
    let t = tessellate_teapot(n);
    let interior = t
        .uvs
        .iter()
        .zip(&t.patch_of_vertex)
        .map(|(uv, &patch)| eval_patch(usize::from(patch), uv.x, uv.y).1 != Vec3::ZERO)
        .collect();
    let corner_params = t
        .triangles
        .iter()
        .map(|tri| tri.map(|i| t.uvs[i as usize]))
        .collect();
    let mesh = SurfaceMesh {
        surface: Surface::Sphere,
        exact_tangents: t
            .tangents_exact
            .iter()
            .map(|d| d.normalize_or_zero())
            .collect(),
        exact_handedness: vec![1.0; t.positions.len()],
        params: t.uvs.clone(),
        corner_params,
        interior,
        positions: t.positions,
        normals: t.normals,
        uvs: t.uvs,
        triangles: t.triangles,
    };
    (mesh, t.patch_of_vertex)
}

/// One method on one rung.
fn measure(rung: &Rung, method: TangentMethod) -> TangentAccuracy {
    match &rung.patches {
        None => tangent_accuracy(&rung.mesh, method, POINTS_PER_TRIANGLE, SEED),
        // The teapot's exact ∂P/∂s is its patch's at the interpolated (s, t)
        // (the UVs are the patch parameters; the frame is right-handed).
        Some(patches) => {
            tangent_accuracy_with(&rung.mesh, method, POINTS_PER_TRIANGLE, SEED, |tri, st| {
                let patch = usize::from(patches[rung.mesh.triangles[tri][0] as usize]);
                (eval_patch(patch, st.x, st.y).1.normalize_or_zero(), 1.0)
            })
        }
    }
}

/// [`TangentErrorStats`] as JSON.
#[derive(Serialize, Clone, Copy, Debug)]
pub struct StatsJson {
    count: usize,
    mean_deg: f64,
    p99_deg: f64,
    max_deg: f64,
    wrong_handedness: usize,
    nan_count: usize,
}

impl From<TangentErrorStats> for StatsJson {
    fn from(s: TangentErrorStats) -> Self {
        Self {
            count: s.count,
            mean_deg: s.mean_deg,
            p99_deg: s.p99_deg,
            max_deg: s.max_deg,
            wrong_handedness: s.wrong_handedness,
            nan_count: s.nan_count,
        }
    }
}

/// One row of the table and one JSON line.
#[derive(Serialize, Clone, Debug)]
pub struct Row {
    surface: &'static str,
    resolution: String,
    /// Cells along the finer direction (quads per patch side on the teapot):
    /// the edge length is proportional to its inverse.
    cells: usize,
    triangles: usize,
    method: String,
    interior_vertices: StatsJson,
    interior_points: StatsJson,
    /// Poles, seams, mirror lines, collapsed UVs, collapsed patch edges.
    boundary_vertices: StatsJson,
    boundary_points: StatsJson,
    ns_per_triangle: f64,
}

impl Row {
    fn wrong_handedness(&self) -> usize {
        self.sets().iter().map(|s| s.wrong_handedness).sum()
    }

    fn nan_count(&self) -> usize {
        self.sets().iter().map(|s| s.nan_count).sum()
    }

    fn sets(&self) -> [&StatsJson; 4] {
        [
            &self.interior_vertices,
            &self.interior_points,
            &self.boundary_vertices,
            &self.boundary_points,
        ]
    }
}

/// How many rows [`run`] measures (for progress).
pub fn planned_rows(quick: bool) -> usize {
    Case::ALL
        .iter()
        .map(|case| case.ladder(quick).len() * TangentMethod::ALL.len())
        .sum()
}

/// Measures every method on every surface's ladder (a shorter one with
/// `quick`), calling `on_row` as each row is measured.
pub fn run(quick: bool, mut on_row: impl FnMut(&Row)) -> Vec<Row> {
    let mut rows = Vec::new();
    for case in Case::ALL {
        for &k in case.ladder(quick) {
            let rung = case.rung(k);
            for method in TangentMethod::ALL {
                let a = measure(&rung, method);
                let row = Row {
                    surface: case.name(),
                    resolution: rung.label.clone(),
                    cells: rung.cells,
                    triangles: rung.mesh.triangles.len(),
                    method: format!("{method:?}"),
                    interior_vertices: a.interior_vertices.into(),
                    interior_points: a.interior_points.into(),
                    boundary_vertices: a.boundary_vertices.into(),
                    boundary_points: a.boundary_points.into(),
                    ns_per_triangle: a.ns_per_triangle,
                };
                on_row(&row);
                rows.push(row);
            }
        }
    }
    rows
}

/// The Markdown table: angles in degrees (interior vertices, interior
/// points, then the boundary vertices: poles, seams, mirror lines).
pub fn table(rows: &[Row]) -> String {
    let mut s = String::from(
        "| surface | resolution | triangles | method | vertex mean | vertex p99 | vertex max | point mean | point p99 | point max | boundary mean | boundary max | wrong w | NaN | ns/triangle |\n\
         |---|---|---:|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|\n",
    );
    for r in rows {
        let (v, p, b) = (
            &r.interior_vertices,
            &r.interior_points,
            &r.boundary_vertices,
        );
        s += &format!(
            "| {} | {} | {} | {} | {} | {} | {} | {} | {} | {} | {} | {} | {} | {} | {:.0} |\n",
            r.surface,
            r.resolution,
            r.triangles,
            r.method,
            deg(v.mean_deg),
            deg(v.p99_deg),
            deg(v.max_deg),
            deg(p.mean_deg),
            deg(p.p99_deg),
            deg(p.max_deg),
            deg(b.mean_deg),
            deg(b.max_deg),
            r.wrong_handedness(),
            r.nan_count(),
            r.ns_per_triangle,
        );
    }
    s
}

/// An angle with three significant digits (two below 0.001°).
fn deg(x: f64) -> String {
    if x == 0.0 {
        "0".into()
    } else if x < 1e-3 {
        format!("{x:.1e}")
    } else if x >= 100.0 {
        format!("{x:.0}")
    } else {
        let digits = (2 - x.abs().log10().floor() as i32).max(0) as usize;
        format!("{x:.digits$}")
    }
}

/// The rows of one surface and method, coarse to fine.
fn ladder<'a>(rows: &'a [Row], surface: &str, method: &str) -> Vec<&'a Row> {
    rows.iter()
        .filter(|r| r.surface == surface && r.method == method)
        .collect()
}

/// Convergence per halving of the edge (ratios of the mean interior-point
/// error, coarse over fine) and the targets.
pub fn summary(rows: &[Row]) -> String {
    let mut s = String::from(
        "\nMean interior-point error, coarse / fine, per halving of the edge:\n\n| surface | method | ratios |\n|---|---|---|\n",
    );
    for case in Case::ALL {
        for method in TangentMethod::ALL {
            let rungs = ladder(rows, case.name(), &format!("{method:?}"));
            let ratios: Vec<String> = rungs
                .windows(2)
                .map(|w| {
                    let (a, b) = (w[0].interior_points.mean_deg, w[1].interior_points.mean_deg);
                    if b > 0.0 {
                        format!("{:.2}", a / b)
                    } else {
                        "exact".into()
                    }
                })
                .collect();
            s += &format!("| {} | {method:?} | {} |\n", case.name(), ratios.join(", "));
        }
    }
    let lengyel = ladder(rows, Case::Torus.name(), "Lengyel");
    let worst = lengyel
        .windows(2)
        .map(|w| w[0].interior_points.mean_deg / w[1].interior_points.mean_deg)
        .fold(f64::INFINITY, f64::min);
    let default = format!("{:?}", TangentMethod::default());
    let verdict = |ok: bool| if ok { "met" } else { "NOT met" };
    s += &format!(
        "\nTargets:\n- Lengyel converges on the torus: smallest ratio per halving {worst:.2} (≥ 3: {}).\n- {default} on the failure meshes, all rungs (NaN; wrong w at interior vertices, interior points, boundary vertices, boundary points):\n",
        verdict(worst >= 3.0),
    );
    for case in Case::ALL.into_iter().filter(|c| c.failure()) {
        let rungs = ladder(rows, case.name(), &default);
        let sum = |f: &dyn Fn(&Row) -> usize| rungs.iter().map(|r| f(r)).sum::<usize>();
        s += &format!(
            "  - {}: {} NaN; wrong w {} / {} / {} / {}\n",
            case.name(),
            sum(&|r| r.nan_count()),
            sum(&|r| r.interior_vertices.wrong_handedness),
            sum(&|r| r.interior_points.wrong_handedness),
            sum(&|r| r.boundary_vertices.wrong_handedness),
            sum(&|r| r.boundary_points.wrong_handedness),
        );
    }
    s
}

/// `tangents.svg`: one panel per surface (the collapsed strip left out: its
/// interior is a flat patch every UV-based method gets exactly), mean
/// interior-point error against resolution (cells along the finer direction:
/// halving the edge doubles it), one line per method.
pub fn chart(rows: &[Row], path: &std::path::Path) -> Result<(), String> {
    use plotters::prelude::*;
    let err = |e: &dyn std::fmt::Display| format!("{}: {e}", path.display());
    let cases: Vec<Case> = Case::ALL
        .into_iter()
        .filter(|&c| c != Case::CollapsedStrip)
        .collect();
    let root = SVGBackend::new(path, (1500, 900)).into_drawing_area();
    root.fill(&WHITE).map_err(|e| err(&e))?;
    let panels = root.split_evenly((2, cases.len().div_ceil(2)));
    for (case, area) in cases.iter().zip(&panels) {
        let series: Vec<Series> = TangentMethod::ALL
            .iter()
            .map(|m| {
                let points = ladder(rows, case.name(), &format!("{m:?}"))
                    .iter()
                    .map(|r| {
                        (
                            r.cells as f64,
                            r.interior_points.mean_deg.max(CHART_FLOOR_DEG),
                        )
                    })
                    .collect();
                Series::new(format!("{m:?}"), points)
            })
            .collect();
        let labels = Labels {
            caption: case.name(),
            x_desc: case.x_desc(),
            y_desc: "mean angle error at interior points, °",
            legend: SeriesLabelPosition::LowerLeft,
        };
        log_log(area, &labels, &series).map_err(|e| err(&e))?;
    }
    root.present().map_err(|e| err(&e))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_teapot_oracle_tells_good_tangents_from_bad() {
        // If the points were compared against the wrong patch or parameter,
        // no method would converge; if the comparison were blind, cross-axis
        // would not be ~90° off.
        let coarse = measure(&Case::Teapot.rung(8), TangentMethod::Lengyel);
        let fine = measure(&Case::Teapot.rung(16), TangentMethod::Lengyel);
        let (c, f) = (coarse.interior_points, fine.interior_points);
        assert_eq!(f.count, 4 * fine_triangles_all_interior(16));
        assert!(f.mean_deg < 0.5, "{f:?}");
        assert!(c.mean_deg / f.mean_deg > 3.0, "{c:?} {f:?}");
        assert_eq!(f.wrong_handedness + f.nan_count, 0);
        let cross = measure(&Case::Teapot.rung(8), TangentMethod::CrossAxis);
        assert!(cross.interior_points.mean_deg > 45.0, "{cross:?}");
    }

    /// Triangles of the `n` teapot none of whose corners lies on a collapsed
    /// patch edge: the triangles `teapot_points` samples as interior.
    fn fine_triangles_all_interior(n: usize) -> usize {
        let (mesh, _) = teapot_surface(n);
        mesh.triangles
            .iter()
            .filter(|tri| tri.iter().all(|&i| mesh.interior[i as usize]))
            .count()
    }

    #[test]
    fn angles_print_with_three_significant_digits() {
        assert_eq!(deg(0.0), "0");
        assert_eq!(deg(0.00000779), "7.8e-6");
        assert_eq!(deg(0.0489), "0.0489");
        assert_eq!(deg(1.234), "1.23");
        assert_eq!(deg(28.94), "28.9");
        assert_eq!(deg(179.6), "180");
    }
}
