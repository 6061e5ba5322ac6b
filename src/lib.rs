//! raypick: ray-cast picking and scene queries.
#![warn(missing_docs)]

mod normal_map;
mod surfaces;
mod tangent;
mod tangent_accuracy;

pub use normal_map::{
    decode_rgb8, encode_rgb8, perturb_non_orthogonal, perturb_normal_at, perturb_tangent_space,
    perturb_view_space, BumpDirection, HeightMap, NormalMap, NormalMapConvention, TextureError,
};
pub use surfaces::{
    collapsed_uv_strip, jittered_torus, mirrored_uv_torus, torus, torus_sheared_uv, uv_sphere,
    Surface, SurfaceMesh, SurfacePoint,
};
pub use tangent::{generate_tangents, orthonormal_frame, tangent_from_frame, TangentMethod};
pub use tangent_accuracy::{tangent_accuracy, TangentAccuracy, TangentErrorStats};
