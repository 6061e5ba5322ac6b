//! A heightmap terrain cast exactly, with a max-height pyramid that lets
//! long rays skip whole blocks of cells they pass above.
//!
//! # Surface
//!
//! `width × depth` heights at the vertices of a lattice in the `xz` plane:
//! vertex `(i, j)` is at `origin + (i·sx, h[i + width·j], j·sz)` (y up). Each
//! of the `(width−1)×(depth−1)` cells is cut along its diagonal from vertex
//! `(i, j)` to `(i+1, j+1)` into two triangles, which [`Heightmap::to_mesh`]
//! emits as triangles `2c` and `2c+1` of cell `c = i + (width−1)·j`:
//!
//! - `2c`, "below the diagonal" (`fx ≥ fz` in the cell): `(i,j), (i+1,j+1), (i+1,j)`;
//! - `2c+1`, "above" (`fz ≥ fx`): `(i,j), (i,j+1), (i+1,j+1)`;
//!
//! both wound counter-clockwise seen from +y. Both sides of the surface hit.
//!
//! # Cast
//!
//! In each cell the ray's segment is split where it crosses the diagonal;
//! on each piece, `f(t) = y(t) − surface(x(t), z(t))` is linear (a line
//! against a plane), so a sign change of `f` between the piece's ends gives
//! the hit by one linear interpolation, exact up to rounding. `f` is
//! evaluated once per boundary point and the value carried into the next
//! piece or cell, so a ray cannot slip between two triangles that
//! disagree in rounding about the height of their shared edge.
//!
//! Above the cells sits a pyramid of maxima: level 0 holds each cell's
//! highest vertex, level `k+1` the maximum over 2×2 blocks of level `k`.
//! The cast descends it front to back and skips a block when the ray is
//! above its maximum over the whole `t` interval it spends over the block.
//! Coordinates are relative to the origin in `f64` throughout.

use glam::{DVec3, Vec3};

use super::FieldError;
use crate::{Mesh, Ray};

/// A ray's hit on a [`Heightmap`].
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct HeightmapHit {
    /// The ray parameter, in units of the ray direction.
    pub t: f32,
    /// The cell `(i, j)`: x index, z index.
    pub cell: [u32; 2],
    /// The triangle index in [`Heightmap::to_mesh`]'s order.
    pub triangle: u32,
    /// The world point, on the surface (its height from the triangle's
    /// plane at the hit's `x, z`).
    pub point: Vec3,
    /// The triangle's unit world normal, on the +y side.
    pub normal: Vec3,
}

/// One level of the max-height pyramid.
#[derive(Clone, Debug, PartialEq)]
struct Level {
    dims: [u32; 2],
    max: Vec<f32>,
}

/// A heightmap: heights at the vertices of a regular lattice in the `xz`
/// plane, two triangles per cell (see the module docs for the diagonal and
/// the triangle order).
#[derive(Clone, Debug, PartialEq)]
pub struct Heightmap {
    origin: DVec3,
    cell_size: [f64; 2],
    width: u32,
    depth: u32,
    heights: Vec<f32>,
    /// Level 0 (one entry per cell) first, then coarser up to a single block.
    levels: Vec<Level>,
}

impl Heightmap {
    /// A heightmap of `width × depth` vertex heights (x fastest), relative
    /// to `origin.y`, with cells of `cell_size = [sx, sz]`.
    ///
    /// Errors: [`FieldError::EmptyAxis`] (fewer than 2 vertices on an axis),
    /// [`FieldError::BadCellSize`], [`FieldError::NonFiniteOrigin`],
    /// [`FieldError::TooLarge`], [`FieldError::LengthMismatch`],
    /// [`FieldError::BadValue`] (a height not finite).
    pub fn new(
        origin: DVec3,
        cell_size: [f64; 2],
        width: u32,
        depth: u32,
        heights: Vec<f32>,
    ) -> Result<Self, FieldError> {
        if !origin.is_finite() {
            return Err(FieldError::NonFiniteOrigin);
        }
        for (axis, &size) in cell_size.iter().enumerate() {
            if !(size.is_finite() && size > 0.0) {
                return Err(FieldError::BadCellSize { axis, size });
            }
        }
        for (axis, n) in [width, depth].into_iter().enumerate() {
            if n < 2 {
                return Err(FieldError::EmptyAxis { axis });
            }
        }
        let expected = (width as u64) * (depth as u64);
        if expected > u32::MAX as u64 {
            return Err(FieldError::TooLarge {
                dims: vec![width, depth],
            });
        }
        if heights.len() as u64 != expected {
            return Err(FieldError::LengthMismatch {
                expected: expected as usize,
                got: heights.len(),
            });
        }
        if let Some(index) = heights.iter().position(|h| !h.is_finite()) {
            return Err(FieldError::BadValue {
                index,
                value: heights[index],
            });
        }
        let mut map = Self {
            origin,
            cell_size,
            width,
            depth,
            heights,
            levels: Vec::new(),
        };
        map.build_pyramid();
        Ok(map)
    }

    fn build_pyramid(&mut self) {
        let dims = [self.width - 1, self.depth - 1];
        let mut max = Vec::with_capacity(dims[0] as usize * dims[1] as usize);
        for j in 0..dims[1] {
            for i in 0..dims[0] {
                let c = self.corners(i, j);
                max.push(c[0].max(c[1]).max(c[2]).max(c[3]));
            }
        }
        self.levels.push(Level { dims, max });
        while self.levels.last().is_some_and(|l| l.dims != [1, 1]) {
            let below = &self.levels[self.levels.len() - 1];
            let dims = [below.dims[0].div_ceil(2), below.dims[1].div_ceil(2)];
            let mut max = vec![f32::NEG_INFINITY; dims[0] as usize * dims[1] as usize];
            for j in 0..below.dims[1] {
                for i in 0..below.dims[0] {
                    let m = &mut max[(i / 2 + dims[0] * (j / 2)) as usize];
                    *m = m.max(below.max[(i + below.dims[0] * j) as usize]);
                }
            }
            self.levels.push(Level { dims, max });
        }
    }

    /// Vertices along x.
    pub fn width(&self) -> u32 {
        self.width
    }

    /// Vertices along z.
    pub fn depth(&self) -> u32 {
        self.depth
    }

    /// The world position of vertex `(0, 0)` at height 0.
    pub fn origin(&self) -> DVec3 {
        self.origin
    }

    /// The height of vertex `(i, j)` (relative to `origin.y`), or `None` outside.
    pub fn height(&self, i: u32, j: u32) -> Option<f32> {
        (i < self.width && j < self.depth).then(|| self.heights[(i + self.width * j) as usize])
    }

    /// The world height of the surface above world `(x, z)` (on the
    /// triangle under that point), or `None` off the map.
    pub fn height_at(&self, x: f64, z: f64) -> Option<f64> {
        let cast = Cast {
            map: self,
            o: DVec3::new(x - self.origin.x, 0.0, z - self.origin.z),
            d: DVec3::Y,
            prev: None,
        };
        if !cast.o.is_finite() {
            return None;
        }
        cast.vertical_t(f64::NEG_INFINITY, f64::INFINITY)
            .map(|(t, ..)| self.origin.y + t)
    }

    /// Heights of cell `(i, j)`'s corners: `[h00, h10, h01, h11]`.
    fn corners(&self, i: u32, j: u32) -> [f32; 4] {
        let w = self.width as usize;
        let k = i as usize + w * j as usize;
        [
            self.heights[k],
            self.heights[k + 1],
            self.heights[k + w],
            self.heights[k + w + 1],
        ]
    }

    /// The surface as a [`Mesh`] in the heightmap's local frame (vertex
    /// `(0, 0)` at height 0 is the local origin; place it with a translation
    /// by [`Heightmap::origin`]), triangles in the order of the module docs.
    pub fn to_mesh(&self) -> Mesh {
        let mut positions = Vec::with_capacity(self.heights.len());
        for j in 0..self.depth {
            for i in 0..self.width {
                positions.push(Vec3::new(
                    (i as f64 * self.cell_size[0]) as f32,
                    self.heights[(i + self.width * j) as usize],
                    (j as f64 * self.cell_size[1]) as f32,
                ));
            }
        }
        let w = self.width;
        let mut triangles = Vec::with_capacity(2 * self.levels[0].max.len());
        for j in 0..self.depth - 1 {
            for i in 0..self.width - 1 {
                let v00 = i + w * j;
                let (v10, v01, v11) = (v00 + 1, v00 + w, v00 + w + 1);
                triangles.push([v00, v11, v10]);
                triangles.push([v00, v01, v11]);
            }
        }
        Mesh::new(positions, triangles)
            .expect("a heightmap has at least one cell and finite heights")
    }

    /// The first point where the ray meets the surface with `t ∈ [t_min,
    /// t_max]`, from either side.
    pub fn cast(&self, ray: &Ray, t_min: f32, t_max: f32) -> Option<HeightmapHit> {
        let o = ray.origin.as_dvec3() - self.origin;
        let d = ray.direction.as_dvec3();
        if !(o.is_finite() && d.is_finite() && d != DVec3::ZERO) || t_min.is_nan() || t_max.is_nan()
        {
            return None;
        }
        let mut cast = Cast {
            map: self,
            o,
            d,
            prev: None,
        };
        let (t_min, t_max) = (t_min as f64, t_max as f64);
        if d.x == 0.0 && d.z == 0.0 {
            return cast.vertical(t_min, t_max);
        }
        let top = self.levels.len() - 1;
        let (t0, t1) = cast.interval(top, 0, 0, t_min, t_max)?;
        cast.visit(top, 0, 0, t0, t1)
    }
}

/// The state of one cast: the ray relative to the origin, and the last
/// boundary point's `(t, f)` for the carry between pieces.
struct Cast<'a> {
    map: &'a Heightmap,
    o: DVec3,
    d: DVec3,
    prev: Option<(f64, f64)>,
}

/// Which triangle of a cell.
#[derive(Clone, Copy)]
enum Half {
    /// `fx ≥ fz`: triangle `2c`.
    Below,
    /// `fz ≥ fx`: triangle `2c+1`.
    Above,
}

impl Cast<'_> {
    /// The `t` interval (clipped to `[t_min, t_max]`, positive length) the
    /// ray's `xz` projection spends over the block `(a, b)` of `level`.
    fn interval(&self, level: usize, a: u32, b: u32, t_min: f64, t_max: f64) -> Option<(f64, f64)> {
        let cells = [self.map.width - 1, self.map.depth - 1];
        let (mut t0, mut t1) = (t_min, t_max);
        for (axis, (o, d)) in [(self.o.x, self.d.x), (self.o.z, self.d.z)]
            .into_iter()
            .enumerate()
        {
            let block = [a, b][axis] as u64;
            let lo = (block << level).min(cells[axis] as u64) as f64;
            let hi = ((block + 1) << level).min(cells[axis] as u64) as f64;
            let size = self.map.cell_size[axis];
            if d == 0.0 {
                // Half-open, but the far edge of the map belongs to its last cell.
                let inside = lo * size <= o
                    && (o < hi * size || (hi == cells[axis] as f64 && o <= hi * size));
                if !inside {
                    return None;
                }
            } else {
                let (ta, tb) = ((lo * size - o) / d, (hi * size - o) / d);
                let (enter, exit) = if d > 0.0 { (ta, tb) } else { (tb, ta) };
                t0 = t0.max(enter);
                t1 = t1.min(exit);
            }
        }
        (t0 < t1).then_some((t0, t1))
    }

    fn visit(&mut self, level: usize, a: u32, b: u32, t0: f64, t1: f64) -> Option<HeightmapHit> {
        let l = &self.map.levels[level];
        let max = l.max[(a + l.dims[0] * b) as usize] as f64;
        let (y0, y1) = (self.o.y + t0 * self.d.y, self.o.y + t1 * self.d.y);
        if y0.min(y1) > max {
            self.prev = None;
            return None;
        }
        if level == 0 {
            return self.cell(a, b, t0, t1);
        }
        let below = &self.map.levels[level - 1];
        let mut children: [(f64, f64, u32, u32); 4] = [(0.0, 0.0, 0, 0); 4];
        let mut n = 0;
        for cb in [2 * b, 2 * b + 1] {
            for ca in [2 * a, 2 * a + 1] {
                if ca < below.dims[0] && cb < below.dims[1] {
                    if let Some((c0, c1)) = self.interval(level - 1, ca, cb, t0, t1) {
                        children[n] = (c0, c1, ca, cb);
                        n += 1;
                    }
                }
            }
        }
        let children = &mut children[..n];
        children.sort_unstable_by(|x, y| x.0.total_cmp(&y.0));
        for &(c0, c1, ca, cb) in children.iter() {
            if let Some(hit) = self.visit(level - 1, ca, cb, c0, c1) {
                return Some(hit);
            }
        }
        None
    }

    /// The cell's fractional coordinates at `t`: `(fx, fz)`, clamped to the cell.
    #[inline(always)]
    fn frac(&self, i: u32, j: u32, t: f64) -> (f64, f64) {
        let fx = (self.o.x + t * self.d.x) / self.map.cell_size[0] - i as f64;
        let fz = (self.o.z + t * self.d.z) / self.map.cell_size[1] - j as f64;
        (fx.clamp(0.0, 1.0), fz.clamp(0.0, 1.0))
    }

    /// The surface height in cell `(i, j)` at `(fx, fz)` on `half`'s plane.
    #[inline(always)]
    fn height(&self, h: [f32; 4], half: Half, fx: f64, fz: f64) -> f64 {
        let [h00, h10, h01, h11] = h.map(f64::from);
        match half {
            Half::Below => h00 + fx * (h10 - h00) + fz * (h11 - h10),
            Half::Above => h00 + fz * (h01 - h00) + fx * (h11 - h01),
        }
    }

    fn f(&self, i: u32, j: u32, h: [f32; 4], half: Half, t: f64) -> f64 {
        let (fx, fz) = self.frac(i, j, t);
        self.o.y + t * self.d.y - self.height(h, half, fx, fz)
    }

    fn half_at(&self, i: u32, j: u32, t: f64) -> Half {
        let (fx, fz) = self.frac(i, j, t);
        if fx >= fz {
            Half::Below
        } else {
            Half::Above
        }
    }

    /// The hit in cell `(i, j)` over `[t0, t1]`, if any.
    fn cell(&mut self, i: u32, j: u32, t0: f64, t1: f64) -> Option<HeightmapHit> {
        let h = self.map.corners(i, j);
        // Where the segment crosses the diagonal fx = fz, if strictly inside.
        let (sx, sz) = (self.map.cell_size[0], self.map.cell_size[1]);
        let (px, pz) = (self.o.x / sx - i as f64, self.o.z / sz - j as f64);
        let (ex, ez) = (self.d.x / sx, self.d.z / sz);
        let td = if ex != ez {
            (pz - px) / (ex - ez)
        } else {
            f64::NAN
        };
        let mut pieces = [(t0, t1); 2];
        let n = if td > t0 && td < t1 {
            pieces = [(t0, td), (td, t1)];
            2
        } else {
            1
        };
        let mut fa = match self.prev {
            Some((t, f)) if t == t0 => f,
            _ => {
                let half = self.half_at(i, j, 0.5 * (pieces[0].0 + pieces[0].1));
                self.f(i, j, h, half, t0)
            }
        };
        for &(ta, tb) in &pieces[..n] {
            let half = self.half_at(i, j, 0.5 * (ta + tb));
            let fb = self.f(i, j, h, half, tb);
            let t = if fa == 0.0 {
                Some(ta)
            } else if fb == 0.0 || (fa < 0.0) != (fb < 0.0) {
                // f is linear on the piece: its root, kept inside [ta, tb].
                Some((ta + (tb - ta) * (fa / (fa - fb))).clamp(ta, tb))
            } else {
                None
            };
            if let Some(t) = t {
                return Some(self.hit(i, j, h, half, t));
            }
            fa = fb;
        }
        self.prev = Some((t1, fa));
        None
    }

    /// A ray with no `xz` motion: one cell, one plane.
    fn vertical(&self, t_min: f64, t_max: f64) -> Option<HeightmapHit> {
        self.vertical_t(t_min, t_max)
            .map(|(t, [i, j], h, half)| self.hit(i, j, h, half, t))
    }

    /// The vertical ray's `t`, cell, corner heights and triangle.
    fn vertical_t(&self, t_min: f64, t_max: f64) -> Option<(f64, [u32; 2], [f32; 4], Half)> {
        let cells = [self.map.width - 1, self.map.depth - 1];
        let mut cell = [0u32; 2];
        for (axis, o) in [self.o.x, self.o.z].into_iter().enumerate() {
            let k = (o / self.map.cell_size[axis]).floor();
            if !(k >= 0.0 && k <= cells[axis] as f64) {
                return None;
            }
            // The far edge belongs to the last cell.
            let k = (k as u32).min(cells[axis] - 1);
            if o > (k + 1) as f64 * self.map.cell_size[axis] {
                return None;
            }
            cell[axis] = k;
        }
        let [i, j] = cell;
        let h = self.map.corners(i, j);
        let half = self.half_at(i, j, 0.0);
        let (fx, fz) = self.frac(i, j, 0.0);
        let t = (self.height(h, half, fx, fz) - self.o.y) / self.d.y;
        (t >= t_min && t <= t_max).then_some((t, cell, h, half))
    }

    fn hit(&self, i: u32, j: u32, h: [f32; 4], half: Half, t: f64) -> HeightmapHit {
        let (fx, fz) = self.frac(i, j, t);
        let (sx, sz) = (self.map.cell_size[0], self.map.cell_size[1]);
        let local = DVec3::new(
            (i as f64 + fx) * sx,
            self.height(h, half, fx, fz),
            (j as f64 + fz) * sz,
        );
        let [h00, h10, h01, h11] = h.map(f64::from);
        let (slope_x, slope_z, k) = match half {
            Half::Below => ((h10 - h00) / sx, (h11 - h10) / sz, 0),
            Half::Above => ((h11 - h01) / sx, (h01 - h00) / sz, 1),
        };
        let c = i + (self.map.width - 1) * j;
        HeightmapHit {
            t: t as f32,
            cell: [i, j],
            triangle: 2 * c + k,
            point: (self.map.origin + local).as_vec3(),
            normal: DVec3::new(-slope_x, 1.0, -slope_z).normalize().as_vec3(),
        }
    }
}
