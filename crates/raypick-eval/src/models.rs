//! The real models the tests and benches read from the project's shared
//! folder (`../shared/models` beside the repository, or `RAYPICK_MODELS`),
//! which is not part of the repository.
//!
//! Where the folder is absent (a user's fresh clone) a test that needs it
//! skips with a notice; with `RAYPICK_REQUIRE_MODELS=1` (CI sets it) it
//! fails instead, so a missing folder can never pass for a green run.

use std::path::PathBuf;

/// The models folder: `RAYPICK_MODELS` if set, else `shared/models` beside
/// the repository. `None` (with a printed notice) where it is absent.
///
/// # Panics
///
/// Where it is absent and `RAYPICK_REQUIRE_MODELS` is `1`.
pub fn models_dir() -> Option<PathBuf> {
    find_models_dir().unwrap_or_else(|e| panic!("{e}"))
}

/// [`models_dir`] for callers that report errors instead of panicking (the
/// CLI): the folder, `Ok(None)` (with a printed notice) where it is absent,
/// and an error where it is absent and `RAYPICK_REQUIRE_MODELS` is `1`.
pub fn find_models_dir() -> Result<Option<PathBuf>, String> {
    let dir = match std::env::var_os("RAYPICK_MODELS") {
        Some(dir) => PathBuf::from(dir),
        None => PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../../shared/models"),
    };
    if dir.is_dir() {
        return Ok(Some(dir));
    }
    if std::env::var("RAYPICK_REQUIRE_MODELS").is_ok_and(|v| v == "1") {
        return Err(format!(
            "{} not found and RAYPICK_REQUIRE_MODELS=1: the real models are required here",
            dir.display()
        ));
    }
    eprintln!(
        "SKIPPED: {} not found (real test models are not part of the repository)",
        dir.display()
    );
    Ok(None)
}

/// A real model loaded from [`models_dir`] (`None` where it is absent).
///
/// # Panics
///
/// On a load error, or as [`models_dir`] does.
pub fn load_model(relative: &str) -> Option<raypick::LoadedScene> {
    let path = models_dir()?.join(relative);
    Some(
        raypick::load_scene(&path, &raypick::LoadOptions::default())
            .unwrap_or_else(|e| panic!("{relative}: {e}")),
    )
}

/// The shared meshes the single-model measurements use, as (name, path in
/// [`models_dir`]): the UV teapot (15.7k triangles), the Stanford bunny
/// (69k) and the Stanford dragon at its second resolution (202k).
pub const SHARED_MESHES: [(&str, &str); 3] = [
    ("teapot", "obj/teapot_uv/teapot.obj"),
    ("bunny", "obj/stanford_bunny/stanford-bunny.obj"),
    ("dragon", "obj/stanford_dragon/dragon_vrip_res2.obj"),
];

/// Every [`SHARED_MESHES`] entry loaded as one mesh (every object of its
/// file joined, [`crate::workload::single_mesh`]), as (name, mesh): empty
/// where the folder is absent (with a notice), an error where it is
/// required ([`find_models_dir`]) or a file does not load.
pub fn shared_meshes() -> Result<Vec<(&'static str, raypick::Mesh)>, String> {
    let Some(dir) = find_models_dir()? else {
        return Ok(Vec::new());
    };
    SHARED_MESHES
        .iter()
        .map(|&(name, relative)| {
            let loaded = raypick::load_scene(&dir.join(relative), &raypick::LoadOptions::default())
                .map_err(|e| format!("{relative}: {e}"))?;
            let mesh = crate::workload::single_mesh(&loaded.scene)
                .map_err(|e| format!("{relative}: {e}"))?;
            Ok((name, mesh))
        })
        .collect()
}
