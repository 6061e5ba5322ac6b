//! raypick: ray-cast picking and scene queries.
#![warn(missing_docs)]

mod surfaces;

pub use surfaces::{
    collapsed_uv_strip, jittered_torus, mirrored_uv_torus, torus, torus_sheared_uv, uv_sphere,
    Surface, SurfaceMesh, SurfacePoint,
};
