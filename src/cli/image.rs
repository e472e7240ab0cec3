//! PNG output, written atomically.

use std::path::Path;

use scaffolding::atomic;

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

/// Writes `data` (row-major, `width × height` pixels) as a PNG at `path`, atomically
/// ([`atomic::write_with`]): `path` is either as it was or complete.
pub fn write_png(
    path: &Path,
    data: &[u8],
    width: u32,
    height: u32,
    pixels: Pixels,
) -> Result<(), ImageError> {
    atomic::write_with(path, |out| {
        let mut encoder = png::Encoder::new(out, width, height);
        encoder.set_color(match pixels {
            Pixels::Gray => png::ColorType::Grayscale,
            Pixels::Rgb => png::ColorType::Rgb,
        });
        encoder.set_depth(png::BitDepth::Eight);
        let mut writer = encoder.write_header()?;
        writer.write_image_data(data)?;
        writer.finish()
    })
    .map_err(|error| {
        let path = path.display().to_string();
        match error {
            png::EncodingError::IoError(source) => ImageError::Io { path, source },
            source => ImageError::Encode { path, source },
        }
    })
}
