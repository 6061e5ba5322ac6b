//! Absorption-only volumes: the transmittance `exp(−∫σ ds)` of a ray
//! through a grid of densities.
//!
//! # Field
//!
//! Densities `σ` (per unit of world length, `≥ 0`) are given at the nodes of
//! a [`Lattice3`]: `(nx+1)·(ny+1)·(nz+1)` values, x fastest, node `(i, j, k)`
//! at `origin + (i·sx, j·sy, k·sz)`. Inside a cell, `σ` is the trilinear
//! interpolant of its 8 corner nodes; outside the lattice, `σ = 0`.
//!
//! # Step rule
//!
//! The optical depth `τ = ∫ σ(o + t·d) |d| dt` is summed cell by cell over
//! the crossings of the grid walk ([`Lattice3::cells`]). Along a line, the
//! trilinear interpolant is a polynomial of degree at most 3 in `t`, and
//! Simpson's rule (the ends and the midpoint of the cell's segment) is exact
//! for cubics, so each cell's integral of the interpolant is exact up to
//! rounding: constant, linear and trilinear fields give their analytic
//! integrals. For a smooth density sampled at the nodes, the only error left
//! is the interpolation's, `O(h²)` in the cell size `h`.

use glam::DVec3;

use super::grid::Lattice3;
use super::FieldError;
use crate::Ray;

/// Densities at the nodes of a lattice, interpolated trilinearly (see the
/// module docs).
#[derive(Clone, Debug, PartialEq)]
pub struct Volume {
    lattice: Lattice3,
    density: Vec<f32>,
}

impl Volume {
    /// A volume on `lattice` with one density per node, x fastest.
    ///
    /// Errors: [`FieldError::LengthMismatch`], [`FieldError::BadValue`] (a
    /// density negative, NaN or infinite), [`FieldError::TooLarge`].
    pub fn new(lattice: Lattice3, density: Vec<f32>) -> Result<Self, FieldError> {
        let [nx, ny, nz] = lattice.dims().map(|d| d as u64 + 1);
        let expected = nx * ny * nz;
        if expected > usize::MAX as u64 / 4 {
            return Err(FieldError::TooLarge {
                dims: lattice.dims().to_vec(),
            });
        }
        if density.len() as u64 != expected {
            return Err(FieldError::LengthMismatch {
                expected: expected as usize,
                got: density.len(),
            });
        }
        if let Some(index) = density.iter().position(|s| !(s.is_finite() && *s >= 0.0)) {
            return Err(FieldError::BadValue {
                index,
                value: density[index],
            });
        }
        Ok(Self { lattice, density })
    }

    /// A volume whose node densities are `f` at each node's world position.
    ///
    /// Errors: as [`Volume::new`].
    pub fn from_fn(lattice: Lattice3, f: impl Fn(DVec3) -> f32) -> Result<Self, FieldError> {
        let [nx, ny, nz] = lattice.dims();
        let (o, s) = (
            DVec3::from(lattice.origin()),
            DVec3::from(lattice.cell_size()),
        );
        let mut density =
            Vec::with_capacity((nx as usize + 1) * (ny as usize + 1) * (nz as usize + 1));
        for k in 0..=nz {
            for j in 0..=ny {
                for i in 0..=nx {
                    density.push(f(o + s * DVec3::new(i as f64, j as f64, k as f64)));
                }
            }
        }
        Self::new(lattice, density)
    }

    /// The lattice.
    pub fn lattice(&self) -> &Lattice3 {
        &self.lattice
    }

    /// The 8 corner densities of `cell`, index `x + 2y + 4z`.
    fn corners(&self, cell: [u32; 3]) -> [f64; 8] {
        let [nx, ny, _] = self.lattice.dims().map(|d| d as usize + 1);
        let base = cell[0] as usize + nx * (cell[1] as usize + ny * cell[2] as usize);
        let mut c = [0.0; 8];
        for (n, v) in c.iter_mut().enumerate() {
            let (x, y, z) = (n & 1, (n >> 1) & 1, n >> 2);
            *v = self.density[base + x + nx * (y + ny * z)] as f64;
        }
        c
    }

    /// The interpolated density at world point `p` (0 outside the lattice).
    pub fn density_at(&self, p: DVec3) -> f64 {
        let rel = (p - DVec3::from(self.lattice.origin())) / DVec3::from(self.lattice.cell_size());
        let dims = self.lattice.dims();
        let mut cell = [0u32; 3];
        let mut f = [0.0; 3];
        for a in 0..3 {
            let n = dims[a] as f64;
            if !(rel[a] >= 0.0 && rel[a] <= n) {
                return 0.0;
            }
            let k = rel[a].floor().min(n - 1.0);
            cell[a] = k as u32;
            f[a] = rel[a] - k;
        }
        trilinear(self.corners(cell), f)
    }

    /// The optical depth `∫σ ds` along the ray for `t ∈ [t_min, t_max]`
    /// (`ds = |d| dt`), exact for the trilinear field up to rounding.
    /// Zero for a ray that misses the lattice or is not valid.
    pub fn optical_depth(&self, ray: &Ray, t_min: f32, t_max: f32) -> f64 {
        if !ray.is_valid() {
            return 0.0;
        }
        let (o, d) = (ray.origin.as_dvec3(), ray.direction.as_dvec3());
        let mut cells = self
            .lattice
            .walk(o.to_array(), d.to_array(), t_min as f64, t_max as f64);
        let rel = o - DVec3::from(self.lattice.origin());
        let size = DVec3::from(self.lattice.cell_size());
        let mut tau = 0.0;
        while let Some((cell, t0, t1, _)) = cells.next_exact() {
            let c = self.corners(cell);
            let corner = DVec3::new(cell[0] as f64, cell[1] as f64, cell[2] as f64);
            let at = |t: f64| {
                let f = ((rel + d * t) / size - corner).clamp(DVec3::ZERO, DVec3::ONE);
                trilinear(c, f.to_array())
            };
            // Simpson's rule: exact for the cubic the interpolant is along a line.
            tau += (t1 - t0) / 6.0 * (at(t0) + 4.0 * at(0.5 * (t0 + t1)) + at(t1));
        }
        tau * d.length()
    }

    /// The transmittance `exp(−τ)` along the ray for `t ∈ [t_min, t_max]`:
    /// the fraction of light that passes (1 through empty space).
    pub fn transmittance(&self, ray: &Ray, t_min: f32, t_max: f32) -> f64 {
        (-self.optical_depth(ray, t_min, t_max)).exp()
    }
}

/// The trilinear interpolant of corners `c` (index `x + 2y + 4z`) at
/// fractional coordinates `f ∈ [0, 1]³`.
#[inline(always)]
fn trilinear(c: [f64; 8], f: [f64; 3]) -> f64 {
    let lerp = |a: f64, b: f64, s: f64| a + (b - a) * s;
    let x00 = lerp(c[0], c[1], f[0]);
    let x10 = lerp(c[2], c[3], f[0]);
    let x01 = lerp(c[4], c[5], f[0]);
    let x11 = lerp(c[6], c[7], f[0]);
    lerp(lerp(x00, x10, f[1]), lerp(x01, x11, f[1]), f[2])
}
