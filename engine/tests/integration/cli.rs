//! `obj2t3d`: exit codes, the `--info` JSON line, and untouched outputs on failure.
#![allow(clippy::unwrap_used)]

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

fn fixture(name: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("tests/fixtures")
        .join(name)
}

fn obj2t3d(args: &[&Path]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_obj2t3d"))
        .args(args)
        .output()
        .unwrap()
}

fn stderr(o: &Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}

#[test]
fn converts_and_info_reads_the_t3d() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("q.t3d");
    let o = obj2t3d(&[&fixture("bad/quad_and_ngon.obj"), &out]);
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    let info = obj2t3d(&[Path::new("--info"), &out]);
    assert_eq!(info.status.code(), Some(0), "{}", stderr(&info));
    let text = String::from_utf8(info.stdout).unwrap();
    assert_eq!(text.lines().count(), 1, "exactly one line: {text}");
    assert!(
        text.starts_with(r#"{"vertices":"#),
        "documented key order: {text}"
    );
    let v: serde_json::Value = serde_json::from_str(&text).unwrap();
    assert_eq!(v["triangles"], 5);
    assert_eq!(v["submeshes"], 1);
    assert_eq!(v["bounds"][0].as_array().unwrap().len(), 3);
    assert!(v["warnings"].is_array());
    assert!(v["vertices"].as_u64().unwrap() >= 5);
}

#[test]
fn info_on_an_obj_reports_warnings() {
    let o = obj2t3d(&[Path::new("--info"), &fixture("bad/zero_normals.obj")]);
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    let v: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    let w = v["warnings"].as_array().unwrap();
    assert!(
        w.iter()
            .any(|w| w.as_str().unwrap().contains("zero-length normal")),
        "{w:?}"
    );
}

#[test]
fn bad_input_exits_1_naming_the_file_and_creates_no_output() {
    let dir = tempfile::tempdir().unwrap();
    for name in [
        "bad/wrapping_normal_index.obj",
        "bad/utf16.obj",
        "bad/polyline.obj",
        "missing.obj",
    ] {
        let out = dir.path().join("out.t3d");
        let o = obj2t3d(&[&fixture(name), &out]);
        assert_eq!(o.status.code(), Some(1), "{name}: {}", stderr(&o));
        let file = Path::new(name)
            .file_name()
            .unwrap()
            .to_string_lossy()
            .into_owned();
        let err = stderr(&o);
        assert!(
            err.starts_with("error: ") && err.contains(&file),
            "{name}: {err}"
        );
        assert!(
            !out.exists(),
            "{name}: a failed conversion must create no output"
        );
    }
    assert_eq!(
        std::fs::read_dir(dir.path()).unwrap().count(),
        0,
        "no temporary files left"
    );
}

#[test]
fn failed_conversion_leaves_an_existing_output_untouched() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("keep.t3d");
    std::fs::write(&out, b"precious").unwrap();
    let o = obj2t3d(&[&fixture("bad/huge_normal_index.obj"), &out]);
    assert_eq!(o.status.code(), Some(1));
    assert_eq!(std::fs::read(&out).unwrap(), b"precious");
}

#[test]
fn info_on_a_corrupt_t3d_exits_1() {
    let dir = tempfile::tempdir().unwrap();
    let bad = dir.path().join("bad.t3d");
    std::fs::write(&bad, b"T3DMESH\0\x01\0\0\0").unwrap();
    let o = obj2t3d(&[Path::new("--info"), &bad]);
    assert_eq!(o.status.code(), Some(1));
    assert!(
        stderr(&o).contains("bad.t3d") && stderr(&o).contains("truncated"),
        "{}",
        stderr(&o)
    );
}

#[test]
fn usage_errors_exit_1() {
    let o = obj2t3d(&[]);
    assert_eq!(o.status.code(), Some(1));
    assert!(stderr(&o).contains("usage"));
}
