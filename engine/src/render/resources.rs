//! Global render settings and per-frame reports.
use crate::assets::{Handle, MeshData, TextureData};
use bevy_ecs::resource::Resource;
use glam::{Vec3, Vec4};
use std::{fmt, str::FromStr};

/// The scene's one directional light.
///
/// Written by game code; read each frame by the renderer (per-frame bind group).
#[derive(Resource, Debug, Clone, Copy, PartialEq)]
pub struct DirectionalLight {
    /// World-space direction *towards* the light (the seed's `LightDir`); normalised on upload,
    /// a zero or non-finite vector falls back to the default.
    pub direction: Vec3,
    /// Linear colour (`col_Light`).
    pub color: Vec3,
}

impl Default for DirectionalLight {
    fn default() -> Self {
        Self {
            direction: Vec3::new(0.4, 1.0, -0.6).normalize(),
            color: Vec3::ONE,
        }
    }
}

impl DirectionalLight {
    /// The unit direction towards the light, never NaN.
    pub fn unit_direction(&self) -> Vec3 {
        self.direction
            .try_normalize()
            .unwrap_or_else(|| Self::default().direction)
    }
}

/// The ambient light colour (`col_LightAmbient`), linear.
#[derive(Resource, Debug, Clone, Copy, PartialEq)]
pub struct AmbientLight {
    /// Linear colour.
    pub color: Vec3,
}

impl Default for AmbientLight {
    fn default() -> Self {
        Self { color: Vec3::ONE }
    }
}

/// The colour the world pass clears to, linear RGBA.
#[derive(Resource, Debug, Clone, Copy, PartialEq)]
pub struct ClearColor(pub Vec4);

impl Default for ClearColor {
    fn default() -> Self {
        Self(Vec4::new(0.005, 0.006, 0.012, 1.0))
    }
}

/// What the fragment shader outputs: the lit result, an input, or one Phong term alone.
/// Changeable at run time; the names are the command line's.
#[derive(Resource, Debug, Clone, Copy, PartialEq, Eq, Hash, Default)]
#[repr(u32)]
pub enum DebugView {
    /// The full Phong result.
    #[default]
    Lit = 0,
    /// Geometric world normal (without the normal map) as colour, `n × 0.5 + 0.5`.
    Normals = 1,
    /// Texture coordinates as red and green.
    Texcoords = 2,
    /// `fract` of the world position (a 1-unit grid of colour ramps).
    WorldPosition = 3,
    /// Distance from the eye `d`, as grey `d / (1 + d)`.
    Depth = 4,
    /// The diffuse term alone.
    Diffuse = 5,
    /// The specular term alone.
    Specular = 6,
    /// The ambient term alone.
    Ambient = 7,
    /// The glow term alone.
    Glow = 8,
    /// The normal the lighting uses (bent by the material's normal map) as colour,
    /// `n × 0.5 + 0.5`.
    NormalMapped = 9,
}

impl DebugView {
    /// Every view, in shader-index order.
    pub const ALL: [DebugView; 10] = [
        DebugView::Lit,
        DebugView::Normals,
        DebugView::Texcoords,
        DebugView::WorldPosition,
        DebugView::Depth,
        DebugView::Diffuse,
        DebugView::Specular,
        DebugView::Ambient,
        DebugView::Glow,
        DebugView::NormalMapped,
    ];

    /// The command-line name.
    pub fn name(self) -> &'static str {
        match self {
            DebugView::Lit => "lit",
            DebugView::Normals => "normals",
            DebugView::Texcoords => "texcoords",
            DebugView::WorldPosition => "world-position",
            DebugView::Depth => "depth",
            DebugView::Diffuse => "diffuse",
            DebugView::Specular => "specular",
            DebugView::Ambient => "ambient",
            DebugView::Glow => "glow",
            DebugView::NormalMapped => "normal-mapped",
        }
    }

    /// The value the shader switches on.
    pub fn to_shader_index(self) -> u32 {
        self as u32
    }
}

impl fmt::Display for DebugView {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

/// An unknown debug view name.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[error(
    "unknown debug view `{name}`; expected one of lit, normals, texcoords, world-position, depth, diffuse, specular, ambient, glow, normal-mapped"
)]
pub struct UnknownDebugView {
    /// What was asked for.
    pub name: String,
}

impl FromStr for DebugView {
    type Err = UnknownDebugView;

    fn from_str(s: &str) -> Result<Self, Self::Err> {
        DebugView::ALL
            .into_iter()
            .find(|v| v.name().eq_ignore_ascii_case(s.trim()))
            .ok_or_else(|| UnknownDebugView { name: s.to_owned() })
    }
}

/// What the renderer holds on the GPU for the scene's assets, as of the last frame it drew.
/// Written by the renderer after each frame (also returned by `Renderer::gpu_assets`); read by
/// tests and by the game's panel. Every count stays bounded however often materials change:
/// meshes and textures follow the assets entities use, texture sets the distinct combinations of
/// maps drawn recently, material slots the largest number of batches in one frame.
#[derive(Resource, Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct GpuAssetStats {
    /// Meshes uploaded (vertex and index buffer each).
    pub meshes: u32,
    /// Textures uploaded, with their mip chains (the renderer's three fallbacks not counted).
    pub textures: u32,
    /// Texture bind groups, one per (diffuse, specular, glow) combination in use.
    pub texture_sets: u32,
    /// Slots of the material constants buffer (one per batch of the busiest frame so far).
    pub material_slots: u32,
    /// Bytes of the meshes' vertex and index buffers.
    pub mesh_bytes: u64,
    /// Bytes of the textures' texels, every mip level included.
    pub texture_bytes: u64,
    /// Bytes of the material constants buffer.
    pub material_bytes: u64,
    /// Bytes of the skybox cubemap's texels (six faces, every mip level); 0 without a sky.
    pub skybox_bytes: u64,
    /// Bytes of the drawn terrain's height, colour and normal textures; 0 without a terrain.
    pub terrain_bytes: u64,
}

impl GpuAssetStats {
    /// Mesh, texture, material, skybox and terrain bytes together.
    pub fn total_bytes(&self) -> u64 {
        self.mesh_bytes
            + self.texture_bytes
            + self.material_bytes
            + self.skybox_bytes
            + self.terrain_bytes
    }
}

/// Which assets keep their CPU copy (vertices and indices, texels) after the renderer uploaded
/// them. By default an asset read from a file (one a file can give back after a lost device,
/// see [`Renderer::recover`](crate::render::Renderer::recover)) does not: once it is on the GPU
/// its CPU data is released ([`MeshData::release_cpu_data`](crate::assets::MeshData::release_cpu_data),
/// [`TextureData::release_cpu_data`](crate::assets::TextureData::release_cpu_data)); bounds,
/// submesh ranges and sizes stay, so culling, batching and scene code keep working. Code that
/// reads vertices or texels after the first frame (tools, picking on triangles, CPU effects)
/// lists the assets here, or sets `all`. Assets made in code always keep theirs: nothing could
/// read them again.
///
/// Written by game code (usually at start-up); read by the renderer when it uploads.
#[derive(Resource, Debug, Clone, Default, PartialEq, Eq)]
pub struct RetainCpuData {
    /// Keep every asset's CPU copy.
    pub all: bool,
    /// Meshes that keep their vertices and indices.
    pub meshes: std::collections::HashSet<Handle<MeshData>>,
    /// Textures that keep their texels.
    pub textures: std::collections::HashSet<Handle<TextureData>>,
}

impl RetainCpuData {
    /// Whether `mesh` keeps its CPU copy.
    pub fn keeps_mesh(&self, mesh: Handle<MeshData>) -> bool {
        self.all || self.meshes.contains(&mesh)
    }

    /// Whether `texture` keeps its CPU copy.
    pub fn keeps_texture(&self, texture: Handle<TextureData>) -> bool {
        self.all || self.textures.contains(&texture)
    }
}

/// A shader compile or validation error, with where it is.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[error("{file}:{line}:{column}: {message}")]
pub struct ShaderError {
    /// The shader file (as shown to the user; `<embedded>/name.wgsl` for built-in copies).
    pub file: String,
    /// 1-based line, 0 when unknown.
    pub line: u32,
    /// 1-based column, 0 when unknown.
    pub column: u32,
    /// What is wrong.
    pub message: String,
}

/// The state of the shaders, for the game to show: the last reload's errors (empty when every
/// shader compiled) and how many reloads succeeded. Written by the renderer.
#[derive(Resource, Debug, Clone, PartialEq, Eq, Default)]
pub struct ShaderStatus {
    /// Errors of the latest attempt; drawing continues with the last good pipeline.
    pub errors: Vec<ShaderError>,
    /// Successful (re)builds so far.
    pub generation: u64,
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn debug_view_names_round_trip() {
        for v in DebugView::ALL {
            assert_eq!(v.name().parse::<DebugView>(), Ok(v), "{v} must parse");
            assert_eq!(DebugView::ALL[v.to_shader_index() as usize], v);
        }
        assert!(
            "normal".parse::<DebugView>().is_err(),
            "unknown names are errors"
        );
    }

    #[test]
    fn zero_light_direction_falls_back() {
        let l = DirectionalLight {
            direction: Vec3::ZERO,
            color: Vec3::ONE,
        };
        assert!(l.unit_direction().is_normalized());
    }
}
