//! The `.t3d` cache beside each OBJ: `x.obj` is loaded from `x.t3d` when the cache was made from
//! the same source by the same importer version; otherwise the OBJ is imported and the cache
//! rewritten atomically. Materials are always read from the MTL files, so editing an MTL needs no
//! rebuild.
//!
//! "The same source" is decided in two steps (see `docs/t3d.md`): when the OBJ's size and
//! modification time equal the [`SourceStamp`] in the cache, the OBJ is not read at all; otherwise
//! its bytes are read and their [`source_hash`] compared, and a cache whose hash still matches
//! (the file was only touched or copied) gets the new stamp.

use std::path::{Path, PathBuf};
use std::time::SystemTime;

use super::error::ObjError;
use super::hash::{SourceStamp, source_hash};
use super::io::{MAX_MESH_FILE_BYTES, read_regular_file, regular_file_metadata};
use super::obj::{Geometry, IMPORTER_VERSION, ImportOptions, Model, import_geometry};
use super::report::ImportReport;
use super::t3d::{T3dFile, read_t3d, write_t3d};

/// Where the cache of an OBJ lives: the same path with the extension `t3d`.
pub fn cache_path_for(obj_path: &Path) -> PathBuf {
    obj_path.with_extension("t3d")
}

/// The cache at `cache`, if it can be read and was made by this importer version.
fn read_usable_cache(cache: &Path) -> Option<T3dFile> {
    match read_t3d(cache) {
        Ok(f) if f.importer_version == IMPORTER_VERSION => Some(f),
        Ok(_) => {
            log::info!("{}: made by another importer, rebuilding", cache.display());
            None
        }
        Err(e) => {
            if cache.exists() {
                log::warn!("{e}; rebuilding the cache");
            }
            None
        }
    }
}

fn geometry_from_cache(f: T3dFile) -> Geometry {
    Geometry {
        mesh: f.mesh,
        material_libraries: f.material_libraries,
        report: ImportReport {
            warnings: f.warnings,
            from_cache: true,
        },
    }
}

/// Loads an OBJ through its `.t3d` cache (see the module docs). A cache that is missing, stale,
/// from another importer or format version, or unreadable for any reason is rebuilt; failing to
/// write the cache is logged and does not fail the load. `report.from_cache` says which path was
/// taken. The OBJ is only ever read through [`read_regular_file`]: a FIFO, a device or a file
/// over [`MAX_MESH_FILE_BYTES`] is an error naming it, whatever the cache holds.
pub fn load_obj_cached(obj_path: &Path, options: &ImportOptions) -> Result<Model, ObjError> {
    // The stamp is taken before the bytes are read: an edit made while they are read gets a
    // later modification time, so it can never be mistaken for what was read.
    let now = SystemTime::now();
    let meta = regular_file_metadata(obj_path, MAX_MESH_FILE_BYTES)?;
    let stamp = SourceStamp::from_metadata(&meta, now);
    let cache = cache_path_for(obj_path);
    let cached = match read_usable_cache(&cache) {
        Some(f) if f.source_stamp.matches(&stamp) => {
            return Ok(geometry_from_cache(f).with_materials(obj_path, options));
        }
        other => other,
    };

    let bytes = read_regular_file(obj_path, MAX_MESH_FILE_BYTES)?;
    // A file that changed size while it was read keeps no stamp: the next load hashes it.
    let stamp = if bytes.len() as u64 == stamp.size {
        stamp
    } else {
        SourceStamp::UNKNOWN
    };
    let hash = source_hash(&bytes);
    let geometry = match cached {
        Some(mut f) if f.source_hash == hash => {
            if stamp.is_known() && f.source_stamp != stamp {
                // Same bytes, new stamp (touched, copied, checked out): record it once so the
                // next load skips the hash.
                f.source_stamp = stamp;
                if let Err(e) = write_t3d(&cache, &f) {
                    log::warn!("{e}; the cache stays valid but is checked by hash");
                }
            }
            geometry_from_cache(f)
        }
        stale => {
            if stale.is_some() {
                log::info!("{}: stale cache, rebuilding", cache.display());
            }
            let g = import_geometry(obj_path, &bytes, options)?;
            let file = T3dFile {
                mesh: g.mesh.clone(),
                source_hash: hash,
                importer_version: IMPORTER_VERSION,
                source_stamp: stamp,
                material_libraries: g.material_libraries.clone(),
                warnings: g
                    .report
                    .warnings
                    .iter()
                    .filter(|w| w.kind.is_geometry())
                    .cloned()
                    .collect(),
            };
            if let Err(e) = write_t3d(&cache, &file) {
                log::warn!("{e}; continuing without a cache");
            }
            g
        }
    };
    Ok(geometry.with_materials(obj_path, options))
}
