//! raypick: ray-cast picking and scene queries.
#![warn(missing_docs)]
