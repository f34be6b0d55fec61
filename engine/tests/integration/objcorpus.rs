//! Every OBJ of the third-party corpus (`../shared/objcorpus/`) imports with its report or fails
//! with an error that names it; none panics. Skips with one line when the corpus is absent.
#![allow(clippy::unwrap_used)]

use std::path::{Path, PathBuf};

use engine::assets::{ImportOptions, import_obj};

fn objs(dir: &Path, out: &mut Vec<PathBuf>) {
    let Ok(entries) = std::fs::read_dir(dir) else {
        return;
    };
    for e in entries.flatten() {
        let p = e.path();
        if p.is_dir() {
            objs(&p, out);
        } else if p.extension().is_some_and(|x| x.eq_ignore_ascii_case("obj")) {
            out.push(p);
        }
    }
}

#[test]
fn every_corpus_obj_imports_or_fails_with_an_error_naming_it() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../shared/objcorpus");
    if !root.is_dir() {
        println!("SKIPPED: objcorpus not found at {}", root.display());
        return;
    }
    let mut files = Vec::new();
    objs(&root, &mut files);
    files.sort();
    assert!(
        files.len() > 50,
        "expected the corpus to hold 100-odd OBJ files, found {}",
        files.len()
    );
    let options = ImportOptions {
        asset_root: Some(root.clone()),
        ..ImportOptions::default()
    };
    let (mut ok, mut failed) = (0, 0);
    for f in &files {
        let result = std::panic::catch_unwind(|| import_obj(f, &options));
        match result {
            Err(_) => panic!("{} made the importer panic", f.display()),
            Ok(Ok(model)) => {
                ok += 1;
                model
                    .mesh
                    .validate()
                    .unwrap_or_else(|e| panic!("{}: invalid mesh: {e}", f.display()));
                assert_eq!(
                    model.materials.len(),
                    model.mesh.material_names.len(),
                    "{}",
                    f.display()
                );
                assert!(
                    model.mesh.vertices.iter().all(|v| {
                        let n = glam::Vec3::from(v.normal);
                        let t = glam::Vec3::from(v.tangent);
                        n.is_normalized() && t.is_normalized()
                    }),
                    "{}: every normal and tangent must be unit length",
                    f.display()
                );
            }
            Ok(Err(e)) => {
                failed += 1;
                let msg = e.to_string();
                let name = f.file_name().unwrap().to_string_lossy();
                assert!(
                    msg.contains(&*name),
                    "error for {} must name it: {msg}",
                    f.display()
                );
                println!("rejected (expected for hostile inputs): {msg}");
            }
        }
    }
    println!(
        "objcorpus: {ok} imported, {failed} rejected cleanly, of {}",
        files.len()
    );
    assert!(
        ok > failed,
        "most of the corpus must import ({ok} ok, {failed} rejected)"
    );
}
