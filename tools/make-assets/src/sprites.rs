//! Sprite textures: a soft round glow and an explosion sheet (a fire ball growing, cooling and
//! fading over 4 × 4 frames). RGBA with straight (not premultiplied) alpha, sRGB colour.
use std::path::{Path, PathBuf};

use anyhow::{Context, Result};
use glam::{Vec2, Vec3};
use image::codecs::png::{CompressionType, FilterType, PngEncoder};
use image::{ExtendedColorType, ImageEncoder, RgbaImage};

use crate::export::atomic_write;
use crate::noise::fbm2;

/// Side of the glow and of one explosion frame, pixels.
pub const CELL: u32 = 64;
/// Frames across and down the explosion sheet.
pub const SHEET: u32 = 4;

fn smoothstep(e0: f32, e1: f32, x: f32) -> f32 {
    let t = ((x - e0) / (e1 - e0)).clamp(0.0, 1.0);
    t * t * (3.0 - 2.0 * t)
}

fn to_u8(v: f32) -> u8 {
    (v.clamp(0.0, 1.0) * 255.0).round() as u8
}

/// A white disc whose alpha falls smoothly from 1 at the centre to 0 at the edge.
pub fn glow() -> RgbaImage {
    RgbaImage::from_fn(CELL, CELL, |x, y| {
        let p = (Vec2::new(x as f32, y as f32) + 0.5) / CELL as f32 * 2.0 - 1.0;
        let r = p.length();
        let falloff = (1.0 - r).max(0.0);
        let a = falloff * falloff * (0.35 + 0.65 * (-6.0 * r * r).exp());
        image::Rgba([255, 255, 255, to_u8(a)])
    })
}

/// One explosion frame at `t` (0 first frame, 1 last): white-hot core to orange to dark red
/// smoke, radius growing, alpha fading, turbulent edge.
fn explosion_pixel(p: Vec2, t: f32, frame: u32) -> [u8; 4] {
    let radius = 0.35 + 0.6 * t.sqrt();
    let turbulence = fbm2(p * 3.5 + Vec2::splat(frame as f32 * 0.37), 4, 17) - 0.5;
    let r = p.length() / radius + turbulence * (0.35 + 0.4 * t);
    let body = 1.0 - smoothstep(0.55, 1.0, r);
    let heat = (1.0 - t * 1.2).max(0.0) * (1.0 - smoothstep(0.0, 0.9, r));
    let white = Vec3::new(1.0, 0.95, 0.8);
    let orange = Vec3::new(1.0, 0.45, 0.08);
    let smoke = Vec3::new(0.25, 0.08, 0.04);
    let hot = orange.lerp(white, heat.clamp(0.0, 1.0));
    let color = smoke.lerp(
        hot,
        (1.0 - t * 0.9).clamp(0.0, 1.0) * (1.0 - 0.5 * r.min(1.0)),
    );
    let alpha = body * (1.0 - t).powf(1.3);
    [to_u8(color.x), to_u8(color.y), to_u8(color.z), to_u8(alpha)]
}

/// The explosion sheet: `SHEET × SHEET` frames of `CELL` pixels, row by row.
pub fn explosion_sheet() -> RgbaImage {
    let frames = SHEET * SHEET;
    RgbaImage::from_fn(CELL * SHEET, CELL * SHEET, |x, y| {
        let frame = (y / CELL) * SHEET + x / CELL;
        let t = frame as f32 / (frames - 1) as f32;
        let local = Vec2::new((x % CELL) as f32, (y % CELL) as f32) + 0.5;
        let p = local / CELL as f32 * 2.0 - 1.0;
        image::Rgba(explosion_pixel(p, t, frame))
    })
}

/// PNG bytes with alpha.
pub fn rgba_png_bytes(image: &RgbaImage) -> Result<Vec<u8>> {
    let mut out = Vec::new();
    PngEncoder::new_with_quality(&mut out, CompressionType::Best, FilterType::Adaptive)
        .write_image(
            image.as_raw(),
            image.width(),
            image.height(),
            ExtendedColorType::Rgba8,
        )
        .context("encoding PNG")?;
    Ok(out)
}

/// Writes `glow.png` and `explosion_sheet.png` into `dir`, atomically, and checks each reads
/// back with the engine's texture loader at its size.
pub fn write(dir: &Path) -> Result<Vec<PathBuf>> {
    let mut written = Vec::new();
    for (name, image) in [
        ("glow.png", glow()),
        ("explosion_sheet.png", explosion_sheet()),
    ] {
        let path = dir.join(name);
        atomic_write(&path, &rgba_png_bytes(&image)?)?;
        let back = engine::assets::load_texture(&path, engine::assets::ColorSpace::Srgb, 4096)
            .with_context(|| format!("reading back {}", path.display()))?;
        anyhow::ensure!(
            (back.width, back.height) == image.dimensions(),
            "{}: read back as {}x{}",
            path.display(),
            back.width,
            back.height
        );
        written.push(path);
    }
    Ok(written)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn sprites_are_deterministic_soft_edged_and_the_sheet_fades() {
        let (a, b) = (glow(), glow());
        assert_eq!(a.as_raw(), b.as_raw(), "same pixels every run");
        assert_eq!(a.get_pixel(0, 0).0[3], 0, "transparent corner");
        assert!(a.get_pixel(CELL / 2, CELL / 2).0[3] > 230, "opaque centre");
        let sheet = explosion_sheet();
        assert_eq!(sheet.as_raw(), explosion_sheet().as_raw());
        let coverage = |frame: u32| -> u32 {
            let (fx, fy) = ((frame % SHEET) * CELL, (frame / SHEET) * CELL);
            (0..CELL)
                .flat_map(|y| (0..CELL).map(move |x| (x, y)))
                .map(|(x, y)| u32::from(sheet.get_pixel(fx + x, fy + y).0[3]))
                .sum()
        };
        assert!(coverage(3) > coverage(14), "later frames fade");
        assert_eq!(coverage(15), 0, "the last frame is gone");
        let corner = sheet.get_pixel(0, 0).0[3];
        assert_eq!(corner, 0, "frames do not touch their cell's edge");
    }
}
