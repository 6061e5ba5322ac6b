//! What measures and checks raypick, apart from the library an editor links:
//! the benchmark workloads, the accuracy and tangent-accuracy experiments and
//! their surfaces, the view-space baseline (the seed's first method), Intel
//! Embree as a reference (feature `embree`) and the cross-check against it,
//! tinybvh as a second reference (feature `tinybvh`), the builder presets
//! against pick speed,
//! the f64 brute-force oracle the tests compare with, and the bench tables
//! and charts. It uses only raypick's public API.
#![warn(missing_docs)]

pub mod accuracy;
pub mod bench;
pub mod build_shapes;
pub mod chart;
#[cfg(feature = "embree")]
pub mod crosscheck;
#[cfg(feature = "embree")]
pub mod embree;
pub mod idbuffer;
pub mod idbuffer_bench;
pub mod line_oracle;
pub mod meshes;
pub mod models;
pub mod oracle;
pub mod preset_bench;
pub mod rng;
pub mod select_oracle;
pub mod surfaces;
pub mod tangent_accuracy;
pub mod tangent_experiment;
#[cfg(feature = "tinybvh")]
pub mod tinybvh;
pub mod view_space;
pub mod workload;
