//! Bump (height) maps, normal maps and the perturbed normal (Blinn,
//! "Simulation of Wrinkled Surfaces", 1978; normal maps as RGB8 textures).
//!
//! # Texel addressing (both map types)
//!
//! Row-major: texel `(i, j)` (column `i < width`, row `j < height`) is
//! `data[j * width + i]`, and its centre is at `u = (i + ½)/width`,
//! `v = (j + ½)/height`. Following glTF, `v = 0` is the **top** row of the
//! image and `v` grows downwards. Sampling wraps (repeats) in both directions;
//! a non-finite coordinate is treated as 0.
//!
//! # Frames
//!
//! A frame is `(n, t, b)` as from [`crate::tangent::orthonormal_frame`]: `t = p_s` along
//! `+u`, `b = p_t` along `+v`, `n` the normal. Tangent-space vectors are
//! `(x, y, z)` in that basis.
//!
//! # Sign conventions
//!
//! - [`BumpDirection::Outward`]: heights are bumps out of the surface,
//!   `n' = n − b_s·p_s − b_t·p_t`, tangent-space `(−b_s, −b_t, 1)` (the seed's
//!   normal-map formula). [`BumpDirection::Inward`] flips both signs.
//! - A stored normal map's green channel points either up the image
//!   ([`NormalMapConvention::GreenUp`]) or down it
//!   ([`NormalMapConvention::GreenDown`]). Because `v` grows downwards, GreenUp
//!   means stored `y = −(component along +v)`.

use glam::{Vec2, Vec3};

/// Which way a normal map's green (`y`) channel points in the image.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Default)]
pub enum NormalMapConvention {
    /// `+y` points to the top of the image (decreasing `v`): OpenGL style,
    /// as glTF, Blender and most tools store it. The default.
    #[default]
    GreenUp,
    /// `+y` points to the bottom of the image (increasing `v`): DirectX style
    /// (Unreal, 3ds Max).
    GreenDown,
}

impl NormalMapConvention {
    /// Factor taking a stored `y` to the component along `+v` (and back).
    fn v_sign(self) -> f32 {
        match self {
            Self::GreenUp => -1.0,
            Self::GreenDown => 1.0,
        }
    }
}

/// Whether bump-map heights raise the surface or sink into it.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Default)]
pub enum BumpDirection {
    /// Heights point out of the surface: `n' = n − b_s·p_s − b_t·p_t`. The
    /// default, and the sign of the seed's normal-map formula.
    #[default]
    Outward,
    /// Heights point into the surface: `n' = n + b_s·p_s + b_t·p_t` (the
    /// seed's first formula; fewer visible artefacts at silhouettes).
    Inward,
}

impl BumpDirection {
    fn sign(self) -> f32 {
        match self {
            Self::Outward => -1.0,
            Self::Inward => 1.0,
        }
    }
}

/// Why a map could not be built from the given data.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[non_exhaustive]
pub enum TextureError {
    /// Width or height is zero.
    #[error("texture size {width}×{height} has no texels")]
    Empty {
        /// Requested width.
        width: usize,
        /// Requested height.
        height: usize,
    },
    /// `data.len()` is not `width · height`.
    #[error("texture {width}×{height} needs {expected} texels, got {actual}")]
    LengthMismatch {
        /// Requested width.
        width: usize,
        /// Requested height.
        height: usize,
        /// `width · height`.
        expected: usize,
        /// Length of the data given.
        actual: usize,
    },
    /// A texel holds NaN or an infinity.
    #[error("texel {index} is not finite")]
    NonFinite {
        /// Index into the data (row-major).
        index: usize,
    },
}

fn check_size(width: usize, height: usize, len: usize) -> Result<(), TextureError> {
    if width == 0 || height == 0 {
        return Err(TextureError::Empty { width, height });
    }
    let expected = width.saturating_mul(height);
    if len != expected {
        return Err(TextureError::LengthMismatch {
            width,
            height,
            expected,
            actual: len,
        });
    }
    Ok(())
}

/// Wrapped texel index of integer coordinate `k` in `0..size`.
fn wrap(k: i64, size: usize) -> usize {
    k.rem_euclid(size as i64) as usize
}

/// Bilinear footprint of texture coordinate `x` (u or v) on `size` texels:
/// the two wrapped texel indices and the weight of the second.
fn footprint(x: f32, size: usize) -> (usize, usize, f32) {
    let x = if x.is_finite() { f64::from(x) } else { 0.0 };
    // Texel centres sit at (k + ½)/size. Wrap first (in f64) so large
    // coordinates keep their fraction.
    let p = (x * size as f64 - 0.5).rem_euclid(size as f64);
    let k = p.floor();
    let frac = (p - k) as f32;
    let k = k as i64;
    (wrap(k, size), wrap(k + 1, size), frac)
}

/// A bump map: one height per texel (seed's `b[s, t]`, in arbitrary height
/// units). See the module docs for addressing.
#[derive(Debug, Clone, PartialEq)]
pub struct HeightMap {
    width: usize,
    height: usize,
    data: Vec<f32>,
}

impl HeightMap {
    /// A `width × height` map from row-major `data`.
    ///
    /// # Errors
    ///
    /// [`TextureError`] if a size is zero, `data.len() != width·height`, or a
    /// height is not finite.
    pub fn new(width: usize, height: usize, data: Vec<f32>) -> Result<Self, TextureError> {
        check_size(width, height, data.len())?;
        if let Some(index) = data.iter().position(|h| !h.is_finite()) {
            return Err(TextureError::NonFinite { index });
        }
        Ok(Self {
            width,
            height,
            data,
        })
    }

    /// A map with `height(i, j)` at texel `(i, j)`.
    ///
    /// # Errors
    ///
    /// As [`Self::new`].
    pub fn from_fn(
        width: usize,
        height: usize,
        mut f: impl FnMut(usize, usize) -> f32,
    ) -> Result<Self, TextureError> {
        let data = (0..height)
            .flat_map(|j| (0..width).map(move |i| (i, j)))
            .map(|(i, j)| f(i, j))
            .collect();
        Self::new(width, height, data)
    }

    /// Width in texels.
    pub fn width(&self) -> usize {
        self.width
    }

    /// Height in texels.
    pub fn height(&self) -> usize {
        self.height
    }

    /// Heights, row-major.
    pub fn data(&self) -> &[f32] {
        &self.data
    }

    /// Height of texel `(i, j)`, wrapping out-of-range indices.
    pub fn texel(&self, i: i64, j: i64) -> f32 {
        self.data[wrap(j, self.height) * self.width + wrap(i, self.width)]
    }

    /// Bilinearly interpolated height at `uv`, wrapping.
    pub fn sample(&self, uv: Vec2) -> f32 {
        let (i0, i1, fx) = footprint(uv.x, self.width);
        let (j0, j1, fy) = footprint(uv.y, self.height);
        let h = |i: usize, j: usize| self.data[j * self.width + i];
        let top = h(i0, j0) + (h(i1, j0) - h(i0, j0)) * fx;
        let bottom = h(i0, j1) + (h(i1, j1) - h(i0, j1)) * fx;
        top + (bottom - top) * fy
    }

    /// The gradient `(b_s, b_t) = (∂b/∂s, ∂b/∂t)` at `uv` by central
    /// differences of [`Self::sample`] one texel either side.
    ///
    /// Units: height units **per texel** (the seed's `b[s+1, t] − b[s, t]`
    /// convention, so the result plugs into [`perturb_view_space`] with the
    /// same strength as [`Self::to_normal_map`]). Multiply by `width`
    /// (`height`) for height units per unit of `u` (`v`). `b_t` is along `+v`,
    /// i.e. down the image.
    pub fn sample_gradient(&self, uv: Vec2) -> (f32, f32) {
        let du = Vec2::new(1.0 / self.width as f32, 0.0);
        let dv = Vec2::new(0.0, 1.0 / self.height as f32);
        let b_s = 0.5 * (self.sample(uv + du) - self.sample(uv - du));
        let b_t = 0.5 * (self.sample(uv + dv) - self.sample(uv - dv));
        (b_s, b_t)
    }

    /// The normal map of this bump map. At texel `(i, j)`,
    /// `−b_s = b[i, j] − b[i+1, j]`, `−b_t = b[i, j] − b[i, j+1]` (wrapping), and
    /// the tangent-space normal is `normalize(−k·b_s, −k·b_t, 1)` with
    /// `k = strength` ([`BumpDirection::Outward`]; a negative strength gives
    /// `Inward`). It is stored in `convention` (GreenUp negates `y`).
    ///
    /// The forward differences make texel `(i, j)` hold the slope between
    /// texel centres `i` and `i + 1`: the normal map is offset by half a texel
    /// from the heights, as in the seed.
    pub fn to_normal_map(&self, strength: f32, convention: NormalMapConvention) -> NormalMap {
        let mut data = Vec::with_capacity(self.data.len());
        for j in 0..self.height as i64 {
            for i in 0..self.width as i64 {
                let here = self.texel(i, j);
                let minus_bs = here - self.texel(i + 1, j);
                let minus_bt = here - self.texel(i, j + 1);
                let n =
                    Vec3::new(strength * minus_bs, strength * minus_bt, 1.0).normalize_or(Vec3::Z);
                data.push(Vec3::new(n.x, convention.v_sign() * n.y, n.z));
            }
        }
        NormalMap {
            width: self.width,
            height: self.height,
            data,
            convention,
        }
    }
}

/// A tangent-space normal map: one vector per texel, stored in its
/// [`NormalMapConvention`]. See the module docs for addressing.
#[derive(Debug, Clone, PartialEq)]
pub struct NormalMap {
    width: usize,
    height: usize,
    data: Vec<Vec3>,
    convention: NormalMapConvention,
}

impl NormalMap {
    /// A `width × height` map from row-major `data` (not required to be unit;
    /// sampling normalises).
    ///
    /// # Errors
    ///
    /// [`TextureError`] if a size is zero, `data.len() != width·height`, or a
    /// component is not finite.
    pub fn new(
        width: usize,
        height: usize,
        data: Vec<Vec3>,
        convention: NormalMapConvention,
    ) -> Result<Self, TextureError> {
        check_size(width, height, data.len())?;
        if let Some(index) = data.iter().position(|n| !n.is_finite()) {
            return Err(TextureError::NonFinite { index });
        }
        Ok(Self {
            width,
            height,
            data,
            convention,
        })
    }

    /// Decode an RGB8 image ([`decode_rgb8`] per texel; not renormalised).
    ///
    /// # Errors
    ///
    /// [`TextureError`] if a size is zero or `rgb.len() != width·height`.
    pub fn from_rgb8(
        width: usize,
        height: usize,
        rgb: &[[u8; 3]],
        convention: NormalMapConvention,
    ) -> Result<Self, TextureError> {
        Self::new(
            width,
            height,
            rgb.iter().map(|&c| decode_rgb8(c)).collect(),
            convention,
        )
    }

    /// Encode every texel with [`encode_rgb8`], row-major.
    pub fn to_rgb8(&self) -> Vec<[u8; 3]> {
        self.data.iter().map(|&n| encode_rgb8(n)).collect()
    }

    /// Width in texels.
    pub fn width(&self) -> usize {
        self.width
    }

    /// Height in texels.
    pub fn height(&self) -> usize {
        self.height
    }

    /// Stored vectors, row-major, in [`Self::convention`].
    pub fn data(&self) -> &[Vec3] {
        &self.data
    }

    /// Which way the stored green channel points.
    pub fn convention(&self) -> NormalMapConvention {
        self.convention
    }

    /// Stored vector of texel `(i, j)`, wrapping out-of-range indices.
    pub fn texel(&self, i: i64, j: i64) -> Vec3 {
        self.data[wrap(j, self.height) * self.width + wrap(i, self.width)]
    }

    /// Bilinearly interpolated stored vector at `uv` (wrapping), normalised;
    /// `+Z` if the interpolation cancels to zero. In the map's own
    /// convention.
    pub fn sample(&self, uv: Vec2) -> Vec3 {
        let (i0, i1, fx) = footprint(uv.x, self.width);
        let (j0, j1, fy) = footprint(uv.y, self.height);
        let n = |i: usize, j: usize| self.data[j * self.width + i];
        let top = n(i0, j0).lerp(n(i1, j0), fx);
        let bottom = n(i0, j1).lerp(n(i1, j1), fx);
        top.lerp(bottom, fy).normalize_or(Vec3::Z)
    }

    /// [`Self::sample`] converted to this crate's tangent space: components
    /// along `(p_s, p_t, n)`, i.e. `y` along `+v`.
    pub fn sample_tangent_space(&self, uv: Vec2) -> Vec3 {
        let n = self.sample(uv);
        Vec3::new(n.x, self.convention.v_sign() * n.y, n.z)
    }
}

/// The RGB8 encoding of a unit vector: `R = (x + 1)/2` (likewise G, B) scaled to 0..=255 and rounded
/// to nearest; components outside `[−1, 1]` are clamped, NaN gives 0.
pub fn encode_rgb8(n: Vec3) -> [u8; 3] {
    n.to_array()
        .map(|x| (((x + 1.0) * 0.5).clamp(0.0, 1.0) * 255.0).round() as u8)
}

/// The RGB8 decoding: `x = 2R − 1` (R in `[0, 1]`, i.e. `2·byte/255 − 1`), not
/// renormalised. For `|x| ≤ 1`, `decode_rgb8(encode_rgb8(n))` is within
/// `1/255` of `n` per component (half of the step `2/255`).
pub fn decode_rgb8(rgb: [u8; 3]) -> Vec3 {
    Vec3::from_array(rgb.map(|c| 2.0 * f32::from(c) / 255.0 - 1.0))
}

/// The tangent-space route: `n' = M_vtᵀ · normalize(n_ts)`, i.e.
/// `x·t + y·b + z·n` for `n_ts = (x, y, z)` in this crate's tangent space
/// (`y` along `+v`; see [`NormalMap::sample_tangent_space`]).
///
/// `frame` is `(n, t, b)`, normally orthonormal. Returns a unit vector; `n`
/// (normalised) if the result is degenerate.
pub fn perturb_tangent_space(frame: (Vec3, Vec3, Vec3), n_ts: Vec3) -> Vec3 {
    let (n, t, b) = frame;
    let m = n_ts.normalize_or(Vec3::Z);
    (t * m.x + b * m.y + n * m.z).normalize_or(n.normalize_or(Vec3::Z))
}

/// The view-space route of bump mapping, valid for an orthonormal
/// `(p_s, p_t, n)`: `n' = normalize(n ∓ b_s·p_s ∓ b_t·p_t)` with the sign of
/// `direction` (`Outward` subtracts). `b_s`, `b_t` in the units the frame's
/// vectors are scaled for (per texel with unit `p_s`, `p_t`, as
/// [`HeightMap::sample_gradient`]). Returns `n` (normalised) if degenerate.
pub fn perturb_view_space(
    n: Vec3,
    p_s: Vec3,
    p_t: Vec3,
    b_s: f32,
    b_t: f32,
    direction: BumpDirection,
) -> Vec3 {
    let k = direction.sign();
    (n + k * (b_s * p_s + b_t * p_t)).normalize_or(n.normalize_or(Vec3::Z))
}

/// Blinn's form for a non-orthogonal `(p_s, p_t, n)`:
/// `n' = normalize(n ± σ·(b_s·(p_t × n) + b_t·(n × p_s)))`, `+` for
/// `Inward`.
///
/// `σ = sign(n · (p_s × p_t))` is not in the seed: for a mirrored frame
/// (`w = −1`) `p_t × n = −p_s`, so without it the bump would flip on mirrored
/// UV islands. With it, for any orthonormal frame of either handedness this
/// equals [`perturb_view_space`]. Returns `n` (normalised) if degenerate.
pub fn perturb_non_orthogonal(
    n: Vec3,
    p_s: Vec3,
    p_t: Vec3,
    b_s: f32,
    b_t: f32,
    direction: BumpDirection,
) -> Vec3 {
    let sigma = if n.dot(p_s.cross(p_t)) < 0.0 {
        -1.0
    } else {
        1.0
    };
    let k = direction.sign() * sigma;
    let offset = b_s * p_t.cross(n) + b_t * n.cross(p_s);
    (n + k * offset).normalize_or(n.normalize_or(Vec3::Z))
}

/// The shading normal at a hit: sample `map` at `uv` (bilinear, wrapping),
/// convert it to this crate's tangent space and apply
/// [`perturb_tangent_space`] with `frame = (n, t, b)` (as from
/// [`crate::tangent::orthonormal_frame`]). Unit, never NaN.
pub fn perturb_normal_at(frame: (Vec3, Vec3, Vec3), map: &NormalMap, uv: Vec2) -> Vec3 {
    perturb_tangent_space(frame, map.sample_tangent_space(uv))
}

#[cfg(test)]
mod tests {
    use super::*;
    use glam::{Mat3, Quat};

    fn close(a: Vec3, b: Vec3, tol: f32) -> bool {
        (a - b).abs().max_element() <= tol
    }

    /// A deterministic orthonormal frame `(n, t, b)` from a rotation, built
    /// without `orthonormal_frame`. `w = −1` mirrors `b`.
    fn rotated_frame(k: u32, w: f32) -> (Vec3, Vec3, Vec3) {
        let a = k as f32;
        let q = Quat::from_euler(glam::EulerRot::YXZ, 0.7 * a, 1.3 * a + 0.2, 0.4 * a - 1.0);
        (q * Vec3::Z, q * Vec3::X, w * (q * Vec3::Y))
    }

    #[test]
    fn rejects_bad_sizes_and_data() {
        assert_eq!(
            HeightMap::new(0, 3, vec![]),
            Err(TextureError::Empty {
                width: 0,
                height: 3
            })
        );
        assert!(matches!(
            HeightMap::new(2, 2, vec![0.0; 3]),
            Err(TextureError::LengthMismatch {
                expected: 4,
                actual: 3,
                ..
            })
        ));
        assert_eq!(
            HeightMap::new(2, 1, vec![0.0, f32::NAN]),
            Err(TextureError::NonFinite { index: 1 })
        );
        assert!(NormalMap::new(1, 1, vec![Vec3::INFINITY], NormalMapConvention::GreenUp).is_err());
        assert!(NormalMap::from_rgb8(2, 1, &[[0, 0, 0]], NormalMapConvention::GreenUp).is_err());
    }

    #[test]
    fn rgb8_round_trip_within_one_step() {
        // Error bound: ≤ 1/255 per component before renormalising (rounding
        // to the nearest of steps 2/255 apart), plus f32 rounding.
        let mut worst = 0.0f32;
        for k in 0..2000 {
            let (n, t, b) = rotated_frame(k, 1.0);
            for v in [
                n,
                t,
                b,
                (n + t).normalize(),
                Vec3::X,
                -Vec3::ONE.normalize(),
            ] {
                let back = decode_rgb8(encode_rgb8(v));
                worst = worst.max((back - v).abs().max_element());
            }
        }
        assert!(worst <= 1.0 / 255.0 + 1e-6, "{worst}");
        assert_eq!(encode_rgb8(Vec3::new(-1.0, 0.0, 1.0)), [0, 128, 255]);
        assert_eq!(encode_rgb8(Vec3::new(-5.0, f32::NAN, 5.0)), [0, 0, 255]);
        assert_eq!(decode_rgb8([0, 255, 255]), Vec3::new(-1.0, 1.0, 1.0));
    }

    #[test]
    fn sampling_hits_texel_centres_and_wraps() {
        let map = HeightMap::from_fn(4, 3, |i, j| (10 * j + i) as f32).unwrap();
        for j in 0..3 {
            for i in 0..4 {
                let uv = Vec2::new((i as f32 + 0.5) / 4.0, (j as f32 + 0.5) / 3.0);
                // Exact up to the f32 rounding of uv (≈ 1e-8 of a texel
                // towards a neighbour that differs by up to 30).
                assert!((map.sample(uv) - map.texel(i, j)).abs() < 1e-5);
                assert!((map.sample(uv + Vec2::new(3.0, -2.0)) - map.texel(i, j)).abs() < 1e-5);
            }
        }
        // Halfway between column 3 and (wrapped) column 0 of row 0.
        assert!((map.sample(Vec2::new(1.0, 0.5 / 3.0)) - 1.5).abs() < 1e-5);
        assert_eq!(map.texel(-1, 3), map.texel(3, 0));
        // v = 0 is the top row: row 0 is the first in memory.
        assert!((map.data()[0] - map.sample(Vec2::new(0.125, 0.5 / 3.0))).abs() < 1e-5);
        assert!(map.sample(Vec2::NAN).is_finite());
    }

    #[test]
    fn gradient_of_a_ramp_is_per_texel() {
        // Heights rise by 0.25 per texel in i and by −0.5 per texel in j (away
        // from the wrap seam).
        let map = HeightMap::from_fn(16, 16, |i, j| 0.25 * i as f32 - 0.5 * j as f32).unwrap();
        let (bs, bt) = map.sample_gradient(Vec2::new(0.4, 0.45));
        assert!(
            (bs - 0.25).abs() < 1e-5 && (bt + 0.5).abs() < 1e-5,
            "{bs} {bt}"
        );
    }

    #[test]
    fn bump_to_normal_map_follows_the_seed() {
        // Ramp of slope 0.1 per texel in i: −b_s = −0.1, b_t = 0 (interior).
        let map = HeightMap::from_fn(8, 8, |i, _| 0.1 * i as f32).unwrap();
        let up = map.to_normal_map(1.0, NormalMapConvention::GreenUp);
        let expected = Vec3::new(-0.1, 0.0, 1.0).normalize();
        assert!(close(up.texel(2, 3), expected, 1e-6), "{}", up.texel(2, 3));
        // Wrap: the last column differences against column 0.
        let wrapped = Vec3::new(0.7, 0.0, 1.0).normalize();
        assert!(close(up.texel(7, 3), wrapped, 1e-6));
        // A slope in j: GreenUp stores y = +b_t, GreenDown y = −b_t.
        let map = HeightMap::from_fn(8, 8, |_, j| 0.2 * j as f32).unwrap();
        let up = map.to_normal_map(2.0, NormalMapConvention::GreenUp);
        let down = map.to_normal_map(2.0, NormalMapConvention::GreenDown);
        let n_ts = Vec3::new(0.0, -0.4, 1.0).normalize(); // (−k·b_s, −k·b_t, 1)
        assert!(close(down.texel(1, 1), n_ts, 1e-6));
        assert!(close(
            up.texel(1, 1),
            n_ts * Vec3::new(1.0, -1.0, 1.0),
            1e-6
        ));
        let uv = Vec2::new(1.5 / 8.0, 1.5 / 8.0);
        assert!(close(up.sample_tangent_space(uv), n_ts, 1e-6));
        assert!(close(down.sample_tangent_space(uv), n_ts, 1e-6));
    }

    #[test]
    fn tangent_space_and_view_space_routes_agree() {
        // For orthonormal frames of both handedness: the seed's tangent-space
        // normal (−b_s, −b_t, 1) taken back by M_vtᵀ equals the view-space
        // formula, and the non-orthogonal formula equals both. The check
        // builds M_vt independently, from rows.
        for k in 0..500 {
            let w = if k % 2 == 0 { 1.0 } else { -1.0 };
            let (n, t, b) = rotated_frame(k, w);
            let (bs, bt) = (0.9 * (k as f32 * 0.37).sin(), 0.6 * (k as f32 * 0.91).cos());
            let rows = Mat3::from_cols(t, b, n).transpose(); // rows t, b, n
            let back = rows.inverse();
            let n_ts = Vec3::new(-bs, -bt, 1.0).normalize();
            let by_matrix = (back * n_ts).normalize();
            let tangent = perturb_tangent_space((n, t, b), n_ts);
            let view = perturb_view_space(n, t, b, bs, bt, BumpDirection::Outward);
            let cross_form = perturb_non_orthogonal(n, t, b, bs, bt, BumpDirection::Outward);
            assert!(
                close(tangent, by_matrix, 1e-5),
                "{k}: {tangent} {by_matrix}"
            );
            assert!(close(view, by_matrix, 1e-5), "{k}: {view} {by_matrix}");
            assert!(
                close(cross_form, by_matrix, 1e-5),
                "{k}: {cross_form} {by_matrix}"
            );
            let inward = perturb_view_space(n, t, b, bs, bt, BumpDirection::Inward);
            let inward_ts = (back * Vec3::new(bs, bt, 1.0)).normalize();
            assert!(close(inward, inward_ts, 1e-5));
            let inward_cross = perturb_non_orthogonal(n, t, b, bs, bt, BumpDirection::Inward);
            assert!(close(inward_cross, inward_ts, 1e-5));
        }
    }

    #[test]
    fn height_map_to_hit_normal_end_to_end() {
        // A tilted plane h = a·u·W (slope a per texel) seen through a normal
        // map and through the gradient: same perturbed normal, tilted against
        // +t (Outward), for both conventions.
        let a = 0.05;
        let map = HeightMap::from_fn(32, 32, |i, j| a * i as f32 + 0.5 * a * j as f32).unwrap();
        let (n, t, b) = rotated_frame(3, 1.0);
        let uv = Vec2::new(0.3, 0.4);
        let (bs, bt) = map.sample_gradient(uv);
        let via_gradient = perturb_view_space(n, t, b, bs, bt, BumpDirection::Outward);
        for convention in [NormalMapConvention::GreenUp, NormalMapConvention::GreenDown] {
            let normals = map.to_normal_map(1.0, convention);
            let via_map = perturb_normal_at((n, t, b), &normals, uv);
            assert!(close(via_map, via_gradient, 1e-5), "{convention:?}");
            assert!(via_map.dot(t) < 0.0 && via_map.dot(b) < 0.0);
        }
    }

    #[test]
    fn flat_map_keeps_the_normal_and_degenerate_inputs_are_finite() {
        let flat = HeightMap::new(2, 2, vec![1.0; 4]).unwrap();
        let normals = flat.to_normal_map(3.0, NormalMapConvention::GreenUp);
        let (n, t, b) = rotated_frame(5, -1.0);
        assert!(close(
            perturb_normal_at((n, t, b), &normals, Vec2::new(0.2, 0.9)),
            n,
            1e-6
        ));
        let zero = NormalMap::new(1, 1, vec![Vec3::ZERO], NormalMapConvention::GreenDown).unwrap();
        assert!(close(
            perturb_normal_at((n, t, b), &zero, Vec2::ZERO),
            n,
            1e-6
        ));
        let degenerate = perturb_view_space(
            Vec3::Z,
            Vec3::ZERO,
            Vec3::ZERO,
            1.0,
            1.0,
            BumpDirection::Inward,
        );
        assert_eq!(degenerate, Vec3::Z);
        let cancel =
            perturb_view_space(Vec3::Z, Vec3::Z, Vec3::X, 1.0, 0.0, BumpDirection::Outward);
        assert_eq!(cancel, Vec3::Z);
        let rgb = normals.to_rgb8();
        assert_eq!(rgb, vec![[128, 128, 255]; 4]);
        let decoded = NormalMap::from_rgb8(2, 2, &rgb, NormalMapConvention::GreenUp).unwrap();
        assert!(close(decoded.sample(Vec2::splat(0.5)), Vec3::Z, 1e-2));
    }
}
