//! Names the Cargo profile this crate is built in, for the bench's report
//! (`RAYPICK_PROFILE`): the folder of the target directory that holds the
//! build scripts' `build/` folder (`release`, `lto`, `debug`), else
//! Cargo's `PROFILE` (`release` or `debug`).
fn main() {
    let out_dir = std::env::var("OUT_DIR").unwrap_or_default();
    let from_out_dir = std::path::Path::new(&out_dir)
        .ancestors()
        .find(|dir| dir.file_name().is_some_and(|name| name == "build"))
        .and_then(|build| build.parent()?.file_name()?.to_str().map(String::from));
    let profile = from_out_dir
        .or_else(|| std::env::var("PROFILE").ok())
        .unwrap_or_else(|| "unknown".into());
    println!("cargo:rustc-env=RAYPICK_PROFILE={profile}");
    println!("cargo:rerun-if-changed=build.rs");
}
