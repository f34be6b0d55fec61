//! Reading asset files safely: only regular files, never more than a stated number of bytes.
//!
//! Every asset read (OBJ, MTL, texture, `.t3d`, scene, input script) goes through
//! [`read_regular_file`], so a FIFO named `x.obj` or a symlink to `/dev/zero` is an error that
//! names the file instead of a hang or an out-of-memory abort.

use std::fs::File;
use std::io::Read;
use std::path::{Path, PathBuf};

/// The largest mesh source (`.obj`) or `.t3d` file read: 1 GiB.
pub const MAX_MESH_FILE_BYTES: u64 = 1 << 30;
/// The largest MTL, scene or script file read: 16 MiB.
pub const MAX_TEXT_FILE_BYTES: u64 = 16 << 20;
/// The largest encoded texture file read: 256 MiB.
pub const MAX_TEXTURE_FILE_BYTES: u64 = 256 << 20;

/// Why [`read_regular_file`] refused or failed.
#[derive(Debug, thiserror::Error)]
pub enum FileReadError {
    /// The file could not be inspected or read.
    #[error("{}: cannot read: {source}", path.display())]
    Io {
        path: PathBuf,
        #[source]
        source: std::io::Error,
    },
    /// The path is a directory, FIFO, socket or device (after following symlinks).
    #[error("{}: not a regular file ({kind})", path.display())]
    NotARegularFile { path: PathBuf, kind: &'static str },
    /// The file is larger than the limit for its kind.
    #[error("{}: file is larger than the limit of {limit} bytes", path.display())]
    TooLarge { path: PathBuf, limit: u64 },
}

impl FileReadError {
    /// The file the error is about.
    pub fn path(&self) -> &Path {
        match self {
            FileReadError::Io { path, .. }
            | FileReadError::NotARegularFile { path, .. }
            | FileReadError::TooLarge { path, .. } => path,
        }
    }
}

fn kind_of(meta: &std::fs::Metadata) -> &'static str {
    #[cfg(unix)]
    {
        use std::os::unix::fs::FileTypeExt;
        let t = meta.file_type();
        if t.is_fifo() {
            return "a FIFO";
        }
        if t.is_socket() {
            return "a socket";
        }
        if t.is_char_device() || t.is_block_device() {
            return "a device";
        }
    }
    if meta.is_dir() {
        "a directory"
    } else {
        "not a file"
    }
}

/// Checks that `path` (after following symlinks) is a regular file of at most `max_bytes`
/// bytes, without opening it (opening a FIFO would block). Returns its length.
pub fn check_regular_file(path: &Path, max_bytes: u64) -> Result<u64, FileReadError> {
    regular_file_metadata(path, max_bytes).map(|meta| meta.len())
}

/// [`check_regular_file`], returning the file's metadata (size, modification time) for callers
/// that key caches on them.
pub fn regular_file_metadata(
    path: &Path,
    max_bytes: u64,
) -> Result<std::fs::Metadata, FileReadError> {
    let meta = std::fs::metadata(path).map_err(|source| FileReadError::Io {
        path: path.to_path_buf(),
        source,
    })?;
    if !meta.is_file() {
        return Err(FileReadError::NotARegularFile {
            path: path.to_path_buf(),
            kind: kind_of(&meta),
        });
    }
    if meta.len() > max_bytes {
        return Err(FileReadError::TooLarge {
            path: path.to_path_buf(),
            limit: max_bytes,
        });
    }
    Ok(meta)
}

/// Opens `path` for reading after [`check_regular_file`]; for readers that stream.
pub fn open_regular_file(path: &Path, max_bytes: u64) -> Result<(File, u64), FileReadError> {
    let len = check_regular_file(path, max_bytes)?;
    let file = File::open(path).map_err(|source| FileReadError::Io {
        path: path.to_path_buf(),
        source,
    })?;
    Ok((file, len))
}

/// Reads a whole regular file of at most `max_bytes` bytes. A file that grows past the limit
/// while it is read is refused too.
pub fn read_regular_file(path: &Path, max_bytes: u64) -> Result<Vec<u8>, FileReadError> {
    let (file, len) = open_regular_file(path, max_bytes)?;
    let mut bytes = Vec::with_capacity(usize::try_from(len).unwrap_or(0));
    file.take(max_bytes.saturating_add(1))
        .read_to_end(&mut bytes)
        .map_err(|source| FileReadError::Io {
            path: path.to_path_buf(),
            source,
        })?;
    if bytes.len() as u64 > max_bytes {
        return Err(FileReadError::TooLarge {
            path: path.to_path_buf(),
            limit: max_bytes,
        });
    }
    Ok(bytes)
}

/// [`read_regular_file`] for text: the bytes as UTF-8 (invalid sequences are an error).
pub fn read_regular_text_file(path: &Path, max_bytes: u64) -> Result<String, FileReadError> {
    let bytes = read_regular_file(path, max_bytes)?;
    String::from_utf8(bytes).map_err(|e| FileReadError::Io {
        path: path.to_path_buf(),
        source: std::io::Error::new(std::io::ErrorKind::InvalidData, e),
    })
}

/// `relative` as it is when it exists from the working directory, else under the nearest
/// ancestor of the working directory that has it, else under the nearest ancestor of the running
/// program's folder that has it; `None` when none does. A program started anywhere inside a
/// project tree (`cargo run` from a crate's folder, `cargo test`, which runs in the package's
/// folder), or a binary of the project's `target/` started from anywhere, finds the project's
/// `shaders/` or `assets/` this way, without a build-time path baked into the binary.
pub fn find_in_ancestors(relative: &Path) -> Option<PathBuf> {
    if relative.exists() {
        return Some(relative.to_path_buf());
    }
    let under = |start: Option<PathBuf>| {
        let start = start?;
        start
            .ancestors()
            .map(|dir| dir.join(relative))
            .find(|candidate| candidate.exists())
    };
    under(std::env::current_dir().ok()).or_else(|| {
        under(
            std::env::current_exe()
                .ok()
                .and_then(|exe| exe.parent().map(Path::to_path_buf)),
        )
    })
}

#[cfg(test)]
mod tests {
    #![allow(clippy::unwrap_used)]
    use super::*;

    #[test]
    fn reads_a_regular_file_within_the_limit() {
        let dir = tempfile::tempdir().unwrap();
        let f = dir.path().join("a.obj");
        std::fs::write(&f, b"v 0 0 0\n").unwrap();
        assert_eq!(read_regular_file(&f, 100).unwrap(), b"v 0 0 0\n");
        let err = read_regular_file(&f, 4).unwrap_err();
        assert!(
            matches!(err, FileReadError::TooLarge { limit: 4, .. }),
            "{err}"
        );
        assert!(err.to_string().contains("a.obj"), "names the file: {err}");
    }

    #[test]
    fn refuses_directories() {
        let dir = tempfile::tempdir().unwrap();
        let err = read_regular_file(dir.path(), 100).unwrap_err();
        assert!(
            matches!(err, FileReadError::NotARegularFile { .. }),
            "{err}"
        );
    }

    #[cfg(unix)]
    #[test]
    fn refuses_a_symlink_to_an_endless_device_without_reading_it() {
        let dir = tempfile::tempdir().unwrap();
        let link = dir.path().join("zero.obj");
        std::os::unix::fs::symlink("/dev/zero", &link).unwrap();
        let err = read_regular_file(&link, MAX_MESH_FILE_BYTES).unwrap_err();
        assert!(
            matches!(
                err,
                FileReadError::NotARegularFile {
                    kind: "a device",
                    ..
                }
            ),
            "{err}"
        );
        assert!(
            err.to_string().contains("zero.obj"),
            "names the file: {err}"
        );
    }

    #[cfg(unix)]
    #[test]
    fn refuses_a_fifo_without_blocking() {
        let dir = tempfile::tempdir().unwrap();
        let fifo = dir.path().join("x.obj");
        let status = std::process::Command::new("mkfifo").arg(&fifo).status();
        if !status.is_ok_and(|s| s.success()) {
            eprintln!("skipping: mkfifo is not available");
            return;
        }
        let err = read_regular_file(&fifo, MAX_MESH_FILE_BYTES).unwrap_err();
        assert!(
            matches!(err, FileReadError::NotARegularFile { kind: "a FIFO", .. }),
            "{err}"
        );
    }
}
