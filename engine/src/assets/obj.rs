//! OBJ import through tobj, guarded so that no file can make it panic.
//!
//! # Pipeline
//! 1. The bytes are decoded ([`super::encoding`]): BOM stripped, Latin-1 repaired, UTF-16
//!    rejected, CR-only line endings normalised.
//! 2. A pre-scan validates every line and rewrites the file into a form tobj handles safely:
//!    every number is checked (line numbers in errors), every face index is range-checked and made
//!    absolute (so tobj's index arithmetic can never overflow or wrap), `l`/`p` elements and one- or
//!    two-vertex faces are removed (tobj would turn `l 1 2 3` into a filled triangle), vertex colours
//!    are dropped, `usemtl` names (empty, TAB-separated) are mapped to numbered slots, `mtllib` lines
//!    are taken out (materials are read by [`super::material`]), and where some faces have texture
//!    coordinates or normals and others do not, the others point at a synthetic zero entry so the
//!    arrays tobj returns always have one entry per vertex.
//! 3. tobj (`GPU_LOAD_OPTIONS`: triangulated, single index) assembles the faces, inside
//!    `catch_unwind` as a last resort.
//! 4. The result is converted to engine space and completed (normals, tangents, bounds).
//!
//! # Handedness
//! OBJ is right-handed (+Y up, -Z forward by convention); the engine is left-handed (+Y up, +Z
//! forward). Import negates Z of every position and normal, which mirrors the mesh, and swaps the
//! second and third index of every triangle, so counter-clockwise front faces in the OBJ stay
//! front faces (clockwise, as D3D-style left-handed rasterisation expects) in the engine.
//! Texture coordinates are flipped vertically (`v' = 1 - v`): OBJ's origin is the bottom-left of
//! the image, the GPU's is the top-left.

use std::collections::HashMap;
use std::io::Cursor;
use std::panic::{AssertUnwindSafe, catch_unwind};
use std::path::{Path, PathBuf};

use super::encoding::{DecodeError, decode_text};
use super::error::ObjError;
use super::io::{MAX_MESH_FILE_BYTES, read_regular_file};
use super::material::{Material, load_materials};
use super::mesh::{Aabb, MeshData, Submesh, Vertex};
use super::normals::fill_normals;
use super::report::{ImportReport, WarningKind};
use super::tangents::compute_tangents;

/// Version of the importer's output. Bump it whenever the geometry produced for the same OBJ
/// changes: every `.t3d` cache written by an older importer is then rebuilt.
pub const IMPORTER_VERSION: u32 = 1;

/// How to import.
#[derive(Debug, Clone)]
pub struct ImportOptions {
    /// Textures and material libraries must resolve inside this folder. `None`: the OBJ's folder.
    pub asset_root: Option<PathBuf>,
    /// Generated normals are smoothed across edges whose faces differ by at most this angle.
    pub crease_angle_degrees: f32,
}

impl Default for ImportOptions {
    fn default() -> Self {
        ImportOptions {
            asset_root: None,
            crease_angle_degrees: 60.0,
        }
    }
}

impl ImportOptions {
    /// The asset root for an OBJ at `obj_path`.
    pub fn root_for(&self, obj_path: &Path) -> PathBuf {
        self.asset_root.clone().unwrap_or_else(|| {
            obj_path
                .parent()
                .map_or_else(|| PathBuf::from("."), Path::to_path_buf)
        })
    }
}

/// An imported OBJ: geometry, one material per material slot of the mesh, and the report.
#[derive(Debug, Clone)]
pub struct Model {
    pub mesh: MeshData,
    /// `materials[s.material]` is the material of submesh `s`.
    pub materials: Vec<Material>,
    /// The `mtllib` references as written in the OBJ.
    pub material_libraries: Vec<String>,
    pub report: ImportReport,
}

/// Geometry without materials: what the `.t3d` cache stores.
#[derive(Debug)]
pub(crate) struct Geometry {
    pub mesh: MeshData,
    pub material_libraries: Vec<String>,
    pub report: ImportReport,
}

/// Imports the OBJ at `path` with its materials. The file is read through
/// [`read_regular_file`]: a FIFO, a device or a file over [`MAX_MESH_FILE_BYTES`] is an error
/// naming it.
pub fn import_obj(path: &Path, options: &ImportOptions) -> Result<Model, ObjError> {
    let bytes = read_regular_file(path, MAX_MESH_FILE_BYTES)?;
    import_obj_bytes(path, &bytes, options)
}

/// Imports OBJ bytes; `path` names the file in errors and locates its MTL files and textures.
pub fn import_obj_bytes(
    path: &Path,
    bytes: &[u8],
    options: &ImportOptions,
) -> Result<Model, ObjError> {
    Ok(import_geometry(path, bytes, options)?.with_materials(path, options))
}

impl Geometry {
    /// Loads the MTL files this geometry names (relative to the OBJ at `obj_path`).
    pub(crate) fn with_materials(self, obj_path: &Path, options: &ImportOptions) -> Model {
        let Geometry {
            mesh,
            material_libraries,
            mut report,
        } = self;
        let materials = load_materials(
            obj_path,
            &material_libraries,
            &mesh.material_names,
            &options.root_for(obj_path),
            &mut report,
        );
        Model {
            mesh,
            materials,
            material_libraries,
            report,
        }
    }
}

/// The pre-scanned file, ready for tobj.
struct Prescan {
    text: String,
    libraries: Vec<String>,
    slot_names: Vec<String>,
}

fn parse_err(path: &Path, line: usize, message: impl Into<String>) -> ObjError {
    ObjError::Parse {
        path: path.to_path_buf(),
        line,
        message: message.into(),
    }
}

/// Parses a number, also the MSVC spellings of non-finite values (`1.#INF`, `-1.#IND`).
fn parse_f32(word: &str) -> Option<f32> {
    word.parse::<f32>().ok().or_else(|| {
        let upper = word.to_ascii_uppercase();
        let neg = upper.starts_with('-');
        if upper.contains("#INF") {
            Some(if neg {
                f32::NEG_INFINITY
            } else {
                f32::INFINITY
            })
        } else if upper.contains("#IND") || upper.contains("#QNAN") || upper.contains("#SNAN") {
            Some(f32::NAN)
        } else {
            None
        }
    })
}

fn parse_floats(words: &[&str]) -> Option<Vec<f32>> {
    words.iter().map(|w| parse_f32(w)).collect()
}

/// Resolves one face index (1-based, negative = relative) to an absolute 1-based index.
#[allow(clippy::too_many_arguments)]
fn resolve_index(
    path: &Path,
    line: usize,
    kind: &'static str,
    text: &str,
    declared_so_far: usize,
    total: usize,
) -> Result<usize, ObjError> {
    let out_of_range = || ObjError::IndexOutOfRange {
        path: path.to_path_buf(),
        line,
        kind,
        index: text.to_owned(),
        count: total,
    };
    let x: i64 = match text.parse() {
        Ok(x) => x,
        Err(_)
            if !text.is_empty()
                && text
                    .trim_start_matches('-')
                    .bytes()
                    .all(|b| b.is_ascii_digit()) =>
        {
            return Err(out_of_range());
        }
        Err(_) => {
            return Err(parse_err(
                path,
                line,
                format!("bad face {kind} index {text:?}"),
            ));
        }
    };
    let abs = if x > 0 {
        usize::try_from(x).ok()
    } else if x < 0 {
        usize::try_from(x.unsigned_abs())
            .ok()
            .and_then(|back| (declared_so_far + 1).checked_sub(back))
            .filter(|&a| a >= 1)
    } else {
        None
    };
    match abs {
        Some(a) if a <= total => Ok(a),
        _ => Err(out_of_range()),
    }
}

fn prescan(path: &Path, text: &str, report: &mut ImportReport) -> Result<Prescan, ObjError> {
    // Pass 1: totals, and whether faces mix formats.
    let (mut nv, mut nvt, mut nvn) = (0usize, 0usize, 0usize);
    let (mut with_vt, mut without_vt, mut with_vn, mut without_vn) = (0usize, 0, 0, 0);
    for line in text.lines() {
        let mut w = line.split_whitespace();
        match w.next() {
            Some("v") => nv += 1,
            Some("vt") => nvt += 1,
            Some("vn") => nvn += 1,
            Some("f") => {
                let verts: Vec<&str> = w.collect();
                if verts.len() < 3 {
                    continue;
                }
                for v in verts {
                    let mut parts = v.split('/');
                    parts.next();
                    let vt = parts.next().is_some_and(|s| !s.is_empty());
                    let vn = parts.next().is_some_and(|s| !s.is_empty());
                    if vt {
                        with_vt += 1
                    } else {
                        without_vt += 1
                    }
                    if vn { with_vn += 1 } else { without_vn += 1 }
                }
            }
            _ => {}
        }
    }
    // A file without any `vt` (or `vn`) whose faces still refer to them: the references are
    // ignored (as tobj does), with a warning.
    let mixed_vt = nvt > 0 && with_vt > 0 && without_vt > 0;
    let mixed_vn = nvn > 0 && with_vn > 0 && without_vn > 0;
    if (nvt == 0 && with_vt > 0) || (nvn == 0 && with_vn > 0) {
        report.warn(
            WarningKind::Ignored,
            format!(
                "{}: faces refer to texture coordinates or normals the file does not define; those references are ignored",
                path.display()
            ),
        );
    }
    if mixed_vt || mixed_vn {
        let what = match (mixed_vt, mixed_vn) {
            (true, true) => "texture coordinates and normals",
            (true, false) => "texture coordinates",
            _ => "normals",
        };
        report.warn(
            WarningKind::MixedFaceFormats,
            format!(
                "{}: some faces have {what} and others not; the missing ones are zero (normals are generated)",
                path.display()
            ),
        );
    }
    let vt_shift = usize::from(mixed_vt);
    let vn_shift = usize::from(mixed_vn);

    let mut data = String::with_capacity(text.len() / 2 + 64);
    let mut elements = String::with_capacity(text.len() / 2 + 64);
    if mixed_vt {
        data.push_str("vt 0 0\n");
    }
    if mixed_vn {
        data.push_str("vn 0 0 0\n");
    }
    let (mut cv, mut cvt, mut cvn) = (0usize, 0usize, 0usize);
    let mut libraries = Vec::new();
    let mut slot_names: Vec<String> = Vec::new();
    let (mut lines_skipped, mut points_skipped) = (0usize, 0usize);
    let mut first_skip_line = 0;
    let mut non_finite_uv = 0usize;
    let obj_dir = path.parent().unwrap_or(Path::new(""));
    let mut idx_buf = String::new();
    for (n, line) in text.lines().enumerate() {
        let ln = n + 1;
        let mut words = line.split_whitespace();
        let Some(key) = words.next() else { continue };
        match key {
            "v" => {
                cv += 1;
                let w: Vec<&str> = words.collect();
                let f = parse_floats(&w)
                    .filter(|f| f.len() >= 3)
                    .ok_or_else(|| parse_err(path, ln, "vertex position needs three numbers"))?;
                if f.len() == 4 && f[3] != 1.0 {
                    let wgt = f[3];
                    if wgt == 0.0 {
                        return Err(parse_err(path, ln, "vertex weight w is zero"));
                    }
                    data.push_str(&format!("v {} {} {}\n", f[0] / wgt, f[1] / wgt, f[2] / wgt));
                } else if w[..3].iter().any(|t| t.parse::<f32>().is_err()) {
                    data.push_str(&format!("v {} {} {}\n", f[0], f[1], f[2]));
                } else {
                    data.push_str("v ");
                    data.push_str(w[0]);
                    data.push(' ');
                    data.push_str(w[1]);
                    data.push(' ');
                    data.push_str(w[2]);
                    data.push('\n');
                }
            }
            "vt" => {
                cvt += 1;
                let w: Vec<&str> = words.collect();
                let f = parse_floats(&w)
                    .filter(|f| !f.is_empty())
                    .ok_or_else(|| parse_err(path, ln, "texture coordinate needs a number"))?;
                let u = f[0];
                let v = f.get(1).copied().unwrap_or(0.0);
                if u.is_finite() && v.is_finite() {
                    data.push_str(&format!("vt {u} {v}\n"));
                } else {
                    non_finite_uv += 1;
                    data.push_str("vt 0 0\n");
                }
            }
            "vn" => {
                cvn += 1;
                let w: Vec<&str> = words.collect();
                let f = parse_floats(&w)
                    .filter(|f| f.len() >= 3)
                    .ok_or_else(|| parse_err(path, ln, "normal needs three numbers"))?;
                if f[..3].iter().all(|c| c.is_finite()) {
                    data.push_str(&format!("vn {} {} {}\n", f[0], f[1], f[2]));
                } else {
                    // Replaced by a geometric normal after import.
                    data.push_str("vn 0 0 0\n");
                }
            }
            "f" | "l" | "p" => {
                let verts: Vec<&str> = words.collect();
                if key != "f" || verts.len() < 3 {
                    let is_line = key == "l" || (key == "f" && verts.len() == 2);
                    if is_line {
                        lines_skipped += 1;
                    } else {
                        points_skipped += 1;
                    }
                    if first_skip_line == 0 {
                        first_skip_line = ln;
                    }
                    continue;
                }
                idx_buf.clear();
                idx_buf.push('f');
                for v in verts {
                    let mut parts = v.split('/');
                    let pv = parts.next().unwrap_or("");
                    let pt = parts.next().unwrap_or("");
                    let pn = parts.next().unwrap_or("");
                    if parts.next().is_some() {
                        return Err(parse_err(path, ln, format!("bad face vertex {v:?}")));
                    }
                    let a = resolve_index(path, ln, "vertex", pv, cv, nv)?;
                    idx_buf.push(' ');
                    idx_buf.push_str(&a.to_string());
                    let t = if pt.is_empty() || nvt == 0 {
                        mixed_vt.then_some(1)
                    } else {
                        Some(resolve_index(path, ln, "texcoord", pt, cvt, nvt)? + vt_shift)
                    };
                    let nn = if pn.is_empty() || nvn == 0 {
                        mixed_vn.then_some(1)
                    } else {
                        Some(resolve_index(path, ln, "normal", pn, cvn, nvn)? + vn_shift)
                    };
                    match (t, nn) {
                        (None, None) => {}
                        (Some(t), None) => idx_buf.push_str(&format!("/{t}")),
                        (None, Some(nn)) => idx_buf.push_str(&format!("//{nn}")),
                        (Some(t), Some(nn)) => idx_buf.push_str(&format!("/{t}/{nn}")),
                    }
                }
                elements.push_str(&idx_buf);
                elements.push('\n');
            }
            "o" | "g" => {
                elements.push_str(line.trim());
                elements.push('\n');
            }
            "usemtl" => {
                let name = line.trim_start()[key.len()..].trim().to_owned();
                if name.is_empty() {
                    report.warn(
                        WarningKind::DefaultMaterial,
                        format!(
                            "{}:{ln}: usemtl without a name; using the default material",
                            path.display()
                        ),
                    );
                }
                let slot = slot_names
                    .iter()
                    .position(|s| *s == name)
                    .unwrap_or_else(|| {
                        slot_names.push(name);
                        slot_names.len() - 1
                    });
                elements.push_str(&format!("usemtl m{slot}\n"));
            }
            "mtllib" => {
                let rest = line.trim_start()[key.len()..].trim();
                if rest.is_empty() {
                    continue;
                }
                if obj_dir.join(rest.replace('\\', "/")).is_file() {
                    libraries.push(rest.to_owned());
                } else {
                    libraries.extend(rest.split_whitespace().map(str::to_owned));
                }
            }
            _ => {}
        }
    }
    if lines_skipped > 0 {
        report.warn(
            WarningKind::LinesSkipped,
            format!("{}:{first_skip_line}: {lines_skipped} line element(s) skipped (never drawn as triangles)", path.display()),
        );
    }
    if points_skipped > 0 {
        report.warn(
            WarningKind::PointsSkipped,
            format!(
                "{}:{first_skip_line}: {points_skipped} point element(s) skipped",
                path.display()
            ),
        );
    }
    if non_finite_uv > 0 {
        report.warn(
            WarningKind::NonFiniteDropped,
            format!(
                "{}: {non_finite_uv} non-finite texture coordinate(s) set to zero",
                path.display()
            ),
        );
    }
    if !slot_names.is_empty() {
        data.insert_str(0, "mtllib slots.mtl\n");
    }
    data.push_str(&elements);
    Ok(Prescan {
        text: data,
        libraries,
        slot_names,
    })
}

/// Imports the geometry of an OBJ (no materials are read).
pub(crate) fn import_geometry(
    path: &Path,
    bytes: &[u8],
    options: &ImportOptions,
) -> Result<Geometry, ObjError> {
    let mut report = ImportReport::default();
    let decoded = decode_text(bytes).map_err(|e| match e {
        DecodeError::Utf16 => ObjError::Utf16 {
            path: path.to_path_buf(),
        },
    })?;
    for r in &decoded.repairs {
        report.warn(
            WarningKind::EncodingRepaired,
            format!("{}: {r}", path.display()),
        );
    }
    let Prescan {
        text,
        libraries,
        mut slot_names,
    } = prescan(path, &decoded.text, &mut report)?;
    drop(decoded);

    let slots_mtl: String = (0..slot_names.len())
        .map(|i| format!("newmtl m{i}\n"))
        .collect();
    let loaded = catch_unwind(AssertUnwindSafe(|| {
        tobj::load_obj_buf(
            &mut Cursor::new(text.as_bytes()),
            &tobj::GPU_LOAD_OPTIONS,
            |_| tobj::load_mtl_buf(&mut Cursor::new(slots_mtl.as_bytes())),
        )
    }));
    let models = match loaded {
        Ok(Ok((models, _))) => models,
        Ok(Err(source)) => {
            return Err(ObjError::Tobj {
                path: path.to_path_buf(),
                source,
            });
        }
        Err(_) => {
            return Err(ObjError::ParserPanicked {
                path: path.to_path_buf(),
            });
        }
    };
    drop(text);
    assemble(path, models, &mut slot_names, options, &mut report).map(|mesh| Geometry {
        mesh,
        material_libraries: libraries,
        report,
    })
}

/// Converts tobj's models into one engine-space mesh with a submesh per material slot.
fn assemble(
    path: &Path,
    models: Vec<tobj::Model>,
    slot_names: &mut Vec<String>,
    options: &ImportOptions,
    report: &mut ImportReport,
) -> Result<MeshData, ObjError> {
    let too_large = |what: &str| ObjError::TooLarge {
        path: path.to_path_buf(),
        what: what.to_owned(),
    };
    let mut vertices: Vec<Vertex> = Vec::new();
    let mut had_normal: Vec<bool> = Vec::new();
    // Triangles (already in engine winding) per slot, in order of first use.
    let mut per_slot: Vec<(usize, Vec<u32>)> = Vec::new();
    let (mut any_uv_missing, mut dropped_non_finite) = (false, 0usize);
    for model in models {
        let m = model.mesh;
        let n = m.positions.len() / 3;
        if n == 0 || m.indices.is_empty() {
            continue;
        }
        let has_uv = m.texcoords.len() == 2 * n;
        let has_normal = m.normals.len() == 3 * n;
        if !has_uv {
            any_uv_missing = true;
        }
        let base = u32::try_from(vertices.len()).map_err(|_| too_large("vertex count"))?;
        if (vertices.len() + n) > u32::MAX as usize {
            return Err(too_large("vertex count"));
        }
        for i in 0..n {
            let p = &m.positions[3 * i..3 * i + 3];
            let texcoord = if has_uv {
                [m.texcoords[2 * i], 1.0 - m.texcoords[2 * i + 1]]
            } else {
                [0.0, 0.0]
            };
            let normal = if has_normal {
                [
                    m.normals[3 * i],
                    m.normals[3 * i + 1],
                    -m.normals[3 * i + 2],
                ]
            } else {
                [0.0; 3]
            };
            vertices.push(Vertex {
                position: [p[0], p[1], -p[2]],
                texcoord,
                normal,
                tangent: [0.0; 3],
            });
            had_normal.push(has_normal);
        }
        let slot = match m.material_id {
            Some(k) if k < slot_names.len() => k,
            _ => match slot_names.iter().position(String::is_empty) {
                Some(s) => s,
                None => {
                    slot_names.push(String::new());
                    slot_names.len() - 1
                }
            },
        };
        let list = match per_slot.iter().position(|(s, _)| *s == slot) {
            Some(i) => &mut per_slot[i].1,
            None => {
                per_slot.push((slot, Vec::new()));
                &mut per_slot.last_mut().ok_or_else(|| too_large("slots"))?.1
            }
        };
        for t in m.indices.chunks_exact(3) {
            let ok = t.iter().all(|&i| {
                vertices
                    .get((base + i) as usize)
                    .is_some_and(|v| v.position.iter().all(|c| c.is_finite()))
            });
            if ok {
                // Swap the second and third index: see "Handedness" above.
                list.extend_from_slice(&[base + t[0], base + t[2], base + t[1]]);
            } else {
                dropped_non_finite += 1;
            }
        }
    }
    if dropped_non_finite > 0 {
        report.warn(
            WarningKind::NonFiniteDropped,
            format!(
                "{}: {dropped_non_finite} triangle(s) with non-finite positions dropped",
                path.display()
            ),
        );
    }
    let mut indices: Vec<u32> = Vec::new();
    let mut submeshes = Vec::new();
    for (slot, tris) in per_slot {
        if tris.is_empty() {
            continue;
        }
        let start = u32::try_from(indices.len()).map_err(|_| too_large("index count"))?;
        indices.extend_from_slice(&tris);
        let end = u32::try_from(indices.len()).map_err(|_| too_large("index count"))?;
        submeshes.push(Submesh {
            material: slot,
            index_range: start..end,
        });
    }
    if indices.is_empty() {
        return Err(ObjError::NoTriangles {
            path: path.to_path_buf(),
        });
    }
    if dropped_non_finite > 0 {
        compact(&mut vertices, &mut had_normal, &mut indices);
    }

    let absent = had_normal.iter().filter(|h| !**h).count();
    let unusable = vertices
        .iter()
        .zip(&had_normal)
        .filter(|(v, h)| {
            **h && {
                let n = glam::Vec3::from(v.normal);
                !n.is_finite() || n.length_squared() <= 1e-20
            }
        })
        .count();
    let stats = fill_normals(
        &mut vertices,
        &mut indices,
        false,
        options.crease_angle_degrees.to_radians(),
    );
    if absent > 0 {
        report.warn(
            WarningKind::NormalsGenerated,
            format!(
                "{}: normals missing; generated for {absent} vertices (smooth within {}°)",
                path.display(),
                options.crease_angle_degrees
            ),
        );
    }
    if unusable > 0 {
        report.warn(
            WarningKind::ZeroNormalsReplaced,
            format!(
                "{}: {unusable} zero-length normal(s) replaced by geometric normals",
                path.display()
            ),
        );
    }
    if stats.degenerate_triangles > 0 {
        report.warn(
            WarningKind::DegenerateTriangles,
            format!(
                "{}: {} degenerate triangle(s) (zero area)",
                path.display(),
                stats.degenerate_triangles
            ),
        );
    }
    if any_uv_missing {
        report.warn(
            WarningKind::UvsMissing,
            format!(
                "{}: texture coordinates missing on some or all faces (set to 0, 0)",
                path.display()
            ),
        );
    }
    compute_tangents(&mut vertices, &indices);
    let bounds = Aabb::from_positions(vertices.iter().map(|v| &v.position)).ok_or_else(|| {
        ObjError::NoTriangles {
            path: path.to_path_buf(),
        }
    })?;
    if u32::try_from(vertices.len()).is_err() {
        return Err(too_large("vertex count"));
    }
    // Submesh slots refer to `slot_names`; drop unused trailing ones? Keep all: they are names.
    let mesh = MeshData {
        vertices,
        indices,
        bounds,
        submeshes,
        material_names: slot_names.clone(),
    };
    mesh.validate().map_err(|what| ObjError::TooLarge {
        path: path.to_path_buf(),
        what,
    })?;
    Ok(mesh)
}

/// Removes vertices no index refers to.
fn compact(vertices: &mut Vec<Vertex>, had_normal: &mut Vec<bool>, indices: &mut [u32]) {
    let mut remap: HashMap<u32, u32> = HashMap::new();
    let mut new_vertices = Vec::new();
    let mut new_had = Vec::new();
    for i in indices.iter_mut() {
        let next = new_vertices.len() as u32;
        let j = *remap.entry(*i).or_insert_with(|| {
            new_vertices.push(vertices[*i as usize]);
            new_had.push(had_normal[*i as usize]);
            next
        });
        *i = j;
    }
    *vertices = new_vertices;
    *had_normal = new_had;
}

#[cfg(test)]
mod tests {
    #![allow(clippy::unwrap_used)]
    use super::*;

    fn import(text: &str) -> Result<Geometry, ObjError> {
        import_geometry(
            Path::new("test.obj"),
            text.as_bytes(),
            &ImportOptions::default(),
        )
    }

    #[test]
    fn triangle_is_mirrored_into_engine_space_with_flipped_winding() {
        let g = import("v 0 0 -1\nv 1 0 -1\nv 0 1 -1\nvt 0 0\nvt 1 0\nvt 0 1\nf 1/1 2/2 3/3\n")
            .unwrap();
        let m = &g.mesh;
        assert_eq!(m.triangle_count(), 1);
        assert!(
            m.vertices.iter().all(|v| v.position[2] == 1.0),
            "z must be negated"
        );
        let p = |i: usize| glam::Vec3::from(m.vertices[m.indices[i] as usize].position);
        // OBJ triangle faces +Z (towards the viewer at +Z). Mirrored, it faces -Z: towards a
        // camera at the origin looking down +Z in the engine, and its generated normal agrees.
        let n = (p(1) - p(0)).cross(p(2) - p(0));
        assert!(
            n.z < 0.0,
            "front face must point at the engine camera, got {n}"
        );
        let vn = m.vertices[0].normal;
        assert!(
            (vn[2] + 1.0).abs() < 1e-6,
            "generated normal {vn:?} must be -Z"
        );
        let uv_of_top = m
            .vertices
            .iter()
            .find(|v| v.position[1] == 1.0)
            .unwrap()
            .texcoord;
        assert_eq!(
            uv_of_top,
            [0.0, 0.0],
            "v must be flipped to a top-left origin"
        );
    }

    #[test]
    fn wrapping_normal_index_is_an_error_with_line() {
        let e = import("v 0 0 0\nv 1 0 0\nv 0 1 0\nvn 0 0 1\nf 1//6148914691236517206 2//1 3//1\n")
            .unwrap_err();
        assert!(
            matches!(e, ObjError::IndexOutOfRange { line: 5, .. }),
            "{e}"
        );
    }

    #[test]
    fn relative_indices_resolve_against_vertices_so_far() {
        let g = import("v 0 0 0\nv 1 0 0\nv 0 1 0\nf -3 -2 -1\n").unwrap();
        assert_eq!(g.mesh.triangle_count(), 1);
        let e = import("v 0 0 0\nf -2 -1 1\n").unwrap_err();
        assert!(
            matches!(e, ObjError::IndexOutOfRange { line: 2, .. }),
            "{e}"
        );
    }

    #[test]
    fn polyline_is_never_a_triangle() {
        let e = import("v 0 0 0\nv 1 0 0\nv 0 1 0\nl 1 2 3\n").unwrap_err();
        assert!(matches!(e, ObjError::NoTriangles { .. }), "{e}");
        let g = import("v 0 0 0\nv 1 0 0\nv 0 1 0\nl 1 2 3\nf 1 2 3\n").unwrap();
        assert_eq!(g.mesh.triangle_count(), 1);
        assert!(g.report.has(WarningKind::LinesSkipped));
    }

    #[test]
    fn mixed_face_formats_give_equal_length_arrays() {
        let g = import(
            "v 0 0 0\nv 1 0 0\nv 0 1 0\nv 1 1 0\nvt 0 0\nvt 1 0\nvt 0 1\nf 1/1 2/2 3/3\nf 2 4 3\n",
        )
        .unwrap();
        assert_eq!(g.mesh.triangle_count(), 2);
        assert!(g.report.has(WarningKind::MixedFaceFormats));
        g.mesh.validate().unwrap();
    }

    #[test]
    fn non_finite_positions_drop_their_faces() {
        let g = import("v nan 0 0\nv 1 0 0\nv 0 1 0\nv 1 1 0\nf 1 2 3\nf 2 4 3\n").unwrap();
        assert_eq!(g.mesh.triangle_count(), 1);
        assert_eq!(
            g.mesh.vertices.len(),
            3,
            "unused vertices are compacted away"
        );
        assert!(g.report.has(WarningKind::NonFiniteDropped));
    }

    #[test]
    fn empty_and_tab_usemtl_use_the_default_material() {
        let g =
            import("v 0 0 0\nv 1 0 0\nv 0 1 0\nusemtl\nf 1 2 3\nusemtl\tmetal\nf 1 3 2\n").unwrap();
        assert!(g.report.has(WarningKind::DefaultMaterial));
        assert_eq!(g.mesh.submeshes.len(), 2);
        assert_eq!(
            g.mesh.material_names,
            vec!["".to_owned(), "metal".to_owned()]
        );
    }
}
