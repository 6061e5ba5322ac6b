//! Writes the examples' images as binary PGM (grey) or PPM (colour) by
//! hand: no image crate in the library's dependencies.

use std::io::Write;
use std::path::PathBuf;

/// The output path: the first argument, or `<temp>/<name>`.
pub fn out_path(name: &str) -> PathBuf {
    std::env::args()
        .nth(1)
        .map(PathBuf::from)
        .unwrap_or_else(|| std::env::temp_dir().join(name))
}

/// Writes `pixels` (`channels` = 1 for PGM, 3 for PPM), rows top to bottom.
pub fn write(
    path: &PathBuf,
    width: usize,
    height: usize,
    channels: usize,
    pixels: &[u8],
) -> std::io::Result<()> {
    let magic = if channels == 1 { "P5" } else { "P6" };
    let mut f = std::io::BufWriter::new(std::fs::File::create(path)?);
    write!(f, "{magic}\n{width} {height}\n255\n")?;
    f.write_all(pixels)?;
    f.flush()?;
    println!("wrote {}", path.display());
    Ok(())
}
