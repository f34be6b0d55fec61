//! Every set the generator writes is read back with the engine's importer and texture loader
//! (`engine::assets`), the same code the game loads it with, and compared with what was meant
//! to be written: no importer repairs, the same triangle count and bounds, one material with the
//! set's name and shininess, and three textures whose pixels are the painted ones.

use std::path::Path;

use anyhow::{Context, Result, bail, ensure};
use engine::assets::{
    ImportOptions, TextureRole, import_obj, load_cubemap_folder, load_texture,
    load_texture_for_role,
};
use image::RgbaImage;

use crate::export::AssetSet;

/// The OBJ writes 4 decimals; bounds agree to well within a thousandth.
const BOUNDS_TOLERANCE: f32 = 1e-3;

/// Checks the files of `set` that were written as `obj_path` and its neighbours.
pub fn written_set(obj_path: &Path, set: &AssetSet) -> Result<()> {
    let name = obj_path.display();
    let model = import_obj(obj_path, &ImportOptions::default())
        .with_context(|| format!("{name}: the engine cannot import what was written"))?;
    if let Some(w) = model.report.warnings.first() {
        bail!("{name}: the engine's importer had to repair the file: {w}");
    }
    let expected = set.mesh.triangles.len();
    ensure!(
        model.mesh.triangle_count() == expected,
        "{name}: the engine reads {} triangles, {expected} were written",
        model.mesh.triangle_count()
    );
    // The importer turns OBJ's right-handed file space into the engine's by negating Z.
    let (lo, hi) = set.mesh.bounds();
    let want = ([lo.x, lo.y, -hi.z], [hi.x, hi.y, -lo.z]);
    let got = (model.mesh.bounds.min, model.mesh.bounds.max);
    let close = |a: [f32; 3], b: [f32; 3]| {
        a.iter()
            .zip(&b)
            .all(|(x, y)| (x - y).abs() <= BOUNDS_TOLERANCE)
    };
    ensure!(
        close(got.0, want.0) && close(got.1, want.1),
        "{name}: the engine reads bounds {got:?}, {want:?} were written"
    );
    let [material] = model.materials.as_slice() else {
        bail!(
            "{name}: the engine reads {} materials, one was written",
            model.materials.len()
        );
    };
    ensure!(
        material.name == set.name && material.shininess == set.shininess,
        "{name}: material {:?} with shininess {} read, {:?} with {} written",
        material.name,
        material.shininess,
        set.name,
        set.shininess
    );
    for (path, role, painted) in [
        (
            &material.diffuse_texture,
            TextureRole::Diffuse,
            &set.diffuse,
        ),
        (
            &material.specular_texture,
            TextureRole::Specular,
            &set.specular,
        ),
        (&material.glow_texture, TextureRole::Glow, &set.glow),
    ] {
        let path = path.as_ref().with_context(|| {
            format!("{name}: the MTL names no {role:?} texture the engine finds")
        })?;
        let texture = load_texture(path, role.color_space(), u32::MAX)
            .with_context(|| format!("{}: the engine cannot load it", path.display()))?;
        let grey = role == TextureRole::Specular;
        texture_matches(path, &texture.mips[0].data, painted, grey)?;
    }
    match (&material.normal_texture, &set.normal) {
        (Some(path), Some(painted)) => {
            let texture = load_texture_for_role(path, TextureRole::Normal, u32::MAX)
                .with_context(|| format!("{}: the engine cannot load it", path.display()))?;
            ensure!(
                texture.color_space == TextureRole::Normal.color_space(),
                "{}: a normal map must be linear",
                path.display()
            );
            texture_matches(path, &texture.mips[0].data, painted, false)?;
        }
        (None, None) => {}
        (found, _) => bail!(
            "{name}: the engine finds normal map {found:?}, but the set {} one",
            if set.normal.is_some() {
                "has"
            } else {
                "has no"
            }
        ),
    }
    for (i, lod) in set.lods.iter().enumerate() {
        let path = obj_path.with_file_name(format!("{}_lod{}.obj", set.name, i + 1));
        let shown = path.display();
        let model = import_obj(&path, &ImportOptions::default())
            .with_context(|| format!("{shown}: the engine cannot import what was written"))?;
        ensure!(
            model.report.warnings.is_empty()
                && model.mesh.triangle_count() == lod.triangles.len()
                && model.materials.len() == 1
                && model.materials[0].name == set.name,
            "{shown}: the engine reads {} triangles and {} material(s) with warnings {:?}; {} \
             triangles and the set's one material were written",
            model.mesh.triangle_count(),
            model.materials.len(),
            model.report.warnings,
            lod.triangles.len()
        );
    }
    Ok(())
}

/// The engine's RGBA8 texels against the painted image as the PNG writer stores it: RGB without
/// alpha, or the red channel as grey for specular maps.
fn texture_matches(path: &Path, texels: &[u8], painted: &RgbaImage, grey: bool) -> Result<()> {
    let expected = painted.pixels().flat_map(|p| {
        let [r, g, b, _] = p.0;
        if grey { [r, r, r, 255] } else { [r, g, b, 255] }
    });
    ensure!(
        texels.len() == painted.as_raw().len(),
        "{}: the engine reads {} bytes of texels, {} were painted",
        path.display(),
        texels.len(),
        painted.as_raw().len()
    );
    if let Some(at) = texels.iter().zip(expected).position(|(a, b)| *a != b) {
        let (w, px) = (painted.width() as usize, at / 4);
        bail!(
            "{}: texel ({}, {}) differs between what was painted and what the engine reads",
            path.display(),
            px % w,
            px / w
        );
    }
    Ok(())
}

/// Reads the skybox folder back with the engine's cubemap loader: six faces of the painted
/// size, in layer order, with the painted texels.
pub fn written_sky(dir: &Path, faces: &[RgbaImage; 6]) -> Result<()> {
    let cube = load_cubemap_folder(dir, u32::MAX)
        .with_context(|| format!("{}: the engine cannot load the cubemap", dir.display()))?;
    ensure!(
        cube.size == faces[0].width(),
        "{}: the engine reads {read}x{read} faces, {painted}x{painted} were painted",
        dir.display(),
        read = cube.size,
        painted = faces[0].width()
    );
    for ((texture, painted), path) in cube.faces.iter().zip(faces).zip(&cube.sources) {
        texture_matches(path, &texture.mips[0].data, painted, false)?;
    }
    Ok(())
}
