//! The `.t3d` cache beside an OBJ: used when up to date, rebuilt when stale or broken, and never
//! replaced by a half-written file.
#![allow(clippy::unwrap_used)]

use std::path::Path;
use std::time::{Duration, SystemTime};

use engine::assets::{
    IMPORTER_VERSION, ImportOptions, SourceStamp, T3D_FORMAT_VERSION, cache_path_for,
    load_obj_cached, read_t3d, source_hash,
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

/// Sets the modification time of `path` to `ago` before now.
fn set_age(path: &Path, ago: Duration) -> SystemTime {
    let t = SystemTime::now() - ago;
    std::fs::File::options()
        .write(true)
        .open(path)
        .unwrap()
        .set_modified(t)
        .unwrap();
    t
}

const HOUR: Duration = Duration::from_secs(3600);

#[test]
fn settled_obj_is_stamped_and_a_matching_stamp_skips_reading_it() {
    let (_dir, obj) = setup(QUAD);
    let t = set_age(&obj, HOUR);
    let first = load_obj_cached(&obj, &ImportOptions::default()).unwrap();
    let stamp = read_t3d(&cache_path_for(&obj)).unwrap().source_stamp;
    assert_eq!(stamp.size, QUAD.len() as u64, "{stamp:?}");
    assert!(stamp.is_known(), "a settled OBJ is stamped: {stamp:?}");
    // Same size, same modification time, other bytes: only a read of the OBJ could tell. The
    // stamp is trusted, so the cached geometry comes back.
    let other = QUAD.replace("v 1 1 0", "v 9 9 0");
    assert_eq!(other.len(), QUAD.len());
    std::fs::write(&obj, &other).unwrap();
    std::fs::File::options()
        .write(true)
        .open(&obj)
        .unwrap()
        .set_modified(t)
        .unwrap();
    let second = load_obj_cached(&obj, &ImportOptions::default()).unwrap();
    assert!(second.report.from_cache);
    assert_eq!(second.mesh, first.mesh, "the OBJ was not read");
    // Any other modification time makes the load read and hash it, and see the change.
    set_age(&obj, HOUR / 2);
    let third = load_obj_cached(&obj, &ImportOptions::default()).unwrap();
    assert!(!third.report.from_cache, "new bytes, new geometry");
    assert_ne!(third.mesh, first.mesh);
}

#[test]
fn touched_obj_is_checked_by_hash_and_gets_the_new_stamp() {
    let (_dir, obj) = setup(QUAD);
    set_age(&obj, HOUR);
    load_obj_cached(&obj, &ImportOptions::default()).unwrap();
    let before = read_t3d(&cache_path_for(&obj)).unwrap();
    // `touch`, `git checkout` or a copy: same bytes, new modification time.
    set_age(&obj, HOUR / 2);
    let m = load_obj_cached(&obj, &ImportOptions::default()).unwrap();
    assert!(m.report.from_cache, "same bytes: the cache is still good");
    let after = read_t3d(&cache_path_for(&obj)).unwrap();
    assert_ne!(after.source_stamp, before.source_stamp, "stamp refreshed");
    assert!(after.source_stamp.is_known());
    assert_eq!(after.mesh, before.mesh);
    assert_eq!(after.source_hash, before.source_hash);
}

#[test]
fn just_written_obj_gets_no_stamp_so_a_same_size_edit_is_seen_at_once() {
    let (_dir, obj) = setup(QUAD);
    load_obj_cached(&obj, &ImportOptions::default()).unwrap();
    assert_eq!(
        read_t3d(&cache_path_for(&obj)).unwrap().source_stamp,
        SourceStamp::UNKNOWN,
        "a file modified within the settle time may change again within the same tick"
    );
    // Rewritten at once with the same size (within one file-system time tick).
    let other = QUAD.replace("v 1 1 0", "v 9 9 0");
    std::fs::write(&obj, &other).unwrap();
    let m = load_obj_cached(&obj, &ImportOptions::default()).unwrap();
    assert!(!m.report.from_cache, "the edit must be seen");
    assert!(
        m.mesh.vertices.iter().any(|v| v.position[0] == 9.0),
        "new geometry"
    );
}

/// The same file as format version 1 wrote it: a 96-byte header without the source stamp.
fn as_version_1(v2: &[u8]) -> Vec<u8> {
    let mut b = v2[..96].to_vec();
    b[8..12].copy_from_slice(&1u32.to_le_bytes());
    b[16..20].copy_from_slice(&96u32.to_le_bytes());
    b.extend_from_slice(&v2[112..]);
    b
}

#[test]
fn cache_of_format_version_1_is_rebuilt_not_misread() {
    let (_dir, obj) = setup(QUAD);
    set_age(&obj, HOUR);
    load_obj_cached(&obj, &ImportOptions::default()).unwrap();
    let cache = cache_path_for(&obj);
    let v2 = std::fs::read(&cache).unwrap();
    std::fs::write(&cache, as_version_1(&v2)).unwrap();
    let m = load_obj_cached(&obj, &ImportOptions::default()).unwrap();
    assert!(!m.report.from_cache, "a version 1 cache must not be used");
    assert_eq!(m.mesh.triangle_count(), 2);
    let rebuilt = std::fs::read(&cache).unwrap();
    assert_eq!(
        rebuilt[8..12],
        T3D_FORMAT_VERSION.to_le_bytes(),
        "rewritten in the current format"
    );
    assert_eq!(rebuilt.len(), v2.len());
}
