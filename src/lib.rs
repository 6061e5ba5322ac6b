//! raypick: ray-cast picking and scene queries.
#![warn(missing_docs)]

mod teapot;
pub use teapot::{eval_patch, tessellate_teapot, TeapotMesh};
