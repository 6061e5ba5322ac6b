//! Precision far from the origin: an object of size s at distance D,
//! the camera near it, hit points compared with the f64 brute-force oracle of
//! tests/common (not with the accuracy module's own reference, which is
//! itself checked against it here).

use glam::DVec3;
use raypick::{Ray, RayCastSettings};
use raypick_eval::accuracy::{self, AccuracyConfig, FarObject, Method, MethodHit};
use raypick_eval::oracle::{oracle_all, world_corners, OracleHit};

const DISTANCES: [f64; 4] = [1.0, 1e3, 1e5, 1e7];

/// The bound for the core's subtract-first path: 2e-6 object radii.
const CORE_BOUND: f64 = 2e-6;

fn oracle_best(object: &FarObject, ray: &Ray) -> Option<OracleHit> {
    oracle_all(object.scene(), ray, &RayCastSettings::default(), |_| true)
        .into_iter()
        .find(|h| h.t >= 0.0)
}

fn point(object: &FarObject, h: &MethodHit) -> DVec3 {
    let [a, b, c] = world_corners(object.scene(), h.instance, h.triangle);
    let (u, v) = (h.u as f64, h.v as f64);
    a * (1.0 - u - v) + b * u + c * v
}

fn oracle_point(object: &FarObject, h: &OracleHit) -> DVec3 {
    let [a, b, c] = world_corners(object.scene(), h.instance, h.triangle);
    a * (1.0 - h.u - h.v) + b * h.u + c * h.v
}

/// Errors in object radii of `method` on silhouette rays against the
/// oracle, sorted, a miss counting as an infinite error (a miss is worse
/// than any hit). Also returns the misses the oracle calls near-edge ties.
fn errors(object: &FarObject, method: Method, rays: &[Ray]) -> (Vec<f64>, usize) {
    let mut out = Vec::new();
    let mut edge_ties = 0;
    for ray in rays {
        let oracle = oracle_best(object, ray).expect("silhouette rays hit the mesh in f64");
        match object.pick(method, ray) {
            Some(hit) => out.push(
                point(object, &hit).distance(oracle_point(object, &oracle))
                    / object.radius() as f64,
            ),
            None => {
                edge_ties += (oracle.edge_distance < 1e-5) as usize;
                out.push(f64::INFINITY);
            }
        }
    }
    out.sort_by(f64::total_cmp);
    (out, edge_ties)
}

fn p99(sorted: &[f64]) -> f64 {
    sorted[((0.99 * sorted.len() as f64).ceil() as usize).max(1) - 1]
}

#[test]
fn the_core_subtract_first_path_stays_within_2e_6_radii_up_to_1e7() {
    for (k, &radius) in [1e-3_f32, 1.0, 1e3].iter().enumerate() {
        for (j, &d) in DISTANCES.iter().enumerate() {
            let object = FarObject::new(d, radius, 3, 100 + (k * 10 + j) as u64).expect("valid");
            let rays = object.disc_rays(150, 7);
            for method in [Method::RaypickWatertight, Method::RaypickMt] {
                let (e, edge_ties) = errors(&object, method, &rays);
                let misses = e.iter().filter(|x| x.is_infinite()).count();
                // MT may leak on a ray the oracle finds within 1e-5 of an
                // edge; the watertight kernel may not miss at all.
                let allowed = if method == Method::RaypickMt {
                    edge_ties
                } else {
                    0
                };
                assert!(
                    misses <= allowed,
                    "{method} s={radius} D/s={d}: {misses} misses"
                );
                let hits = &e[..e.len() - misses];
                let worst = hits.last().copied().unwrap_or(0.0);
                assert!(
                    worst <= CORE_BOUND,
                    "{method} s={radius} D/s={d}: worst error {worst:e} radii"
                );
            }
        }
    }
}

#[test]
fn the_f32_inverse_path_is_measurably_worse_from_1e5_on() {
    for (j, &d) in DISTANCES.iter().enumerate() {
        let object = FarObject::new(d, 1.0, 3, 200 + j as u64).expect("valid");
        let rays = object.disc_rays(150, 8);
        let core = p99(&errors(&object, Method::RaypickWatertight, &rays).0);
        let inverse = p99(&errors(&object, Method::F32Inverse, &rays).0);
        if d <= 1.0 {
            // Near the origin the f32 inverse is as good as the core: the
            // comparison below is about distance, not a broken method.
            assert!(inverse <= CORE_BOUND, "D/s={d}: {inverse:e}");
        }
        if d >= 1e5 {
            assert!(
                inverse > 10.0 * core.max(1e-7) && inverse > 10.0 * CORE_BOUND,
                "D/s={d}: f32 inverse p99 {inverse:e} vs subtract-first {core:e}"
            );
        }
    }
}

#[test]
fn view_space_camera_relative_stays_accurate_and_naive_does_not() {
    for (j, &d) in DISTANCES.iter().enumerate() {
        let object = FarObject::new(d, 1.0, 3, 300 + j as u64).expect("valid");
        let rays = object.disc_rays(100, 9);
        let relative = p99(&errors(&object, Method::ViewRelative, &rays).0);
        let naive = p99(&errors(&object, Method::ViewNaive, &rays).0);
        assert!(
            relative <= CORE_BOUND,
            "D/s={d}: camera-relative {relative:e}"
        );
        if d >= 1e5 {
            assert!(
                naive > 10.0 * relative.max(1e-7) && naive > 10.0 * CORE_BOUND,
                "D/s={d}: naive {naive:e} vs camera-relative {relative:e}"
            );
        }
    }
}

#[test]
fn the_accuracy_reference_agrees_with_the_test_oracle() {
    for (j, &d) in DISTANCES.iter().enumerate() {
        let object = FarObject::new(d, 1.0, 2, 400 + j as u64).expect("valid");
        let mut rays = object.disc_rays(60, 1);
        rays.extend(object.edge_rays(30, 2));
        for ray in &rays {
            let oracle = oracle_best(&object, ray).expect("oracle hit");
            let reference = object.reference(ray).expect("reference hit");
            let gap = reference.point.distance(oracle_point(&object, &oracle));
            assert!(gap <= 1e-9 * (d + 1.0), "D/s={d}: {gap:e}");
            assert!((reference.t - oracle.t).abs() <= 1e-12 * (d + 1.0));
        }
    }
}

#[test]
fn aimed_rays_really_pass_at_edges_and_vertices() {
    // The leak counts mean something only if the rays pass within the
    // kernels' rounding of an edge (one barycentric ≈ 0) or a vertex (two ≈
    // 0). Rounding one unit direction alone leaves ~2e-6 (barycentric) at
    // this size; the ulp search gets below 1e-6 (median ~1e-8).
    for (j, &d) in DISTANCES.iter().enumerate() {
        let object = FarObject::new(d, 1.0, 3, 500 + j as u64).expect("valid");
        for ray in object.edge_rays(40, 3) {
            let h = oracle_best(&object, &ray).expect("edge rays hit in f64");
            assert!(h.edge_distance < 1e-6, "D/s={d}: {h:?}");
        }
        for ray in object.vertex_rays(40, 4) {
            let h = oracle_best(&object, &ray).expect("vertex rays hit in f64");
            let mut b = [h.u, h.v, 1.0 - h.u - h.v];
            b.sort_by(f64::total_cmp);
            assert!(b[1] < 1e-6, "D/s={d}: {h:?}");
        }
    }
}

#[test]
fn the_table_reports_what_the_direct_measurement_shows() {
    let config = AccuracyConfig {
        distances: vec![1.0, 1e7],
        rays: 80,
        aimed_rays: 80,
        repeats: 1,
        ..AccuracyConfig::default()
    };
    let table = accuracy::run(&config).expect("valid config");
    assert_eq!(table.rows.len(), 2 * Method::all().len());
    let text = table.to_string();
    for m in Method::all() {
        assert!(text.contains(m.name()), "{text}");
        for &d in &config.distances {
            let r = table.row(m, d).expect("row");
            assert_eq!(r.rays, 80);
            assert!(r.median_ns > 0.0);
        }
    }
    let wt = table.row(Method::RaypickWatertight, 1e7).expect("row");
    assert_eq!(
        (wt.misses, wt.edge_leaks, wt.vertex_leaks),
        (0, 0, 0),
        "{text}"
    );
    assert!(wt.p99_error <= CORE_BOUND, "{text}");
    // The leak columns see leaks: Möller–Trumbore is not watertight (5–13 %
    // of aimed rays in the full run), so some of 160 aimed rays get through.
    let mt = table.row(Method::RaypickMt, 1.0).expect("row");
    assert!(mt.edge_leaks + mt.vertex_leaks > 0, "{text}");
    let inv = table.row(Method::F32Inverse, 1e7).expect("row");
    assert!(inv.misses > 0 || inv.p99_error > 1e-3, "{text}");
    let near = table.row(Method::F32Inverse, 1.0).expect("row");
    assert!(near.p99_error <= CORE_BOUND && near.misses == 0, "{text}");
    // The ID buffer in f64 with the large translations cancelled first: as
    // exact at 1e7 as at 1, up to the f32 rounding of the pixel position
    // it samples (about 3e-5 px here); never leaking. Its frame read gives
    // the point at the pixel's centre, up to half a pixel's diagonal away
    // (0.003 object radii facing the eye, more where the surface slants):
    // far from exact.
    for d in [1.0, 1e7] {
        let one = table.row(Method::IdBuffer1x1, d).expect("row");
        assert_eq!(
            (one.misses, one.edge_leaks, one.vertex_leaks),
            (0, 0, 0),
            "{text}"
        );
        assert!(one.p99_error <= 5.0 * CORE_BOUND, "{text}");
        let frame = table.row(Method::IdBufferFrame, d).expect("row");
        assert_eq!(
            (frame.misses, frame.edge_leaks, frame.vertex_leaks),
            (0, 0, 0),
            "{text}"
        );
        assert!(
            frame.p99_error <= 0.01 && frame.p99_error > 100.0 * CORE_BOUND,
            "{text}"
        );
    }
}

#[test]
fn bad_setups_are_errors_not_panics() {
    assert!(FarObject::new(f64::NAN, 1.0, 3, 0).is_err());
    assert!(FarObject::new(-1.0, 1.0, 3, 0).is_err());
    assert!(FarObject::new(1.0, 0.0, 3, 0).is_err());
    assert!(FarObject::new(1.0, f32::INFINITY, 3, 0).is_err());
    assert!(FarObject::new(1e40, 1.0, 3, 0).is_err());
    assert!(FarObject::new(1.0, 1.0, 99, 0).is_err());
    // So far that the eye, 4 radii away, rounds onto the target in f32.
    assert!(FarObject::new(1e12, 1.0, 1, 0).is_err());
    let bad = AccuracyConfig {
        distances: vec![1.0, f64::INFINITY],
        ..AccuracyConfig::default()
    };
    assert!(accuracy::run(&bad).is_err());
}

#[test]
fn the_icosphere_is_closed_and_on_the_unit_sphere() {
    for n in 0..4 {
        let mesh = accuracy::unit_icosphere(n);
        assert_eq!(mesh.triangles().len(), 20 * 4usize.pow(n));
        assert_eq!(mesh.positions().len(), 10 * 4usize.pow(n) + 2);
        for p in mesh.positions() {
            assert!((p.length() - 1.0).abs() < 1e-6);
        }
        let mut edges = std::collections::HashMap::new();
        for t in mesh.triangles() {
            for (a, b) in [(t[0], t[1]), (t[1], t[2]), (t[2], t[0])] {
                *edges.entry((a, b)).or_insert(0) += 1;
            }
            // Counter-clockwise seen from outside: the normal points away
            // from the centre.
            let [a, b, c] = t.map(|i| mesh.positions()[i as usize]);
            assert!((b - a).cross(c - a).dot(a) > 0.0);
        }
        // Every directed edge once and its reverse once: closed, consistently wound.
        for (&(a, b), &count) in &edges {
            assert_eq!(count, 1);
            assert_eq!(edges.get(&(b, a)), Some(&1));
        }
    }
}

#[test]
fn the_charts_are_svg_with_text() {
    let config = AccuracyConfig {
        distances: vec![1.0, 1e5],
        rays: 20,
        aimed_rays: 10,
        repeats: 1,
        subdivisions: 1,
        ..AccuracyConfig::default()
    };
    let table = accuracy::run(&config).expect("valid");
    let dir = std::env::temp_dir().join(format!("raypick-charts-{}", std::process::id()));
    std::fs::create_dir_all(&dir).expect("temp dir");
    let (a, p) = (dir.join("accuracy.svg"), dir.join("precision.svg"));
    accuracy::write_charts(&table, &a, &p).expect("charts");
    for path in [&a, &p] {
        let svg = std::fs::read_to_string(path).expect("written");
        assert!(svg.starts_with("<svg") && svg.contains("<text"), "{path:?}");
        assert!(svg.contains("raypick-watertight") && svg.contains("view-naive"));
    }
    let missing = dir.join("no/such/dir/x.svg");
    assert!(accuracy::write_charts(&table, &missing, &p).is_err());
    std::fs::remove_dir_all(&dir).ok();
}

/// Embree moves rays into instances with its f32 inverse: it drifts like the
/// f32-inverse method far from the origin, and is as good as the
/// core near it.
#[cfg(feature = "embree")]
#[test]
fn embree_drifts_like_the_f32_inverse_far_from_the_origin() {
    for (j, &d) in DISTANCES.iter().enumerate() {
        let object = FarObject::new(d, 1.0, 3, 600 + j as u64).expect("valid");
        let rays = object.disc_rays(100, 10);
        let core = p99(&errors(&object, Method::RaypickWatertight, &rays).0);
        let embree = p99(&errors(&object, Method::Embree, &rays).0);
        let inverse = p99(&errors(&object, Method::F32Inverse, &rays).0);
        if d <= 1.0 {
            assert!(embree <= CORE_BOUND, "D/s={d}: {embree:e}");
        }
        if d >= 1e5 {
            assert!(
                embree > 10.0 * core.max(1e-7),
                "D/s={d}: {embree:e} vs {core:e}"
            );
            // Same order of magnitude as our model of it (at 1e7 both miss
            // some rays, and a miss counts as an infinite error).
            if embree.is_finite() || inverse.is_finite() {
                assert!(
                    embree < 10.0 * inverse && inverse < 10.0 * embree,
                    "D/s={d}: {embree:e} {inverse:e}"
                );
            }
        }
    }
}
