//! Cubemaps: six square sRGB faces of one size, and the one mapping between a direction and a
//! (face, uv) pair that the GPU's cube sampling uses.
//!
//! The face order and orientation are the D3D / Vulkan ones (layer 0..6 = +X, −X, +Y, −Y, +Z,
//! −Z). Those are defined for a left-handed, +Y up space, which is the engine's: looking along
//! a face's axis from the centre with +Y up (+Z for the ±Y faces), the face's image appears
//! unmirrored, `u` growing to the right and `v` downwards (texel row 0 at the top).
//! [`face_uv_from_direction`] is what a `texture_cube` lookup does; [`direction_from_face_uv`]
//! is its inverse, used to paint a face texel by texel from the direction it shows (so the
//! faces meet without seams).

use std::path::{Path, PathBuf};

use glam::{Vec2, Vec3};

use super::error::CubemapError;
use super::texture::{ColorSpace, TextureData, load_texture};

/// One face of a cube, in GPU layer order.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum CubeFace {
    PosX,
    NegX,
    PosY,
    NegY,
    PosZ,
    NegZ,
}

impl CubeFace {
    /// The six faces in GPU layer order (+X, −X, +Y, −Y, +Z, −Z).
    pub const ALL: [CubeFace; 6] = [
        CubeFace::PosX,
        CubeFace::NegX,
        CubeFace::PosY,
        CubeFace::NegY,
        CubeFace::PosZ,
        CubeFace::NegZ,
    ];

    /// The array layer of this face in a cube texture.
    pub fn layer(self) -> u32 {
        self as u32
    }

    /// The standard file name of this face in a cubemap folder: `px.png`, `nx.png`, `py.png`,
    /// `ny.png`, `pz.png`, `nz.png`.
    pub fn file_name(self) -> &'static str {
        match self {
            CubeFace::PosX => "px.png",
            CubeFace::NegX => "nx.png",
            CubeFace::PosY => "py.png",
            CubeFace::NegY => "ny.png",
            CubeFace::PosZ => "pz.png",
            CubeFace::NegZ => "nz.png",
        }
    }

    /// The face's outward axis, as a unit vector.
    pub fn axis(self) -> Vec3 {
        match self {
            CubeFace::PosX => Vec3::X,
            CubeFace::NegX => Vec3::NEG_X,
            CubeFace::PosY => Vec3::Y,
            CubeFace::NegY => Vec3::NEG_Y,
            CubeFace::PosZ => Vec3::Z,
            CubeFace::NegZ => Vec3::NEG_Z,
        }
    }

    /// A short name for messages: `+X`, `-X`, ...
    pub fn label(self) -> &'static str {
        match self {
            CubeFace::PosX => "+X",
            CubeFace::NegX => "-X",
            CubeFace::PosY => "+Y",
            CubeFace::NegY => "-Y",
            CubeFace::PosZ => "+Z",
            CubeFace::NegZ => "-Z",
        }
    }
}

/// The face a direction points at and where on it, `uv` in `[0, 1]²` (u right, v down), as a
/// `texture_cube` lookup picks them: the axis of largest magnitude chooses the face, then the
/// other two coordinates divided by it give the position (the table "Cube Map Face Selection"
/// of the Vulkan specification; D3D's is the same). An exact tie goes to Z, then Y; the GPU may
/// pick the other face there, which shows the same edge. `None` for a zero or non-finite
/// direction.
pub fn face_uv_from_direction(direction: Vec3) -> Option<(CubeFace, Vec2)> {
    if !direction.is_finite() || direction == Vec3::ZERO {
        return None;
    }
    let Vec3 { x, y, z } = direction;
    let (ax, ay, az) = (x.abs(), y.abs(), z.abs());
    // (face, sc, tc, |major axis|), the table of the Vulkan spec ("Cube Map Face Selection").
    let (face, sc, tc, ma) = if az >= ax && az >= ay {
        if z >= 0.0 {
            (CubeFace::PosZ, x, -y, az)
        } else {
            (CubeFace::NegZ, -x, -y, az)
        }
    } else if ay >= ax {
        if y >= 0.0 {
            (CubeFace::PosY, x, z, ay)
        } else {
            (CubeFace::NegY, x, -z, ay)
        }
    } else if x >= 0.0 {
        (CubeFace::PosX, -z, -y, ax)
    } else {
        (CubeFace::NegX, z, -y, ax)
    };
    Some((face, Vec2::new(sc / ma + 1.0, tc / ma + 1.0) * 0.5))
}

/// The unit direction that shows at `uv` (`[0, 1]²`, u right, v down) on `face`: the inverse
/// of [`face_uv_from_direction`]. Texel `(i, j)` of an `n`×`n` face shows the direction at
/// `uv = ((i + 0.5) / n, (j + 0.5) / n)`.
pub fn direction_from_face_uv(face: CubeFace, uv: Vec2) -> Vec3 {
    let (sc, tc) = (uv.x * 2.0 - 1.0, uv.y * 2.0 - 1.0);
    let d = match face {
        CubeFace::PosX => Vec3::new(1.0, -tc, -sc),
        CubeFace::NegX => Vec3::new(-1.0, -tc, sc),
        CubeFace::PosY => Vec3::new(sc, 1.0, tc),
        CubeFace::NegY => Vec3::new(sc, -1.0, -tc),
        CubeFace::PosZ => Vec3::new(sc, -tc, 1.0),
        CubeFace::NegZ => Vec3::new(-sc, -tc, -1.0),
    };
    d.normalize()
}

/// A cubemap on the CPU: six square sRGB faces of one size, each with its mip chain, in GPU
/// layer order (see [`CubeFace::ALL`]). Loaded by [`load_cubemap`] or [`load_cubemap_folder`]
/// (scene loading), stored in [`Assets<CubemapData>`](super::Assets), uploaded by the renderer's
/// skybox pass.
#[derive(Debug, Clone, PartialEq)]
pub struct CubemapData {
    /// Side of every face, in texels.
    pub size: u32,
    /// The faces, in [`CubeFace::ALL`] order.
    pub faces: [TextureData; 6],
    /// The files the faces were read from (empty for a cubemap made in code).
    pub sources: Vec<PathBuf>,
}

impl CubemapData {
    /// A cubemap from six faces (in [`CubeFace::ALL`] order); `None` when they are not all
    /// square and of one size. `sources` is left empty.
    pub fn from_faces(faces: [TextureData; 6]) -> Option<Self> {
        let size = faces[0].width;
        faces
            .iter()
            .all(|f| f.width == size && f.height == size && size > 0)
            .then_some(Self {
                size,
                faces,
                sources: Vec::new(),
            })
    }

    /// A cubemap of `size`×`size` faces whose texel colours (sRGB bytes, RGBA) come from
    /// `color(face, direction)`, the direction being the one the texel shows.
    pub fn from_fn(size: u32, mut color: impl FnMut(CubeFace, Vec3) -> [u8; 4]) -> Option<Self> {
        if size == 0 {
            return None;
        }
        let n = size as usize;
        let faces = CubeFace::ALL.map(|face| {
            let mut data = Vec::with_capacity(n * n * 4);
            for j in 0..n {
                for i in 0..n {
                    let uv = Vec2::new((i as f32 + 0.5) / n as f32, (j as f32 + 0.5) / n as f32);
                    data.extend(color(face, direction_from_face_uv(face, uv)));
                }
            }
            TextureData::from_rgba8(size, size, data, ColorSpace::Srgb)
        });
        let [a, b, c, d, e, f] = faces;
        Self::from_faces([a?, b?, c?, d?, e?, f?])
    }

    /// Drops the texels of every face (after the GPU copy is made).
    pub fn release_cpu_data(&mut self) {
        for f in &mut self.faces {
            f.release_cpu_data();
        }
    }

    /// Whether the texels were released.
    pub fn is_released(&self) -> bool {
        self.faces.iter().any(TextureData::is_released)
    }

    /// Bytes of texels over every face and mip level (0 once released).
    pub fn texel_bytes(&self) -> usize {
        self.faces.iter().map(TextureData::texel_bytes).sum()
    }
}

/// Loads six face files (in [`CubeFace::ALL`] order: +X, −X, +Y, −Y, +Z, −Z) as sRGB. Every
/// error names the file: a missing or broken face, a face that is not square, or one whose size
/// differs from the +X face's. Faces larger than `max_dimension` are downscaled to it (all the
/// same way, so they stay one size).
pub fn load_cubemap(paths: &[PathBuf; 6], max_dimension: u32) -> Result<CubemapData, CubemapError> {
    let mut faces = Vec::with_capacity(6);
    let mut size = None;
    for (face, path) in CubeFace::ALL.into_iter().zip(paths) {
        let texture = load_texture(path, ColorSpace::Srgb, max_dimension).map_err(|source| {
            CubemapError::Face {
                face: face.label(),
                source,
            }
        })?;
        let (w, h) = texture.source_size;
        if w != h {
            return Err(CubemapError::NotSquare {
                path: path.clone(),
                width: w,
                height: h,
            });
        }
        let (first, expected) = *size.get_or_insert((&paths[0], w));
        if w != expected {
            return Err(CubemapError::SizeMismatch {
                path: path.clone(),
                size: w,
                first: first.clone(),
                expected,
            });
        }
        faces.push(texture);
    }
    let faces: [TextureData; 6] = faces.try_into().map_err(|_| CubemapError::Incomplete {
        path: paths[0].clone(),
    })?;
    let mut cubemap = CubemapData::from_faces(faces).ok_or_else(|| CubemapError::Incomplete {
        path: paths[0].clone(),
    })?;
    cubemap.sources = paths.to_vec();
    Ok(cubemap)
}

/// The six face paths of a cubemap folder: `dir/px.png`, `dir/nx.png`, ... (see
/// [`CubeFace::file_name`]).
pub fn cubemap_folder_paths(dir: &Path) -> [PathBuf; 6] {
    CubeFace::ALL.map(|f| dir.join(f.file_name()))
}

/// Loads the cubemap folder `dir` (the six standard names, see [`cubemap_folder_paths`]).
pub fn load_cubemap_folder(dir: &Path, max_dimension: u32) -> Result<CubemapData, CubemapError> {
    load_cubemap(&cubemap_folder_paths(dir), max_dimension)
}

#[cfg(test)]
mod tests {
    #![allow(clippy::unwrap_used)]
    use super::*;

    #[test]
    fn each_axis_lands_in_the_centre_of_its_own_face() {
        for face in CubeFace::ALL {
            let (got, uv) = face_uv_from_direction(face.axis()).unwrap();
            assert_eq!(got, face, "{} must select its own face", face.label());
            assert_eq!(uv, Vec2::splat(0.5), "{} lands in the centre", face.label());
        }
    }

    /// The Vulkan/D3D table, spelled out per face: where "right" (u = 1) and "down" (v = 1)
    /// point for an observer inside the cube looking along the face's axis, in the engine's
    /// left-handed +Y-up space. right = up × forward (left-handed), down = −up.
    #[test]
    fn faces_are_unmirrored_seen_from_inside_in_a_left_handed_space() {
        for face in CubeFace::ALL {
            let forward = face.axis();
            let up = match face {
                CubeFace::PosY => Vec3::NEG_Z,
                CubeFace::NegY => Vec3::Z,
                _ => Vec3::Y,
            };
            let right = up.cross(forward);
            let at = |d: Vec3| face_uv_from_direction(forward + 0.5 * d).unwrap();
            let (f, uv) = at(right);
            assert_eq!(
                (f, uv),
                (face, Vec2::new(0.75, 0.5)),
                "{} right",
                face.label()
            );
            let (f, uv) = at(-up);
            assert_eq!(
                (f, uv),
                (face, Vec2::new(0.5, 0.75)),
                "{} down",
                face.label()
            );
        }
        // The spec's own rows, for two faces: +X has sc = -z, tc = -y; -Y has sc = x, tc = -z.
        let (f, uv) = face_uv_from_direction(Vec3::new(1.0, 0.5, -0.5)).unwrap();
        assert_eq!((f, uv), (CubeFace::PosX, Vec2::new(0.75, 0.25)));
        let (f, uv) = face_uv_from_direction(Vec3::new(0.5, -1.0, 0.5)).unwrap();
        assert_eq!((f, uv), (CubeFace::NegY, Vec2::new(0.75, 0.25)));
    }

    #[test]
    fn direction_from_face_uv_inverts_the_lookup_on_every_face() {
        for face in CubeFace::ALL {
            for (u, v) in [(0.5, 0.5), (0.1, 0.2), (0.9, 0.7), (0.01, 0.99)] {
                let d = direction_from_face_uv(face, Vec2::new(u, v));
                assert!((d.length() - 1.0).abs() < 1e-5);
                let (f, uv) = face_uv_from_direction(d).unwrap();
                assert_eq!(f, face, "({u}, {v}) on {}", face.label());
                assert!(
                    (uv - Vec2::new(u, v)).abs().max_element() < 1e-5,
                    "({u}, {v}) on {} came back as {uv}",
                    face.label()
                );
            }
        }
    }

    /// Two texels side by side across a face edge show neighbouring directions, so painting
    /// from the direction gives seamless edges.
    #[test]
    fn texels_across_a_face_edge_show_neighbouring_directions() {
        let n = 64.0;
        let edge = |face, u: f32, v: f32| direction_from_face_uv(face, Vec2::new(u, v));
        // +Z's right edge meets +X's left edge (both at x = z).
        let a = edge(CubeFace::PosZ, 1.0 - 0.5 / n, 0.5);
        let b = edge(CubeFace::PosX, 0.5 / n, 0.5);
        assert!(a.angle_between(b) < 2.5 / n, "+Z|+X: {a} vs {b}");
        // +Z's top edge meets +Y's bottom edge.
        let a = edge(CubeFace::PosZ, 0.5, 0.5 / n);
        let b = edge(CubeFace::PosY, 0.5, 1.0 - 0.5 / n);
        assert!(a.angle_between(b) < 2.5 / n, "+Z|+Y: {a} vs {b}");
        // -X's right edge meets +Z's left edge.
        let a = edge(CubeFace::NegX, 1.0 - 0.5 / n, 0.3);
        let b = edge(CubeFace::PosZ, 0.5 / n, 0.3);
        assert!(a.angle_between(b) < 2.5 / n, "-X|+Z: {a} vs {b}");
    }

    #[test]
    fn zero_and_non_finite_directions_select_nothing() {
        assert_eq!(face_uv_from_direction(Vec3::ZERO), None);
        assert_eq!(face_uv_from_direction(Vec3::new(f32::NAN, 0.0, 1.0)), None);
    }

    fn write_png(path: &Path, w: u32, h: u32) {
        image::RgbImage::from_pixel(w, h, image::Rgb([9, 9, 9]))
            .save(path)
            .unwrap();
    }

    #[test]
    fn a_folder_of_six_faces_loads_in_layer_order() {
        let dir = tempfile::tempdir().unwrap();
        for (i, face) in CubeFace::ALL.into_iter().enumerate() {
            let c = 40 * i as u8;
            image::RgbImage::from_pixel(4, 4, image::Rgb([c, 0, 0]))
                .save(dir.path().join(face.file_name()))
                .unwrap();
        }
        let cube = load_cubemap_folder(dir.path(), 64).unwrap();
        assert_eq!(cube.size, 4);
        for (i, face) in cube.faces.iter().enumerate() {
            assert_eq!(
                face.mips[0].data[0],
                40 * i as u8,
                "face {i} in layer order"
            );
            assert_eq!(face.mips.len(), 3, "4, 2, 1");
        }
        assert_eq!(cube.sources[5], dir.path().join("nz.png"));
    }

    #[test]
    fn bad_folders_are_errors_naming_the_file() {
        let dir = tempfile::tempdir().unwrap();
        for face in CubeFace::ALL {
            write_png(&dir.path().join(face.file_name()), 4, 4);
        }
        std::fs::remove_file(dir.path().join("py.png")).unwrap();
        let e = load_cubemap_folder(dir.path(), 64).unwrap_err().to_string();
        assert!(
            e.contains("py.png") && e.contains("+Y"),
            "missing face: {e}"
        );

        write_png(&dir.path().join("py.png"), 4, 2);
        let e = load_cubemap_folder(dir.path(), 64).unwrap_err().to_string();
        assert!(e.contains("py.png") && e.contains("4x2"), "not square: {e}");

        write_png(&dir.path().join("py.png"), 8, 8);
        let e = load_cubemap_folder(dir.path(), 64).unwrap_err().to_string();
        assert!(
            e.contains("py.png") && e.contains("8x8") && e.contains("px.png"),
            "other size: {e}"
        );
    }

    #[test]
    fn from_fn_paints_each_texel_from_its_direction() {
        let cube = CubemapData::from_fn(8, |_, d| {
            let c = |v: f32| ((v * 0.5 + 0.5) * 255.0) as u8;
            [c(d.x), c(d.y), c(d.z), 255]
        })
        .unwrap();
        // The centre texels of +X are reddest, of -Z least blue.
        let centre = |face: CubeFace| {
            let m = &cube.faces[face.layer() as usize].mips[0];
            let i = (4 * 8 + 4) * 4;
            [m.data[i], m.data[i + 1], m.data[i + 2]]
        };
        assert!(centre(CubeFace::PosX)[0] > 240);
        assert!(centre(CubeFace::NegZ)[2] < 15);
    }
}
