//! The OBJ rows of `shared/BAD-INPUTS.md`, as tiny committed fixtures: each gives a typed error
//! naming the file (and line where it helps) or a documented recovery with a warning.
#![allow(clippy::unwrap_used)]

use std::path::{Path, PathBuf};

use engine::assets::{ImportOptions, Model, ObjError, WarningKind, import_obj};

fn fixture(name: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("tests/fixtures")
        .join(name)
}

fn import(name: &str) -> Result<Model, ObjError> {
    import_obj(&fixture(name), &ImportOptions::default())
}

fn ok(name: &str) -> Model {
    let m = import(name).unwrap_or_else(|e| panic!("{name} should import: {e}"));
    m.mesh
        .validate()
        .unwrap_or_else(|e| panic!("{name}: invalid mesh {e}"));
    m
}

fn err(name: &str) -> ObjError {
    let e = match import(name) {
        Ok(_) => panic!("{name} should be rejected"),
        Err(e) => e,
    };
    let file = Path::new(name)
        .file_name()
        .unwrap()
        .to_string_lossy()
        .into_owned();
    assert!(e.to_string().contains(&file), "error must name {file}: {e}");
    e
}

#[test]
fn wrapping_normal_index_is_an_error_not_a_tobj_panic() {
    let e = err("bad/wrapping_normal_index.obj");
    assert!(
        matches!(
            e,
            ObjError::IndexOutOfRange {
                line: 5,
                kind: "normal",
                ..
            }
        ),
        "{e}"
    );
}

#[test]
fn multiply_overflowing_normal_index_is_an_error() {
    let e = err("bad/huge_normal_index.obj");
    assert!(
        matches!(e, ObjError::IndexOutOfRange { line: 5, .. }),
        "{e}"
    );
}

#[test]
fn out_of_range_indices_are_errors_with_line() {
    for name in [
        "bad/index_past_end.obj",
        "bad/index_zero.obj",
        "bad/index_very_negative.obj",
        "bad/index_beyond_i64.obj",
    ] {
        let e = err(name);
        assert!(
            matches!(e, ObjError::IndexOutOfRange { line: 4, .. }),
            "{name}: {e}"
        );
        assert!(
            e.to_string().contains(":4:"),
            "{name}: message must carry the line: {e}"
        );
    }
}

#[test]
fn non_finite_positions_drop_their_faces_with_a_warning() {
    for name in [
        "bad/nan_position.obj",
        "bad/inf_position.obj",
        "bad/overflow_position.obj",
    ] {
        let m = ok(name);
        assert_eq!(
            m.mesh.triangle_count(),
            1,
            "{name}: the face using the bad vertex is dropped"
        );
        assert!(
            m.report.has(WarningKind::NonFiniteDropped),
            "{name}: {:?}",
            m.report
        );
    }
    assert!(matches!(
        err("bad/all_nan.obj"),
        ObjError::NoTriangles { .. }
    ));
}

#[test]
fn non_finite_normals_and_uvs_are_repaired() {
    let m = ok("bad/nan_normal_and_uv.obj");
    assert!(m.mesh.vertices.iter().all(|v| v.is_finite()));
    assert!(m.report.has(WarningKind::NonFiniteDropped));
    assert!(m.report.has(WarningKind::ZeroNormalsReplaced));
}

#[test]
fn files_without_triangles_are_rejected() {
    for name in [
        "bad/empty.obj",
        "bad/comments_only.obj",
        "bad/polyline.obj",
        "bad/points_only.obj",
    ] {
        assert!(matches!(err(name), ObjError::NoTriangles { .. }), "{name}");
    }
}

#[test]
fn trailing_usemtl_adds_no_empty_submesh() {
    let m = ok("bad/trailing_usemtl.obj");
    assert_eq!(m.mesh.submeshes.len(), 1);
    assert!(m.mesh.submeshes.iter().all(|s| !s.index_range.is_empty()));
}

#[test]
fn degenerate_triangles_are_kept_without_nan() {
    let m = ok("bad/degenerate.obj");
    assert_eq!(m.mesh.triangle_count(), 2);
    assert!(m.report.has(WarningKind::DegenerateTriangles));
    assert!(m.mesh.vertices.iter().all(|v| v.is_finite()));
}

#[test]
fn zero_normals_are_replaced_by_geometric_ones() {
    let m = ok("bad/zero_normals.obj");
    assert!(m.report.has(WarningKind::ZeroNormalsReplaced));
    for v in &m.mesh.vertices {
        assert_eq!(
            v.normal,
            [0.0, 0.0, -1.0],
            "the triangle faces -Z in engine space"
        );
    }
}

#[test]
fn empty_or_tab_usemtl_uses_the_default_material() {
    for name in ["bad/empty_usemtl.obj", "bad/tab_usemtl.obj"] {
        let m = ok(name);
        assert!(
            m.report.has(WarningKind::DefaultMaterial),
            "{name}: {:?}",
            m.report
        );
        assert_eq!(
            m.materials[m.mesh.submeshes[0].material],
            engine::assets::Material::default()
        );
    }
}

#[test]
fn missing_mtl_keeps_geometry_and_warns_once_naming_it() {
    let m = ok("bad/missing_mtl.obj");
    let w: Vec<_> = m
        .report
        .warnings
        .iter()
        .filter(|w| w.kind == WarningKind::MaterialMissing)
        .collect();
    assert!(
        w.iter().any(|w| w.message.contains("does_not_exist.mtl")),
        "{w:?}"
    );
    assert_eq!(
        m.materials[0].name, "stone",
        "the material slot keeps its name"
    );
}

#[test]
fn mixed_face_formats_never_give_arrays_of_different_lengths() {
    let m = ok("bad/mixed_faces.obj");
    assert!(m.report.has(WarningKind::MixedFaceFormats));
    assert_eq!(m.mesh.triangle_count(), 2);
}

#[test]
fn encodings_are_repaired_or_rejected_clearly() {
    let bom = ok("bad/bom.obj");
    assert_eq!(
        bom.mesh.vertices.len(),
        3,
        "the BOM must not eat the first vertex"
    );
    let latin1 = ok("bad/latin1.obj");
    assert!(latin1.report.has(WarningKind::EncodingRepaired));
    let cr = ok("bad/cr_only.obj");
    assert_eq!(cr.mesh.triangle_count(), 1);
    assert!(cr.report.has(WarningKind::EncodingRepaired));
    assert!(matches!(err("bad/utf16.obj"), ObjError::Utf16 { .. }));
    assert!(
        err("bad/utf16.obj")
            .to_string()
            .contains("UTF-16 is not supported")
    );
    ok("bad/no_final_newline_crlf.obj");
}

#[test]
fn quads_and_ngons_are_triangulated() {
    assert_eq!(ok("bad/quad_and_ngon.obj").mesh.triangle_count(), 5);
}

#[test]
fn zero_w_is_an_error_with_line() {
    assert!(matches!(
        err("bad/w_zero.obj"),
        ObjError::Parse { line: 1, .. }
    ));
}

#[test]
fn materials_resolve_textures_relative_to_the_mtl() {
    let root = fixture("textured");
    let options = ImportOptions {
        asset_root: Some(root.clone()),
        ..ImportOptions::default()
    };
    let m = import_obj(&root.join("models/box.obj"), &options).unwrap();
    let panel = m.materials.iter().find(|x| x.name == "panel").unwrap();
    let tex = root.canonicalize().unwrap().join("tex");
    let canon = |p: &Option<PathBuf>| p.as_ref().map(|p| p.canonicalize().unwrap());
    assert_eq!(
        canon(&panel.diffuse_texture),
        Some(tex.join("diffuse.png")),
        "..\\, options and wrong case"
    );
    assert_eq!(
        canon(&panel.specular_texture),
        Some(tex.join("spec.png")),
        "map_Ks is the specular map"
    );
    assert_eq!(
        canon(&panel.glow_texture),
        Some(tex.join("glow.png")),
        "map_Ke is the glow map"
    );
    assert_eq!(panel.glow_factor, [1.0, 0.5, 0.0], "Ke is the glow factor");
    assert_eq!(panel.diffuse_factor, [0.5; 3]);
    assert_eq!(panel.specular_factor, [0.25; 3]);
    assert_eq!(panel.shininess, 80.0);
    // "ghost" is used but not defined.
    assert!(
        m.report
            .warnings
            .iter()
            .any(|w| w.kind == WarningKind::MaterialMissing && w.message.contains("ghost"))
    );
    // The "escape" material points outside the root: not used by the OBJ, but warned about.
    assert!(
        m.report
            .warnings
            .iter()
            .any(|w| w.kind == WarningKind::TextureMissing && w.message.contains("outside")),
        "{:?}",
        m.report
    );
}
