//! Which cells of a 2D grid a viewer sees: the visibility map game AI
//! asks for (fog of war, guards' sight, cover).
//!
//! Rule: cell `c` is visible from the viewer when the segment from the
//! viewer to `c`'s centre crosses no filled cell other than `c` itself,
//! "crosses" as in the grid walk: over a `t` interval of positive length, so
//! a segment through the corner where two filled cells touch diagonally
//! passes between them. A filled cell is visible when nothing is in front
//! of it (you see the wall); the viewer's own cell blocks everything else
//! if it is filled. The walk runs in `f64` from the viewer to each centre
//! (`(W·H)` walks of at most `W + H` cells each).

use glam::Vec3;

use super::grid::Grid2;

/// The answer of [`Grid2::visibility_from`]: one flag per cell, x fastest.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct VisibilityMap {
    dims: [u32; 2],
    visible: Vec<bool>,
}

impl VisibilityMap {
    /// Whether `cell` is visible (`false` outside the grid).
    pub fn is_visible(&self, cell: [u32; 2]) -> bool {
        cell[0] < self.dims[0]
            && cell[1] < self.dims[1]
            && self.visible[(cell[0] + self.dims[0] * cell[1]) as usize]
    }

    /// The flags, x fastest.
    pub fn cells(&self) -> &[bool] {
        &self.visible
    }

    /// The number of visible cells.
    pub fn count(&self) -> usize {
        self.visible.iter().filter(|&&v| v).count()
    }
}

impl Grid2 {
    /// Every cell seen from `viewer` (a world point; its y is ignored, the
    /// grid lies in the `xz` plane), by the rule of the module docs. A
    /// non-finite viewer sees nothing.
    pub fn visibility_from(&self, viewer: Vec3) -> VisibilityMap {
        let lattice = self.lattice();
        let dims = lattice.dims();
        let mut visible = vec![false; lattice.cell_count()];
        if viewer.is_finite() {
            let v = [viewer.x as f64, viewer.z as f64];
            for j in 0..dims[1] {
                for i in 0..dims[0] {
                    let centre = lattice.cell_centre([i, j]);
                    let d = [centre.x - v[0], centre.y - v[1]];
                    let mut walk = lattice.walk(v, d, 0.0, 1.0);
                    let blocked = std::iter::from_fn(|| walk.next_exact())
                        .any(|(cell, ..)| cell != [i, j] && self.is_filled(cell));
                    visible[(i + dims[0] * j) as usize] = !blocked;
                }
            }
        }
        VisibilityMap { dims, visible }
    }
}
