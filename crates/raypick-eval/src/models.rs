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
    let dir = match std::env::var_os("RAYPICK_MODELS") {
        Some(dir) => PathBuf::from(dir),
        None => PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../../shared/models"),
    };
    if dir.is_dir() {
        return Some(dir);
    }
    let required = std::env::var("RAYPICK_REQUIRE_MODELS").is_ok_and(|v| v == "1");
    assert!(
        !required,
        "{} not found and RAYPICK_REQUIRE_MODELS=1: the real models are required here",
        dir.display()
    );
    eprintln!(
        "SKIPPED: {} not found (real test models are not part of the repository)",
        dir.display()
    );
    None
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
