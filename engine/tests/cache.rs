//! The `.t3d` cache beside an OBJ: used when up to date, rebuilt when stale or broken, and never
//! replaced by a half-written file.
#![allow(clippy::unwrap_used)]

use std::path::Path;

use engine::assets::{
    IMPORTER_VERSION, ImportOptions, cache_path_for, load_obj_cached, read_t3d, source_hash,
};

const QUAD: &str = "v 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\nf 1 2 3 4\n";

fn setup(text: &str) -> (tempfile::TempDir, std::path::PathBuf) {
    let dir = tempfile::tempdir().unwrap();
    let obj = dir.path().join("m.obj");
    std::fs::write(&obj, text).unwrap();
    (dir, obj)
}

#[test]
fn first_load_imports_and_writes_cache_second_uses_it() {
    let (_dir, obj) = setup(QUAD);
    let a = load_obj_cached(&obj, &ImportOptions::default()).unwrap();
    assert!(!a.report.from_cache, "no cache yet");
    let t3d = read_t3d(&cache_path_for(&obj)).unwrap();
    assert_eq!(t3d.source_hash, source_hash(QUAD.as_bytes()));
    assert_eq!(t3d.importer_version, IMPORTER_VERSION);
    let b = load_obj_cached(&obj, &ImportOptions::default()).unwrap();
    assert!(b.report.from_cache, "up-to-date cache must be used");
    assert_eq!(a.mesh, b.mesh, "cache gives the same mesh as the import");
    assert_eq!(
        a.report.warnings, b.report.warnings,
        "geometry warnings survive the cache"
    );
}

#[test]
fn stale_cache_is_rebuilt_when_the_obj_changes() {
    let (_dir, obj) = setup(QUAD);
    load_obj_cached(&obj, &ImportOptions::default()).unwrap();
    std::fs::write(&obj, "v 0 0 0\nv 2 0 0\nv 0 2 0\nf 1 2 3\n").unwrap();
    let m = load_obj_cached(&obj, &ImportOptions::default()).unwrap();
    assert!(
        !m.report.from_cache,
        "a changed OBJ must not use the old cache"
    );
    assert_eq!(m.mesh.triangle_count(), 1);
    assert_eq!(
        read_t3d(&cache_path_for(&obj))
            .unwrap()
            .mesh
            .triangle_count(),
        1,
        "cache rewritten"
    );
}

#[test]
fn corrupt_or_truncated_cache_is_rebuilt() {
    let (_dir, obj) = setup(QUAD);
    load_obj_cached(&obj, &ImportOptions::default()).unwrap();
    let cache = cache_path_for(&obj);
    let bytes = std::fs::read(&cache).unwrap();
    // An interrupted write of the old kind: half a file under the cache's name.
    std::fs::write(&cache, &bytes[..bytes.len() / 2]).unwrap();
    let m = load_obj_cached(&obj, &ImportOptions::default()).unwrap();
    assert!(
        !m.report.from_cache,
        "a truncated cache must not be trusted"
    );
    assert_eq!(
        std::fs::read(&cache).unwrap(),
        bytes,
        "the cache is rebuilt in full"
    );
}

#[test]
fn interrupted_write_never_becomes_the_cache() {
    let (dir, obj) = setup(QUAD);
    load_obj_cached(&obj, &ImportOptions::default()).unwrap();
    let good = std::fs::read(cache_path_for(&obj)).unwrap();
    // A writer killed mid-way leaves only its temporary file behind.
    std::fs::write(dir.path().join(".m.t3d.999.0.tmp"), &good[..10]).unwrap();
    let m = load_obj_cached(&obj, &ImportOptions::default()).unwrap();
    assert!(m.report.from_cache);
    assert_eq!(std::fs::read(cache_path_for(&obj)).unwrap(), good);
}

#[test]
fn failing_import_leaves_the_old_cache_alone() {
    let (_dir, obj) = setup(QUAD);
    load_obj_cached(&obj, &ImportOptions::default()).unwrap();
    let good = std::fs::read(cache_path_for(&obj)).unwrap();
    std::fs::write(&obj, "v 0 0 0\nf 1 2 3\n").unwrap();
    let e = load_obj_cached(&obj, &ImportOptions::default()).unwrap_err();
    assert!(e.to_string().contains("m.obj"), "{e}");
    assert_eq!(std::fs::read(cache_path_for(&obj)).unwrap(), good);
}

#[test]
fn cache_of_a_missing_obj_is_an_error_naming_it() {
    let e = load_obj_cached(
        Path::new("/nonexistent/ship.obj"),
        &ImportOptions::default(),
    )
    .unwrap_err();
    assert!(e.to_string().contains("ship.obj"), "{e}");
}
