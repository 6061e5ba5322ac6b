//! Names the Cargo profile this crate is built in, for the bench's report
//! (`RAYPICK_PROFILE`): the folder of the target directory that holds the
//! build scripts' `build/` folder (`release`, `lto`, `debug`), else
//! Cargo's `PROFILE` (`release` or `debug`). With the feature `tinybvh`,
//! also compiles the vendored tinybvh ([`tinybvh`]).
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
    #[cfg(feature = "tinybvh")]
    tinybvh(&out_dir);
}

/// `native/tinybvh_wrapper.cpp` over `vendor/tinybvh/tiny_bvh.h`, compiled
/// once per layout into a static library of its own, each with the
/// instruction set its layout needs (the Rust side checks the CPU before it
/// calls one): BVH8_CPU with AVX2 and FMA, BVH4_CPU with SSE4.2. The rest
/// of the build keeps its own target features. x86_64 only: on other
/// targets nothing is compiled and the module reports no layout.
#[cfg(feature = "tinybvh")]
fn tinybvh(out_dir: &str) {
    println!("cargo:rerun-if-changed=native/tinybvh_wrapper.cpp");
    println!("cargo:rerun-if-changed=vendor/tinybvh/tiny_bvh.h");
    if std::env::var("CARGO_CFG_TARGET_ARCH").as_deref() != Ok("x86_64") {
        return;
    }
    for (prefix, layout, flags) in [
        ("bvh8", "BVH8_CPU", &["-mavx2", "-mfma"][..]),
        ("bvh4", "BVH4_CPU", &["-msse4.2"][..]),
    ] {
        let dir = std::path::Path::new(out_dir).join(prefix);
        std::fs::create_dir_all(&dir).expect("OUT_DIR is writable");
        let mut build = cc::Build::new();
        build
            .cpp(true)
            .std("c++17")
            .file("native/tinybvh_wrapper.cpp")
            .include("vendor/tinybvh")
            .out_dir(&dir)
            // A reference is measured optimised, in every profile.
            .opt_level(3)
            .define("NDEBUG", None)
            .define("RAYPICK_TINYBVH_PREFIX", prefix)
            .define("RAYPICK_TINYBVH_LAYOUT", layout)
            .define(
                "RAYPICK_TINYBVH_NAMESPACE",
                format!("tinybvh_{prefix}").as_str(),
            )
            // The header's own warnings (unused values, its #pragma
            // messages) are not ours to fix.
            .warnings(false);
        for flag in flags {
            build.flag(flag);
        }
        build.compile(&format!("raypick_tinybvh_{prefix}"));
    }
}
