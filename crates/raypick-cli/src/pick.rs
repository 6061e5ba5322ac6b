//! `raypick pick`: the ray through one pixel.

use std::io::Write;

use clap::{Args, ValueEnum};
use glam::Vec3;
use raypick::idbuffer::IdBufferSettings;
use raypick::select::{PrimitiveHit, SnapSettings};
use raypick::{Camera, CameraError, Projection, RayCastSettings, Scene};

use crate::args::{
    format_vec3, parse_direction, parse_fov, parse_pair, parse_size, parse_vec3, KernelArg,
    SceneArg,
};
use crate::json::{describe, to_line, HitLine};
use crate::lines_json::{describe_line, describe_point, PrimitiveLine};

/// Camera flags shared by the commands that look through a camera.
#[derive(Args)]
pub struct CameraArgs {
    /// Image size in pixels: at most 16384 a side and 2^25 (33,554,432) pixels.
    #[arg(long, allow_hyphen_values = true, value_parser = parse_size, default_value = "800,600", value_name = "W,H")]
    pub size: (u32, u32),
    /// Eye position (with --target); without both, the camera frames the scene's bounds from +z.
    #[arg(long, allow_hyphen_values = true, value_parser = parse_vec3, value_name = "x,y,z", requires = "target")]
    pub eye: Option<Vec3>,
    /// Point looked at.
    #[arg(long, allow_hyphen_values = true, value_parser = parse_vec3, value_name = "x,y,z", requires = "eye")]
    pub target: Option<Vec3>,
    /// Up direction.
    #[arg(long, allow_hyphen_values = true, value_parser = parse_direction, value_name = "x,y,z", default_value = "0,1,0")]
    pub up: Vec3,
    /// Vertical field of view in degrees.
    #[arg(long, allow_hyphen_values = true, value_parser = parse_fov, default_value = "45", value_name = "DEG")]
    pub fov: f32,
}

impl CameraArgs {
    /// `pixel` as given to `flag`, if it lies on the `--size` image
    /// (`0..=W`, `0..=H`: edges included, pixel centres at +0.5).
    pub fn pixel_on_image(&self, flag: &str, (x, y): (f32, f32)) -> Result<(f32, f32), String> {
        let (w, h) = self.size;
        if (0.0..=w as f32).contains(&x) && (0.0..=h as f32).contains(&y) {
            Ok((x, y))
        } else {
            Err(format!(
                "{flag} {x},{y} is outside the {w}×{h} image (x from 0 to {w}, y from 0 to {h})"
            ))
        }
    }

    /// The camera these flags describe, framing `scene` when no eye is given.
    pub fn camera(&self, scene: &Scene) -> Result<Camera, String> {
        let fov_y = self.fov.to_radians();
        let (eye, target) = match (self.eye, self.target) {
            (Some(eye), Some(target)) => (eye, target),
            _ => {
                let b = scene.world_bounds();
                if !b.is_valid() {
                    return Err("the scene is empty: nothing to frame".into());
                }
                let radius = ((b.max - b.min).length() * 0.5).max(f32::MIN_POSITIVE);
                // The bounding sphere fits the vertical field of view, 5 % margin.
                let distance = radius / (fov_y * 0.5).sin() * 1.05;
                let eye = b.center() + Vec3::Z * distance;
                if !eye.is_finite() {
                    return Err(format!(
                        "the scene's bounds {:?} .. {:?} are too large to frame from +z: give --eye and --target",
                        b.min.to_array(),
                        b.max.to_array()
                    ));
                }
                (eye, b.center())
            }
        };
        self.look_at(eye, target)
    }

    /// The camera at `eye` looking at `target` with these flags' `--up` and
    /// `--fov`; an error names the flags at fault.
    pub fn look_at(&self, eye: Vec3, target: Vec3) -> Result<Camera, String> {
        let projection = Projection::Perspective {
            fov_y: self.fov.to_radians(),
        };
        Camera::look_at(eye, target, self.up, projection).map_err(|e| match e {
            CameraError::Degenerate if eye == target => format!(
                "--eye and --target are the same point {}: the camera looks nowhere",
                format_vec3(eye)
            ),
            CameraError::Degenerate => format!(
                "--up {} is parallel to the view direction {}: give an up that is not",
                format_vec3(self.up),
                format_vec3(target - eye)
            ),
            e => format!("--fov {}: {e}", self.fov),
        })
    }
}

/// `--method`: how `pick` finds what is under the pixel.
#[derive(Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum MethodArg {
    /// The ray through the pixel, through the BVHs in model space.
    Ray,
    /// A 1×1 ID-buffer pass at the pixel, completed from its barycentrics
    /// into the same hit (docs/idbuffer.md).
    IdBuffer,
}

/// `raypick pick` arguments.
#[derive(Args)]
pub struct PickArgs {
    #[command(flatten)]
    scene: SceneArg,
    /// Pixel coordinates (pixel centres at +0.5, y down).
    #[arg(long, allow_hyphen_values = true, value_parser = parse_pair, value_name = "X,Y")]
    pixel: (f32, f32),
    #[command(flatten)]
    camera: CameraArgs,
    /// Triangle kernel (--method ray).
    #[arg(long, value_enum, default_value = "watertight")]
    kernel: KernelArg,
    /// How to pick.
    #[arg(long, value_enum, default_value = "ray")]
    method: MethodArg,
    /// With --method id-buffer: draw no barycentrics, so the pick names the
    /// instance and triangle only (no t, u, v, point, uv or frame).
    #[arg(long, requires = "method")]
    no_barycentrics: bool,
    /// The K-th (0-based, wrapping) distinct instance under the pixel in
    /// click-cycling order (nearest hit first, equal t by id) instead of the
    /// nearest (--method ray).
    #[arg(long, value_name = "K")]
    cycle: Option<usize>,
    /// Also pick line segments and points within PX pixels of the pixel
    /// (visible ones only; one nearer in pixels wins, and any wins over the
    /// triangle under the pixel); the JSON gains `kind`
    /// (docs/json.md, `primitive-line`). --method ray, no --cycle.
    #[arg(long, allow_hyphen_values = true, value_name = "PX", value_parser = parse_radius, conflicts_with = "cycle")]
    lines_radius: Option<f32>,
    /// One JSON line, the same object as a line of `cast --json`.
    #[arg(long)]
    json: bool,
}

/// A radius in pixels: finite, not negative.
fn parse_radius(s: &str) -> Result<f32, String> {
    match s.trim().parse::<f32>() {
        Ok(r) if r.is_finite() && r >= 0.0 => Ok(r),
        _ => Err(format!(
            "`{s}` is not a radius in pixels (a finite number ≥ 0)"
        )),
    }
}

/// `pick --lines-radius`: triangles, lines and points together.
fn run_with_lines(args: &PickArgs, radius: f32, out: &mut impl Write) -> Result<(), String> {
    if args.method != MethodArg::Ray {
        return Err("--lines-radius needs --method ray".into());
    }
    let (x, y) = args.camera.pixel_on_image("--pixel", args.pixel)?;
    let scene = args.scene.load()?;
    let camera = args.camera.camera(&scene)?;
    let (w, h) = args.camera.size;
    let rays = RayCastSettings::default().with_kernel(args.kernel.into());
    let lines = SnapSettings::default().with_radius(radius);
    let hit = scene.pick_primitive(&camera, x, y, w, h, &lines, &rays);
    let io = super::io_error;
    if args.json {
        let line = PrimitiveLine::new(hit.as_ref(), &scene);
        return writeln!(out, "{}", to_line(&line)?).map_err(io);
    }
    let text = match &hit {
        None => "miss".to_string(),
        Some(PrimitiveHit::Triangle(h)) => describe(h, &scene),
        Some(PrimitiveHit::Line(h)) => describe_line(h, &scene),
        Some(PrimitiveHit::Point(h)) => describe_point(h, &scene),
    };
    writeln!(out, "{text}").map_err(io)
}

/// Runs `pick`.
pub fn run(args: &PickArgs, out: &mut impl Write) -> Result<(), String> {
    if let Some(radius) = args.lines_radius {
        return run_with_lines(args, radius, out);
    }
    let (x, y) = args.camera.pixel_on_image("--pixel", args.pixel)?;
    let scene = args.scene.load()?;
    let camera = args.camera.camera(&scene)?;
    let (w, h) = args.camera.size;
    let ray = camera.ray_through_pixel(x, y, w, h);
    let (hit, line) = match args.method {
        MethodArg::Ray => {
            let settings = RayCastSettings::default().with_kernel(args.kernel.into());
            let hit = match args.cycle {
                None => scene.cast_ray(&ray, &settings),
                Some(k) => {
                    let hits = raypick::select::distinct_hits(&scene, &ray, &settings);
                    (!hits.is_empty()).then(|| hits[k % hits.len()])
                }
            };
            let line = HitLine::new(0, hit.as_ref(), &scene);
            (hit, line)
        }
        MethodArg::IdBuffer if args.cycle.is_some() => {
            return Err("--cycle needs --method ray".into());
        }
        MethodArg::IdBuffer => {
            let settings = IdBufferSettings::default().with_barycentrics(!args.no_barycentrics);
            let pixel = scene.pick_id(&camera, x, y, w, h, &settings);
            let hit = pixel
                .and_then(|p| p.ray_hit(&scene, &ray))
                .and_then(|r| scene.complete_hit(&r));
            let line = match (pixel, &hit) {
                (Some(p), None) => {
                    HitLine::triangle_only(0, p.instance, p.triangle, ray.direction, &scene)
                }
                _ => HitLine::new(0, hit.as_ref(), &scene),
            };
            (hit, line)
        }
    };
    let io = super::io_error;
    if args.json {
        writeln!(out, "{}", to_line(&line)?).map_err(io)
    } else {
        match (&hit, line.instance_and_triangle()) {
            (Some(h), _) => writeln!(out, "{}", describe(h, &scene)).map_err(io),
            (None, Some((instance, triangle))) => writeln!(
                out,
                "hit instance {instance}, triangle {triangle} (no point: picked without barycentrics)"
            )
            .map_err(io),
            (None, None) => writeln!(out, "miss").map_err(io),
        }
    }
}
