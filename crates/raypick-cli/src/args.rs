//! Arguments shared by several subcommands, and their parsers.

use std::path::PathBuf;

use clap::{Args, ValueEnum};
use glam::Vec3;
use raypick::{Kernel, LoadOptions, Scene};

use crate::progress;

/// Scene files of this many bytes or more are loaded under a spinner.
const LARGE_FILE: u64 = 16_000_000;

/// The scene to load: a file, or the built-in three teapots.
#[derive(Args)]
pub struct SceneArg {
    /// OBJ, glTF or GLB file; the built-in default scene (three Utah teapots) when omitted.
    pub scene: Option<PathBuf>,
}

impl SceneArg {
    /// Loads the scene (or builds the default one).
    pub fn load(&self) -> Result<Scene, String> {
        self.load_with_notes().map(|(scene, _)| scene)
    }

    /// Loads the scene with the loader's notes (skipped primitives, missing
    /// material files); the default scene has none.
    pub fn load_with_notes(&self) -> Result<(Scene, Vec<String>), String> {
        let Some(path) = &self.scene else {
            return Ok((raypick::default_scene(), Vec::new()));
        };
        // The loader reports no progress: a large file gets a spinner.
        let bytes = std::fs::metadata(path).map_or(0, |m| m.len());
        let spinner = (bytes >= LARGE_FILE).then(|| {
            progress::spinner(&format!(
                "loading {} ({} MB)",
                path.display(),
                bytes / 1_000_000
            ))
        });
        let loaded = raypick::load_scene(path, &LoadOptions::default());
        if let Some(spinner) = spinner {
            spinner.finish_and_clear();
        }
        loaded
            .map(|loaded| (loaded.scene, loaded.notes))
            .map_err(|e| error_chain(&e))
    }
}

/// An error and its sources on one line.
fn error_chain(e: &dyn std::error::Error) -> String {
    let mut s = e.to_string();
    let mut source = e.source();
    while let Some(cause) = source {
        let text = cause.to_string();
        if !s.contains(&text) {
            s += &format!(": {text}");
        }
        source = cause.source();
    }
    s.replace('\n', " ")
}

/// `--kernel mt|watertight`.
#[derive(Clone, Copy, ValueEnum)]
pub enum KernelArg {
    /// Möller–Trumbore.
    Mt,
    /// Woop–Benthin–Wald watertight.
    Watertight,
}

impl From<KernelArg> for Kernel {
    fn from(k: KernelArg) -> Self {
        match k {
            KernelArg::Mt => Kernel::MollerTrumbore,
            KernelArg::Watertight => Kernel::Watertight,
        }
    }
}

// Numeric flags take values with a leading minus (`--eye -3,2,10`): each
// is declared `allow_hyphen_values`, so clap hands the value to its parser
// instead of reading it as a flag, and the parser says what is wrong.

/// Largest width or height of an image the command draws, in pixels.
pub const MAX_SIDE: u32 = 16384;
/// Most pixels of an image the command draws (2^25: an 8K frame,
/// 7680×4320, fits). The ID buffer holds 24 bytes a pixel and the picture
/// 3, so the largest image takes under 1 GiB.
pub const MAX_PIXELS: u64 = 1 << 25;

/// Parses `x,y,z` as three finite numbers.
pub fn parse_vec3(s: &str) -> Result<Vec3, String> {
    match parse_floats(s)?.as_slice() {
        &[x, y, z] => Ok(Vec3::new(x, y, z)),
        _ => Err("expected three comma-separated numbers x,y,z".into()),
    }
}

/// Parses `x,y,z` as a direction: three finite numbers, not all zero.
pub fn parse_direction(s: &str) -> Result<Vec3, String> {
    parse_vec3(s).and_then(|v| {
        if v == Vec3::ZERO {
            Err("a direction cannot be the zero vector".into())
        } else {
            Ok(v)
        }
    })
}

/// `v` as the command line writes it: `x,y,z`.
pub fn format_vec3(v: Vec3) -> String {
    format!("{},{},{}", v.x, v.y, v.z)
}

/// Parses `a,b` as two finite numbers.
pub fn parse_pair(s: &str) -> Result<(f32, f32), String> {
    match parse_floats(s)?.as_slice() {
        &[a, b] => Ok((a, b)),
        _ => Err("expected two comma-separated numbers".into()),
    }
}

/// Parses `W,H`: two whole numbers from 1 to [`MAX_SIDE`], at most
/// [`MAX_PIXELS`] together.
pub fn parse_size(s: &str) -> Result<(u32, u32), String> {
    let side = |p: &str| {
        p.trim()
            .parse::<u32>()
            .ok()
            .filter(|v| (1..=MAX_SIDE).contains(v))
    };
    match s.split(',').map(side).collect::<Vec<_>>().as_slice() {
        &[Some(w), Some(h)] => check_image_size(w as u64, h as u64).map(|()| (w, h)),
        _ => Err(format!(
            "expected W,H, two whole numbers from 1 to {MAX_SIDE}"
        )),
    }
}

/// Refuses an image of `w × h` pixels over [`MAX_PIXELS`] before anything
/// is allocated.
pub fn check_image_size(w: u64, h: u64) -> Result<(), String> {
    if w * h > MAX_PIXELS {
        Err(format!(
            "{w}×{h} is {} pixels, more than the {MAX_PIXELS} an image may have",
            w * h
        ))
    } else {
        Ok(())
    }
}

/// Parses a vertical field of view in degrees, strictly between 0 and 180.
pub fn parse_fov(s: &str) -> Result<f32, String> {
    // The camera takes radians in (0, π): 180° and anything that rounds to
    // π in f32 is refused here too, and NaN fails every comparison.
    s.trim()
        .parse::<f32>()
        .ok()
        .filter(|&deg| {
            deg > 0.0 && deg.to_radians() > 0.0 && deg.to_radians() < std::f32::consts::PI
        })
        .ok_or_else(|| "expected degrees strictly between 0 and 180".to_string())
}

/// Parses a finite number that is zero or more.
pub fn parse_non_negative(s: &str) -> Result<f32, String> {
    let v = parse_number(s)?;
    if v >= 0.0 {
        Ok(v)
    } else {
        Err(format!("must be 0 or more, got {v}"))
    }
}

/// Parses a whole number from `min` to `max`.
pub fn parse_whole(s: &str, min: u64, max: u64) -> Result<u64, String> {
    s.trim()
        .parse::<u64>()
        .ok()
        .filter(|v| (min..=max).contains(v))
        .ok_or_else(|| format!("expected a whole number from {min} to {max}"))
}

fn parse_number(s: &str) -> Result<f32, String> {
    s.trim()
        .parse::<f32>()
        .ok()
        .filter(|v| v.is_finite())
        .ok_or_else(|| format!("'{}' is not a finite number", s.trim()))
}

fn parse_floats(s: &str) -> Result<Vec<f32>, String> {
    s.split(',').map(parse_number).collect()
}
