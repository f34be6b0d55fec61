//! Materials from MTL files (through tobj): diffuse, specular, glow and normal maps and factors,
//! the specular exponent, and texture paths resolved safely inside the asset root.

use std::collections::HashMap;
use std::io::Cursor;
use std::path::{Component, Path, PathBuf};

use super::encoding::{DecodeError, decode_text};
use super::io::{MAX_TEXT_FILE_BYTES, read_regular_file};
use super::report::{ImportReport, WarningKind};

/// A Phong material as the seed's pixel shader uses it:
/// `diffuse = diffuse_factor * diffuse_texture`, `specular = specular_factor * specular_texture`,
/// `glow = glow_factor * glow_texture`, specular exponent `shininess`.
///
/// A `None` texture means "sample a 1x1 white texture": the factor alone decides. Where an MTL
/// names a texture that is missing, the importer drops it and sets the factor so the result
/// equals the documented fallback (white diffuse, black specular, black glow), with a warning.
#[derive(Debug, Clone, PartialEq)]
pub struct Material {
    /// The name from `newmtl` (`""` for the default material).
    pub name: String,
    /// `Kd`; default white.
    pub diffuse_factor: [f32; 3],
    /// `Ks`; default white when `map_Ks` is given, black otherwise.
    pub specular_factor: [f32; 3],
    /// `Ke`; default white when `map_Ke` is given, black otherwise.
    pub glow_factor: [f32; 3],
    /// `Ns`, the specular exponent; default 32.
    pub shininess: f32,
    /// `map_Kd`, sampled as sRGB.
    pub diffuse_texture: Option<PathBuf>,
    /// `map_Ks`, sampled as linear.
    pub specular_texture: Option<PathBuf>,
    /// `map_Ke`, sampled as sRGB.
    pub glow_texture: Option<PathBuf>,
    /// The tangent-space normal map: `norm`, else `map_Bump` / `map_bump` / `bump` (the last of
    /// those in the material wins), sampled as linear. A greyscale image is a height map and is
    /// converted to a normal map when loaded
    /// ([`load_texture_for_role`](super::load_texture_for_role)). `None` (also when the file is
    /// missing, with a warning) means flat: the geometric normal.
    pub normal_texture: Option<PathBuf>,
    /// How strongly the normal map bends the normal: the map line's `-bm` option; default 1,
    /// 0 is flat. Scales the map's tangential part.
    pub normal_strength: f32,
}

impl Default for Material {
    /// The default material: white diffuse, no specular, no glow.
    fn default() -> Self {
        Material {
            name: String::new(),
            diffuse_factor: [1.0; 3],
            specular_factor: [0.0; 3],
            glow_factor: [0.0; 3],
            shininess: 32.0,
            diffuse_texture: None,
            specular_texture: None,
            glow_texture: None,
            normal_texture: None,
            normal_strength: 1.0,
        }
    }
}

/// The options that take arguments (`(min, max)` of them) in an MTL map line.
fn texture_option_arity(token: &str) -> Option<(usize, usize)> {
    Some(match token {
        "-blendu" | "-blendv" | "-cc" | "-clamp" | "-imfchan" | "-type" | "-bm" | "-boost"
        | "-texres" | "-colorspace" => (1, 1),
        "-mm" => (2, 2),
        "-o" | "-s" | "-t" => (1, 3),
        _ => return None,
    })
}

/// Splits an MTL map line's tokens from `i` on into options: returns the index after the
/// last option and the value of `-bm` if one was given.
fn take_texture_options(tokens: &[&str], mut i: usize) -> (usize, Option<f32>) {
    let mut bm = None;
    while let Some(tok) = tokens.get(i) {
        let Some((min, max)) = texture_option_arity(tok) else {
            break;
        };
        let is_bm = *tok == "-bm";
        i += 1;
        let mut taken = 0;
        while taken < max {
            match tokens.get(i) {
                Some(t) if taken < min || t.parse::<f32>().is_ok() => {
                    if is_bm && taken == 0 {
                        bm = t.parse::<f32>().ok().filter(|v| v.is_finite());
                    }
                    i += 1;
                    taken += 1;
                }
                _ => break,
            }
        }
    }
    (i, bm)
}

/// Parses an MTL map line (after its key): the file name (which may contain spaces) and the
/// `-bm` bump multiplier. Options may come before the name or, as some exporters write them,
/// after it (`bump.jpg -bm 1.5`).
pub(crate) fn parse_texture_reference(raw: &str) -> (String, Option<f32>) {
    let tokens: Vec<&str> = raw.split_whitespace().collect();
    let (start, mut bm) = take_texture_options(&tokens, 0);
    let mut end = tokens.len();
    // Trailing options: the first known option after at least one name token whose options
    // run to the end of the line.
    for j in start + 1..tokens.len() {
        if texture_option_arity(tokens[j]).is_some() {
            let (stop, trailing_bm) = take_texture_options(&tokens, j);
            if stop == tokens.len() {
                end = j;
                bm = trailing_bm.or(bm);
                break;
            }
        }
    }
    let name = tokens.get(start..end).unwrap_or_default().join(" ");
    (name, bm)
}

/// Removes MTL texture options (`-s 1 1 1`, `-clamp on`, `-bm 0.5`, ..., before or after the
/// name) and returns the file name (which may contain spaces).
pub(crate) fn strip_texture_options(raw: &str) -> String {
    parse_texture_reference(raw).0
}

/// Normalises `.` and `..` lexically (without touching the file system).
fn normalize_lexically(path: &Path) -> PathBuf {
    let mut out = PathBuf::new();
    for c in path.components() {
        match c {
            Component::ParentDir => {
                if !out.pop() {
                    out.push("..");
                }
            }
            Component::CurDir => {}
            other => out.push(other.as_os_str()),
        }
    }
    out
}

pub(crate) fn absolute(path: &Path) -> PathBuf {
    normalize_lexically(&std::path::absolute(path).unwrap_or_else(|_| path.to_path_buf()))
}

/// Finds `path` even when the case of its file name is wrong (MTLs written on Windows).
fn find_case_insensitive(path: &Path) -> Option<PathBuf> {
    if path.is_file() {
        return Some(path.to_path_buf());
    }
    let parent = path.parent()?;
    let wanted = path.file_name()?.to_str()?.to_lowercase();
    std::fs::read_dir(parent)
        .ok()?
        .flatten()
        .map(|e| e.path())
        .find(|p| {
            p.is_file()
                && p.file_name()
                    .and_then(|n| n.to_str())
                    .is_some_and(|n| n.to_lowercase() == wanted)
        })
}

/// Resolves a texture (or `mtllib`) reference written in a file in `base_dir`: options are
/// stripped, `\` is accepted as a separator, `..` is allowed but the result must stay inside
/// `asset_root`, and a wrong-case file name is tolerated. When the path as written does not
/// work, the bare file name next to the referencing file is tried. Returns the existing file, or
/// why none was found.
pub fn resolve_texture_path(
    base_dir: &Path,
    reference: &str,
    asset_root: &Path,
) -> Result<PathBuf, String> {
    let name = strip_texture_options(reference).replace('\\', "/");
    if name.is_empty() {
        return Err("empty texture name".to_owned());
    }
    let root = absolute(asset_root);
    let is_windows_absolute = name.as_bytes().get(1) == Some(&b':');
    let mut reason = String::new();
    if !is_windows_absolute {
        let candidate = absolute(&base_dir.join(&name));
        if !candidate.starts_with(&root) {
            reason = format!("{name:?} is outside the asset root {}", root.display());
        } else if let Some(found) = find_case_insensitive(&candidate) {
            return Ok(found);
        } else {
            reason = format!("{} not found", candidate.display());
        }
    }
    if let Some(file) = Path::new(&name).file_name() {
        let beside = absolute(&base_dir.join(file));
        if beside.starts_with(&root)
            && let Some(found) = find_case_insensitive(&beside)
        {
            return Ok(found);
        }
    }
    if reason.is_empty() {
        reason = format!("{name:?} not found");
    }
    Err(reason)
}

/// Rewrites MTL text so tobj can neither panic nor reject the whole file on one bad line:
/// colours with one value are widened, malformed or non-finite numbers dropped, nameless
/// `newmtl` given a unique name. Returns the text and the line numbers dropped.
fn sanitize_mtl(text: &str) -> (String, Vec<usize>) {
    let mut out = String::with_capacity(text.len());
    let mut dropped = Vec::new();
    let mut unnamed = 0;
    for (n, line) in text.lines().enumerate() {
        let mut words = line.split_whitespace();
        let key = words.next().unwrap_or("");
        let rest: Vec<&str> = words.collect();
        let floats: Option<Vec<f32>> = rest
            .iter()
            .map(|w| w.parse::<f32>().ok().filter(|f| f.is_finite()))
            .collect();
        let keep = match key {
            "Ka" | "Kd" | "Ks" | "Ke" | "Tf" => match floats.as_deref() {
                Some([x]) => {
                    out.push_str(&format!("{key} {x} {x} {x}\n"));
                    continue;
                }
                Some([x, y, z, ..]) => {
                    out.push_str(&format!("{key} {x} {y} {z}\n"));
                    continue;
                }
                _ => false,
            },
            "Ns" | "Ni" | "d" => matches!(floats.as_deref(), Some([_, ..])),
            "Tr" => true,
            "illum" => rest.first().is_some_and(|w| w.parse::<u8>().is_ok()),
            "newmtl" if rest.is_empty() => {
                unnamed += 1;
                out.push_str(&format!("newmtl <unnamed {unnamed}>\n"));
                continue;
            }
            k if k.starts_with("map_") || matches!(k, "bump" | "norm" | "disp" | "refl") => {
                !rest.is_empty()
            }
            _ => true,
        };
        if keep {
            out.push_str(line);
        } else {
            dropped.push(n + 1);
            out.push('#');
        }
        out.push('\n');
    }
    (out, dropped)
}

fn parse_mtl_file(path: &Path, report: &mut ImportReport) -> Vec<tobj::Material> {
    let bytes = match read_regular_file(path, MAX_TEXT_FILE_BYTES) {
        Ok(b) => b,
        Err(e) => {
            report.warn(
                WarningKind::MaterialMissing,
                format!("material library not read: {e}"),
            );
            return Vec::new();
        }
    };
    let decoded = match decode_text(&bytes) {
        Ok(d) => d,
        Err(DecodeError::Utf16) => {
            report.warn(
                WarningKind::MaterialMissing,
                format!(
                    "{}: UTF-16 is not supported; materials ignored",
                    path.display()
                ),
            );
            return Vec::new();
        }
    };
    for r in &decoded.repairs {
        report.warn(
            WarningKind::EncodingRepaired,
            format!("{}: {r}", path.display()),
        );
    }
    let (text, dropped) = sanitize_mtl(&decoded.text);
    if let Some(first) = dropped.first() {
        report.warn(
            WarningKind::Ignored,
            format!(
                "{}:{first}: {} malformed material line(s) ignored",
                path.display(),
                dropped.len()
            ),
        );
    }
    let parsed = std::panic::catch_unwind(|| tobj::load_mtl_buf(&mut Cursor::new(text.as_bytes())));
    match parsed {
        Ok(Ok((mats, _))) => mats,
        Ok(Err(e)) => {
            report.warn(
                WarningKind::MaterialMissing,
                format!("{}: material library rejected: {e}", path.display()),
            );
            Vec::new()
        }
        Err(_) => {
            report.warn(
                WarningKind::MaterialMissing,
                format!(
                    "{}: material parser failed (contained panic)",
                    path.display()
                ),
            );
            Vec::new()
        }
    }
}

fn finite3(v: Option<[f32; 3]>) -> Option<[f32; 3]> {
    v.filter(|a| a.iter().all(|c| c.is_finite()))
}

fn convert(
    m: &tobj::Material,
    mtl_dir: &Path,
    root: &Path,
    mtl_path: &Path,
    report: &mut ImportReport,
) -> Material {
    let mut texture = |raw: Option<&String>, what: &str| -> (Option<PathBuf>, bool) {
        let Some(raw) = raw else {
            return (None, false);
        };
        match resolve_texture_path(mtl_dir, raw, root) {
            Ok(p) => (Some(p), true),
            Err(reason) => {
                report.warn(
                    WarningKind::TextureMissing,
                    format!(
                        "{}: material {:?}: {what} texture {raw:?}: {reason}; using the fallback",
                        mtl_path.display(),
                        m.name
                    ),
                );
                (None, false)
            }
        }
    };
    let (diffuse_texture, _) = texture(m.diffuse_texture.as_ref(), "diffuse");
    let (specular_texture, spec_ok) = texture(m.specular_texture.as_ref(), "specular");
    let (glow_texture, glow_ok) = texture(m.unknown_param.get("map_Ke"), "glow");
    // `norm` is the explicit normal map; tobj gives `map_Bump`, `map_bump` and `bump` as one.
    let normal_raw = m.unknown_param.get("norm").or(m.normal_texture.as_ref());
    let (normal_texture, _) = texture(normal_raw, "normal");
    let normal_strength = normal_raw
        .and_then(|raw| parse_texture_reference(raw).1)
        .unwrap_or(1.0);
    let spec_named = m.specular_texture.is_some();
    let glow_named = m.unknown_param.contains_key("map_Ke");
    let pick = |factor: Option<[f32; 3]>, named: bool, ok: bool| -> [f32; 3] {
        if named && !ok {
            [0.0; 3] // black fallback
        } else {
            factor.unwrap_or(if named { [1.0; 3] } else { [0.0; 3] })
        }
    };
    Material {
        name: m.name.clone(),
        diffuse_factor: finite3(m.diffuse).unwrap_or([1.0; 3]),
        specular_factor: pick(finite3(m.specular), spec_named, spec_ok),
        glow_factor: pick(finite3(m.emissive), glow_named, glow_ok),
        shininess: m
            .shininess
            .filter(|s| s.is_finite() && *s >= 0.0)
            .unwrap_or(32.0),
        diffuse_texture,
        specular_texture,
        glow_texture,
        normal_texture,
        normal_strength,
    }
}

/// Loads the material libraries named by an OBJ (as written in its `mtllib` lines) and returns
/// one [`Material`] per slot name in `slot_names` (`""` is the default material). Missing
/// libraries, materials and textures become warnings; this never fails.
pub(crate) fn load_materials(
    obj_path: &Path,
    libraries: &[String],
    slot_names: &[String],
    asset_root: &Path,
    report: &mut ImportReport,
) -> Vec<Material> {
    let obj_dir = obj_path.parent().unwrap_or(Path::new(""));
    let mut by_name: HashMap<String, Material> = HashMap::new();
    for lib in libraries {
        let path = match resolve_texture_path(obj_dir, lib, asset_root) {
            Ok(p) => p,
            Err(reason) => {
                report.warn(
                    WarningKind::MaterialMissing,
                    format!(
                        "{}: material library {lib:?}: {reason}; default materials used",
                        obj_path.display()
                    ),
                );
                continue;
            }
        };
        let mtl_dir = path.parent().unwrap_or(Path::new("")).to_path_buf();
        for m in parse_mtl_file(&path, report) {
            let converted = convert(&m, &mtl_dir, asset_root, &path, report);
            by_name.insert(m.name.clone(), converted);
        }
    }
    slot_names
        .iter()
        .map(|name| {
            if name.is_empty() {
                return Material::default();
            }
            by_name.get(name).cloned().unwrap_or_else(|| {
                report.warn(
                    WarningKind::MaterialMissing,
                    format!(
                        "{}: material {name:?} is not defined; using the default material",
                        obj_path.display()
                    ),
                );
                Material {
                    name: name.clone(),
                    ..Material::default()
                }
            })
        })
        .collect()
}

#[cfg(test)]
mod tests {
    #![allow(clippy::unwrap_used)]
    use super::*;

    #[test]
    fn texture_options_are_stripped() {
        assert_eq!(strip_texture_options("-s 1 1 1 tex.png"), "tex.png");
        assert_eq!(
            strip_texture_options("-o 0.5 -clamp on my tex.png"),
            "my tex.png"
        );
        assert_eq!(strip_texture_options("-bm 0.3 bump.png"), "bump.png");
        assert_eq!(strip_texture_options("plain.png"), "plain.png");
    }

    #[test]
    fn texture_paths_resolve_with_backslash_dotdot_and_wrong_case() {
        let dir = tempfile::tempdir().unwrap();
        let root = dir.path();
        std::fs::create_dir_all(root.join("models")).unwrap();
        std::fs::create_dir_all(root.join("tex")).unwrap();
        std::fs::write(root.join("tex/Wood.png"), b"x").unwrap();
        let base = root.join("models");
        let found = resolve_texture_path(&base, "..\\tex\\wood.PNG", root).unwrap();
        assert_eq!(found, root.join("tex/Wood.png"));
    }

    #[test]
    fn texture_path_may_not_escape_the_asset_root() {
        let dir = tempfile::tempdir().unwrap();
        let root = dir.path().join("assets");
        std::fs::create_dir_all(&root).unwrap();
        std::fs::write(dir.path().join("secret.png"), b"x").unwrap();
        let err = resolve_texture_path(&root, "../secret.png", &root).unwrap_err();
        assert!(err.contains("outside the asset root"), "{err}");
    }

    #[test]
    fn malformed_mtl_lines_are_dropped_not_fatal() {
        let (text, dropped) = sanitize_mtl("newmtl a\nKd 0.5\nKs 1 2\nNs x\nnewmtl\n");
        assert!(text.contains("Kd 0.5 0.5 0.5"), "{text}");
        assert_eq!(dropped, vec![3, 4]);
        let mats = tobj::load_mtl_buf(&mut Cursor::new(text.as_bytes()))
            .unwrap()
            .0;
        assert_eq!(mats.len(), 2, "both materials survive");
    }

    /// Writes `mtl` and the named texture files into a temp dir and converts its materials.
    fn materials_from(
        mtl: &str,
        files: &[&str],
    ) -> (tempfile::TempDir, Vec<Material>, ImportReport) {
        let dir = tempfile::tempdir().unwrap();
        for f in files {
            std::fs::write(dir.path().join(f), b"x").unwrap();
        }
        let path = dir.path().join("m.mtl");
        std::fs::write(&path, mtl).unwrap();
        let mut report = ImportReport::default();
        let mats: Vec<Material> = parse_mtl_file(&path, &mut report)
            .iter()
            .map(|m| convert(m, dir.path(), dir.path(), &path, &mut report))
            .collect();
        (dir, mats, report)
    }

    #[test]
    fn normal_maps_come_from_norm_map_bump_and_bump_with_options() {
        let (dir, mats, report) = materials_from(
            "newmtl a\nnorm -bm 0.5 n.png\n\
             newmtl b\nmap_Bump -imfchan r -bm 2 my bump.png\n\
             newmtl c\nbump h.png -bm 1.5\n\
             newmtl d\nmap_bump -colorspace linear h.png\n\
             newmtl e\nKd 1 1 1\n",
            &["n.png", "my bump.png", "h.png"],
        );
        let by = |n: &str| mats.iter().find(|m| m.name == n).unwrap();
        let file = |n: &str| Some(dir.path().join(n));
        assert_eq!(by("a").normal_texture, file("n.png"));
        assert_eq!(by("a").normal_strength, 0.5);
        assert_eq!(by("b").normal_texture, file("my bump.png"));
        assert_eq!(by("b").normal_strength, 2.0);
        assert_eq!(
            by("c").normal_texture,
            file("h.png"),
            "options after the name"
        );
        assert_eq!(by("c").normal_strength, 1.5);
        assert_eq!(by("d").normal_texture, file("h.png"));
        assert_eq!(by("d").normal_strength, 1.0, "no -bm: strength 1");
        assert_eq!(by("e").normal_texture, None);
        assert!(report.warnings.is_empty(), "{:?}", report.warnings);
    }

    #[test]
    fn norm_wins_over_bump_and_a_missing_normal_map_is_a_warning() {
        let (dir, mats, report) = materials_from(
            "newmtl a\nbump h.png\nnorm n.png\nnewmtl b\nmap_Bump gone.png\n",
            &["n.png", "h.png"],
        );
        assert_eq!(mats[0].normal_texture, Some(dir.path().join("n.png")));
        assert_eq!(mats[1].normal_texture, None, "missing file: flat");
        assert_eq!(report.warnings.len(), 1, "{:?}", report.warnings);
        let w = &report.warnings[0];
        assert_eq!(w.kind, WarningKind::TextureMissing);
        assert!(
            w.message.contains("normal texture") && w.message.contains("gone.png"),
            "{w:?}"
        );
    }

    #[test]
    fn trailing_words_that_are_not_options_stay_in_the_name() {
        assert_eq!(
            parse_texture_reference("bump 01.png"),
            ("bump 01.png".to_owned(), None)
        );
        assert_eq!(
            parse_texture_reference("-bm 2 bump 01.png"),
            ("bump 01.png".to_owned(), Some(2.0))
        );
    }
}
