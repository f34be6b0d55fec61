//! Files that are not files: a FIFO or a symlink to an endless device named like an asset, and
//! files over the documented size limits. Every asset reader (OBJ, cached OBJ, MTL, texture,
//! `.t3d`) and `obj2t3d --info` answers at once with an error naming the file, never a hang or an
//! out-of-memory abort. Each call runs on a watchdog thread, so a regression fails instead of
//! hanging the test run.
#![cfg(unix)]
#![allow(clippy::unwrap_used)]

use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};
use std::sync::mpsc;
use std::time::{Duration, Instant};

use engine::assets::io::{MAX_MESH_FILE_BYTES, MAX_TEXT_FILE_BYTES, MAX_TEXTURE_FILE_BYTES};
use engine::assets::{
    Assets, ColorSpace, ImportOptions, TextureData, TextureRole, WarningKind, cache_path_for,
    import_obj, load_obj_cached, load_texture, read_t3d,
};

/// Long enough for a slow debug build, far shorter than "never".
const PROMPTLY: Duration = Duration::from_secs(20);

/// Runs `f` on its own thread and returns its result, or fails the test if it takes longer
/// than [`PROMPTLY`] (the thread is left blocked; the test process ends anyway).
fn promptly<T: Send + 'static>(what: &str, f: impl FnOnce() -> T + Send + 'static) -> T {
    let (tx, rx) = mpsc::channel();
    std::thread::spawn(move || {
        let _ = tx.send(f());
    });
    match rx.recv_timeout(PROMPTLY) {
        Ok(v) => v,
        Err(_) => panic!("{what} did not return within {PROMPTLY:?}: it blocks on the file"),
    }
}

#[derive(Debug, Clone, Copy)]
enum Special {
    Fifo,
    ZeroDevice,
}

const SPECIALS: [Special; 2] = [Special::Fifo, Special::ZeroDevice];

/// Creates `dir/name` as a FIFO or a symlink to `/dev/zero`; `None` (with a printed skip line)
/// where this system cannot make one.
fn make_special(dir: &Path, name: &str, kind: Special) -> Option<PathBuf> {
    let path = dir.join(name);
    match kind {
        Special::Fifo => {
            let made = Command::new("mkfifo")
                .arg(&path)
                .status()
                .is_ok_and(|s| s.success());
            if !made {
                println!("SKIP FIFO case for {name}: mkfifo is not available");
                return None;
            }
        }
        Special::ZeroDevice => {
            if !Path::new("/dev/zero").exists() {
                println!("SKIP /dev/zero case for {name}: no /dev/zero");
                return None;
            }
            std::os::unix::fs::symlink("/dev/zero", &path).unwrap();
        }
    }
    Some(path)
}

fn assert_names(err: &str, name: &str, what: &str) {
    assert!(
        err.contains(name),
        "{what}: the error must name {name}: {err}"
    );
    assert!(
        err.contains("not a regular file"),
        "{what}: the error must say why: {err}"
    );
}

#[test]
fn obj_readers_refuse_fifos_and_devices_at_once() {
    for kind in SPECIALS {
        let dir = tempfile::tempdir().unwrap();
        let Some(obj) = make_special(dir.path(), "x.obj", kind) else {
            continue;
        };
        let p = obj.clone();
        let e = promptly("import_obj", move || {
            import_obj(&p, &ImportOptions::default()).unwrap_err()
        });
        assert_names(&e.to_string(), "x.obj", &format!("import_obj {kind:?}"));
        let p = obj.clone();
        let e = promptly("load_obj_cached", move || {
            load_obj_cached(&p, &ImportOptions::default()).unwrap_err()
        });
        assert_names(
            &e.to_string(),
            "x.obj",
            &format!("load_obj_cached {kind:?}"),
        );
        assert!(
            !cache_path_for(&obj).exists(),
            "{kind:?}: no cache is written for a refused OBJ"
        );
    }
}

#[test]
fn t3d_reader_refuses_fifos_and_devices_at_once() {
    for kind in SPECIALS {
        let dir = tempfile::tempdir().unwrap();
        let Some(t3d) = make_special(dir.path(), "x.t3d", kind) else {
            continue;
        };
        let e = promptly("read_t3d", move || read_t3d(&t3d).unwrap_err());
        assert_names(&e.to_string(), "x.t3d", &format!("read_t3d {kind:?}"));
    }
}

const TRIANGLE: &str = "mtllib x.mtl\nv 0 0 0\nv 1 0 0\nv 0 1 0\nusemtl m\nf 1 2 3\n";

#[test]
fn a_cache_that_is_a_fifo_or_device_is_replaced_by_a_real_one() {
    for kind in SPECIALS {
        let dir = tempfile::tempdir().unwrap();
        let obj = dir.path().join("x.obj");
        std::fs::write(&obj, TRIANGLE).unwrap();
        if make_special(dir.path(), "x.t3d", kind).is_none() {
            continue;
        }
        let p = obj.clone();
        let m = promptly("load_obj_cached", move || {
            load_obj_cached(&p, &ImportOptions::default()).unwrap()
        });
        assert!(!m.report.from_cache, "{kind:?}");
        assert_eq!(m.mesh.triangle_count(), 1);
        let meta = std::fs::symlink_metadata(cache_path_for(&obj)).unwrap();
        assert!(meta.is_file(), "{kind:?}: the cache is now a regular file");
        assert!(
            Path::new("/dev/zero").exists(),
            "the device behind the link is untouched"
        );
    }
}

#[test]
fn mtl_that_is_a_fifo_or_device_is_a_warning_naming_it_and_the_model_loads() {
    for kind in SPECIALS {
        let dir = tempfile::tempdir().unwrap();
        let obj = dir.path().join("x.obj");
        std::fs::write(&obj, TRIANGLE).unwrap();
        if make_special(dir.path(), "x.mtl", kind).is_none() {
            continue;
        }
        let m = promptly("import_obj with a special MTL", move || {
            import_obj(&obj, &ImportOptions::default()).unwrap()
        });
        let warning = m
            .report
            .warnings
            .iter()
            .find(|w| w.kind == WarningKind::MaterialMissing && w.message.contains("x.mtl"));
        assert!(
            warning.is_some(),
            "{kind:?}: expected a warning naming x.mtl, got {:?}",
            m.report.messages()
        );
        assert_eq!(m.materials.len(), 1, "{kind:?}: default material used");
    }
}

#[test]
fn texture_readers_refuse_fifos_and_devices_at_once() {
    for kind in SPECIALS {
        let dir = tempfile::tempdir().unwrap();
        let Some(png) = make_special(dir.path(), "x.png", kind) else {
            continue;
        };
        let p = png.clone();
        let e = promptly("load_texture", move || {
            load_texture(&p, ColorSpace::Srgb, 4096).unwrap_err()
        });
        assert_names(&e.to_string(), "x.png", &format!("load_texture {kind:?}"));
        let (tex, err) = promptly("Assets::load_texture", move || {
            let mut assets = Assets::<TextureData>::default();
            let (h, err) = assets.load_texture(&png, TextureRole::Diffuse, 4096);
            (assets.get(h).cloned(), err.map(|e| e.to_string()))
        });
        assert_names(
            &err.unwrap_or_default(),
            "x.png",
            &format!("Assets::load_texture {kind:?}"),
        );
        assert_eq!(
            tex.unwrap(),
            TextureData::fallback(TextureRole::Diffuse),
            "{kind:?}: the fallback texture stands in"
        );
    }
}

/// A sparse file of `len` bytes: costs no disk space and no time to make.
fn sparse(dir: &Path, name: &str, len: u64) -> PathBuf {
    let path = dir.join(name);
    std::fs::File::create(&path).unwrap().set_len(len).unwrap();
    path
}

#[test]
fn files_over_the_documented_limits_are_refused_before_reading() {
    let dir = tempfile::tempdir().unwrap();
    let limit_of = |e: &str, name: &str, limit: u64| {
        assert!(e.contains(name), "names the file: {e}");
        assert!(e.contains(&limit.to_string()), "states the limit: {e}");
    };
    let obj = sparse(dir.path(), "big.obj", MAX_MESH_FILE_BYTES + 1);
    let p = obj.clone();
    let e = promptly("import_obj", move || {
        import_obj(&p, &ImportOptions::default())
            .unwrap_err()
            .to_string()
    });
    limit_of(&e, "big.obj", MAX_MESH_FILE_BYTES);
    let e = promptly("load_obj_cached", move || {
        load_obj_cached(&obj, &ImportOptions::default())
            .unwrap_err()
            .to_string()
    });
    limit_of(&e, "big.obj", MAX_MESH_FILE_BYTES);
    let t3d = sparse(dir.path(), "big.t3d", MAX_MESH_FILE_BYTES + 1);
    let e = promptly("read_t3d", move || read_t3d(&t3d).unwrap_err().to_string());
    limit_of(&e, "big.t3d", MAX_MESH_FILE_BYTES);
    let png = sparse(dir.path(), "big.png", MAX_TEXTURE_FILE_BYTES + 1);
    let e = promptly("load_texture", move || {
        load_texture(&png, ColorSpace::Srgb, 4096)
            .unwrap_err()
            .to_string()
    });
    limit_of(&e, "big.png", MAX_TEXTURE_FILE_BYTES);
    // An MTL over its limit: the model still loads, with a warning naming it and the limit.
    let obj = dir.path().join("x.obj");
    std::fs::write(&obj, TRIANGLE).unwrap();
    sparse(dir.path(), "x.mtl", MAX_TEXT_FILE_BYTES + 1);
    let m = promptly("import_obj with a huge MTL", move || {
        import_obj(&obj, &ImportOptions::default()).unwrap()
    });
    let messages = m.report.messages().join("\n");
    limit_of(&messages, "x.mtl", MAX_TEXT_FILE_BYTES);
}

/// Runs `obj2t3d` with `args`; fails the test if it does not exit within [`PROMPTLY`].
fn obj2t3d_promptly(args: &[&Path]) -> (Option<i32>, String) {
    let mut child = Command::new(env!("CARGO_BIN_EXE_obj2t3d"))
        .args(args)
        .stdin(Stdio::null())
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    let start = Instant::now();
    loop {
        if let Some(status) = child.try_wait().unwrap() {
            let out = child.wait_with_output().unwrap();
            return (
                status.code(),
                String::from_utf8_lossy(&out.stderr).into_owned(),
            );
        }
        if start.elapsed() > PROMPTLY {
            let _ = child.kill();
            let _ = child.wait();
            panic!("obj2t3d {args:?} did not exit within {PROMPTLY:?}");
        }
        std::thread::sleep(Duration::from_millis(20));
    }
}

#[test]
fn obj2t3d_refuses_fifos_and_devices_at_once() {
    for kind in SPECIALS {
        for name in ["x.obj", "x.t3d"] {
            let dir = tempfile::tempdir().unwrap();
            let Some(input) = make_special(dir.path(), name, kind) else {
                continue;
            };
            let (code, err) = obj2t3d_promptly(&[Path::new("--info"), &input]);
            assert_eq!(code, Some(1), "--info {name} {kind:?}: {err}");
            assert!(err.starts_with("error: "), "{err}");
            assert_names(&err, name, &format!("obj2t3d --info {name} {kind:?}"));
        }
        let dir = tempfile::tempdir().unwrap();
        let Some(input) = make_special(dir.path(), "in.obj", kind) else {
            continue;
        };
        let out = dir.path().join("out.t3d");
        let (code, err) = obj2t3d_promptly(&[&input, &out]);
        assert_eq!(code, Some(1), "convert {kind:?}: {err}");
        assert_names(&err, "in.obj", &format!("obj2t3d convert {kind:?}"));
        assert!(!out.exists(), "no output for a refused input");
    }
}
