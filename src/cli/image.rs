//! PNG output, written atomically.

use std::fs;
use std::io::BufWriter;
use std::path::Path;

/// Errors writing an image.
#[derive(Debug, thiserror::Error)]
pub enum ImageError {
    /// The file could not be created, written or renamed.
    #[error("cannot write {path}: {source}")]
    Io {
        /// The destination.
        path: String,
        /// The cause.
        source: std::io::Error,
    },
    /// The PNG encoder failed.
    #[error("cannot encode {path}: {source}")]
    Encode {
        /// The destination.
        path: String,
        /// The cause.
        source: png::EncodingError,
    },
}

/// The colour layout of a pixel buffer.
#[derive(Clone, Copy, Debug)]
pub enum Pixels {
    /// One byte a pixel.
    Gray,
    /// Three bytes a pixel.
    Rgb,
}

/// Writes `data` (row-major, `width × height` pixels) as a PNG at `path`. The image goes to a
/// temporary file first and is renamed into place, so `path` is either absent or complete.
pub fn write_png(
    path: &Path,
    data: &[u8],
    width: u32,
    height: u32,
    pixels: Pixels,
) -> Result<(), ImageError> {
    let shown = path.display().to_string();
    let io = |source| ImageError::Io {
        path: shown.clone(),
        source,
    };
    let tmp = path.with_extension("png.partial");
    let file = fs::File::create(&tmp).map_err(io)?;
    let mut encoder = png::Encoder::new(BufWriter::new(file), width, height);
    encoder.set_color(match pixels {
        Pixels::Gray => png::ColorType::Grayscale,
        Pixels::Rgb => png::ColorType::Rgb,
    });
    encoder.set_depth(png::BitDepth::Eight);
    let encode = |source| ImageError::Encode {
        path: shown.clone(),
        source,
    };
    let mut writer = encoder.write_header().map_err(encode)?;
    writer.write_image_data(data).map_err(encode)?;
    writer.finish().map_err(encode)?;
    fs::rename(&tmp, path).map_err(io)
}
