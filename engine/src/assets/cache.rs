//! The `.t3d` cache beside each OBJ: `x.obj` is loaded from `x.t3d` when the cache was made from
//! the same source bytes by the same importer version; otherwise the OBJ is imported and the cache
//! rewritten atomically. Materials are always read from the MTL files, so editing an MTL needs no
//! rebuild.

use std::path::{Path, PathBuf};

use super::error::ObjError;
use super::hash::source_hash;
use super::material::load_materials;
use super::obj::{Geometry, IMPORTER_VERSION, ImportOptions, Model, import_geometry};
use super::report::ImportReport;
use super::t3d::{T3dFile, read_t3d, write_t3d};

/// Where the cache of an OBJ lives: the same path with the extension `t3d`.
pub fn cache_path_for(obj_path: &Path) -> PathBuf {
    obj_path.with_extension("t3d")
}

/// Loads an OBJ through its `.t3d` cache (see the module docs). A cache that is missing, stale,
/// from another importer version or unreadable for any reason is rebuilt; failing to write the
/// cache is logged and does not fail the load. `report.from_cache` says which path was taken.
pub fn load_obj_cached(obj_path: &Path, options: &ImportOptions) -> Result<Model, ObjError> {
    let bytes = std::fs::read(obj_path).map_err(|source| ObjError::Io {
        path: obj_path.to_path_buf(),
        source,
    })?;
    let hash = source_hash(&bytes);
    let cache = cache_path_for(obj_path);
    let cached = match read_t3d(&cache) {
        Ok(f) if f.source_hash == hash && f.importer_version == IMPORTER_VERSION => Some(f),
        Ok(_) => {
            log::info!("{}: stale cache, rebuilding", cache.display());
            None
        }
        Err(e) => {
            if cache.exists() {
                log::warn!("{e}; rebuilding the cache");
            }
            None
        }
    };
    let geometry = match cached {
        Some(f) => Geometry {
            mesh: f.mesh,
            material_libraries: f.material_libraries,
            report: ImportReport {
                warnings: f.warnings,
                from_cache: true,
            },
        },
        None => {
            let g = import_geometry(obj_path, &bytes, options)?;
            let file = T3dFile {
                mesh: g.mesh.clone(),
                source_hash: hash,
                importer_version: IMPORTER_VERSION,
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
    let Geometry {
        mesh,
        material_libraries,
        mut report,
    } = geometry;
    let materials = load_materials(
        obj_path,
        &material_libraries,
        &mesh.material_names,
        &options.root_for(obj_path),
        &mut report,
    );
    Ok(Model {
        mesh,
        materials,
        material_libraries,
        report,
    })
}
