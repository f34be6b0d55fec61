//! [`TerrainError`]: why a terrain could not be loaded. Every variant names a file.
use crate::assets::{FileReadError, TextureError};
use crate::ron_file::RonFileError;
use std::path::{Path, PathBuf};

/// Why [`TerrainData::load`](super::TerrainData::load) (or a terrain built in code) failed.
#[derive(Debug, thiserror::Error)]
pub enum TerrainError {
    /// The descriptor or the height image is missing, not a regular file or too large.
    #[error(transparent)]
    File(#[from] FileReadError),
    /// The descriptor is not UTF-8 text.
    #[error("{}: not UTF-8 text", path.display())]
    NotUtf8 {
        /// The descriptor.
        path: PathBuf,
    },
    /// The descriptor does not parse (RON syntax, a missing or unknown field), or its `size` or
    /// `height_scale` is out of range; names the descriptor and line.
    #[error(transparent)]
    Descriptor(#[from] RonFileError),
    /// The height image could not be decoded as a PNG.
    #[error("{}: cannot decode the height PNG: {source}", path.display())]
    Decode {
        /// The height image.
        path: PathBuf,
        /// What the decoder said.
        #[source]
        source: image::ImageError,
    },
    /// The height image is not 16-bit greyscale.
    #[error(
        "{}: the height image must be 16-bit greyscale (Luma16), found {found}",
        path.display()
    )]
    NotLuma16 {
        /// The height image.
        path: PathBuf,
        /// Its colour type.
        found: String,
    },
    /// The height image is not square.
    #[error("{}: the height image must be square, found {width}x{height}", path.display())]
    NotSquare {
        /// The height image.
        path: PathBuf,
        /// Its width.
        width: u32,
        /// Its height.
        height: u32,
    },
    /// The side is not 2^n + 1 (n >= 2) or exceeds [`MAX_SIDE`](super::data::MAX_SIDE).
    #[error(
        "{}: the height field must be (2^n + 1)² samples with 5 <= side <= {}, found side {side}",
        path.display(),
        super::data::MAX_SIDE
    )]
    BadSide {
        /// The height image.
        path: PathBuf,
        /// Samples per side found.
        side: u32,
    },
    /// Heights built in code do not fill `side`².
    #[error("{}: expected {expected} heights, got {got}", path.display())]
    BadHeightCount {
        /// `<heights>` for a field built in code.
        path: PathBuf,
        /// `side`².
        expected: usize,
        /// Heights given.
        got: usize,
    },
    /// The colour or normal map could not be loaded (the error names it).
    #[error(transparent)]
    Map(TextureError),
}

impl TerrainError {
    /// The file the error is about.
    pub fn path(&self) -> &Path {
        match self {
            TerrainError::File(e) => e.path(),
            TerrainError::Descriptor(e) => e.path(),
            TerrainError::Map(source) => match source {
                TextureError::File(e) => e.path(),
                TextureError::Io { path, .. }
                | TextureError::Decode { path, .. }
                | TextureError::Empty { path }
                | TextureError::ZeroSize { path, .. } => path,
            },
            TerrainError::NotUtf8 { path }
            | TerrainError::Decode { path, .. }
            | TerrainError::NotLuma16 { path, .. }
            | TerrainError::NotSquare { path, .. }
            | TerrainError::BadSide { path, .. }
            | TerrainError::BadHeightCount { path, .. } => path,
        }
    }
}
