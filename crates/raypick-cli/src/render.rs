//! `raypick render`: a ray-cast picture of a scene, one primary ray per pixel
//! through [`Scene::cast_ray`], Lambert shading with a fixed light; with
//! `--figure4`, the seed's Figure 4: the built-in teapot bump-mapped through
//! the frames of every tangent method, side by side.

use std::io::Write;
use std::path::PathBuf;

use clap::{Args, ValueEnum};
use glam::Vec3;
use raypick::normal_map::{HeightMap, NormalMap, NormalMapConvention};
use raypick::shapes::{teapot_mesh, DEFAULT_TEAPOT_SUBDIVISIONS};
use raypick::{Camera, Hit, Mesh, Model, RayCastSettings, Scene, TangentMethod};

use indicatif::ProgressBar;

use crate::args::{check_image_size, SceneArg};
use crate::pick::CameraArgs;
use crate::png_out::{Panel, PngOut};
use crate::progress;

/// `raypick render` arguments.
#[derive(Args)]
pub struct RenderArgs {
    #[command(flatten)]
    scene: SceneArg,
    #[command(flatten)]
    camera: CameraArgs,
    /// Output PNG file.
    #[arg(long, default_value = "render.png", value_name = "FILE.png")]
    out: PathBuf,
    /// Bump map applied through each hit's tangent frame (hits without UVs stay smooth).
    #[arg(long, value_enum, default_value = "none")]
    bump: BumpArg,
    /// The seed's Figure 4: the built-in teapot with the procedural bump map, one panel per
    /// tangent method (SCENE and --bump are ignored; --size is the size of one panel).
    #[arg(long)]
    figure4: bool,
}

/// `--bump`.
#[derive(Clone, Copy, PartialEq, Eq, ValueEnum)]
enum BumpArg {
    /// Smooth shading normals.
    None,
    /// A checker of round bumps, `sin(2π·4s)·sin(2π·4t)`, in texture space.
    Procedural,
}

/// Light direction (towards the light) in view coordinates: from the upper
/// left, in front of the camera.
const LIGHT_VIEW: Vec3 = Vec3::new(-0.45, 0.6, 0.66);
/// Share of the albedo lit regardless of the light.
const AMBIENT: f32 = 0.12;
/// Surface colour (linear RGB in 0..1, shown as is).
const ALBEDO: Vec3 = Vec3::new(0.93, 0.78, 0.55);
/// Background colour, RGB.
const BACKGROUND: [u8; 3] = [40, 44, 52];

/// The procedural bump map: bumps per texture unit along `s` and `t`.
const BUMP_FREQUENCY: f32 = 4.0;
/// Texels per side of the procedural map (64 per bump period).
const BUMP_TEXELS: usize = 256;
/// Largest slope of the bumps, in surface units per texture unit times the
/// texel count (what `to_normal_map` multiplies): tilts the normal by up to
/// `atan(1) = 45°`.
const BUMP_TILT: f32 = 1.0;

/// The procedural bump map of `--bump procedural` as a normal map.
fn procedural_bump() -> Result<NormalMap, String> {
    let n = BUMP_TEXELS;
    let phase = |i: usize| std::f32::consts::TAU * BUMP_FREQUENCY * (i as f32 + 0.5) / n as f32;
    let heights = HeightMap::from_fn(n, n, |i, j| phase(i).sin() * phase(j).sin())
        .map_err(|e| e.to_string())?;
    // Heights in [−1, 1]; the steepest texel step is 2π·f/n, so this strength
    // makes the steepest tangent-space slope BUMP_TILT.
    let strength = BUMP_TILT * n as f32 / (std::f32::consts::TAU * BUMP_FREQUENCY);
    Ok(heights.to_normal_map(strength, NormalMapConvention::GreenUp))
}

/// Shades one hit: Lambert with the light `light` (world, unit), the normal
/// from `bump` where the hit has a frame, facing the viewer.
fn shade(hit: &Hit, ray_dir: Vec3, light: Vec3, bump: Option<&NormalMap>) -> [u8; 3] {
    let smooth = hit.frame.map_or(hit.geometric_normal, |f| f.normal);
    let normal = bump
        .and_then(|map| hit.perturbed_normal(map))
        .unwrap_or(smooth);
    // Seen from behind (an open lid, a mirrored instance): light the side we see.
    let normal = if hit.geometric_normal.dot(ray_dir) > 0.0 {
        -normal
    } else {
        normal
    };
    let lit = AMBIENT + (1.0 - AMBIENT) * normal.dot(light).max(0.0);
    (ALBEDO * lit)
        .to_array()
        .map(|c| (c.clamp(0.0, 1.0) * 255.0).round() as u8)
}

/// RGB8 pixels, row-major from the top, of `scene` seen by `camera`: one ray
/// per pixel centre, rows shared round-robin among the available threads,
/// each row done a step of `rows_done`.
fn render(
    scene: &Scene,
    camera: &Camera,
    (width, height): (u32, u32),
    bump: Option<&NormalMap>,
    rows_done: &ProgressBar,
) -> Vec<u8> {
    let light = (camera.world_from_view().matrix3.as_mat3() * LIGHT_VIEW).normalize();
    let settings = RayCastSettings::default();
    let row_bytes = width as usize * 3;
    let mut pixels = vec![0u8; row_bytes * height as usize];
    let threads = std::thread::available_parallelism().map_or(1, |n| n.get());
    let mut shares: Vec<Vec<(usize, &mut [u8])>> = (0..threads).map(|_| Vec::new()).collect();
    for (y, row) in pixels.chunks_mut(row_bytes).enumerate() {
        shares[y % threads].push((y, row));
    }
    std::thread::scope(|s| {
        for share in shares {
            let settings = &settings;
            s.spawn(move || {
                for (y, row) in share {
                    for (x, px) in row.chunks_exact_mut(3).enumerate() {
                        let ray =
                            camera.ray_through_pixel(x as f32 + 0.5, y as f32 + 0.5, width, height);
                        let rgb = scene
                            .cast_ray(&ray, settings)
                            .map_or(BACKGROUND, |hit| shade(&hit, ray.direction, light, bump));
                        px.copy_from_slice(&rgb);
                    }
                    rows_done.inc(1);
                }
            });
        }
    });
    pixels
}

/// The teapot mesh with tangents from `method`, or with the exact patch
/// tangents it carries (`None`).
fn teapot_with(method: Option<TangentMethod>) -> Result<Mesh, String> {
    let exact = teapot_mesh(DEFAULT_TEAPOT_SUBDIVISIONS);
    let Some(method) = method else {
        return Ok(exact);
    };
    let missing = |what: &str| format!("the teapot mesh has no {what}");
    Mesh::new(exact.positions().to_vec(), exact.triangles().to_vec())
        .and_then(|m| m.with_normals(exact.normals().unwrap_or_default().to_vec()))
        .and_then(|m| m.with_uvs(exact.uvs().unwrap_or_default().to_vec()))
        .and_then(|m| m.with_generated_tangents(method))
        .map_err(|e| format!("{}: {e}", missing("valid normals and uvs")))
}

/// The panels of Figure 4: one per tangent method, then the exact tangents.
const FIGURE4: [(Option<TangentMethod>, &str); 6] = [
    (Some(TangentMethod::CrossAxis), "cross-axis (x × n)"),
    (Some(TangentMethod::Lengyel), "Lengyel"),
    (Some(TangentMethod::EdgeSum), "edge sum"),
    (Some(TangentMethod::EdgeLeastSquares), "edge least-squares"),
    (Some(TangentMethod::MikkTSpace), "MikkTSpace"),
    (None, "exact patch ∂P/∂s"),
];

/// Panels across Figure 4.
const FIGURE4_COLUMNS: u32 = 3;

/// Runs `render`.
pub fn run(args: &RenderArgs, out: &mut impl Write) -> Result<(), String> {
    let size = args.camera.size;
    let io = super::io_error;
    if args.figure4 {
        let rows = FIGURE4.len().div_ceil(FIGURE4_COLUMNS as usize) as u64;
        check_image_size(FIGURE4_COLUMNS as u64 * size.0 as u64, rows * size.1 as u64)
            .map_err(|e| format!("--figure4 --size {},{}: {e}", size.0, size.1))?;
    }
    let png = PngOut::create("--out", &args.out)?;
    if args.figure4 {
        let bump = procedural_bump()?;
        let bar = progress::bar(FIGURE4.len() as u64 * size.1 as u64, "render rows");
        let mut panels = Vec::with_capacity(FIGURE4.len());
        for (method, label) in FIGURE4 {
            let mut scene = Scene::new();
            let model = scene.add_model(Model::new(teapot_with(method)?));
            scene
                .add_instance(model, glam::Affine3A::IDENTITY)
                .map_err(|e| e.to_string())?;
            let camera = match args.camera.eye {
                Some(_) => args.camera.camera(&scene)?,
                // A three-quarter view from above, the spout to the right.
                None => args
                    .camera
                    .look_at(Vec3::new(1.25, 2.0, 3.3), Vec3::new(0.12, 0.68, 0.0))?,
            };
            panels.push(Panel {
                pixels: render(&scene, &camera, size, Some(&bump), &bar),
                label: label.to_string(),
            });
        }
        bar.finish_and_clear();
        png.write(size, FIGURE4_COLUMNS, &panels)?;
    } else {
        let scene = args.scene.load()?;
        let camera = args.camera.camera(&scene)?;
        let bump = match args.bump {
            BumpArg::None => None,
            BumpArg::Procedural => Some(procedural_bump()?),
        };
        let bar = progress::bar(size.1 as u64, "render rows");
        let panel = Panel {
            pixels: render(&scene, &camera, size, bump.as_ref(), &bar),
            label: String::new(),
        };
        bar.finish_and_clear();
        png.write(size, 1, &[panel])?;
    }
    writeln!(out, "wrote {}", args.out.display()).map_err(io)
}

#[cfg(test)]
mod tests {
    use super::*;
    use raypick::Projection;

    fn pixel(pixels: &[u8], width: u32, x: u32, y: u32) -> [u8; 3] {
        let i = 3 * (y * width + x) as usize;
        [pixels[i], pixels[i + 1], pixels[i + 2]]
    }

    #[test]
    fn the_teapot_is_drawn_lit_on_the_background() {
        let mut scene = Scene::new();
        let model = scene.add_model(Model::new(teapot_with(None).unwrap()));
        scene.add_instance(model, glam::Affine3A::IDENTITY).unwrap();
        // Looking down −z at the teapot's body, the light from the upper
        // left front: the body's upper left is lit more than its lower right.
        let camera = Camera::look_at(
            Vec3::new(0.0, 0.7, 8.0),
            Vec3::new(0.0, 0.7, 0.0),
            Vec3::Y,
            Projection::Perspective { fov_y: 0.5 },
        )
        .unwrap();
        let (w, h) = (60, 40);
        let bar = ProgressBar::hidden();
        let pixels = render(&scene, &camera, (w, h), None, &bar);
        assert_eq!(pixels.len(), (3 * w * h) as usize);
        assert_eq!(pixel(&pixels, w, 0, 0), BACKGROUND);
        assert_eq!(pixel(&pixels, w, w - 1, h - 1), BACKGROUND);
        let upper_left = pixel(&pixels, w, 26, 17);
        let lower_right = pixel(&pixels, w, 34, 23);
        assert_ne!(upper_left, BACKGROUND);
        assert_ne!(lower_right, BACKGROUND);
        assert!(
            upper_left[0] > lower_right[0],
            "{upper_left:?} {lower_right:?}"
        );
        // The bump changes the shading but keeps the silhouette.
        let bump = procedural_bump().unwrap();
        let bumped = render(&scene, &camera, (w, h), Some(&bump), &bar);
        assert_ne!(bumped, pixels);
        for (a, b) in pixels.chunks(3).zip(bumped.chunks(3)) {
            assert_eq!(a == BACKGROUND, b == BACKGROUND);
        }
    }

    #[test]
    fn every_figure4_mesh_has_tangents() {
        for (method, _) in FIGURE4 {
            let mesh = teapot_with(method).unwrap();
            assert!(mesh
                .tangents()
                .is_some_and(|t| t.iter().all(|t| t.is_finite())));
        }
    }
}
