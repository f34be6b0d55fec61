//! Typed errors of the asset layer. Every variant names the file it is about.

use std::path::PathBuf;

use super::io::FileReadError;

/// Why an OBJ (or one of its MTL files) could not be imported.
#[derive(Debug, thiserror::Error)]
pub enum ObjError {
    /// The file is not a regular file, is larger than
    /// [`MAX_MESH_FILE_BYTES`](super::io::MAX_MESH_FILE_BYTES), or could not be read.
    #[error(transparent)]
    File(#[from] FileReadError),
    /// The file could not be read.
    #[error("{}: cannot read: {source}", path.display())]
    Io {
        path: PathBuf,
        #[source]
        source: std::io::Error,
    },
    /// The file is UTF-16 (detected from its byte-order mark or its zero bytes).
    #[error("{}: UTF-16 is not supported; save the file as UTF-8", path.display())]
    Utf16 { path: PathBuf },
    /// A line could not be parsed.
    #[error("{}:{line}: {message}", path.display())]
    Parse {
        path: PathBuf,
        line: usize,
        message: String,
    },
    /// A face refers to a vertex, texture coordinate or normal that does not exist.
    #[error(
        "{}:{line}: face {kind} index {index} is out of range (the file has {count})",
        path.display()
    )]
    IndexOutOfRange {
        path: PathBuf,
        line: usize,
        kind: &'static str,
        index: String,
        count: usize,
    },
    /// The file contains no triangle (empty, comments only, only lines or points).
    #[error("{}: no triangles", path.display())]
    NoTriangles { path: PathBuf },
    /// More vertices or indices than a `u32` index can address.
    #[error("{}: mesh too large ({what})", path.display())]
    TooLarge { path: PathBuf, what: String },
    /// tobj rejected the file (its errors carry no line number).
    #[error("{}: {source}", path.display())]
    Tobj {
        path: PathBuf,
        #[source]
        source: tobj::LoadError,
    },
    /// tobj panicked; the panic was contained.
    #[error("{}: the OBJ parser failed on this file (contained panic)", path.display())]
    ParserPanicked { path: PathBuf },
}

/// Why a `.t3d` file could not be read or written.
#[derive(Debug, thiserror::Error)]
pub enum T3dError {
    /// The file is not a regular file, is larger than
    /// [`MAX_MESH_FILE_BYTES`](super::io::MAX_MESH_FILE_BYTES), or could not be opened.
    #[error(transparent)]
    File(#[from] FileReadError),
    #[error("{}: cannot access: {source}", path.display())]
    Io {
        path: PathBuf,
        #[source]
        source: std::io::Error,
    },
    #[error("{}: not a t3d file (bad magic)", path.display())]
    BadMagic { path: PathBuf },
    #[error("{}: written with the other byte order", path.display())]
    WrongEndianness { path: PathBuf },
    #[error("{}: t3d format version {found} is not supported (expected {expected})", path.display())]
    UnsupportedVersion {
        path: PathBuf,
        found: u32,
        expected: u32,
    },
    #[error("{}: truncated: expected {expected} bytes, found {actual}", path.display())]
    Truncated {
        path: PathBuf,
        expected: u64,
        actual: u64,
    },
    #[error("{}: {actual} bytes but the header describes {expected}", path.display())]
    SizeMismatch {
        path: PathBuf,
        expected: u64,
        actual: u64,
    },
    #[error("{}: invalid t3d: {what}", path.display())]
    Invalid { path: PathBuf, what: String },
}

/// Why a texture could not be loaded.
#[derive(Debug, thiserror::Error)]
pub enum TextureError {
    /// The file is not a regular file, is larger than
    /// [`MAX_TEXTURE_FILE_BYTES`](super::io::MAX_TEXTURE_FILE_BYTES), or could not be read.
    #[error(transparent)]
    File(#[from] FileReadError),
    #[error("{}: cannot read texture: {source}", path.display())]
    Io {
        path: PathBuf,
        #[source]
        source: std::io::Error,
    },
    #[error("{}: cannot decode texture: {source}", path.display())]
    Decode {
        path: PathBuf,
        #[source]
        source: image::ImageError,
    },
    #[error("{}: empty texture file", path.display())]
    Empty { path: PathBuf },
    #[error("{}: texture has a zero dimension ({width}x{height})", path.display())]
    ZeroSize {
        path: PathBuf,
        width: u32,
        height: u32,
    },
}

/// Why a cubemap (six face files) could not be loaded. Every variant names a file.
#[derive(Debug, thiserror::Error)]
pub enum CubemapError {
    /// A face file is missing, not a regular file, too large or cannot be decoded.
    #[error("cubemap face {face}: {source}")]
    Face {
        /// `+X`, `-X`, `+Y`, `-Y`, `+Z` or `-Z`.
        face: &'static str,
        /// Why; names the file.
        #[source]
        source: TextureError,
    },
    /// A face is not square.
    #[error("{}: a cubemap face must be square, this one is {width}x{height}", path.display())]
    NotSquare {
        path: PathBuf,
        width: u32,
        height: u32,
    },
    /// A face's size differs from the first face's.
    #[error(
        "{}: cubemap face is {size}x{size} but {} is {expected}x{expected}; all six must be one size",
        path.display(),
        first.display()
    )]
    SizeMismatch {
        path: PathBuf,
        size: u32,
        first: PathBuf,
        expected: u32,
    },
    /// Fewer than six usable faces (not reachable through the loaders; kept for safety).
    #[error("{}: cubemap needs six faces", path.display())]
    Incomplete { path: PathBuf },
}

impl CubemapError {
    /// The file the error is about.
    pub fn path(&self) -> &std::path::Path {
        match self {
            CubemapError::Face { source, .. } => texture_error_path(source),
            CubemapError::NotSquare { path, .. }
            | CubemapError::SizeMismatch { path, .. }
            | CubemapError::Incomplete { path } => path,
        }
    }
}

fn texture_error_path(e: &TextureError) -> &std::path::Path {
    match e {
        TextureError::File(f) => f.path(),
        TextureError::Io { path, .. }
        | TextureError::Decode { path, .. }
        | TextureError::Empty { path }
        | TextureError::ZeroSize { path, .. } => path,
    }
}

/// Any asset error, for callers that load several kinds.
#[derive(Debug, thiserror::Error)]
pub enum AssetError {
    #[error(transparent)]
    Obj(#[from] ObjError),
    #[error(transparent)]
    T3d(#[from] T3dError),
    #[error(transparent)]
    Texture(#[from] TextureError),
    #[error(transparent)]
    Cubemap(#[from] CubemapError),
}
