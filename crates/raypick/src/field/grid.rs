//! Occupancy grids in 2D and 3D, walked cell by cell along a ray
//! (Amanatides and Woo 1987).
//!
//! The walk keeps, per axis, the `t` of the next cell boundary and steps
//! the axis (or every tied axis) with the smallest. Each boundary's `t` is
//! computed in closed form, `t = (k·size − (o − origin)) / d` in `f64`, not
//! accumulated by repeated additions, so a boundary shared by two cells has
//! one `t`, the walk agrees with a per-cell slab test that uses the same
//! formula bit for bit, and no drift builds up along long rays.

use glam::{DVec2, DVec3, Vec3};

use super::FieldError;
use crate::Ray;

/// Which side of a cell a face is on, along its axis.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Side {
    /// The face at the cell's smaller coordinate (entered moving towards +).
    Min,
    /// The face at the cell's larger coordinate (entered moving towards −).
    Max,
}

/// A face of a cell: its axis (0 = x; 1 = y in 3D, z in 2D; 2 = z) and side.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub struct Face {
    /// The axis the face is perpendicular to.
    pub axis: usize,
    /// Which side of the cell.
    pub side: Side,
}

impl Face {
    /// The outward unit normal of the face in world space (for a 2D grid in
    /// the `xz` plane, axis 1 is z).
    pub fn normal(self, dims: usize) -> Vec3 {
        let axis = if dims == 2 && self.axis == 1 {
            2
        } else {
            self.axis
        };
        let mut n = Vec3::ZERO;
        n[axis] = match self.side {
            Side::Min => -1.0,
            Side::Max => 1.0,
        };
        n
    }
}

/// A cell crossed by a ray: the `t` interval it spends inside (positive
/// length) and the face it came in through (`None` when the walk started
/// inside the cell, at `t_min`). At an edge or corner the face is the one
/// of the lowest tied axis.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Crossing<const N: usize> {
    /// The cell's index per axis.
    pub cell: [u32; N],
    /// Where the ray enters the cell (or `t_min`).
    pub t_enter: f32,
    /// Where it leaves (or `t_max`).
    pub t_exit: f32,
    /// The face it entered through.
    pub face: Option<Face>,
}

/// The first filled cell along a ray: the crossing of that cell.
pub type GridHit<const N: usize> = Crossing<N>;

/// The geometry of a regular grid: an `f64` minimum corner, a cell size and
/// a cell count per axis. Cell `k` covers `[origin + k·size, origin +
/// (k+1)·size)` along each axis (see the module conventions of
/// [`field`](crate::field)).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Lattice<const N: usize> {
    origin: [f64; N],
    cell_size: [f64; N],
    dims: [u32; N],
}

/// A 2D lattice in the world `xz` plane (axis 0 = x, axis 1 = z).
pub type Lattice2 = Lattice<2>;
/// A 3D lattice (axes x, y, z).
pub type Lattice3 = Lattice<3>;

impl<const N: usize> Lattice<N> {
    /// A lattice of `dims` cells of `cell_size` from `origin`.
    ///
    /// Errors: [`FieldError::NonFiniteOrigin`], [`FieldError::BadCellSize`],
    /// [`FieldError::EmptyAxis`], [`FieldError::TooLarge`] (more than
    /// `u32::MAX` cells in all, so that every index fits in a `u32`).
    pub fn new(origin: [f64; N], cell_size: [f64; N], dims: [u32; N]) -> Result<Self, FieldError> {
        if origin.iter().any(|o| !o.is_finite()) {
            return Err(FieldError::NonFiniteOrigin);
        }
        for axis in 0..N {
            let size = cell_size[axis];
            if !(size.is_finite() && size > 0.0) {
                return Err(FieldError::BadCellSize { axis, size });
            }
            if dims[axis] == 0 {
                return Err(FieldError::EmptyAxis { axis });
            }
        }
        let count = dims
            .iter()
            .try_fold(1u64, |acc, &d| acc.checked_mul(d as u64));
        if count.is_none_or(|c| c > u32::MAX as u64) {
            return Err(FieldError::TooLarge {
                dims: dims.to_vec(),
            });
        }
        Ok(Self {
            origin,
            cell_size,
            dims,
        })
    }

    /// The minimum corner.
    pub fn origin(&self) -> [f64; N] {
        self.origin
    }

    /// The cell size per axis.
    pub fn cell_size(&self) -> [f64; N] {
        self.cell_size
    }

    /// The cell count per axis.
    pub fn dims(&self) -> [u32; N] {
        self.dims
    }

    /// The number of cells.
    pub fn cell_count(&self) -> usize {
        self.dims.iter().map(|&d| d as usize).product()
    }

    /// The linear index of `cell` (axis 0 fastest), or `None` outside.
    pub fn index(&self, cell: [u32; N]) -> Option<usize> {
        let mut index = 0usize;
        for axis in (0..N).rev() {
            if cell[axis] >= self.dims[axis] {
                return None;
            }
            index = index * self.dims[axis] as usize + cell[axis] as usize;
        }
        Some(index)
    }

    /// The walk over the cells crossed for `t ∈ [t_min, t_max]`, given the
    /// ray's components on the lattice's axes.
    pub(crate) fn walk(
        &self,
        origin: [f64; N],
        direction: [f64; N],
        t_min: f64,
        t_max: f64,
    ) -> Cells<N> {
        let mut rel = [0.0; N];
        for axis in 0..N {
            rel[axis] = origin[axis] - self.origin[axis];
        }
        Cells::new(rel, direction, self.cell_size, self.dims, t_min, t_max)
    }
}

impl Lattice2 {
    /// A 2D lattice from glam values: `origin` and `cell_size` as `(x, z)`.
    pub fn from_xz(origin: DVec2, cell_size: DVec2, dims: [u32; 2]) -> Result<Self, FieldError> {
        Self::new(origin.to_array(), cell_size.to_array(), dims)
    }

    /// Every cell the ray's `xz` projection crosses for `t ∈ [t_min, t_max]`,
    /// in order along the ray.
    pub fn cells(&self, ray: &Ray, t_min: f32, t_max: f32) -> Cells<2> {
        let (o, d) = (ray.origin.as_dvec3(), ray.direction.as_dvec3());
        self.walk([o.x, o.z], [d.x, d.z], t_min as f64, t_max as f64)
    }

    /// The centre of `cell` as `(x, z)`.
    pub fn cell_centre(&self, cell: [u32; 2]) -> DVec2 {
        DVec2::new(
            self.origin[0] + (cell[0] as f64 + 0.5) * self.cell_size[0],
            self.origin[1] + (cell[1] as f64 + 0.5) * self.cell_size[1],
        )
    }
}

impl Lattice3 {
    /// A 3D lattice from glam values.
    pub fn from_dvec3(origin: DVec3, cell_size: DVec3, dims: [u32; 3]) -> Result<Self, FieldError> {
        Self::new(origin.to_array(), cell_size.to_array(), dims)
    }

    /// Every cell the ray crosses for `t ∈ [t_min, t_max]`, in order.
    pub fn cells(&self, ray: &Ray, t_min: f32, t_max: f32) -> Cells<3> {
        let (o, d) = (ray.origin.as_dvec3(), ray.direction.as_dvec3());
        self.walk(o.to_array(), d.to_array(), t_min as f64, t_max as f64)
    }
}

/// The iterator over the cells a ray crosses ([`Lattice2::cells`],
/// [`Lattice3::cells`]), in order of increasing `t`.
#[derive(Clone, Debug)]
pub struct Cells<const N: usize> {
    /// Ray origin minus lattice origin, world units.
    rel: [f64; N],
    direction: [f64; N],
    size: [f64; N],
    dims: [u32; N],
    cell: [u32; N],
    /// `t` of the next boundary per axis (`∞` on axes the ray does not move along).
    next: [f64; N],
    /// `t` of the boundary after that, computed a step ahead so that its
    /// division is not on the walk's critical path.
    after: [f64; N],
    /// Entry `t` of the current cell.
    t: f64,
    face: Option<Face>,
    t_end: f64,
    done: bool,
}

impl<const N: usize> Cells<N> {
    /// `t` of the boundary plane `k` on `axis`: the one formula every cell
    /// sharing that plane uses.
    #[inline(always)]
    fn plane_t(&self, axis: usize, k: u32) -> f64 {
        self.plane_t_at(axis, k as f64)
    }

    /// [`Cells::plane_t`] for a plane index that may lie beyond the grid.
    #[inline(always)]
    fn plane_t_at(&self, axis: usize, k: f64) -> f64 {
        (k * self.size[axis] - self.rel[axis]) / self.direction[axis]
    }

    fn new(
        rel: [f64; N],
        direction: [f64; N],
        size: [f64; N],
        dims: [u32; N],
        t_min: f64,
        t_max: f64,
    ) -> Self {
        let mut walk = Self {
            rel,
            direction,
            size,
            dims,
            cell: [0; N],
            next: [f64::INFINITY; N],
            after: [f64::INFINITY; N],
            t: t_min,
            face: None,
            t_end: t_max,
            done: true,
        };
        let valid = rel.iter().chain(direction.iter()).all(|v| v.is_finite())
            && direction.iter().any(|&d| d != 0.0)
            && !t_min.is_nan()
            && !t_max.is_nan();
        if !valid {
            return walk;
        }
        // Clip [t_min, t_max] to the lattice; fix the axes the ray lies along.
        let (mut t0, mut t1) = (t_min, t_max);
        for axis in 0..N {
            let d = direction[axis];
            if d == 0.0 {
                let k = (rel[axis] / size[axis]).floor();
                if !(k >= 0.0 && k < dims[axis] as f64) {
                    return walk;
                }
                // The half-open rule, on the exact products.
                let mut k = k as u32;
                if (k as f64) * size[axis] > rel[axis] {
                    if k == 0 {
                        return walk;
                    }
                    k -= 1;
                } else if ((k + 1) as f64) * size[axis] <= rel[axis] {
                    k += 1;
                    if k >= dims[axis] {
                        return walk;
                    }
                }
                walk.cell[axis] = k;
            } else {
                let (a, b) = (walk.plane_t(axis, 0), walk.plane_t(axis, dims[axis]));
                let (enter, exit) = if d > 0.0 { (a, b) } else { (b, a) };
                t0 = t0.max(enter);
                t1 = t1.min(exit);
            }
        }
        if t0 >= t1 {
            return walk;
        }
        // The start cell on the moving axes: the cell whose entry plane is
        // at or before t0 and whose exit plane is after it.
        for axis in 0..N {
            let d = direction[axis];
            if d == 0.0 {
                continue;
            }
            let last = dims[axis] - 1;
            let guess = ((rel[axis] + t0 * d) / size[axis]).floor();
            let mut k = guess.clamp(0.0, last as f64) as u32;
            if d > 0.0 {
                while k < last && walk.plane_t(axis, k + 1) <= t0 {
                    k += 1;
                }
                while k > 0 && walk.plane_t(axis, k) > t0 {
                    k -= 1;
                }
                walk.next[axis] = walk.plane_t(axis, k + 1);
                walk.after[axis] = walk.plane_t_at(axis, k as f64 + 2.0);
            } else {
                while k > 0 && walk.plane_t(axis, k) <= t0 {
                    k -= 1;
                }
                while k < last && walk.plane_t(axis, k + 1) > t0 {
                    k += 1;
                }
                walk.next[axis] = walk.plane_t(axis, k);
                walk.after[axis] = walk.plane_t_at(axis, k as f64 - 1.0);
            }
            walk.cell[axis] = k;
        }
        // The entry face: the lowest axis whose entry plane is at t0.
        walk.face = (0..N).find_map(|axis| {
            let d = direction[axis];
            let k = walk.cell[axis];
            if d > 0.0 && walk.plane_t(axis, k) == t0 {
                Some(Face {
                    axis,
                    side: Side::Min,
                })
            } else if d < 0.0 && walk.plane_t(axis, k + 1) == t0 {
                Some(Face {
                    axis,
                    side: Side::Max,
                })
            } else {
                None
            }
        });
        walk.t = t0;
        walk.t_end = t1;
        walk.done = false;
        walk
    }
}

impl<const N: usize> Cells<N> {
    /// The next crossing with its `t` interval in `f64`, as computed.
    pub(crate) fn next_exact(&mut self) -> Option<([u32; N], f64, f64, Option<Face>)> {
        while !self.done {
            let t_exit = self.next.iter().fold(self.t_end, |m, &t| m.min(t));
            let crossing = (self.cell, self.t, t_exit, self.face);
            let positive = t_exit > self.t;
            if t_exit >= self.t_end {
                self.done = true;
            } else {
                // Step every axis whose boundary is at t_exit (edges and
                // corners step together).
                self.face = None;
                for axis in 0..N {
                    if self.next[axis] != t_exit {
                        continue;
                    }
                    let k = self.cell[axis];
                    if self.direction[axis] > 0.0 {
                        if k + 1 >= self.dims[axis] {
                            self.done = true;
                            break;
                        }
                        self.cell[axis] = k + 1;
                        self.next[axis] = self.after[axis];
                        self.after[axis] = self.plane_t_at(axis, k as f64 + 3.0);
                        self.face.get_or_insert(Face {
                            axis,
                            side: Side::Min,
                        });
                    } else {
                        if k == 0 {
                            self.done = true;
                            break;
                        }
                        self.cell[axis] = k - 1;
                        self.next[axis] = self.after[axis];
                        self.after[axis] = self.plane_t_at(axis, k as f64 - 2.0);
                        self.face.get_or_insert(Face {
                            axis,
                            side: Side::Max,
                        });
                    }
                }
                self.t = t_exit;
            }
            if positive {
                return Some(crossing);
            }
        }
        None
    }
}

impl<const N: usize> Iterator for Cells<N> {
    type Item = Crossing<N>;

    fn next(&mut self) -> Option<Crossing<N>> {
        self.next_exact().map(|(cell, t0, t1, face)| Crossing {
            cell,
            t_enter: t0 as f32,
            t_exit: t1 as f32,
            face,
        })
    }
}

/// An occupancy grid: a [`Lattice`] and one filled flag per cell.
#[derive(Clone, Debug, PartialEq)]
pub struct Grid<const N: usize> {
    lattice: Lattice<N>,
    filled: Vec<bool>,
}

/// A 2D occupancy grid in the `xz` plane (a ray caster's map, a game level).
pub type Grid2 = Grid<2>;
/// A 3D occupancy grid (voxels).
pub type Grid3 = Grid<3>;

impl<const N: usize> Grid<N> {
    /// An empty grid on `lattice`.
    pub fn empty(lattice: Lattice<N>) -> Self {
        Self {
            filled: vec![false; lattice.cell_count()],
            lattice,
        }
    }

    /// A grid from one flag per cell, axis 0 fastest.
    ///
    /// Errors: [`FieldError::LengthMismatch`].
    pub fn from_cells(lattice: Lattice<N>, filled: Vec<bool>) -> Result<Self, FieldError> {
        if filled.len() != lattice.cell_count() {
            return Err(FieldError::LengthMismatch {
                expected: lattice.cell_count(),
                got: filled.len(),
            });
        }
        Ok(Self { lattice, filled })
    }

    /// The lattice.
    pub fn lattice(&self) -> &Lattice<N> {
        &self.lattice
    }

    /// Whether `cell` is filled (`false` outside the grid).
    pub fn is_filled(&self, cell: [u32; N]) -> bool {
        self.lattice.index(cell).is_some_and(|i| self.filled[i])
    }

    /// Fills or clears `cell`; returns `false` (and does nothing) outside.
    pub fn set(&mut self, cell: [u32; N], filled: bool) -> bool {
        match self.lattice.index(cell) {
            Some(i) => {
                self.filled[i] = filled;
                true
            }
            None => false,
        }
    }

    /// The flags, axis 0 fastest.
    pub fn cells_filled(&self) -> &[bool] {
        &self.filled
    }

    fn first_of(&self, mut cells: Cells<N>) -> Option<GridHit<N>> {
        cells.find(|c| self.is_filled(c.cell))
    }
}

impl Grid2 {
    /// The first filled cell the ray's `xz` projection crosses in
    /// `[t_min, t_max]`: its entry `t` (`t_min` if the ray starts inside
    /// it) and entry face.
    pub fn first_filled(&self, ray: &Ray, t_min: f32, t_max: f32) -> Option<GridHit<2>> {
        self.first_of(self.lattice.cells(ray, t_min, t_max))
    }
}

impl Grid3 {
    /// The first filled cell the ray crosses in `[t_min, t_max]`: its entry
    /// `t` (`t_min` if the ray starts inside it) and entry face.
    pub fn first_filled(&self, ray: &Ray, t_min: f32, t_max: f32) -> Option<GridHit<3>> {
        self.first_of(self.lattice.cells(ray, t_min, t_max))
    }
}
