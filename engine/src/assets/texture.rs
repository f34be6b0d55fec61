//! CPU-side textures: any format `image` decodes (sniffed from the bytes, not the extension),
//! converted to RGBA8, limited to a caller-given size, with a full mip chain.

use std::io::Cursor;
use std::path::Path;

use image::GenericImageView;

use super::error::TextureError;
use super::io::{MAX_TEXTURE_FILE_BYTES, read_regular_file};

/// How the renderer must sample a texture.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum ColorSpace {
    /// sRGB-encoded colour (diffuse, glow): upload as `Rgba8UnormSrgb`.
    Srgb,
    /// Linear data (specular, normal maps): upload as `Rgba8Unorm`.
    Linear,
}

/// What a texture is used for; decides its colour space and its fallback.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum TextureRole {
    Diffuse,
    Specular,
    Glow,
    /// A tangent-space normal map (`norm`, `map_Bump`, `bump`): RGB bytes `n × 127 + 128` with x
    /// along +u, y towards the top of the image and z out of the surface. A greyscale image is
    /// taken as a height map and converted at load (see [`height_to_normal_map`]).
    Normal,
}

impl TextureRole {
    /// Diffuse and glow are sRGB, specular and normal maps are linear.
    pub fn color_space(self) -> ColorSpace {
        match self {
            TextureRole::Diffuse | TextureRole::Glow => ColorSpace::Srgb,
            TextureRole::Specular | TextureRole::Normal => ColorSpace::Linear,
        }
    }

    /// The RGBA8 colour of the fallback texture: white diffuse, black specular, black glow,
    /// flat normal ([`FLAT_NORMAL_RGBA`]).
    pub fn fallback_rgba(self) -> [u8; 4] {
        match self {
            TextureRole::Diffuse => [255, 255, 255, 255],
            TextureRole::Specular | TextureRole::Glow => [0, 0, 0, 255],
            TextureRole::Normal => FLAT_NORMAL_RGBA,
        }
    }
}

/// The texel of a flat tangent-space normal map: the unperturbed normal (0, 0, 1).
pub const FLAT_NORMAL_RGBA: [u8; 4] = [128, 128, 255, 255];

/// How steep a height map's slopes become when it is converted to a normal map: a height step
/// of the full range (0 → 1) across one texel is a slope of this many units per unit.
pub const HEIGHT_MAP_SLOPE_SCALE: f32 = 4.0;

/// One mip level: `width * height * 4` bytes of RGBA8, rows top to bottom, no padding.
#[derive(Debug, Clone, PartialEq)]
pub struct MipLevel {
    pub width: u32,
    pub height: u32,
    pub data: Vec<u8>,
}

/// An RGBA8 texture with its mip chain (`mips[0]` is full size, each next level
/// `max(1, n >> 1)`, down to 1x1).
#[derive(Debug, Clone, PartialEq)]
pub struct TextureData {
    pub width: u32,
    pub height: u32,
    pub color_space: ColorSpace,
    pub mips: Vec<MipLevel>,
    /// The size of the image in the file, before any downscaling to the size limit.
    pub source_size: (u32, u32),
}

fn srgb_to_linear(c: u8) -> f32 {
    let c = f32::from(c) / 255.0;
    if c <= 0.04045 {
        c / 12.92
    } else {
        ((c + 0.055) / 1.055).powf(2.4)
    }
}

fn linear_to_srgb(l: f32) -> u8 {
    let l = l.clamp(0.0, 1.0);
    let s = if l <= 0.003_130_8 {
        l * 12.92
    } else {
        1.055 * l.powf(1.0 / 2.4) - 0.055
    };
    (s * 255.0 + 0.5) as u8
}

/// Box-filters `src` (RGBA8) down to `dw x dh`; every source pixel contributes, also for odd
/// sizes. sRGB colour is averaged in linear light; alpha and linear data directly.
fn downsample(src: &MipLevel, dw: u32, dh: u32, cs: ColorSpace, lut: &[f32; 256]) -> MipLevel {
    let (sw, sh) = (src.width as usize, src.height as usize);
    let (dw_, dh_) = (dw as usize, dh as usize);
    let mut data = Vec::with_capacity(dw_ * dh_ * 4);
    for y in 0..dh_ {
        let (y0, y1) = (y * sh / dh_, ((y + 1) * sh).div_ceil(dh_).min(sh));
        for x in 0..dw_ {
            let (x0, x1) = (x * sw / dw_, ((x + 1) * sw).div_ceil(dw_).min(sw));
            let mut sum = [0f32; 4];
            let mut n = 0f32;
            for sy in y0..y1 {
                for sx in x0..x1 {
                    let i = (sy * sw + sx) * 4;
                    if let Some(px) = src.data.get(i..i + 4) {
                        for c in 0..3 {
                            sum[c] += match cs {
                                ColorSpace::Srgb => lut[px[c] as usize],
                                ColorSpace::Linear => f32::from(px[c]) / 255.0,
                            };
                        }
                        sum[3] += f32::from(px[3]) / 255.0;
                        n += 1.0;
                    }
                }
            }
            let n = n.max(1.0);
            for (c, s) in sum.iter().enumerate() {
                let v = s / n;
                data.push(if c < 3 && cs == ColorSpace::Srgb {
                    linear_to_srgb(v)
                } else {
                    (v.clamp(0.0, 1.0) * 255.0 + 0.5) as u8
                });
            }
        }
    }
    MipLevel {
        width: dw,
        height: dh,
        data,
    }
}

impl TextureData {
    /// A texture from RGBA8 pixels (`width * height * 4` bytes), with its mip chain generated.
    /// Returns `None` when the sizes do not match the data or are zero.
    pub fn from_rgba8(
        width: u32,
        height: u32,
        data: Vec<u8>,
        color_space: ColorSpace,
    ) -> Option<Self> {
        let expected = (width as usize)
            .checked_mul(height as usize)?
            .checked_mul(4)?;
        if width == 0 || height == 0 || data.len() != expected {
            return None;
        }
        let lut: [f32; 256] = std::array::from_fn(|i| srgb_to_linear(i as u8));
        let mut mips = vec![MipLevel {
            width,
            height,
            data,
        }];
        while let Some(last) = mips.last() {
            if last.width == 1 && last.height == 1 {
                break;
            }
            let (dw, dh) = ((last.width >> 1).max(1), (last.height >> 1).max(1));
            let next = downsample(last, dw, dh, color_space, &lut);
            mips.push(next);
        }
        Some(TextureData {
            width,
            height,
            color_space,
            mips,
            source_size: (width, height),
        })
    }

    /// A 1x1 texture of one colour.
    pub fn solid(rgba: [u8; 4], color_space: ColorSpace) -> Self {
        TextureData {
            width: 1,
            height: 1,
            color_space,
            mips: vec![MipLevel {
                width: 1,
                height: 1,
                data: rgba.to_vec(),
            }],
            source_size: (1, 1),
        }
    }

    /// The 1x1 fallback for a role: white diffuse, black specular, black glow.
    pub fn fallback(role: TextureRole) -> Self {
        Self::solid(role.fallback_rgba(), role.color_space())
    }

    /// Drops the texels of every mip level (their memory too), keeping size, colour space and
    /// source size. The renderer calls this after uploading a texture read from a file (one
    /// the file can give back) unless it is listed in `render::RetainCpuData`. Replacing the asset (`Assets::replace`) brings texels back.
    pub fn release_cpu_data(&mut self) {
        self.mips = Vec::new();
    }

    /// Whether the texels were released (a texture always has at least one mip level).
    pub fn is_released(&self) -> bool {
        self.mips.is_empty()
    }

    /// Bytes of texels over every mip level (0 once released).
    pub fn texel_bytes(&self) -> usize {
        self.mips.iter().map(|m| m.data.len()).sum()
    }
}

/// Decodes texture bytes (format sniffed from the bytes). Images larger than `max_dimension` on
/// either side (the GPU's `max_texture_dimension_2d`) are downscaled to fit, keeping the aspect
/// ratio; `image`'s memory limit (512 MiB) still rejects absurd headers before decoding.
pub fn load_texture_bytes(
    path: &Path,
    bytes: &[u8],
    color_space: ColorSpace,
    max_dimension: u32,
) -> Result<TextureData, TextureError> {
    if bytes.is_empty() {
        return Err(TextureError::Empty {
            path: path.to_path_buf(),
        });
    }
    let reader = image::ImageReader::new(Cursor::new(bytes))
        .with_guessed_format()
        .map_err(|source| TextureError::Io {
            path: path.to_path_buf(),
            source,
        })?;
    let img = reader.decode().map_err(|source| TextureError::Decode {
        path: path.to_path_buf(),
        source,
    })?;
    let (w, h) = img.dimensions();
    if w == 0 || h == 0 {
        return Err(TextureError::ZeroSize {
            path: path.to_path_buf(),
            width: w,
            height: h,
        });
    }
    let mut rgba = img.to_rgba8();
    let max_dimension = max_dimension.max(1);
    if w > max_dimension || h > max_dimension {
        let scale = f64::from(max_dimension) / f64::from(w.max(h));
        let nw = ((f64::from(w) * scale) as u32).clamp(1, max_dimension);
        let nh = ((f64::from(h) * scale) as u32).clamp(1, max_dimension);
        log::warn!(
            "{}: {w}x{h} exceeds the limit {max_dimension}; downscaled to {nw}x{nh}",
            path.display()
        );
        rgba = image::imageops::resize(&rgba, nw, nh, image::imageops::FilterType::Triangle);
    }
    let (rw, rh) = rgba.dimensions();
    let mut tex = TextureData::from_rgba8(rw, rh, rgba.into_raw(), color_space).ok_or(
        TextureError::ZeroSize {
            path: path.to_path_buf(),
            width: rw,
            height: rh,
        },
    )?;
    tex.source_size = (w, h);
    Ok(tex)
}

/// Reads and decodes a texture file (see [`load_texture_bytes`]). The file is read through
/// [`read_regular_file`]: a FIFO, a device or a file over [`MAX_TEXTURE_FILE_BYTES`] is an error
/// naming it.
pub fn load_texture(
    path: &Path,
    color_space: ColorSpace,
    max_dimension: u32,
) -> Result<TextureData, TextureError> {
    let bytes = read_regular_file(path, MAX_TEXTURE_FILE_BYTES)?;
    load_texture_bytes(path, &bytes, color_space, max_dimension)
}

/// Whether every texel of the top mip level has equal red, green and blue.
fn is_greyscale(tex: &TextureData) -> bool {
    tex.mips
        .first()
        .is_some_and(|m| m.data.chunks_exact(4).all(|p| p[0] == p[1] && p[1] == p[2]))
}

/// Converts a height map (the red channel of `tex`'s top level, 0 low, 255 high; rows top to
/// bottom) to a tangent-space normal map by central differences, wrapping at the edges as the
/// sampler repeats: `n = normalize(-k·∂h/∂x, -k·∂h/∂y_up, 1)` with `k` =
/// [`HEIGHT_MAP_SLOPE_SCALE`], x along +u and y towards the top of the image. Returns a new
/// linear texture with its mip chain; `None` for a released texture.
pub fn height_to_normal_map(tex: &TextureData) -> Option<TextureData> {
    let top = tex.mips.first()?;
    let (w, h) = (top.width as usize, top.height as usize);
    let height = |x: usize, y: usize| -> f32 {
        top.data
            .get((y * w + x) * 4)
            .map_or(0.0, |&v| f32::from(v) / 255.0)
    };
    let mut data = Vec::with_capacity(w * h * 4);
    for y in 0..h {
        for x in 0..w {
            let dx = (height((x + 1) % w, y) - height((x + w - 1) % w, y)) * 0.5;
            // Image rows go down; the tangent frame's y goes up.
            let dy_up = (height(x, (y + h - 1) % h) - height(x, (y + 1) % h)) * 0.5;
            let n = glam::Vec3::new(
                -HEIGHT_MAP_SLOPE_SCALE * dx,
                -HEIGHT_MAP_SLOPE_SCALE * dy_up,
                1.0,
            )
            .normalize();
            let enc = |c: f32| (c * 127.0 + 128.0).round().clamp(0.0, 255.0) as u8;
            data.extend_from_slice(&[enc(n.x), enc(n.y), enc(n.z), 255]);
        }
    }
    let mut out = TextureData::from_rgba8(top.width, top.height, data, ColorSpace::Linear)?;
    out.source_size = tex.source_size;
    Some(out)
}

/// Reads a texture for `role` (see [`load_texture`]) in the role's colour space. For
/// [`TextureRole::Normal`] a greyscale image is a height (bump) map: it is converted to a
/// tangent-space normal map with [`height_to_normal_map`], and the conversion is logged.
pub fn load_texture_for_role(
    path: &Path,
    role: TextureRole,
    max_dimension: u32,
) -> Result<TextureData, TextureError> {
    let tex = load_texture(path, role.color_space(), max_dimension)?;
    if role == TextureRole::Normal
        && is_greyscale(&tex)
        && let Some(converted) = height_to_normal_map(&tex)
    {
        log::info!(
            "{}: greyscale bump map converted to a tangent-space normal map",
            path.display()
        );
        return Ok(converted);
    }
    Ok(tex)
}

/// Loads a texture for `role`, or its fallback (white diffuse, black specular, black glow) with
/// the error that caused it. Prefer [`super::Assets::load_texture`], which also warns only once
/// per path.
pub fn load_texture_or_fallback(
    path: &Path,
    role: TextureRole,
    max_dimension: u32,
) -> (TextureData, Option<TextureError>) {
    match load_texture_for_role(path, role, max_dimension) {
        Ok(t) => (t, None),
        Err(e) => (TextureData::fallback(role), Some(e)),
    }
}

#[cfg(test)]
mod tests {
    #![allow(clippy::unwrap_used)]
    use super::*;

    fn png(img: image::DynamicImage) -> Vec<u8> {
        let mut out = Vec::new();
        img.write_to(&mut Cursor::new(&mut out), image::ImageFormat::Png)
            .unwrap();
        out
    }

    #[test]
    fn png_named_jpg_is_sniffed_from_the_bytes() {
        let bytes = png(image::DynamicImage::ImageRgb8(image::RgbImage::from_pixel(
            2,
            2,
            image::Rgb([10, 20, 30]),
        )));
        let t = load_texture_bytes(Path::new("wrong.jpg"), &bytes, ColorSpace::Srgb, 64).unwrap();
        assert_eq!(&t.mips[0].data[..4], &[10, 20, 30, 255]);
    }

    #[test]
    fn grey_stays_grey_and_sixteen_bit_becomes_eight() {
        let bytes = png(image::DynamicImage::ImageLuma8(
            image::GrayImage::from_pixel(1, 1, image::Luma([77])),
        ));
        let t = load_texture_bytes(Path::new("g.png"), &bytes, ColorSpace::Linear, 64).unwrap();
        assert_eq!(
            t.mips[0].data,
            vec![77, 77, 77, 255],
            "grey must not turn red"
        );
        let img16 = image::ImageBuffer::<image::Rgba<u16>, _>::from_pixel(
            1,
            1,
            image::Rgba([65535, 0, 32896, 65535]),
        );
        let bytes = png(image::DynamicImage::ImageRgba16(img16));
        let t = load_texture_bytes(Path::new("h.png"), &bytes, ColorSpace::Linear, 64).unwrap();
        assert_eq!(t.mips[0].data, vec![255, 0, 128, 255]);
    }

    #[test]
    fn odd_size_gets_full_mip_chain() {
        let t = TextureData::from_rgba8(3, 5, vec![200; 3 * 5 * 4], ColorSpace::Srgb).unwrap();
        let sizes: Vec<(u32, u32)> = t.mips.iter().map(|m| (m.width, m.height)).collect();
        assert_eq!(sizes, vec![(3, 5), (1, 2), (1, 1)]);
        assert!(
            t.mips
                .iter()
                .all(|m| m.data.len() == (m.width * m.height * 4) as usize)
        );
        assert_eq!(
            t.mips[2].data,
            vec![200; 4],
            "a flat image stays flat in every level"
        );
    }

    #[test]
    fn srgb_mips_average_in_linear_light() {
        let t = TextureData::from_rgba8(
            2,
            1,
            vec![0, 0, 0, 255, 255, 255, 255, 255],
            ColorSpace::Srgb,
        )
        .unwrap();
        assert_eq!(
            t.mips[1].data[0], 188,
            "mid-grey in linear light is sRGB 188"
        );
        let l = TextureData::from_rgba8(
            2,
            1,
            vec![0, 0, 0, 255, 255, 255, 255, 255],
            ColorSpace::Linear,
        )
        .unwrap();
        assert_eq!(l.mips[1].data[0], 128);
    }

    #[test]
    fn empty_and_truncated_files_are_errors_naming_the_path() {
        let e = load_texture_bytes(Path::new("empty.png"), &[], ColorSpace::Srgb, 64).unwrap_err();
        assert!(e.to_string().contains("empty.png"), "{e}");
        let bytes = png(image::DynamicImage::ImageRgb8(image::RgbImage::new(8, 8)));
        let e = load_texture_bytes(
            Path::new("cut.png"),
            &bytes[..bytes.len() / 2],
            ColorSpace::Srgb,
            64,
        )
        .unwrap_err();
        assert!(e.to_string().contains("cut.png"), "{e}");
        let (fallback, err) =
            load_texture_or_fallback(Path::new("/nonexistent/x.png"), TextureRole::Glow, 64);
        assert!(err.unwrap().to_string().contains("/nonexistent/x.png"));
        assert_eq!(fallback, TextureData::fallback(TextureRole::Glow));
    }

    #[test]
    fn over_limit_texture_is_downscaled_to_fit() {
        let bytes = png(image::DynamicImage::ImageRgb8(image::RgbImage::new(300, 1)));
        let t = load_texture_bytes(Path::new("wide.png"), &bytes, ColorSpace::Srgb, 128).unwrap();
        assert_eq!((t.width, t.height), (128, 1));
        assert_eq!(t.source_size, (300, 1));
    }

    #[test]
    fn roles_have_the_documented_colour_spaces_and_fallbacks() {
        assert_eq!(TextureRole::Diffuse.color_space(), ColorSpace::Srgb);
        assert_eq!(TextureRole::Glow.color_space(), ColorSpace::Srgb);
        assert_eq!(TextureRole::Specular.color_space(), ColorSpace::Linear);
        assert_eq!(
            TextureData::fallback(TextureRole::Diffuse).mips[0].data,
            vec![255; 4]
        );
    }

    #[test]
    fn greyscale_normal_map_is_converted_from_heights_and_colour_is_kept() {
        let dir = tempfile::tempdir().unwrap();
        // Height rises towards +u (left to right): the normal leans towards -u, not up or down.
        let ramp = image::GrayImage::from_fn(8, 8, |x, _| image::Luma([(x * 20) as u8]));
        let grey = dir.path().join("h.png");
        std::fs::write(&grey, png(image::DynamicImage::ImageLuma8(ramp))).unwrap();
        let t = load_texture_for_role(&grey, TextureRole::Normal, 64).unwrap();
        assert_eq!(t.color_space, ColorSpace::Linear);
        let px = &t.mips[0].data[(3 * 8 + 3) * 4..(3 * 8 + 3) * 4 + 4];
        assert!(px[0] < 120, "leans to -u: {px:?}");
        assert!(
            (i32::from(px[1]) - 128).abs() <= 1,
            "no tilt along v: {px:?}"
        );
        assert!(px[2] > 200, "mostly out of the surface: {px:?}");
        // Higher towards the top of the image: the normal leans down the image.
        let rows = image::GrayImage::from_fn(8, 8, |_, y| image::Luma([(200 - y * 20) as u8]));
        std::fs::write(&grey, png(image::DynamicImage::ImageLuma8(rows))).unwrap();
        let t = load_texture_for_role(&grey, TextureRole::Normal, 64).unwrap();
        let px = &t.mips[0].data[(3 * 8 + 3) * 4..(3 * 8 + 3) * 4 + 4];
        assert!(px[1] < 120, "rises towards the top: leans down: {px:?}");
        // A colour image is taken as a normal map as it is.
        let colour = image::RgbImage::from_pixel(4, 4, image::Rgb([100, 150, 240]));
        let cpath = dir.path().join("n.png");
        std::fs::write(&cpath, png(image::DynamicImage::ImageRgb8(colour))).unwrap();
        let t = load_texture_for_role(&cpath, TextureRole::Normal, 64).unwrap();
        assert_eq!(&t.mips[0].data[..4], &[100, 150, 240, 255]);
        assert_eq!(
            TextureData::fallback(TextureRole::Normal).mips[0].data,
            FLAT_NORMAL_RGBA
        );
    }
}
