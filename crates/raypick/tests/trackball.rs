//! Trackball properties. Every configuration randomises the
//! object's rotation `R_w`, the camera's rotation `R_v`, the camera position,
//! the projection and an off-axis object position: with `R_v = I`, or the
//! object on the optical axis, a wrong axis formula can pass.
//!
//! Oracles: the screen motion is measured with `Camera::project` on points
//! moved by the returned transforms (evaluated in f64), not with the
//! trackball's own axis; fixed points and compositions are checked against
//! analytic answers.

use glam::{Affine3A, DAffine3, DMat3, DVec3, Quat, Vec2, Vec3};
use raypick::trackball::rotate_about_origin;
use raypick::{
    Camera, Model, Projection, RayCastSettings, Scene, SceneError, Trackball, TrackballDrag,
};
use raypick_eval::meshes::icosphere;
use raypick_eval::oracle::world_corners;
use raypick_eval::rng::Rng;

/// A random camera and viewport, and an object placed off-axis in view.
struct Setup {
    camera: Camera,
    width: u32,
    height: u32,
    /// The object's origin (world), `T_w`.
    origin: Vec3,
    /// `R_w`.
    r_w: Quat,
    /// Uniform size of the object (a sphere of this radius about its origin).
    size: f32,
    /// `T_w · R_w · S_w`, `S_w` uniform `size`, mirrored in x 30 % of the time.
    world_from_local: Affine3A,
}

impl Setup {
    /// The trackball for this camera at the default sensitivity.
    fn trackball(&self) -> Trackball {
        Trackball::new(self.camera, self.height)
    }
}

fn random_camera(rng: &mut Rng) -> (Camera, u32, u32) {
    loop {
        let eye = rng.vec3(-20.0, 20.0);
        let forward = rng.unit_vec3();
        let up = rng.unit_vec3();
        if forward.dot(up).abs() > 0.95 {
            continue;
        }
        let projection = if rng.f32() < 0.75 {
            Projection::Perspective {
                fov_y: rng.range(0.4, 1.6),
            }
        } else {
            Projection::Orthographic {
                height: rng.range(4.0, 20.0),
            }
        };
        let width = 400 + rng.below(800) as u32;
        let height = 400 + rng.below(800) as u32;
        if let Ok(camera) = Camera::look_at(eye, eye + forward, up, projection) {
            return (camera, width, height);
        }
    }
}

fn random_setup(rng: &mut Rng) -> Setup {
    let (camera, width, height) = random_camera(rng);
    // Off-axis: the object's origin is seen through a random pixel away from
    // the image centre.
    let (w, h) = (width as f32, height as f32);
    let (px, py) = loop {
        let p = (rng.range(0.1, 0.9) * w, rng.range(0.1, 0.9) * h);
        if (p.0 - 0.5 * w).abs() + (p.1 - 0.5 * h).abs() > 0.1 * h {
            break p;
        }
    };
    let depth = rng.range(4.0, 20.0);
    let origin = camera.ray_through_pixel(px, py, width, height).at(depth);
    let extent = match camera.projection() {
        Projection::Orthographic { height } => height,
        _ => depth,
    };
    let size = extent * rng.range(0.1, 0.2);
    let r_w = rng.quat();
    let mut scale = Vec3::splat(size);
    if rng.f32() < 0.3 {
        scale.x = -scale.x;
    }
    Setup {
        camera,
        width,
        height,
        origin,
        r_w,
        size,
        world_from_local: Affine3A::from_scale_rotation_translation(scale, r_w, origin),
    }
}

/// A general transform (non-uniform scale, shear, mirror) placed like `s`.
fn general_transform(rng: &mut Rng, s: &Setup) -> Affine3A {
    Affine3A::from_translation(s.origin)
        * Affine3A::from_scale(Vec3::splat(s.size * 0.5))
        * rng.transform(0.0)
}

fn to_f64(m: Affine3A) -> DAffine3 {
    DAffine3 {
        matrix3: m.matrix3.as_dmat3(),
        translation: m.translation.as_dvec3(),
    }
}

/// Where `after` puts the material point that `before` put at `world`.
fn moved(before: Affine3A, after: Affine3A, world: DVec3) -> DVec3 {
    to_f64(after).transform_point3(to_f64(before).inverse().transform_point3(world))
}

/// The view's `+z` (towards the camera) in world space.
fn towards_camera(camera: &Camera) -> DVec3 {
    camera.world_from_view().matrix3 * DVec3::Z
}

/// Largest entry of `|a − b|` over the linear parts, relative to `b`'s
/// largest; the translations must be equal (a drag never changes them).
fn relative_difference(a: Affine3A, b: Affine3A) -> f32 {
    assert_eq!(a.translation, b.translation);
    let (a, b) = (a.matrix3.to_cols_array(), b.matrix3.to_cols_array());
    let scale = b.iter().fold(0f32, |m, x| m.max(x.abs()));
    a.iter()
        .zip(&b)
        .fold(0f32, |m, (x, y)| m.max((x - y).abs()))
        / scale
}

/// How an axis formula turns the view-space axis `u` into a world axis.
#[derive(Clone, Copy, Debug)]
enum AxisFormula {
    /// The library: `Trackball::rotation` (`R_v⁻¹ · u`).
    Library,
    /// The seed's text: `R_w⁻¹ · u`.
    SeedInverseObjectRotation,
    /// `u` used as a world axis as it is.
    Untransformed,
}

fn rotation_by(formula: AxisFormula, tb: &Trackball, s: &Setup, from: Vec2, to: Vec2) -> Quat {
    // The test's own reading of the seed: v in view coordinates (y up),
    // u = (−v_y, v_x, 0), angle |v| · sensitivity.
    let d = to - from;
    let v = Vec3::new(d.x, -d.y, 0.0);
    let u = Vec3::new(-v.y, v.x, 0.0).normalize();
    let angle = v.length() * tb.radians_per_pixel();
    match formula {
        AxisFormula::Library => tb.rotation(from, to).expect("non-zero drag"),
        AxisFormula::SeedInverseObjectRotation => Quat::from_axis_angle(s.r_w.inverse() * u, angle),
        AxisFormula::Untransformed => Quat::from_axis_angle(u, angle),
    }
}

/// Angle (degrees) between the screen motion of the object's front point
/// and the drag direction, for a drag `d` at the default sensitivity.
///
/// The front point is the sphere's point nearest the camera in depth,
/// `origin + size · ẑ_view`. Its motion is the central difference of the
/// drags by `+d` and `−d`: the first-order motion, with the second-order
/// perspective term (radial, `θ·tan(α)/2` relative, up to ~1° for these
/// drags) cancelled; what remains is `O(θ²)` ≈ 1e-3 rad at most.
fn front_point_error_degrees(formula: AxisFormula, s: &Setup, d: Vec2) -> f64 {
    let tb = s.trackball();
    let c = Vec2::new(s.width as f32, s.height as f32) * 0.5;
    let front = s.origin.as_dvec3() + towards_camera(&s.camera) * s.size as f64;
    let screen = |to: Vec2| {
        let after = rotate_about_origin(s.world_from_local, rotation_by(formula, &tb, s, c, to));
        let p = moved(s.world_from_local, after, front).as_vec3();
        s.camera
            .project(p, s.width, s.height)
            .expect("front point in front of the camera")
    };
    let motion = (screen(c + d) - screen(c - d)).as_dvec2();
    let d = d.as_dvec2();
    let cos = motion.dot(d) / (motion.length() * d.length());
    cos.clamp(-1.0, 1.0).acos().to_degrees()
}

fn random_drag(rng: &mut Rng, min: f32, max: f32) -> Vec2 {
    let a = rng.range(0.0, std::f32::consts::TAU);
    Vec2::new(a.cos(), a.sin()) * rng.range(min, max)
}

/// Property 1, and the two wrong formulas through the same harness.
#[test]
fn front_point_moves_in_the_drag_direction() {
    const N: usize = 10_000;
    let formulas = [
        AxisFormula::Library,
        AxisFormula::SeedInverseObjectRotation,
        AxisFormula::Untransformed,
    ];
    let mut failures = [0usize; 3];
    let mut worst = [0f64; 3];
    let mut rng = Rng(0x7ac6_b411);
    for _ in 0..N {
        let s = random_setup(&mut rng);
        let d = random_drag(&mut rng, 2.0, 10.0);
        for (k, &formula) in formulas.iter().enumerate() {
            let err = front_point_error_degrees(formula, &s, d);
            worst[k] = worst[k].max(err);
            if err.is_nan() || err > 0.5 {
                failures[k] += 1;
            }
        }
    }
    for k in 0..3 {
        println!(
            "property 1, {:?}: {} of {N} configurations fail (> 0.5°), worst {:.3}°",
            formulas[k], failures[k], worst[k]
        );
    }
    assert_eq!(failures[0], 0, "the library's axis must pass everywhere");
    // The harness can fail: both wrong formulas fail almost always.
    assert!(failures[1] > N * 9 / 10, "seed formula: {}", failures[1]);
    assert!(failures[2] > N * 9 / 10, "untransformed: {}", failures[2]);
}

/// With `R_v = I` and the object on the optical axis every formula that
/// uses `u` unchanged would pass: the harness must vary the camera. This
/// pins the case where the untransformed axis is right (camera unrotated)
/// and the seed's formula still fails for a rotated object.
#[test]
fn an_unrotated_camera_is_the_case_where_untransformed_passes() {
    let mut rng = Rng(11);
    let camera = Camera::look_at(
        Vec3::new(0.0, 0.0, 10.0),
        Vec3::ZERO,
        Vec3::Y,
        Projection::Perspective { fov_y: 1.0 },
    )
    .expect("camera");
    let r_w = Quat::from_axis_angle(Vec3::new(1.0, 2.0, 3.0).normalize(), 1.0);
    let s = Setup {
        camera,
        width: 800,
        height: 600,
        origin: Vec3::ZERO,
        r_w,
        size: 1.0,
        world_from_local: Affine3A::from_rotation_translation(r_w, Vec3::ZERO),
    };
    let d = random_drag(&mut rng, 3.0, 5.0);
    assert!(front_point_error_degrees(AxisFormula::Library, &s, d) < 0.5);
    assert!(front_point_error_degrees(AxisFormula::Untransformed, &s, d) < 0.5);
    assert!(front_point_error_degrees(AxisFormula::SeedInverseObjectRotation, &s, d) > 0.5);
}

/// Property 2: the origin does not move, in world (bit for bit) or on screen.
#[test]
fn origin_does_not_move() {
    let mut rng = Rng(2);
    for _ in 0..2_000 {
        let s = random_setup(&mut rng);
        let m = general_transform(&mut rng, &s);
        let tb = s.trackball();
        let from = Vec2::new(rng.range(0.0, 800.0), rng.range(0.0, 800.0));
        let after = tb.drag(m, from, from + random_drag(&mut rng, 0.5, 400.0));
        assert_ne!(after, m, "a real drag changes the transform");
        assert_eq!(after.translation, m.translation);
        assert_eq!(after.transform_point3(Vec3::ZERO), s.origin);
        let project = |p| s.camera.project(p, s.width, s.height);
        assert_eq!(project(after.translation.into()), project(s.origin));
    }
}

/// Property 3: the view-space axis `u` is fixed by the rotation: as a
/// rotation (`R_v · R' · R_v⁻¹ · u = u`) and as a material point of the
/// dragged object (`origin + size · R_v⁻¹ u` stays put).
#[test]
fn view_space_axis_is_fixed() {
    let mut rng = Rng(3);
    for _ in 0..2_000 {
        let s = random_setup(&mut rng);
        let m = general_transform(&mut rng, &s);
        let tb = s.trackball();
        let d = random_drag(&mut rng, 0.5, 400.0);
        let u_view = DVec3::new(d.y as f64, d.x as f64, 0.0).normalize(); // (−v_y, v_x, 0), v = (dx, −dy)
        let q = tb.rotation(Vec2::ZERO, d).expect("rotation").as_dquat();
        let wfv = s.camera.world_from_view().matrix3;
        let image = wfv.transpose() * (q * (wfv * u_view));
        assert!((image - u_view).length() < 1e-6, "{image} vs {u_view}");
        // The rotation is not the identity: a vector across the axis moves.
        let across = DVec3::new(-u_view.y, u_view.x, 0.0);
        let angle = (wfv.transpose() * (q * (wfv * across))).angle_between(across);
        let expected = d.length() as f64 * tb.radians_per_pixel() as f64;
        assert!(
            (angle - expected.min(std::f64::consts::TAU - expected)).abs() < 1e-5,
            "{angle} vs {expected}"
        );

        let after = tb.drag(m, Vec2::ZERO, d);
        let on_axis = s.origin.as_dvec3() + wfv * u_view * s.size as f64;
        let err = (moved(m, after, on_axis) - on_axis).length();
        // f32 rounding of R'·L (half an ulp per entry), amplified by the
        // condition of L (general_transform: scale 0.2..3 and shear).
        assert!(err < 1e-4 * s.size as f64, "{err}");
    }
}

/// Property 4: a drag by `v` then by `−v` returns to the start within 1e-6.
#[test]
fn drag_then_reverse_drag_returns() {
    let mut rng = Rng(4);
    for _ in 0..5_000 {
        let s = random_setup(&mut rng);
        let m = general_transform(&mut rng, &s);
        let tb = s.trackball();
        let a = Vec2::new(rng.range(0.0, 1000.0), rng.range(0.0, 1000.0));
        let b = a + random_drag(&mut rng, 0.5, 300.0);
        let there = tb.drag(m, a, b);
        let back = tb.drag(there, b, a);
        assert!(relative_difference(back, m) < 1e-6, "{back:?} vs {m:?}");
        // The same gesture through the accumulator.
        let mut gesture = TrackballDrag::new(m);
        gesture.update(&tb, a, b);
        let back = gesture.update(&tb, b, a);
        assert!(relative_difference(back, m) < 1e-6);
        // And the reverse is not a no-op: the harness can fail.
        assert!(relative_difference(there, m) > 1e-4);
    }
}

/// Property 5: collinear drags compose to one drag of the summed (signed)
/// length, including a drag that turns back over itself.
#[test]
fn collinear_drags_compose() {
    let mut rng = Rng(5);
    for _ in 0..5_000 {
        let s = random_setup(&mut rng);
        let m = general_transform(&mut rng, &s);
        let tb = s.trackball();
        let dir = random_drag(&mut rng, 1.0, 1.0);
        let (a, b) = (rng.range(1.0, 200.0), rng.range(-200.0, 200.0));
        let p0 = Vec2::new(rng.range(0.0, 1000.0), rng.range(0.0, 1000.0));
        let (p1, p2) = (p0 + dir * a, p0 + dir * (a + b));
        let one = tb.drag(m, p0, p2);
        let two = tb.drag(tb.drag(m, p0, p1), p1, p2);
        assert!(relative_difference(two, one) < 1e-6, "{two:?} vs {one:?}");
        let (Some(q01), Some(q12)) = (tb.rotation(p0, p1), tb.rotation(p1, p2)) else {
            continue;
        };
        let composed = q12 * q01;
        let direct = tb.rotation(p0, p2).unwrap_or(Quat::IDENTITY);
        // q and −q are the same rotation.
        assert!(
            composed.dot(direct).abs() > 1.0 - 1e-6,
            "{composed} vs {direct}"
        );
    }
}

/// A gesture through `TrackballDrag` equals the same drags chained through
/// `Trackball::drag` (non-commuting directions, so the composition order
/// matters: `R_total ← R' · R_total`).
#[test]
fn gesture_equals_chained_drags() {
    let mut rng = Rng(9);
    for _ in 0..500 {
        let s = random_setup(&mut rng);
        let m = general_transform(&mut rng, &s);
        let tb = s.trackball();
        let mut gesture = TrackballDrag::new(m);
        let (mut chained, mut p) = (m, Vec2::new(300.0, 300.0));
        let mut current = m;
        for _ in 0..20 {
            let q = p + random_drag(&mut rng, 5.0, 100.0);
            chained = tb.drag(chained, p, q);
            current = gesture.update(&tb, p, q);
            p = q;
        }
        assert_eq!(current, gesture.world_from_local());
        assert_eq!(gesture.start(), m);
        assert!(
            relative_difference(current, chained) < 1e-5,
            "{current:?} vs {chained:?}"
        );
    }
}

/// Max-abs entry of `RᵀR − I` and the determinant.
fn orthonormality(r: DMat3) -> (f64, f64) {
    let e = r.transpose() * r - DMat3::IDENTITY;
    let err = e.to_cols_array().iter().fold(0f64, |m, x| m.max(x.abs()));
    (err, r.determinant())
}

/// Property 6: after 10^6 random drags the rotation part stays orthonormal
/// (|RᵀR − I| < 1e-5, det within 1e-5 of the original's sign), for a rigid
/// start (the linear part itself) and for a scaled, sheared start (the
/// rotation part `L · L_start⁻¹`). Prints the drift of the alternative:
/// feeding `Trackball::drag` its own output 10^6 times.
#[test]
fn a_million_drags_stay_orthonormal() {
    const DRAGS: usize = 1_000_000;
    let mut rng = Rng(6);
    let s = random_setup(&mut rng);
    let tb = s.trackball();
    let mirror = Affine3A::from_scale(Vec3::new(-1.0, 1.0, 1.0));
    let rigid = Affine3A::from_rotation_translation(s.r_w, s.origin) * mirror;
    let general = general_transform(&mut rng, &s);
    let mut gestures = [TrackballDrag::new(rigid), TrackballDrag::new(general)];
    let mut naive = rigid;
    let mut p = Vec2::new(500.0, 500.0);
    for _ in 0..DRAGS {
        let q = p + random_drag(&mut rng, 0.0, 20.0);
        for g in &mut gestures {
            g.update(&tb, p, q);
        }
        naive = tb.drag(naive, p, q);
        p = q;
    }
    let (err, det) = orthonormality(gestures[0].world_from_local().matrix3.as_dmat3());
    println!("property 6, TrackballDrag, rigid mirrored start: |RᵀR − I| = {err:.2e}, det = {det}");
    assert!(err < 1e-5 && (det + 1.0).abs() < 1e-5, "{err} {det}");
    assert_eq!(
        gestures[0].world_from_local().translation,
        rigid.translation
    );

    let l = gestures[1].world_from_local().matrix3.as_dmat3();
    let (err, det) = orthonormality(l * general.matrix3.as_dmat3().inverse());
    println!(
        "property 6, TrackballDrag, sheared start, L·L₀⁻¹: |RᵀR − I| = {err:.2e}, det = {det}"
    );
    assert!(err < 1e-5 && (det - 1.0).abs() < 1e-5, "{err} {det}");
    let q = gestures[1].rotation();
    assert!((q.length() - 1.0).abs() < 1e-6, "{}", q.length());

    let (err, det) = orthonormality(naive.matrix3.as_dmat3());
    println!("property 6, Trackball::drag on its own output {DRAGS} times: |RᵀR − I| = {err:.2e}, det = {det}");
}

/// Property 7: zero and NaN (and infinite) drags change nothing, bit for bit,
/// in every entry point.
#[test]
fn zero_and_nan_drags_change_nothing() {
    let mut rng = Rng(7);
    let s = random_setup(&mut rng);
    let m = general_transform(&mut rng, &s);
    let tb = s.trackball();
    let p = Vec2::new(100.0, 200.0);
    let bad = [
        (p, p),
        (p, Vec2::new(f32::NAN, 200.0)),
        (Vec2::new(100.0, f32::NAN), p),
        (p, Vec2::new(f32::INFINITY, 0.0)),
        (Vec2::splat(f32::INFINITY), Vec2::splat(f32::INFINITY)),
        (Vec2::splat(f32::NEG_INFINITY), p),
    ];
    let mut scene = Scene::new();
    let model = scene.add_model(Model::new(icosphere(1, 1.0, Vec3::ZERO)));
    let id = scene.add_instance(model, m).expect("valid");
    for (from, to) in bad {
        assert_eq!(tb.rotation(from, to), None, "{from} → {to}");
        assert_eq!(tb.drag(m, from, to).to_cols_array(), m.to_cols_array());
        let mut g = TrackballDrag::new(m);
        assert_eq!(g.update(&tb, from, to).to_cols_array(), m.to_cols_array());
        assert_eq!(g.rotation(), Quat::IDENTITY);
        assert_eq!(scene.drag_instance(id, &tb, from, to), Ok(m));
        assert_eq!(scene.instance(id).expect("live").world_from_local, m);
    }
    // A NaN quaternion handed in directly is refused too.
    assert_eq!(
        rotate_about_origin(m, Quat::from_xyzw(f32::NAN, 0.0, 0.0, 1.0)),
        m
    );
    let mut g = TrackballDrag::new(m);
    g.compose(Quat::from_xyzw(0.0, 0.0, 0.0, 0.0));
    assert_eq!(g.world_from_local(), m);
}

#[test]
fn drag_instance_turns_the_instance_and_refuses_unknown_ids() {
    let mut rng = Rng(8);
    let s = random_setup(&mut rng);
    let tb = s.trackball();
    let mut scene = Scene::new();
    let model = scene.add_model(Model::new(icosphere(1, 1.0, Vec3::ZERO)));
    let id = scene
        .add_instance(model, s.world_from_local)
        .expect("valid");
    let (a, b) = (Vec2::new(10.0, 10.0), Vec2::new(40.0, 25.0));
    let after = scene.drag_instance(id, &tb, a, b).expect("live");
    assert_eq!(after, tb.drag(s.world_from_local, a, b));
    assert_eq!(scene.instance(id).expect("live").world_from_local, after);
    scene.remove_instance(id).expect("live");
    assert_eq!(
        scene.drag_instance(id, &tb, a, b),
        Err(SceneError::UnknownInstance(id))
    );
}

/// Closest point of a triangle to `p` (Ericson, Real-Time Collision
/// Detection 5.1.5), in f64.
fn closest_on_triangle(p: DVec3, [a, b, c]: [DVec3; 3]) -> DVec3 {
    let (ab, ac, ap) = (b - a, c - a, p - a);
    let (d1, d2) = (ab.dot(ap), ac.dot(ap));
    if d1 <= 0.0 && d2 <= 0.0 {
        return a;
    }
    let bp = p - b;
    let (d3, d4) = (ab.dot(bp), ac.dot(bp));
    if d3 >= 0.0 && d4 <= d3 {
        return b;
    }
    let vc = d1 * d4 - d3 * d2;
    if vc <= 0.0 && d1 >= 0.0 && d3 <= 0.0 {
        return a + ab * (d1 / (d1 - d3));
    }
    let cp = p - c;
    let (d5, d6) = (ab.dot(cp), ac.dot(cp));
    if d6 >= 0.0 && d5 <= d6 {
        return c;
    }
    let vb = d5 * d2 - d1 * d6;
    if vb <= 0.0 && d2 >= 0.0 && d6 <= 0.0 {
        return a + ac * (d2 / (d2 - d6));
    }
    let va = d3 * d6 - d5 * d4;
    if va <= 0.0 && d4 - d3 >= 0.0 && d5 - d6 >= 0.0 {
        return b + (c - b) * ((d4 - d3) / ((d4 - d3) + (d5 - d6)));
    }
    let denom = 1.0 / (va + vb + vc);
    a + ab * (vb * denom) + ac * (vc * denom)
}

/// Property 8: pick an instance, drag it, project the original hit point
/// moved by the rotation, pick there: the same instance, and the new hit
/// lies on the original triangle as moved (so the same triangle, or a
/// neighbour when the point sits on a shared edge or vertex). The oracle is
/// the f64 distance from the new hit to the moved triangle.
#[test]
fn picking_follows_the_dragged_point() {
    let mut rng = Rng(0x8888);
    let mut scene = Scene::new();
    let model = scene.add_model(Model::new(icosphere(3, 1.0, Vec3::ZERO)));
    let target = scene
        .add_instance(model, Affine3A::IDENTITY)
        .expect("valid");
    // A second instance behind the target, so a pick that slips off the
    // target hits something else instead of nothing.
    let behind = scene
        .add_instance(model, Affine3A::IDENTITY)
        .expect("valid");
    let mesh = scene.model(model).expect("model").mesh().clone();
    let settings = RayCastSettings::default();
    let (mut tested, mut hidden, mut worst) = (0, 0, 0f64);
    // [interior picks, edge/vertex picks]: (tested, re-picked on the same triangle)
    let mut same_triangle = [(0, 0); 2];
    while tested < 2_000 {
        let s = random_setup(&mut rng);
        let m = general_transform(&mut rng, &s);
        let far = s.origin.as_dvec3() - towards_camera(&s.camera) * (4.0 * s.size as f64);
        let back = Affine3A::from_scale_rotation_translation(
            Vec3::splat(3.0 * s.size),
            Quat::IDENTITY,
            far.as_vec3(),
        );
        scene.set_transform(target, m).expect("valid");
        scene.set_transform(behind, back).expect("valid");

        let centre = s
            .camera
            .project(s.origin, s.width, s.height)
            .expect("in front");
        // Every other pick aims at a vertex or an edge midpoint of a random
        // triangle, where the re-pick may land on a neighbour.
        let on_edge = tested % 2 == 1;
        let pixel = if on_edge {
            let [a, b, _] = mesh.triangle_positions(rng.below(mesh.triangles().len()));
            let aim = if rng.f32() < 0.5 { a } else { (a + b) * 0.5 };
            match s.camera.project(m.transform_point3(aim), s.width, s.height) {
                Some(pixel) => pixel,
                None => continue,
            }
        } else {
            centre + random_drag(&mut rng, 0.0, 30.0)
        };
        let ray = s
            .camera
            .ray_through_pixel(pixel.x, pixel.y, s.width, s.height);
        let Some(hit) = scene.cast_ray(&ray, &settings) else {
            continue;
        };
        // Skip grazing hits: a small turn can hide a point near the
        // silhouette behind the object's own front.
        if hit.instance != target || hit.geometric_normal.dot(ray.direction).abs() < 0.3 {
            continue;
        }
        let edge_distance = hit.u.min(hit.v).min(1.0 - hit.u - hit.v);
        if on_edge && edge_distance > 1e-4 {
            continue; // the aimed point was hidden: this hit is elsewhere
        }
        let (from, to) = (pixel, pixel + random_drag(&mut rng, 1.0, 15.0));
        let after = scene
            .drag_instance(target, &s.trackball(), from, to)
            .expect("live");
        let moved_point = to_f64(after).transform_point3(hit.local_point.as_dvec3());
        let Some(at) = s.camera.project(moved_point.as_vec3(), s.width, s.height) else {
            continue;
        };
        let ray2 = s.camera.ray_through_pixel(at.x, at.y, s.width, s.height);
        // f32 rounding of the world point (coordinates up to ~50: ulp 4e-6),
        // of the projected pixel and of the ray: a few 1e-6 world units;
        // relative to the object (size ≥ 0.4) 1e-4 leaves a wide margin yet
        // is far below a triangle (edges ≥ 0.005 · size: radius 0.5 · size
        // times scales ≥ 0.2, icosphere(3) edges ≈ 0.05 of the radius).
        let tol = 1e-4 * s.size as f64;
        // Only a moved point that is still visible can be re-picked. The
        // f64 brute-force oracle decides: its first hit along the new ray
        // must be on the target at the moved point. (A point near the
        // silhouette of a strongly squashed instance can turn out of view
        // or behind the instance's own front.)
        let oracle = raypick_eval::oracle::oracle_all(&scene, &ray2, &settings, |_| true);
        let visible = oracle.first().is_some_and(|first| {
            let p = ray2.origin.as_dvec3() + ray2.direction.as_dvec3() * first.t;
            // Grazing: the ray enters and leaves the target at the same
            // point (a front and a back face at the same t), e.g. at a
            // vertex that the turn brought onto the silhouette.
            let grazing = oracle.iter().any(|h| {
                h.instance == target
                    && h.front_face != first.front_face
                    && (h.t - first.t).abs() < tol
            });
            first.instance == target && (p - moved_point).length() < tol && !grazing
        });
        if !visible {
            hidden += 1;
            continue;
        }
        tested += 1;
        let hit2 = scene
            .cast_ray(&ray2, &settings)
            .unwrap_or_else(|| panic!("lost the object at {at}"));
        assert_eq!(hit2.instance, target, "picked the wrong instance at {at}");
        let moved_triangle = world_corners(&scene, target, hit.triangle);
        let p2 = hit2.point.as_dvec3();
        let off = (closest_on_triangle(p2, moved_triangle) - p2).length();
        let to_point = (p2 - moved_point).length();
        worst = worst.max(off.max(to_point) / s.size as f64);
        assert!(off < tol, "new hit {off} off the moved triangle");
        assert!(to_point < tol, "new hit {to_point} from the moved point");
        let class = &mut same_triangle[on_edge as usize];
        class.0 += 1;
        if hit2.triangle == hit.triangle {
            class.1 += 1;
        }
    }
    let [(interior, interior_same), (edge, edge_same)] = same_triangle;
    println!(
        "property 8: interior picks {interior_same} of {interior} re-picked on the same triangle, \
         edge/vertex picks {edge_same} of {edge} (the rest on a neighbour across the shared \
         edge or vertex); {hidden} moved points hidden (skipped); worst distance / size {worst:.2e}"
    );
    assert!(interior_same > interior * 9 / 10);
    assert!(
        hidden < tested / 10,
        "{hidden} hidden: the test would say little"
    );
    // The edge picks exercise the neighbour case: some must land across.
    assert!(edge_same < edge, "no edge pick tested the neighbour case");
}
