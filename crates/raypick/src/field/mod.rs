//! Ray casting through regular grids: what ray casting does besides picking.
//!
//! - [`grid`]: 2D and 3D occupancy grids walked cell by cell (Amanatides and
//!   Woo, "A Fast Voxel Traversal Algorithm for Ray Tracing", Eurographics
//!   1987): the first filled cell with its entry `t` and face, and every cell
//!   crossed with its entry and exit `t` (a Wolfenstein-style ray caster, a
//!   voxel world).
//! - [`heightmap`]: a terrain of `W×H` heights, two triangles per cell, cast
//!   exactly and with a max-height pyramid that skips empty space.
//! - [`volume`]: absorption-only transmittance `exp(−∫σ ds)` through a grid of
//!   densities interpolated trilinearly.
//! - [`visibility`]: which cells of a 2D grid a viewer sees (game AI).
//!
//! Line of sight between points of a [`Scene`](crate::Scene) is a scene query:
//! [`Scene::line_of_sight`](crate::Scene::line_of_sight).
//!
//! # Conventions
//!
//! - Every query takes the engine's [`Ray`](crate::Ray): `origin + t·direction`,
//!   the direction not necessarily unit, `t` in units of it. Results carry `t`
//!   as `f32` like every other hit of the engine; it is computed in `f64`.
//! - A lattice has an `f64` origin (its minimum corner), a positive cell size
//!   per axis and a cell count per axis. Cell `k` along an axis covers
//!   `[origin + k·size, origin + (k+1)·size)`. The ray origin is made relative
//!   to the lattice origin in `f64` before anything else, so grids far from
//!   the world origin keep their precision.
//! - 2D grids (the ray caster's map, the heightmap, the visibility map) lie in
//!   the world's `xz` plane (the engine's y is up): axis 0 is x, axis 1 is z,
//!   and the ray's y component is ignored, which leaves `t` unchanged: a
//!   camera ray's `t` on a 2D wall is its 3D `t`. 3D grids use x, y, z.
//! - A crossing is a cell the ray passes through over a `t` interval of
//!   positive length. A ray through an edge or corner steps every tied axis at
//!   once, so cells it only touches at a point are not crossed. A ray lying
//!   in a cell face (zero direction component) belongs to the cell above the
//!   face (the half-open rule), and a grid's far face along such an axis is
//!   outside it.
//! - Bad input to a constructor is a [`FieldError`]; queries never fail: a
//!   ray with a NaN or zero (in the grid's plane) direction crosses nothing.

pub mod grid;
pub mod heightmap;
pub mod visibility;
pub mod volume;

pub use grid::{
    Cells, Crossing, Face, Grid, Grid2, Grid3, GridHit, Lattice, Lattice2, Lattice3, Side,
};
pub use heightmap::{Heightmap, HeightmapHit};
pub use visibility::VisibilityMap;
pub use volume::Volume;

/// Why a grid, heightmap or volume could not be built.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum FieldError {
    /// An axis has no cells.
    #[error("grid axis {axis} has no cells")]
    EmptyAxis {
        /// The axis (0 = x; 1 = y, or z for a 2D grid; 2 = z).
        axis: usize,
    },
    /// The cell count does not fit in memory indices.
    #[error("grid of {dims:?} cells is too large")]
    TooLarge {
        /// The requested cell counts.
        dims: Vec<u32>,
    },
    /// A cell size is zero, negative or not finite.
    #[error("cell size {size} on axis {axis} is not a positive finite number")]
    BadCellSize {
        /// The axis.
        axis: usize,
        /// The size given.
        size: f64,
    },
    /// The origin is not finite.
    #[error("grid origin is not finite")]
    NonFiniteOrigin,
    /// The data has the wrong number of values.
    #[error("expected {expected} values, got {got}")]
    LengthMismatch {
        /// Values the grid needs.
        expected: usize,
        /// Values given.
        got: usize,
    },
    /// A height or density is NaN or infinite, or a density is negative.
    #[error("value {index} ({value}) is not allowed here")]
    BadValue {
        /// Index of the value in the data.
        index: usize,
        /// The value.
        value: f32,
    },
}
