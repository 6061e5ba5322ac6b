//! Arguments shared by several subcommands, and their parsers.

use std::path::PathBuf;

use clap::{Args, ValueEnum};
use glam::Vec3;
use raypick::{Kernel, LoadOptions, Scene};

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
        match &self.scene {
            None => Ok((raypick::default_scene(), Vec::new())),
            Some(path) => raypick::load_scene(path, &LoadOptions::default())
                .map(|loaded| (loaded.scene, loaded.notes))
                .map_err(|e| error_chain(&e)),
        }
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

/// Parses `x,y,z`.
pub fn parse_vec3(s: &str) -> Result<Vec3, String> {
    match parse_floats(s)?.as_slice() {
        &[x, y, z] => Ok(Vec3::new(x, y, z)),
        _ => Err(format!("expected x,y,z, got '{s}'")),
    }
}

/// Parses `a,b` as two finite numbers.
pub fn parse_pair(s: &str) -> Result<(f32, f32), String> {
    match parse_floats(s)?.as_slice() {
        &[a, b] => Ok((a, b)),
        _ => Err(format!("expected two comma-separated numbers, got '{s}'")),
    }
}

/// Parses `W,H` as two positive integers.
pub fn parse_size(s: &str) -> Result<(u32, u32), String> {
    let parts: Vec<&str> = s.split(',').collect();
    match parts.as_slice() {
        [w, h] => {
            let w: u32 = w
                .trim()
                .parse()
                .map_err(|_| format!("bad width in '{s}'"))?;
            let h: u32 = h
                .trim()
                .parse()
                .map_err(|_| format!("bad height in '{s}'"))?;
            if w == 0 || h == 0 {
                return Err(format!("size must be positive, got '{s}'"));
            }
            Ok((w, h))
        }
        _ => Err(format!("expected W,H, got '{s}'")),
    }
}

fn parse_floats(s: &str) -> Result<Vec<f32>, String> {
    s.split(',')
        .map(|p| {
            p.trim()
                .parse::<f32>()
                .ok()
                .filter(|v| v.is_finite())
                .ok_or_else(|| format!("'{}' is not a finite number", p.trim()))
        })
        .collect()
}
