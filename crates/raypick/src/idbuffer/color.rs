//! Picking by colour index (Hanrahan and Haeberli, "Direct WYSIWYG
//! Painting and Texturing on 3D Shapes", SIGGRAPH 1990): every object gets a
//! colour that is only an identifier, the scene is drawn flat in those
//! colours into an 8-bit RGB(A) image, and the pixel under the mouse is
//! looked up in the list of colours "within a small tolerance".
//!
//! - A [`ColorCode`] spaces the colours: each channel takes only the levels
//!   `0, step, 2·step, …` (at most 255), so that a colour read back with an
//!   error of up to `tolerance` still names its object. `step = 1` with 3
//!   channels is the plain 24-bit mode ([`ColorCode::RGB24`], 16,777,215
//!   objects; 4 channels: 4,294,967,295); larger steps leave room for
//!   error and cost ids: `(255/step + 1)^channels − 1`.
//! - A [`Palette`] gives each live instance of a scene its colour (in id
//!   order; colour 0, black, is the background) and looks colours up.
//! - [`Scene::render_colors`] draws the colour image with `samples ×
//!   samples` samples per pixel averaged into each pixel, as a multisampled
//!   buffer is resolved: at edges the colours mix, which is what spacing
//!   is meant to survive.
//!
//! What spacing protects against, and what it does not (the tests in
//! `tests/idbuffer_color.rs` count both): a mix of two colours that lies
//! between levels is more than `tolerance` from every colour and reads as
//! nothing, where without spacing every mix is some colour and may name an
//! object that is not in the pixel at all. But a mix can still land on a
//! level: the half-and-half mix of two colours two steps apart in one
//! channel is exactly the colour between them. Only an ID buffer of whole
//! ids (or a read that is never mixed, one sample per pixel) is exact.

use thiserror::Error;

use super::{IdBuffer, IdBufferSettings};
use crate::camera::Camera;
use crate::scene::{InstanceId, Scene};

/// An 8-bit RGBA colour.
pub type Rgba = [u8; 4];

/// Why a colour code, palette or colour pass was refused.
#[derive(Debug, Error, Clone, PartialEq, Eq)]
#[non_exhaustive]
pub enum ColorError {
    /// The step is 0, the channels are not 3 or 4, or the tolerance is half
    /// a step or more (two colours would then be within it of one value).
    #[error("invalid colour code: step {step}, {channels} channels, tolerance {tolerance} (step ≥ 1, 3 or 4 channels, 2·tolerance < step)")]
    InvalidCode {
        /// The spacing asked for.
        step: u8,
        /// The channels asked for.
        channels: u8,
        /// The tolerance asked for.
        tolerance: u8,
    },
    /// More objects than the code has colours.
    #[error("{objects} objects, but the colour code has only {capacity} ids")]
    TooManyObjects {
        /// Objects to colour.
        objects: usize,
        /// Colours of the code (the background excluded).
        capacity: u64,
    },
}

/// Ids as spaced 8-bit colours: object `n` is colour `n + 1` written in
/// base `levels` over the channels (R first), each digit times `step`;
/// colour 0 is the background. With 3 channels alpha is 255 and ignored.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub struct ColorCode {
    step: u8,
    channels: u8,
    tolerance: u8,
}

impl ColorCode {
    /// Every 24-bit RGB colour an id, read exactly: 16,777,215 objects.
    pub const RGB24: ColorCode = ColorCode {
        step: 1,
        channels: 3,
        tolerance: 0,
    };

    /// Every 32-bit RGBA colour an id, read exactly: 4,294,967,295 objects.
    pub const RGBA32: ColorCode = ColorCode {
        step: 1,
        channels: 4,
        tolerance: 0,
    };

    /// Channel levels `step` apart, read back to within `tolerance`, over 3
    /// (RGB) or 4 (RGBA) channels.
    pub fn new(step: u8, channels: u8, tolerance: u8) -> Result<Self, ColorError> {
        let valid = step >= 1 && (channels == 3 || channels == 4) && 2 * tolerance < step;
        if !valid {
            return Err(ColorError::InvalidCode {
                step,
                channels,
                tolerance,
            });
        }
        Ok(Self {
            step,
            channels,
            tolerance,
        })
    }

    /// Distance between channel levels.
    pub fn step(&self) -> u8 {
        self.step
    }

    /// 3 (RGB) or 4 (RGBA).
    pub fn channels(&self) -> u8 {
        self.channels
    }

    /// Largest per-channel error a read may have and still name a colour.
    pub fn tolerance(&self) -> u8 {
        self.tolerance
    }

    /// Levels per channel: `0, step, …, ⌊255/step⌋·step`.
    pub fn levels(&self) -> u32 {
        255 / self.step as u32 + 1
    }

    /// Objects the code can name: `levels^channels − 1`.
    pub fn capacity(&self) -> u64 {
        (self.levels() as u64).pow(self.channels as u32) - 1
    }

    /// The background's colour: black (and alpha 0 with 4 channels).
    pub fn background(&self) -> Rgba {
        self.color_of_code(0)
    }

    /// The colour of object `index` (`None` beyond [`ColorCode::capacity`]).
    pub fn encode(&self, index: u64) -> Option<Rgba> {
        (index < self.capacity()).then(|| self.color_of_code(index + 1))
    }

    fn color_of_code(&self, mut code: u64) -> Rgba {
        let levels = self.levels() as u64;
        let mut rgba = [0, 0, 0, 255];
        for c in rgba.iter_mut().take(self.channels as usize) {
            *c = (code % levels) as u8 * self.step;
            code /= levels;
        }
        rgba
    }

    /// The object whose colour is within the tolerance of `color` in every
    /// channel (the colour list scanned for one within the tolerance):
    /// `None` for the background or a colour
    /// near no level. Since `2·tolerance < step`, at most one colour
    /// qualifies, so rounding each channel to its nearest level finds the
    /// one a scan of the list would.
    pub fn decode(&self, color: Rgba) -> Option<u64> {
        let (step, levels) = (self.step as u32, self.levels());
        let mut code = 0u64;
        for &c in color.iter().take(self.channels as usize).rev() {
            let level = ((c as u32 + step / 2) / step).min(levels - 1);
            if (c as u32).abs_diff(level * step) > self.tolerance as u32 {
                return None;
            }
            code = code * levels as u64 + level as u64;
        }
        code.checked_sub(1)
    }
}

/// The colours of a scene's live instances (in id order, object `n` the
/// `n`-th), under one [`ColorCode`].
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Palette {
    code: ColorCode,
    /// Ascending.
    instances: Vec<InstanceId>,
}

impl Palette {
    /// A colour for every live instance of `scene`; refused when there are
    /// more than the code can name.
    pub fn new(scene: &Scene, code: ColorCode) -> Result<Self, ColorError> {
        let instances: Vec<InstanceId> = scene.instances().map(|(id, _)| id).collect();
        if instances.len() as u64 > code.capacity() {
            return Err(ColorError::TooManyObjects {
                objects: instances.len(),
                capacity: code.capacity(),
            });
        }
        Ok(Self { code, instances })
    }

    /// The code.
    pub fn code(&self) -> ColorCode {
        self.code
    }

    /// Instances coloured.
    pub fn len(&self) -> usize {
        self.instances.len()
    }

    /// No instance coloured.
    pub fn is_empty(&self) -> bool {
        self.instances.is_empty()
    }

    /// The colour of `instance` (`None` for one the palette does not list,
    /// such as one added after it was made).
    pub fn color(&self, instance: InstanceId) -> Option<Rgba> {
        let n = self.instances.binary_search(&instance).ok()?;
        self.code.encode(n as u64)
    }

    /// The instance a colour read back names ([`ColorCode::decode`]).
    pub fn lookup(&self, color: Rgba) -> Option<InstanceId> {
        let n = self.code.decode(color)?;
        self.instances.get(usize::try_from(n).ok()?).copied()
    }
}

/// An 8-bit RGBA image, row-major from the top.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct ColorImage {
    width: u32,
    height: u32,
    pixels: Vec<Rgba>,
}

/// Most samples per pixel side ([`Scene::render_colors`]).
pub const MAX_SAMPLES: u32 = 8;

impl ColorImage {
    /// The colour image of an ID buffer drawn at `samples` times the
    /// image's resolution on each side: each pixel the rounded mean of its
    /// `samples²` samples' colours (instances the palette does not list
    /// count as background), as a multisampled buffer resolves. `samples`
    /// is clamped to `1..=MAX_SAMPLES`; samples outside the buffer's
    /// scissor count as background.
    pub fn resolve(ids: &IdBuffer, palette: &Palette, samples: u32) -> Self {
        let s = samples.clamp(1, MAX_SAMPLES);
        let (width, height) = (ids.width() / s, ids.height() / s);
        let background = palette.code().background();
        let mut pixels = Vec::with_capacity(width as usize * height as usize);
        for y in 0..height {
            for x in 0..width {
                let mut sum = [0u32; 4];
                for j in 0..s {
                    for i in 0..s {
                        let c = ids
                            .instance(x * s + i, y * s + j)
                            .and_then(|id| palette.color(id))
                            .unwrap_or(background);
                        for (acc, v) in sum.iter_mut().zip(c) {
                            *acc += v as u32;
                        }
                    }
                }
                let n = s * s;
                pixels.push(sum.map(|v| ((v + n / 2) / n) as u8));
            }
        }
        Self {
            width,
            height,
            pixels,
        }
    }

    /// Width in pixels.
    pub fn width(&self) -> u32 {
        self.width
    }

    /// Height in pixels.
    pub fn height(&self) -> u32 {
        self.height
    }

    /// Pixel `(x, y)`; `None` outside the image.
    pub fn get(&self, x: u32, y: u32) -> Option<Rgba> {
        (x < self.width && y < self.height)
            .then(|| self.pixels[y as usize * self.width as usize + x as usize])
    }

    /// The pixels, row-major from the top.
    pub fn pixels(&self) -> &[Rgba] {
        &self.pixels
    }
}

impl Scene {
    /// The colour-index image of `camera`'s `width × height` view:
    /// the ID buffer drawn at `samples × samples` samples per pixel (without
    /// barycentrics: 16 bytes a sample while drawing) and resolved through
    /// `palette` ([`ColorImage::resolve`]). Read it back with
    /// [`Palette::lookup`].
    pub fn render_colors(
        &self,
        camera: &Camera,
        width: u32,
        height: u32,
        palette: &Palette,
        samples: u32,
        settings: &IdBufferSettings,
    ) -> ColorImage {
        let s = samples.clamp(1, MAX_SAMPLES);
        let settings = settings.with_barycentrics(false);
        let ids = self.render_ids(
            camera,
            width.saturating_mul(s),
            height.saturating_mul(s),
            &settings,
        );
        ColorImage::resolve(&ids, palette, s)
    }
}
