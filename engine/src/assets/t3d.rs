//! The `.t3d` binary mesh format (version 2), documented byte by byte in `docs/t3d.md`.
//!
//! The reader checks the magic, byte order and version, computes the size of every section with
//! checked arithmetic and compares the total with the bytes really present **before** allocating
//! anything, then validates every index against the vertex count, every float for finiteness and
//! every submesh and string reference. The writer writes a temporary file in the destination's
//! folder and renames it into place, so a reader never sees a half-written file.

use std::fs::File;
use std::io::{Read, Write};
use std::path::{Path, PathBuf};

use super::error::T3dError;
use super::hash::SourceStamp;
use super::io::{MAX_MESH_FILE_BYTES, open_regular_file};
use super::mesh::{Aabb, MeshData, Submesh, Vertex};
use super::report::{ImportWarning, WarningKind};

/// The first eight bytes of every `.t3d` file.
pub const T3D_MAGIC: [u8; 8] = *b"T3DMESH\0";
/// The format version this build reads and writes.
/// Version 2 added the source stamp (size and modification time of the OBJ) and hashes the
/// source with XXH3-64 instead of FNV-1a; version 1 files are refused (a cache is rebuilt).
pub const T3D_FORMAT_VERSION: u32 = 2;
const BYTE_ORDER_MARK: u32 = 0x0102_0304;
const HEADER_SIZE: usize = 112;
/// Layout id 1: position f32x3, texcoord f32x2, normal f32x3, tangent f32x3.
const VERTEX_LAYOUT: u32 = 1;
const SUBMESH_ENTRY: u64 = 12;
const STRING_ENTRY: u64 = 8;
const WARNING_ENTRY: u64 = 12;

/// The contents of a `.t3d` file.
#[derive(Debug, Clone, PartialEq)]
pub struct T3dFile {
    pub mesh: MeshData,
    /// [`super::source_hash`] of the OBJ bytes it was made from.
    pub source_hash: u64,
    /// [`super::IMPORTER_VERSION`] of the importer that made it.
    pub importer_version: u32,
    /// Size and modification time of the OBJ when it was read ([`SourceStamp::UNKNOWN`] if
    /// not recorded).
    pub source_stamp: SourceStamp,
    /// The OBJ's `mtllib` references, as written (resolved against the OBJ's folder).
    pub material_libraries: Vec<String>,
    /// The geometry warnings of the import.
    pub warnings: Vec<ImportWarning>,
}

#[derive(Debug, Clone, Copy)]
struct Header {
    vertex_count: u32,
    index_count: u32,
    submesh_count: u32,
    material_count: u32,
    library_count: u32,
    warning_count: u32,
    string_bytes: u32,
    bounds: Aabb,
    source_hash: u64,
    importer_version: u32,
    source_stamp: SourceStamp,
}

/// Byte offsets of the sections, computed with checked arithmetic.
#[derive(Debug, Clone, Copy)]
struct Layout {
    tables_end: u64,
    vertices_at: u64,
    indices_at: u64,
    total: u64,
}

fn u32_at(b: &[u8], at: usize) -> u32 {
    let mut a = [0u8; 4];
    if let Some(s) = b.get(at..at + 4) {
        a.copy_from_slice(s);
    }
    u32::from_le_bytes(a)
}

fn u64_at(b: &[u8], at: usize) -> u64 {
    u64::from(u32_at(b, at)) | (u64::from(u32_at(b, at + 4)) << 32)
}

fn f32_at(b: &[u8], at: usize) -> f32 {
    f32::from_bits(u32_at(b, at))
}

fn invalid(path: &Path, what: impl Into<String>) -> T3dError {
    T3dError::Invalid {
        path: path.to_path_buf(),
        what: what.into(),
    }
}

fn parse_header(path: &Path, b: &[u8], actual_len: u64) -> Result<(Header, Layout), T3dError> {
    if b.len() < 8 || b[..8] != T3D_MAGIC {
        if b.len() < 8 && T3D_MAGIC.starts_with(b) {
            return Err(T3dError::Truncated {
                path: path.to_path_buf(),
                expected: HEADER_SIZE as u64,
                actual: actual_len,
            });
        }
        return Err(T3dError::BadMagic {
            path: path.to_path_buf(),
        });
    }
    if b.len() < HEADER_SIZE {
        return Err(T3dError::Truncated {
            path: path.to_path_buf(),
            expected: HEADER_SIZE as u64,
            actual: actual_len,
        });
    }
    let order = u32_at(b, 12);
    if order == BYTE_ORDER_MARK.swap_bytes() {
        return Err(T3dError::WrongEndianness {
            path: path.to_path_buf(),
        });
    }
    let version = u32_at(b, 8);
    if version != T3D_FORMAT_VERSION {
        return Err(T3dError::UnsupportedVersion {
            path: path.to_path_buf(),
            found: version,
            expected: T3D_FORMAT_VERSION,
        });
    }
    if order != BYTE_ORDER_MARK {
        return Err(invalid(path, format!("bad byte-order mark {order:#010x}")));
    }
    let header_size = u32_at(b, 16);
    if header_size as usize != HEADER_SIZE {
        return Err(invalid(
            path,
            format!("header size {header_size}, expected {HEADER_SIZE}"),
        ));
    }
    let stride = u32_at(b, 20);
    if stride as usize != Vertex::STRIDE {
        return Err(invalid(
            path,
            format!("vertex stride {stride}, expected {}", Vertex::STRIDE),
        ));
    }
    let layout = u32_at(b, 24);
    if layout != VERTEX_LAYOUT {
        return Err(invalid(path, format!("unknown vertex layout {layout}")));
    }
    let h = Header {
        vertex_count: u32_at(b, 28),
        index_count: u32_at(b, 32),
        submesh_count: u32_at(b, 36),
        material_count: u32_at(b, 40),
        library_count: u32_at(b, 44),
        warning_count: u32_at(b, 48),
        string_bytes: u32_at(b, 52),
        bounds: Aabb {
            min: [f32_at(b, 56), f32_at(b, 60), f32_at(b, 64)],
            max: [f32_at(b, 68), f32_at(b, 72), f32_at(b, 76)],
        },
        source_hash: u64_at(b, 80),
        importer_version: u32_at(b, 88),
        source_stamp: SourceStamp {
            size: u64_at(b, 96),
            modified_ns: u64_at(b, 104),
        },
    };
    if u32_at(b, 92) != 0 {
        return Err(invalid(path, "unknown flags"));
    }
    if h.vertex_count == 0 || h.index_count == 0 {
        return Err(invalid(path, "no triangles"));
    }
    if !h.index_count.is_multiple_of(3) {
        return Err(invalid(
            path,
            format!("index count {} is not a multiple of 3", h.index_count),
        ));
    }
    let overflow = || invalid(path, "section sizes overflow");
    let mul = |n: u32, size: u64| u64::from(n).checked_mul(size).ok_or_else(overflow);
    let mut at = HEADER_SIZE as u64;
    for part in [
        mul(h.submesh_count, SUBMESH_ENTRY)?,
        mul(h.material_count, STRING_ENTRY)?,
        mul(h.library_count, STRING_ENTRY)?,
        mul(h.warning_count, WARNING_ENTRY)?,
        u64::from(h.string_bytes).next_multiple_of(4),
    ] {
        at = at.checked_add(part).ok_or_else(overflow)?;
    }
    let tables_end = at;
    let vertices_at = at;
    let indices_at = vertices_at
        .checked_add(mul(h.vertex_count, Vertex::STRIDE as u64)?)
        .ok_or_else(overflow)?;
    let total = indices_at
        .checked_add(mul(h.index_count, 4)?)
        .ok_or_else(overflow)?;
    if total > actual_len {
        return Err(T3dError::Truncated {
            path: path.to_path_buf(),
            expected: total,
            actual: actual_len,
        });
    }
    if total < actual_len {
        return Err(T3dError::SizeMismatch {
            path: path.to_path_buf(),
            expected: total,
            actual: actual_len,
        });
    }
    Ok((
        h,
        Layout {
            tables_end,
            vertices_at,
            indices_at,
            total,
        },
    ))
}

/// Everything between the header and the vertex data.
struct Tables {
    submeshes: Vec<Submesh>,
    material_names: Vec<String>,
    libraries: Vec<String>,
    warnings: Vec<ImportWarning>,
}

/// Parses the tables; `b` is the whole prefix of the file up to the vertex data.
fn parse_tables(path: &Path, h: &Header, b: &[u8]) -> Result<Tables, T3dError> {
    let mut at = HEADER_SIZE;
    let sub_at = at;
    at += h.submesh_count as usize * SUBMESH_ENTRY as usize;
    let mat_at = at;
    at += h.material_count as usize * STRING_ENTRY as usize;
    let lib_at = at;
    at += h.library_count as usize * STRING_ENTRY as usize;
    let warn_at = at;
    at += h.warning_count as usize * WARNING_ENTRY as usize;
    let strings = b
        .get(at..at + h.string_bytes as usize)
        .ok_or_else(|| invalid(path, "string table out of range"))?;
    let string = |off: u32, len: u32| -> Result<String, T3dError> {
        let end = off
            .checked_add(len)
            .filter(|&e| e <= h.string_bytes)
            .ok_or_else(|| invalid(path, "string reference out of range"))?;
        let s = strings
            .get(off as usize..end as usize)
            .ok_or_else(|| invalid(path, "string reference out of range"))?;
        String::from_utf8(s.to_vec()).map_err(|_| invalid(path, "string is not UTF-8"))
    };
    let mut submeshes = Vec::with_capacity(h.submesh_count as usize);
    for i in 0..h.submesh_count as usize {
        let e = sub_at + i * SUBMESH_ENTRY as usize;
        let (first, count, material) = (u32_at(b, e), u32_at(b, e + 4), u32_at(b, e + 8));
        let end = first
            .checked_add(count)
            .filter(|&end| end <= h.index_count)
            .ok_or_else(|| invalid(path, format!("submesh {i} index range out of bounds")))?;
        if count == 0 || first % 3 != 0 || count % 3 != 0 {
            return Err(invalid(path, format!("submesh {i} has a bad index range")));
        }
        if material >= h.material_count {
            return Err(invalid(
                path,
                format!(
                    "submesh {i} uses material {material} of {}",
                    h.material_count
                ),
            ));
        }
        submeshes.push(Submesh {
            material: material as usize,
            index_range: first..end,
        });
    }
    let names = |at: usize, n: u32| -> Result<Vec<String>, T3dError> {
        (0..n as usize)
            .map(|i| {
                let e = at + i * STRING_ENTRY as usize;
                string(u32_at(b, e), u32_at(b, e + 4))
            })
            .collect()
    };
    let material_names = names(mat_at, h.material_count)?;
    let libraries = names(lib_at, h.library_count)?;
    let warnings = (0..h.warning_count as usize)
        .map(|i| {
            let e = warn_at + i * WARNING_ENTRY as usize;
            Ok(ImportWarning {
                kind: WarningKind::from_code(u32_at(b, e)),
                message: string(u32_at(b, e + 4), u32_at(b, e + 8))?,
            })
        })
        .collect::<Result<Vec<_>, T3dError>>()?;
    Ok(Tables {
        submeshes,
        material_names,
        libraries,
        warnings,
    })
}

/// The largest float bits (sign cleared) of a vertex slice: `>= 0x7f80_0000` means a non-finite
/// component. One max reduction vectorises well; the slow search runs only on failure.
fn max_float_bits(vertices: &[Vertex]) -> u32 {
    let bits: &[u32] = bytemuck::cast_slice(vertices);
    bits.iter().fold(0u32, |m, &b| m.max(b & 0x7fff_ffff))
}

fn max_index(indices: &[u32]) -> u32 {
    indices.iter().copied().fold(0u32, u32::max)
}

fn finish(
    path: &Path,
    h: Header,
    t: Tables,
    (vertices, max_bits): (Vec<Vertex>, u32),
    (indices, max): (Vec<u32>, u32),
) -> Result<T3dFile, T3dError> {
    if max_bits >= 0x7f80_0000 {
        let i = vertices.iter().position(|v| !v.is_finite()).unwrap_or(0);
        return Err(invalid(
            path,
            format!("vertex {i} has a non-finite component"),
        ));
    }
    if max >= h.vertex_count {
        return Err(invalid(
            path,
            format!("index {max} out of range for {} vertices", h.vertex_count),
        ));
    }
    let b = h.bounds;
    if !b.min.iter().chain(&b.max).all(|c| c.is_finite()) {
        return Err(invalid(path, "non-finite bounds"));
    }
    Ok(T3dFile {
        mesh: MeshData {
            vertices,
            indices,
            bounds: h.bounds,
            submeshes: t.submeshes,
            material_names: t.material_names,
        },
        source_hash: h.source_hash,
        importer_version: h.importer_version,
        source_stamp: h.source_stamp,
        material_libraries: t.libraries,
        warnings: t.warnings,
    })
}

/// Reads `n` values of `T` through a small, cache-resident buffer, folding `check` over each
/// chunk while it is hot. The result is allocated once with its final (already checked) size
/// and written once; nothing is zeroed first.
fn read_pod_chunked<T: bytemuck::Pod>(
    file: &mut File,
    n: usize,
    mut check: impl FnMut(&[T]),
) -> std::io::Result<Vec<T>> {
    const CHUNK_BYTES: usize = 128 * 1024;
    let chunk_len = (CHUNK_BYTES / size_of::<T>()).max(1);
    let mut chunk: Vec<T> = bytemuck::zeroed_vec(chunk_len.min(n));
    let mut out: Vec<T> = Vec::with_capacity(n);
    while out.len() < n {
        let k = (n - out.len()).min(chunk_len);
        let part = chunk.get_mut(..k).unwrap_or_default();
        file.read_exact(bytemuck::cast_slice_mut(part))?;
        check(part);
        out.extend_from_slice(part);
    }
    Ok(out)
}

/// Reads a `.t3d` from memory; `path` names it in errors.
pub fn read_t3d_bytes(path: &Path, bytes: &[u8]) -> Result<T3dFile, T3dError> {
    let (h, l) = parse_header(path, bytes, bytes.len() as u64)?;
    let t = parse_tables(
        path,
        &h,
        bytes.get(..l.tables_end as usize).unwrap_or_default(),
    )?;
    let vbytes = bytes
        .get(l.vertices_at as usize..l.indices_at as usize)
        .ok_or_else(|| invalid(path, "vertex data out of range"))?;
    let ibytes = bytes
        .get(l.indices_at as usize..l.total as usize)
        .ok_or_else(|| invalid(path, "index data out of range"))?;
    let vertices: Vec<Vertex> = bytemuck::pod_collect_to_vec(vbytes);
    let indices: Vec<u32> = bytemuck::pod_collect_to_vec(ibytes);
    let (vmax, imax) = (max_float_bits(&vertices), max_index(&indices));
    finish(path, h, t, (vertices, vmax), (indices, imax))
}

/// Reads a `.t3d` file. Only a regular file of at most [`MAX_MESH_FILE_BYTES`] is opened (see
/// [`open_regular_file`]). The vertex and index data are read straight into their final
/// buffers, which are allocated only after the header's counts have been checked against the
/// file size.
pub fn read_t3d(path: &Path) -> Result<T3dFile, T3dError> {
    let io = |source| T3dError::Io {
        path: path.to_path_buf(),
        source,
    };
    let (mut file, len) = open_regular_file(path, MAX_MESH_FILE_BYTES)?;
    let mut head = vec![0u8; HEADER_SIZE.min(len as usize)];
    file.read_exact(&mut head).map_err(io)?;
    let (h, l) = parse_header(path, &head, len)?;
    // Tables and strings are bounded by the (checked) file size.
    let mut prefix = head;
    prefix.resize(l.tables_end as usize, 0);
    file.read_exact(&mut prefix[HEADER_SIZE..]).map_err(io)?;
    let t = parse_tables(path, &h, &prefix)?;
    let mut vmax = 0u32;
    let vertices = read_pod_chunked(&mut file, h.vertex_count as usize, |c: &[Vertex]| {
        vmax = vmax.max(max_float_bits(c));
    })
    .map_err(io)?;
    let mut imax = 0u32;
    let indices = read_pod_chunked(&mut file, h.index_count as usize, |c: &[u32]| {
        imax = imax.max(max_index(c));
    })
    .map_err(io)?;
    finish(path, h, t, (vertices, vmax), (indices, imax))
}

fn push_u32(out: &mut Vec<u8>, v: u32) {
    out.extend_from_slice(&v.to_le_bytes());
}

fn count(n: usize, what: &str) -> std::io::Result<u32> {
    u32::try_from(n).map_err(|_| std::io::Error::other(format!("too many {what} for t3d")))
}

/// Serialises a `.t3d` file.
pub fn write_t3d_bytes(file: &T3dFile) -> std::io::Result<Vec<u8>> {
    let m = &file.mesh;
    m.validate().map_err(std::io::Error::other)?;
    let mut strings: Vec<u8> = Vec::new();
    let mut add = |s: &str| -> std::io::Result<(u32, u32)> {
        let off = count(strings.len(), "string bytes")?;
        strings.extend_from_slice(s.as_bytes());
        Ok((off, count(s.len(), "string bytes")?))
    };
    let mats = m
        .material_names
        .iter()
        .map(|s| add(s))
        .collect::<std::io::Result<Vec<_>>>()?;
    let libs = file
        .material_libraries
        .iter()
        .map(|s| add(s))
        .collect::<std::io::Result<Vec<_>>>()?;
    let warns = file
        .warnings
        .iter()
        .map(|w| Ok((w.kind.code(), add(&w.message)?)))
        .collect::<std::io::Result<Vec<_>>>()?;
    let string_bytes = count(strings.len(), "string bytes")?;
    strings.resize(strings.len().next_multiple_of(4), 0);

    let mut out = Vec::with_capacity(
        HEADER_SIZE
            + strings.len()
            + 64 * m.submeshes.len()
            + m.vertex_bytes().len()
            + m.index_bytes().len(),
    );
    out.extend_from_slice(&T3D_MAGIC);
    for v in [
        T3D_FORMAT_VERSION,
        BYTE_ORDER_MARK,
        HEADER_SIZE as u32,
        Vertex::STRIDE as u32,
        VERTEX_LAYOUT,
        count(m.vertices.len(), "vertices")?,
        count(m.indices.len(), "indices")?,
        count(m.submeshes.len(), "submeshes")?,
        count(mats.len(), "materials")?,
        count(libs.len(), "libraries")?,
        count(warns.len(), "warnings")?,
        string_bytes,
    ] {
        push_u32(&mut out, v);
    }
    for c in m.bounds.min.iter().chain(&m.bounds.max) {
        out.extend_from_slice(&c.to_le_bytes());
    }
    out.extend_from_slice(&file.source_hash.to_le_bytes());
    push_u32(&mut out, file.importer_version);
    push_u32(&mut out, 0);
    out.extend_from_slice(&file.source_stamp.size.to_le_bytes());
    out.extend_from_slice(&file.source_stamp.modified_ns.to_le_bytes());
    debug_assert_eq!(out.len(), HEADER_SIZE);
    for s in &m.submeshes {
        push_u32(&mut out, s.index_range.start);
        push_u32(&mut out, s.index_range.end - s.index_range.start);
        push_u32(&mut out, count(s.material, "materials")?);
    }
    for (off, len) in mats.iter().chain(&libs) {
        push_u32(&mut out, *off);
        push_u32(&mut out, *len);
    }
    for (kind, (off, len)) in &warns {
        push_u32(&mut out, *kind);
        push_u32(&mut out, *off);
        push_u32(&mut out, *len);
    }
    out.extend_from_slice(&strings);
    // The format is little-endian; so is every platform the engine targets.
    #[cfg(target_endian = "big")]
    compile_error!("the t3d writer assumes a little-endian target");
    out.extend_from_slice(m.vertex_bytes());
    out.extend_from_slice(m.index_bytes());
    Ok(out)
}

/// A temporary path beside `path`, unique within this process.
fn temp_path_for(path: &Path) -> PathBuf {
    use std::sync::atomic::{AtomicU64, Ordering};
    static COUNTER: AtomicU64 = AtomicU64::new(0);
    let n = COUNTER.fetch_add(1, Ordering::Relaxed);
    let name = path
        .file_name()
        .map_or_else(|| "out".into(), |n| n.to_string_lossy().into_owned());
    path.with_file_name(format!(".{name}.{}.{n}.tmp", std::process::id()))
}

/// Writes `bytes` to `path` atomically: a temporary file in the same folder, flushed, then
/// renamed over `path`. On failure the temporary file is removed and `path` is untouched.
pub(crate) fn write_atomically(path: &Path, bytes: &[u8]) -> Result<(), T3dError> {
    let tmp = temp_path_for(path);
    let result = (|| {
        let mut f = File::create(&tmp)?;
        f.write_all(bytes)?;
        f.sync_all()?;
        drop(f);
        std::fs::rename(&tmp, path)
    })();
    result.map_err(|source| {
        let _ = std::fs::remove_file(&tmp);
        T3dError::Io {
            path: path.to_path_buf(),
            source,
        }
    })
}

/// Writes a `.t3d` file atomically (see [`write_atomically`]).
pub fn write_t3d(path: &Path, file: &T3dFile) -> Result<(), T3dError> {
    let bytes = write_t3d_bytes(file).map_err(|e| invalid(path, e.to_string()))?;
    write_atomically(path, &bytes)
}

#[cfg(test)]
mod tests {
    #![allow(clippy::unwrap_used)]
    use super::*;
    use proptest::prelude::*;

    fn sample() -> T3dFile {
        let v = |p: [f32; 3]| Vertex {
            position: p,
            texcoord: [p[0], p[1]],
            normal: [0.0, 0.0, -1.0],
            tangent: [1.0, 0.0, 0.0],
        };
        T3dFile {
            mesh: MeshData {
                vertices: vec![
                    v([0.0, 0.0, 0.0]),
                    v([0.0, 1.0, 0.0]),
                    v([1.0, 0.0, 0.0]),
                    v([1.0, 1.0, 0.0]),
                ],
                indices: vec![0, 1, 2, 2, 1, 3],
                bounds: Aabb {
                    min: [0.0; 3],
                    max: [1.0, 1.0, 0.0],
                },
                submeshes: vec![
                    Submesh {
                        material: 1,
                        index_range: 0..3,
                    },
                    Submesh {
                        material: 0,
                        index_range: 3..6,
                    },
                ],
                material_names: vec!["".into(), "métal".into()],
            },
            source_hash: 0xdead_beef_0123_4567,
            importer_version: 7,
            source_stamp: SourceStamp {
                size: 1234,
                modified_ns: 1_700_000_000_123_456_789,
            },
            material_libraries: vec!["a b.mtl".into()],
            warnings: vec![ImportWarning {
                kind: WarningKind::UvsMissing,
                message: "x.obj: no uvs".into(),
            }],
        }
    }

    fn p() -> &'static Path {
        Path::new("mem.t3d")
    }

    #[test]
    fn round_trip_preserves_everything() {
        let f = sample();
        let bytes = write_t3d_bytes(&f).unwrap();
        assert_eq!(read_t3d_bytes(p(), &bytes).unwrap(), f, "bytes round trip");
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("m.t3d");
        write_t3d(&path, &f).unwrap();
        assert_eq!(read_t3d(&path).unwrap(), f, "file round trip");
        assert_eq!(
            std::fs::read_dir(dir.path()).unwrap().count(),
            1,
            "no temporary file left"
        );
    }

    #[test]
    fn every_truncation_is_an_error_not_a_panic() {
        let bytes = write_t3d_bytes(&sample()).unwrap();
        for n in 0..bytes.len() {
            let e = read_t3d_bytes(p(), &bytes[..n]).unwrap_err();
            assert!(
                matches!(e, T3dError::Truncated { .. } | T3dError::BadMagic { .. }),
                "cut at {n}: {e}"
            );
        }
    }

    #[test]
    fn truncated_error_names_expected_and_actual_size() {
        let bytes = write_t3d_bytes(&sample()).unwrap();
        let e = read_t3d_bytes(p(), &bytes[..bytes.len() - 1]).unwrap_err();
        match e {
            T3dError::Truncated {
                expected, actual, ..
            } => {
                assert_eq!(
                    (expected, actual),
                    (bytes.len() as u64, bytes.len() as u64 - 1)
                );
            }
            other => panic!("expected Truncated, got {other}"),
        }
    }

    #[test]
    fn huge_counts_are_rejected_before_allocating() {
        let mut bytes = write_t3d_bytes(&sample()).unwrap();
        bytes[28..32].copy_from_slice(&u32::MAX.to_le_bytes());
        let e = read_t3d_bytes(p(), &bytes).unwrap_err();
        assert!(matches!(e, T3dError::Truncated { .. }), "{e}");
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("huge.t3d");
        std::fs::write(&path, &bytes).unwrap();
        assert!(matches!(
            read_t3d(&path).unwrap_err(),
            T3dError::Truncated { .. }
        ));
    }

    #[test]
    fn bad_magic_version_and_byte_order_are_named() {
        let good = write_t3d_bytes(&sample()).unwrap();
        let mut b = good.clone();
        b[0] = b'X';
        assert!(matches!(
            read_t3d_bytes(p(), &b).unwrap_err(),
            T3dError::BadMagic { .. }
        ));
        let mut b = good.clone();
        b[8..12].copy_from_slice(&0u32.to_le_bytes());
        assert!(matches!(
            read_t3d_bytes(p(), &b).unwrap_err(),
            T3dError::UnsupportedVersion {
                found: 0,
                expected: T3D_FORMAT_VERSION,
                ..
            }
        ));
        let mut b = good.clone();
        b[12..16].copy_from_slice(&BYTE_ORDER_MARK.to_be_bytes());
        assert!(matches!(
            read_t3d_bytes(p(), &b).unwrap_err(),
            T3dError::WrongEndianness { .. }
        ));
    }

    /// The same file as format version 1 wrote it: a 96-byte header without the source stamp.
    fn as_version_1(v2: &[u8]) -> Vec<u8> {
        let mut b = v2[..96].to_vec();
        b[8..12].copy_from_slice(&1u32.to_le_bytes());
        b[16..20].copy_from_slice(&96u32.to_le_bytes());
        b.extend_from_slice(&v2[HEADER_SIZE..]);
        b
    }

    #[test]
    fn version_1_files_are_refused_not_misread() {
        let v1 = as_version_1(&write_t3d_bytes(&sample()).unwrap());
        let e = read_t3d_bytes(p(), &v1).unwrap_err();
        assert!(
            matches!(
                e,
                T3dError::UnsupportedVersion {
                    found: 1,
                    expected: 2,
                    ..
                }
            ),
            "{e}"
        );
        assert!(e.to_string().contains("mem.t3d"), "names the file: {e}");
    }

    #[test]
    fn stamp_round_trips_at_its_documented_offsets() {
        let bytes = write_t3d_bytes(&sample()).unwrap();
        assert_eq!(bytes[96..104], 1234u64.to_le_bytes());
        assert_eq!(bytes[104..112], 1_700_000_000_123_456_789u64.to_le_bytes());
        let f = read_t3d_bytes(p(), &bytes).unwrap();
        assert_eq!(f.source_stamp, sample().source_stamp);
    }

    #[test]
    fn out_of_range_index_and_nan_are_rejected() {
        let mut f = sample();
        f.mesh.indices[5] = 4;
        // Bypass the writer's own validation by patching bytes.
        let mut bytes = write_t3d_bytes(&sample()).unwrap();
        let at = bytes.len() - 4;
        bytes[at..].copy_from_slice(&4u32.to_le_bytes());
        let e = read_t3d_bytes(p(), &bytes).unwrap_err();
        assert!(e.to_string().contains("index 4 out of range"), "{e}");
        let mut bytes = write_t3d_bytes(&sample()).unwrap();
        let vat = bytes.len() - 24 - 4 * 44;
        bytes[vat..vat + 4].copy_from_slice(&f32::NAN.to_le_bytes());
        let e = read_t3d_bytes(p(), &bytes).unwrap_err();
        assert!(e.to_string().contains("non-finite"), "{e}");
        assert!(
            write_t3d_bytes(&f).is_err(),
            "the writer refuses invalid meshes too"
        );
    }

    #[test]
    fn unaligned_buffer_reads_fine() {
        let bytes = write_t3d_bytes(&sample()).unwrap();
        let mut shifted = vec![0u8; bytes.len() + 1];
        shifted[1..].copy_from_slice(&bytes);
        assert_eq!(read_t3d_bytes(p(), &shifted[1..]).unwrap(), sample());
    }

    proptest! {
        #[test]
        fn corrupted_bytes_never_panic(pos in 0usize..400, byte in any::<u8>()) {
            let mut bytes = write_t3d_bytes(&sample()).unwrap();
            let n = bytes.len();
            bytes[pos % n] = byte;
            let _ = read_t3d_bytes(p(), &bytes);
        }

        #[test]
        fn random_bytes_never_panic(bytes in proptest::collection::vec(any::<u8>(), 0..300)) {
            let mut b = T3D_MAGIC.to_vec();
            b.extend_from_slice(&bytes);
            let _ = read_t3d_bytes(p(), &b);
        }
    }
}
