//! The PNG files the command writes: the file is opened before the work
//! that fills it (so a bad `--out` fails at once, naming the path), the
//! picture's size is checked before anything is allocated, and panels with
//! labels are put in a grid.

use std::fs::File;
use std::io::BufWriter;
use std::path::{Path, PathBuf};

use crate::args::check_image_size;

/// A panel of a picture: RGB8 pixels, row-major from the top, and a label
/// drawn at its top left.
pub(crate) struct Panel {
    pub pixels: Vec<u8>,
    pub label: String,
}

/// A PNG file given by a flag, created and ready to be written.
pub(crate) struct PngOut {
    path: PathBuf,
    file: File,
}

impl PngOut {
    /// Creates `path` (given as `flag`): a name ending in `.png` in a folder
    /// that exists and may be written.
    pub fn create(flag: &str, path: &Path) -> Result<Self, String> {
        let named = |what: String| format!("{flag} {}: {what}", path.display());
        if !path
            .extension()
            .is_some_and(|e| e.eq_ignore_ascii_case("png"))
        {
            return Err(named("expected a file name ending in .png".into()));
        }
        if let Some(folder) = path.parent().filter(|f| !f.as_os_str().is_empty()) {
            if !folder.is_dir() {
                return Err(named(format!("folder {} does not exist", folder.display())));
            }
        }
        let file = File::create(path).map_err(|e| named(e.to_string()))?;
        Ok(Self {
            path: path.to_path_buf(),
            file,
        })
    }

    /// Writes `panels` (each `size`) in a grid of `columns`, with their
    /// labels.
    pub fn write(self, size: (u32, u32), columns: u32, panels: &[Panel]) -> Result<(), String> {
        use plotters::prelude::*;
        let named = |what: &dyn std::fmt::Display| format!("{}: {what}", self.path.display());
        let columns = columns.clamp(1, panels.len().max(1) as u32);
        let rows = (panels.len() as u32).div_ceil(columns).max(1);
        let (w, h) = (size.0 * columns, size.1 * rows);
        check_image_size(w as u64, h as u64)?;
        let mut pixels = vec![0u8; w as usize * h as usize * 3];
        {
            let mut backend = BitMapBackend::with_buffer(&mut pixels, (w, h));
            for (k, panel) in panels.iter().enumerate() {
                let (col, row) = (k as u32 % columns, k as u32 / columns);
                let at = ((col * size.0) as i32, (row * size.1) as i32);
                backend
                    .blit_bitmap(at, size, &panel.pixels)
                    .map_err(|e| named(&e))?;
            }
            let root = backend.into_drawing_area();
            let font = ("sans-serif", (size.1 / 14).clamp(10, 28))
                .into_font()
                .color(&WHITE);
            for (k, panel) in panels.iter().enumerate() {
                if panel.label.is_empty() {
                    continue;
                }
                let (col, row) = (k as u32 % columns, k as u32 / columns);
                let at = ((col * size.0 + 8) as i32, (row * size.1 + 6) as i32);
                root.draw(&Text::new(panel.label.as_str(), at, font.clone()))
                    .map_err(|e| named(&e))?;
            }
            root.present().map_err(|e| named(&e))?;
        }
        let mut encoder = png::Encoder::new(BufWriter::new(self.file), w, h);
        encoder.set_color(png::ColorType::Rgb);
        encoder.set_depth(png::BitDepth::Eight);
        encoder
            .write_header()
            .and_then(|mut writer| writer.write_image_data(&pixels))
            .map_err(|e| named(&e))
    }
}
