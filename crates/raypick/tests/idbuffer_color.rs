//! Colour-index picking: ids as spaced 8-bit colours read back
//! with a tolerance, against its own description (a scan of the list of
//! colours) and against the ID buffer's exact ids; what spacing protects
//! against when edges are interpolated (a 4×4-multisampled read), and what
//! it costs.

use glam::{Affine3A, Vec3};
use raypick::idbuffer::color::{ColorCode, ColorError, ColorImage, Palette, Rgba};
use raypick::idbuffer::{IdBuffer, IdBufferSettings};
use raypick::{Camera, InstanceId, Mesh, Model, Projection, Scene};
use raypick_eval::rng::Rng;

/// The method's look-up, literally: go through the list of colour indices and
/// return the first within the tolerance in every channel.
fn scan(palette: &Palette, scene: &Scene, color: Rgba) -> Option<InstanceId> {
    let code = palette.code();
    let tol = code.tolerance() as i32;
    scene.instances().map(|(id, _)| id).find(|&id| {
        let c = palette.color(id).unwrap();
        (0..code.channels() as usize).all(|k| (c[k] as i32 - color[k] as i32).abs() <= tol)
    })
}

/// `n` unit squares in a row along x, 1.5 apart, facing +z.
fn squares(n: usize) -> Scene {
    let mesh = Mesh::new(
        vec![
            Vec3::new(0.0, 0.0, 0.0),
            Vec3::new(1.0, 0.0, 0.0),
            Vec3::new(1.0, 1.0, 0.0),
            Vec3::new(0.0, 1.0, 0.0),
        ],
        vec![[0, 1, 2], [0, 2, 3]],
    )
    .unwrap();
    let mut scene = Scene::new();
    let m = scene.add_model(Model::new(mesh));
    for i in 0..n {
        // Slightly turned, so that edges cross pixels at every offset.
        let t = Affine3A::from_rotation_translation(
            glam::Quat::from_rotation_z(0.07 * i as f32),
            Vec3::new(1.5 * i as f32, 0.0, 0.0),
        );
        scene.add_instance(m, t).unwrap();
    }
    scene
}

#[test]
fn capacities_are_two_to_the_24_or_32_less_the_background_and_more_objects_are_refused() {
    // 2^24 with RGB and 2^32 with alpha, less the background.
    assert_eq!(ColorCode::RGB24.capacity(), (1 << 24) - 1);
    assert_eq!(ColorCode::RGBA32.capacity(), (1u64 << 32) - 1);
    let code = ColorCode::new(128, 3, 32).unwrap();
    assert_eq!((code.levels(), code.capacity()), (2, 7));
    assert_eq!(ColorCode::new(64, 3, 16).unwrap().capacity(), 63);
    assert_eq!(
        ColorCode::new(51, 4, 25).unwrap().capacity(),
        6u64.pow(4) - 1
    );
    assert!(Palette::new(&squares(7), code).is_ok());
    assert_eq!(
        Palette::new(&squares(8), code),
        Err(ColorError::TooManyObjects {
            objects: 8,
            capacity: 7
        })
    );
    assert_eq!(code.encode(6), Some([128, 128, 128, 255]));
    assert_eq!(code.encode(7), None);
    // Codes whose tolerance would let two colours match one value.
    for (step, channels, tolerance) in [(0, 3, 0), (16, 3, 8), (16, 2, 1), (16, 5, 1)] {
        assert!(
            ColorCode::new(step, channels, tolerance).is_err(),
            "{step} {channels} {tolerance}"
        );
    }
}

#[test]
fn the_tolerance_look_up_is_a_scan_of_the_colour_list() {
    // Oracle: the literal scan. Colours near every palette colour (within
    // and just beyond the tolerance) and random colours.
    let scene = squares(40);
    let mut rng = Rng::new(0xc0105);
    for code in [
        ColorCode::RGB24,
        ColorCode::RGBA32,
        ColorCode::new(16, 3, 5).unwrap(),
        ColorCode::new(64, 4, 31).unwrap(),
        ColorCode::new(100, 3, 20).unwrap(),
    ] {
        let Ok(palette) = Palette::new(&scene, code) else {
            continue;
        };
        for _ in 0..4000 {
            let color: Rgba = if rng.below(2) == 0 {
                let id = InstanceId(rng.below(40) as u32);
                let c = palette.color(id).unwrap();
                let t = code.tolerance() as i32 + 1;
                c.map(|v| (v as i32 + rng.below(2 * t as usize + 1) as i32 - t).clamp(0, 255) as u8)
            } else {
                [0; 4].map(|_: u8| rng.below(256) as u8)
            };
            assert_eq!(
                palette.lookup(color),
                scan(&palette, &scene, color),
                "{code:?} {color:?}"
            );
        }
        assert_eq!(palette.lookup(code.background()), None);
    }
}

/// For each pixel of a colour image resolved from `fine` (4×4 samples a
/// pixel): whether the look-up names an instance that has a sample in the
/// pixel (right), none, or one that has none (an accident).
fn read_back(fine: &IdBuffer, palette: &Palette, samples: u32) -> (usize, usize, usize, usize) {
    let image = ColorImage::resolve(fine, palette, samples);
    let (mut mixed, mut right, mut none, mut wrong) = (0, 0, 0, 0);
    for y in 0..image.height() {
        for x in 0..image.width() {
            let present: Vec<Option<InstanceId>> = (0..samples * samples)
                .map(|k| fine.instance(x * samples + k % samples, y * samples + k / samples))
                .collect();
            let read = palette.lookup(image.get(x, y).unwrap());
            if present.iter().all(|p| *p == present[0]) {
                // Not mixed: every code reads it exactly.
                assert_eq!(read, present[0], "{:?} pixel ({x}, {y})", palette.code());
                continue;
            }
            mixed += 1;
            match read {
                None => none += 1,
                Some(id) if present.contains(&Some(id)) => right += 1,
                Some(_) => wrong += 1,
            }
        }
    }
    (mixed, right, none, wrong)
}

#[test]
fn spacing_turns_most_wrong_reads_at_interpolated_edges_into_no_read_and_costs_ids() {
    // Seven squares on the background, drawn at 4×4 samples a pixel and
    // resolved (the interpolation at edges). Unspaced (24-bit, exact
    // look-up), a pixel half covered by colour (6, 0, 0) over black reads
    // (3, 0, 0): another object, not in the pixel at all. Spaced by 128
    // with tolerance 32, mixes fall between levels and read as nothing
    // (here never as a wrong object); the price is 7 ids instead of
    // 16,777,215.
    let scene = squares(7);
    let camera = Camera::look_at(
        Vec3::new(5.0, 0.5, 8.0),
        Vec3::new(5.0, 0.5, 0.0),
        Vec3::Y,
        Projection::Orthographic { height: 1.8 },
    )
    .unwrap();
    let (w, h, s) = (240, 40, 4);
    let fine = scene.render_ids(
        &camera,
        w * s,
        h * s,
        &IdBufferSettings::default().with_barycentrics(false),
    );
    let mut rows = Vec::new();
    for code in [
        ColorCode::RGB24,
        ColorCode::new(16, 3, 4).unwrap(),
        ColorCode::new(64, 3, 16).unwrap(),
        ColorCode::new(128, 3, 32).unwrap(),
    ] {
        let palette = Palette::new(&scene, code).unwrap();
        let (mixed, right, none, wrong) = read_back(&fine, &palette, s);
        eprintln!(
            "step {:>3} tolerance {:>2} ({:>8} ids): {mixed} mixed pixels: {right} read as an object in the pixel, {none} as nothing, {wrong} as an object not there",
            code.step(),
            code.tolerance(),
            code.capacity()
        );
        // One sample a pixel: never mixed, always exact.
        let exact = ColorImage::resolve(
            &scene.render_ids(&camera, w, h, &IdBufferSettings::default()),
            &palette,
            1,
        );
        let ids = scene.render_ids(&camera, w, h, &IdBufferSettings::default());
        for y in 0..h {
            for x in 0..w {
                assert_eq!(palette.lookup(exact.get(x, y).unwrap()), ids.instance(x, y));
            }
        }
        rows.push((code, mixed, right, none, wrong));
    }
    let (_, mixed, _, _, unspaced_wrong) = rows[0];
    let (_, _, _, spaced_none, spaced_wrong) = rows[3];
    assert!(mixed > 100);
    assert!(
        unspaced_wrong > mixed / 10,
        "unspaced: {unspaced_wrong} of {mixed}"
    );
    assert_eq!(spaced_wrong, 0);
    assert!(spaced_none > rows[0].3);
}

#[test]
fn render_colors_is_the_resolve_of_the_multisampled_buffer() {
    let scene = squares(5);
    let camera = Camera::look_at(
        Vec3::new(3.0, 0.5, 8.0),
        Vec3::new(3.0, 0.5, 0.0),
        Vec3::Y,
        Projection::Perspective { fov_y: 0.5 },
    )
    .unwrap();
    let palette = Palette::new(&scene, ColorCode::new(32, 4, 8).unwrap()).unwrap();
    let s = IdBufferSettings::default();
    let image = scene.render_colors(&camera, 100, 30, &palette, 3, &s);
    let fine = scene.render_ids(&camera, 300, 90, &s);
    assert_eq!(image, ColorImage::resolve(&fine, &palette, 3));
    // Samples are clamped to 1..=MAX_SAMPLES.
    assert_eq!(
        scene.render_colors(&camera, 100, 30, &palette, 0, &s),
        ColorImage::resolve(&scene.render_ids(&camera, 100, 30, &s), &palette, 1)
    );
    // An instance added after the palette was made reads as background.
    let mut more = squares(5);
    more.add_instance(
        raypick::ModelId(0),
        Affine3A::from_translation(Vec3::new(3.0, 0.5, 1.0)),
    )
    .unwrap();
    let image = more.render_colors(&camera, 100, 30, &palette, 1, &s);
    assert!(image
        .pixels()
        .iter()
        .all(|&c| palette.lookup(c) != Some(InstanceId(5))));
}
