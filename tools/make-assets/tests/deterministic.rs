//! The generator's output (meshes, textures, skybox faces, sprites, terrain) is byte-for-byte deterministic: two runs into two empty folders write
//! the same files with the same bytes, and those are exactly the files committed under
//! `assets/` (so the committed assets are what the generator makes today).
#![allow(clippy::unwrap_used)]

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::process::Command;

/// Every file under `root`, by its path relative to `root`.
fn files_under(root: &Path) -> BTreeMap<PathBuf, Vec<u8>> {
    let mut out = BTreeMap::new();
    let mut stack = vec![root.to_path_buf()];
    while let Some(dir) = stack.pop() {
        for entry in std::fs::read_dir(&dir).unwrap() {
            let path = entry.unwrap().path();
            if path.is_dir() {
                stack.push(path);
            } else {
                let rel = path.strip_prefix(root).unwrap().to_path_buf();
                out.insert(rel, std::fs::read(&path).unwrap());
            }
        }
    }
    out
}

fn generate_into(dir: &Path) -> BTreeMap<PathBuf, Vec<u8>> {
    let out = Command::new(env!("CARGO_BIN_EXE_make-assets"))
        .arg("--assets")
        .arg(dir)
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "make-assets failed: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert_eq!(
        stdout.matches("checked with the engine's importer").count(),
        7,
        "every one of the seven sets is read back by the engine: {stdout}"
    );
    assert!(
        stdout.contains("checked with the engine's cubemap loader"),
        "the skybox is read back by the engine: {stdout}"
    );
    assert!(
        stdout.contains("terrain images read back and checked"),
        "the terrain's images are read back: {stdout}"
    );
    files_under(dir)
}

#[test]
fn two_runs_write_identical_bytes_and_reproduce_the_committed_assets() {
    let (a, b) = (tempfile::tempdir().unwrap(), tempfile::tempdir().unwrap());
    let first = generate_into(a.path());
    let second = generate_into(b.path());
    assert_eq!(
        first.keys().collect::<Vec<_>>(),
        second.keys().collect::<Vec<_>>(),
        "both runs write the same files"
    );
    assert_eq!(
        first.len(),
        57,
        "seven sets of five files, normal maps for the cockpit and the three asteroids, two \
         coarser OBJs for each asteroid, six skybox faces, two sprites and the terrain's \
         descriptor and three images: {:?}",
        first.keys()
    );
    for (path, bytes) in &first {
        assert!(
            second[path] == *bytes,
            "{}: the two runs wrote different bytes",
            path.display()
        );
    }
    let committed = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../assets");
    for (path, bytes) in &first {
        let theirs = std::fs::read(committed.join(path)).unwrap_or_default();
        assert!(
            theirs == *bytes,
            "assets/{} differs from what the generator writes; run \
             `cargo run --release -p make-assets` and commit the result",
            path.display()
        );
    }
}
