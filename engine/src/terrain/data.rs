//! [`TerrainData`]: a square heightfield with its colour and normal maps, as loaded from a
//! terrain descriptor (`docs`: the terrain file format), and the world-space height query.
//!
//! Sample (i, j): column i along +X, row j along +Z, row 0 at the field's minimum-Z edge.
//! Local coordinates put the field's centre at the origin: sample (i, j) lies at
//! x = -size/2 + i·size/(side-1), z = -size/2 + j·size/(side-1), y = height·height_scale.
//! A [`Terrain`](super::Terrain) places it in the world by its entity's translation.
use super::error::TerrainError;
use crate::assets::io::{MAX_TEXT_FILE_BYTES, MAX_TEXTURE_FILE_BYTES, read_regular_file};
use crate::assets::{ColorSpace, TextureData, load_texture};
use crate::ron_file::{RonFileError, RonText};
use glam::{Vec2, Vec3};
use serde::Deserialize;
use std::path::{Path, PathBuf};

/// The largest heightfield side accepted: 2^12 + 1 samples (a 64 MiB R32Float texture; one
/// more doubling would exceed wgpu's default `max_texture_dimension_2d`, 8192).
pub const MAX_SIDE: u32 = 4097;

/// The largest colour or normal map side kept (larger maps are downscaled on load).
const MAX_MAP_SIDE: u32 = 8192;

/// The terrain descriptor, `terrain.ron` (every field required, unknown fields an error).
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TerrainDescriptor {
    /// 16-bit greyscale PNG of (2^n + 1)² samples, relative to the descriptor.
    pub height: PathBuf,
    /// 8-bit sRGB colour map, stretched edge to edge.
    pub color: PathBuf,
    /// 8-bit linear normal map (rgb = n·0.5 + 0.5, x east, y up, z north), edge to edge.
    pub normal: PathBuf,
    /// World extent along X and Z (> 0, finite).
    pub size: f32,
    /// World height of sample value 65535 (>= 0, finite).
    pub height_scale: f32,
}

/// A loaded terrain: heights (0..1, row-major, `side`² of them) and maps. Written by
/// [`TerrainData::load`] or built in code with [`TerrainData::from_heights`]; read by the
/// terrain pass (which uploads heights and maps) and by [`TerrainData::height_at`].
#[derive(Debug, Clone)]
pub struct TerrainData {
    /// Samples per side, 2^n + 1 (n >= 2).
    pub side: u32,
    /// `side * side` heights in 0..1, row j (along +Z) after row j-1.
    pub heights: Vec<f32>,
    /// World extent along X and along Z.
    pub size: f32,
    /// World height of height 1.
    pub height_scale: f32,
    /// The colour map (sRGB); `None`: white.
    pub color: Option<TextureData>,
    /// The terrain-space normal map (linear); `None`: normals from the heights.
    pub normal: Option<TextureData>,
    /// The files it was loaded from: the descriptor, then the height, colour and normal
    /// images (empty when built in code). Hot reload watches them.
    pub sources: Vec<PathBuf>,
}

/// Whether `side` is 2^n + 1 with n >= 2 (at least 4 quads a side, the smallest patch).
pub fn is_valid_side(side: u32) -> bool {
    side >= 5 && (side - 1).is_power_of_two()
}

impl TerrainData {
    /// A terrain from heights in 0..1 (row-major, `side`² values), with no maps.
    pub fn from_heights(
        side: u32,
        heights: Vec<f32>,
        size: f32,
        height_scale: f32,
    ) -> Result<Self, TerrainError> {
        check_field(None, side, heights.len(), size, height_scale)?;
        Ok(Self {
            side,
            heights,
            size,
            height_scale,
            color: None,
            normal: None,
            sources: Vec::new(),
        })
    }

    /// A terrain sampled from `f(x, z) -> height in 0..1` over local coordinates.
    pub fn from_fn(
        side: u32,
        size: f32,
        height_scale: f32,
        f: impl Fn(f32, f32) -> f32,
    ) -> Result<Self, TerrainError> {
        let n = side as usize;
        let step = size / (side.max(2) - 1) as f32;
        let mut heights = Vec::with_capacity(n * n);
        for j in 0..n {
            for i in 0..n {
                let x = -size * 0.5 + i as f32 * step;
                let z = -size * 0.5 + j as f32 * step;
                heights.push(f(x, z).clamp(0.0, 1.0));
            }
        }
        Self::from_heights(side, heights, size, height_scale)
    }

    /// Reads the descriptor at `path`, its 16-bit height PNG and its colour and normal maps
    /// (paths relative to the descriptor). Every error names the file (and the line for the
    /// descriptor): missing or unreadable files, RON errors, a height image that is not
    /// 16-bit greyscale, not square or not (2^n + 1) samples a side, a bad `size` or
    /// `height_scale`.
    pub fn load(path: &Path) -> Result<Self, TerrainError> {
        let bytes = read_regular_file(path, MAX_TEXT_FILE_BYTES)?;
        let text = String::from_utf8(bytes).map_err(|_| TerrainError::NotUtf8 {
            path: path.to_path_buf(),
        })?;
        let file = RonText::new(path, &text);
        let desc: TerrainDescriptor = file.parse_with(ron::Options::default())?;
        if !(desc.size.is_finite() && desc.size > 0.0) {
            return Err(file
                .invalid(
                    "size",
                    format!("size must be a finite number > 0, got {}", desc.size),
                )
                .into());
        }
        if !(desc.height_scale.is_finite() && desc.height_scale >= 0.0) {
            return Err(file
                .invalid(
                    "height_scale",
                    format!(
                        "height_scale must be a finite number >= 0, got {}",
                        desc.height_scale
                    ),
                )
                .into());
        }
        let dir = path.parent().unwrap_or(Path::new("."));
        let height_path = dir.join(&desc.height);
        let color_path = dir.join(&desc.color);
        let normal_path = dir.join(&desc.normal);
        let (side, heights) = load_heights(&height_path)?;
        let color =
            load_texture(&color_path, ColorSpace::Srgb, MAX_MAP_SIDE).map_err(TerrainError::Map)?;
        let normal = load_texture(&normal_path, ColorSpace::Linear, MAX_MAP_SIDE)
            .map_err(TerrainError::Map)?;
        Ok(Self {
            side,
            heights,
            size: desc.size,
            height_scale: desc.height_scale,
            color: Some(color),
            normal: Some(normal),
            sources: vec![path.to_path_buf(), height_path, color_path, normal_path],
        })
    }

    /// World distance between two neighbouring samples.
    pub fn spacing(&self) -> f32 {
        self.size / (self.side - 1) as f32
    }

    /// Height (0..1) of sample (i, j), clamped to the field.
    pub fn sample(&self, i: i64, j: i64) -> f32 {
        let last = i64::from(self.side) - 1;
        let (i, j) = (i.clamp(0, last) as usize, j.clamp(0, last) as usize);
        self.heights
            .get(j * self.side as usize + i)
            .copied()
            .unwrap_or(0.0)
    }

    /// Local height (world units above the terrain's origin) at sample-space position `p`
    /// (column, row; fractional), bilinear over the four samples around it, clamped to the
    /// field at its borders. `shaders/terrain.wgsl` (`height_at_sample`) evaluates the same
    /// formula on the GPU, operation for operation.
    pub fn height_at_sample(&self, p: Vec2) -> f32 {
        let last = (self.side - 1) as f32;
        let p = p.clamp(Vec2::ZERO, Vec2::splat(last));
        let base = p.floor().min(Vec2::splat(last - 1.0));
        let f = p - base;
        let (i, j) = (base.x as i64, base.y as i64);
        let h00 = self.sample(i, j);
        let h10 = self.sample(i + 1, j);
        let h01 = self.sample(i, j + 1);
        let h11 = self.sample(i + 1, j + 1);
        let h0 = h00 + (h10 - h00) * f.x;
        let h1 = h01 + (h11 - h01) * f.x;
        (h0 + (h1 - h0) * f.y) * self.height_scale
    }

    /// Sample-space position (column, row) of local coordinates (x, z).
    pub fn sample_from_local(&self, x: f32, z: f32) -> Vec2 {
        (Vec2::new(x, z) + Vec2::splat(self.size * 0.5)) / self.spacing()
    }

    /// Local height at local (x, z) (the field centred on the origin), bilinear; `None`
    /// outside the field (borders included).
    pub fn height_at(&self, x: f32, z: f32) -> Option<f32> {
        let half = self.size * 0.5;
        if !(x >= -half && x <= half && z >= -half && z <= half) {
            return None;
        }
        Some(self.height_at_sample(self.sample_from_local(x, z)))
    }

    /// Unit normal at local (x, z) from central differences of [`Self::height_at_sample`]
    /// one sample apart; `None` outside the field.
    pub fn normal_at(&self, x: f32, z: f32) -> Option<Vec3> {
        self.height_at(x, z)?;
        let p = self.sample_from_local(x, z);
        let dx = self.height_at_sample(p + Vec2::X) - self.height_at_sample(p - Vec2::X);
        let dz = self.height_at_sample(p + Vec2::Y) - self.height_at_sample(p - Vec2::Y);
        let s = 2.0 * self.spacing();
        Some(Vec3::new(-dx / s, 1.0, -dz / s).normalize_or(Vec3::Y))
    }

    /// Bytes of the CPU copy (heights and maps).
    pub fn cpu_bytes(&self) -> usize {
        self.heights.len() * 4
            + self.color.as_ref().map_or(0, TextureData::texel_bytes)
            + self.normal.as_ref().map_or(0, TextureData::texel_bytes)
    }
}

fn check_field(
    path: Option<&Path>,
    side: u32,
    len: usize,
    size: f32,
    height_scale: f32,
) -> Result<(), TerrainError> {
    let path = path.map_or_else(|| PathBuf::from("<heights>"), Path::to_path_buf);
    if !is_valid_side(side) || side > MAX_SIDE {
        return Err(TerrainError::BadSide { path, side });
    }
    if len != side as usize * side as usize {
        return Err(TerrainError::BadHeightCount {
            path,
            expected: side as usize * side as usize,
            got: len,
        });
    }
    if !(size.is_finite() && size > 0.0 && height_scale.is_finite() && height_scale >= 0.0) {
        return Err(RonFileError::Invalid {
            path,
            line: 1,
            message: format!("size ({size}) must be > 0 and height_scale ({height_scale}) >= 0"),
        }
        .into());
    }
    Ok(())
}

/// Reads a 16-bit greyscale PNG of (2^n + 1)² samples into heights 0..1.
fn load_heights(path: &Path) -> Result<(u32, Vec<f32>), TerrainError> {
    let bytes = read_regular_file(path, MAX_TEXTURE_FILE_BYTES)?;
    let decoder =
        image::ImageReader::with_format(std::io::Cursor::new(&bytes), image::ImageFormat::Png);
    let img = decoder.decode().map_err(|source| TerrainError::Decode {
        path: path.to_path_buf(),
        source,
    })?;
    let (w, h) = (img.width(), img.height());
    let image::DynamicImage::ImageLuma16(luma) = img else {
        return Err(TerrainError::NotLuma16 {
            path: path.to_path_buf(),
            found: format!("{:?}", img.color()),
        });
    };
    if w != h {
        return Err(TerrainError::NotSquare {
            path: path.to_path_buf(),
            width: w,
            height: h,
        });
    }
    if !is_valid_side(w) || w > MAX_SIDE {
        return Err(TerrainError::BadSide {
            path: path.to_path_buf(),
            side: w,
        });
    }
    let heights = luma
        .into_raw()
        .into_iter()
        .map(|v| f32::from(v) / 65535.0)
        .collect();
    Ok((w, heights))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn write_png16(path: &Path, w: u32, h: u32, f: impl Fn(u32, u32) -> u16) {
        let img = image::ImageBuffer::<image::Luma<u16>, Vec<u16>>::from_fn(w, h, |x, y| {
            image::Luma([f(x, y)])
        });
        img.save(path).expect("write test png");
    }

    fn write_rgb(path: &Path) {
        let img = image::RgbImage::from_pixel(4, 4, image::Rgb([128, 255, 128]));
        img.save(path).expect("write test png");
    }

    fn descriptor(dir: &Path, extra: &str) -> PathBuf {
        let p = dir.join("terrain.ron");
        std::fs::write(
            &p,
            format!(
                "(\n    height: \"height.png\",\n    color: \"color.png\",\n    normal: \
                 \"normal.png\",\n    size: 64.0,\n    height_scale: 10.0,{extra}\n)\n"
            ),
        )
        .expect("write descriptor");
        p
    }

    fn folder(side: u32) -> tempfile::TempDir {
        let dir = tempfile::tempdir().expect("tempdir");
        write_png16(&dir.path().join("height.png"), side, side, |x, y| {
            ((x * 1000 + y * 7) % 65536) as u16
        });
        write_rgb(&dir.path().join("color.png"));
        write_rgb(&dir.path().join("normal.png"));
        dir
    }

    #[test]
    fn a_valid_terrain_loads_with_its_samples_in_row_order() {
        let dir = folder(5);
        let t = TerrainData::load(&descriptor(dir.path(), "")).expect("loads");
        assert_eq!(t.side, 5);
        assert_eq!(t.size, 64.0);
        // Sample (i=3, j=2) is column 3 of row 2.
        let expected = (3 * 1000 + 2 * 7) as f32 / 65535.0;
        assert!((t.sample(3, 2) - expected).abs() < 1e-7);
        // Its world position: x = -32 + 3·16, z = -32 + 2·16.
        let h = t.height_at(16.0, 0.0).expect("inside");
        assert!((h - expected * 10.0).abs() < 1e-5, "{h}");
        assert!(t.color.is_some() && t.normal.is_some());
    }

    #[test]
    fn bad_descriptors_and_images_are_errors_naming_the_file() {
        // Not 2^n + 1.
        let dir = folder(6);
        let e = TerrainData::load(&descriptor(dir.path(), "")).expect_err("6 is not 2^n+1");
        assert!(
            e.to_string().contains("height.png") && e.to_string().contains("2^n"),
            "{e}"
        );
        // Not square.
        let dir = folder(5);
        write_png16(&dir.path().join("height.png"), 5, 9, |_, _| 0);
        let e = TerrainData::load(&descriptor(dir.path(), "")).expect_err("not square");
        assert!(e.to_string().contains("square"), "{e}");
        // 8-bit height.
        let dir = folder(5);
        image::GrayImage::new(5, 5)
            .save(dir.path().join("height.png"))
            .expect("write");
        let e = TerrainData::load(&descriptor(dir.path(), "")).expect_err("8-bit");
        assert!(e.to_string().contains("16-bit"), "{e}");
        // Missing colour map.
        let dir = folder(5);
        std::fs::remove_file(dir.path().join("color.png")).expect("rm");
        let e = TerrainData::load(&descriptor(dir.path(), "")).expect_err("missing");
        assert!(e.to_string().contains("color.png"), "{e}");
        // Unknown field: an error on its line.
        let dir = folder(5);
        let e = TerrainData::load(&descriptor(dir.path(), "\n    extra: 1,"))
            .expect_err("unknown field");
        assert!(
            e.to_string().contains("terrain.ron:7"),
            "names the file and line: {e}"
        );
        // Bad size.
        let dir = folder(5);
        let p = dir.path().join("terrain.ron");
        std::fs::write(
            &p,
            "(\n height: \"height.png\",\n color: \"color.png\",\n normal: \"normal.png\",\n \
             size: -1.0,\n height_scale: 1.0,\n)",
        )
        .expect("write");
        let e = TerrainData::load(&p).expect_err("negative size");
        assert!(e.to_string().contains("terrain.ron:5"), "{e}");
    }

    #[test]
    fn height_query_is_bilinear_and_none_outside() {
        // A plane h = (x + z) is reproduced exactly by bilinear interpolation.
        let t = TerrainData::from_fn(9, 8.0, 100.0, |x, z| (x + z + 8.0) / 16.0).expect("field");
        for &(x, z) in &[(0.0, 0.0), (1.3, -2.7), (-4.0, 4.0), (3.99, 0.01)] {
            let h = t.height_at(x, z).expect("inside");
            let expected = (x + z + 8.0) / 16.0 * 100.0;
            assert!((h - expected).abs() < 1e-3, "({x},{z}): {h} vs {expected}");
        }
        assert_eq!(t.height_at(4.01, 0.0), None);
        assert_eq!(t.height_at(0.0, -4.5), None);
        assert_eq!(t.height_at(f32::NAN, 0.0), None);
        let n = t.normal_at(0.5, 0.5).expect("inside");
        let expected = Vec3::new(-100.0 / 16.0, 1.0, -100.0 / 16.0).normalize();
        assert!(n.abs_diff_eq(expected, 1e-4), "{n} vs {expected}");
    }
}
