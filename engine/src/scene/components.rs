//! The components and resources of the scene layer.
use crate::assets::{self, Handle, MeshData, TextureData};
use crate::render::Material;
use bevy_ecs::prelude::*;
use glam::Vec3;
use std::collections::HashMap;
use std::path::{Path, PathBuf};

use super::format::SunDesc;

/// The player camera. Spawned by the first scene load ([`load_scene`](super::load_scene)) and
/// kept across reloads; read by games that steer it.
#[derive(Component, Debug, Clone, Copy, Default)]
pub struct PlayerCamera;

/// An entity that belongs to the loaded scene; written by [`apply_scene`](super::apply_scene),
/// which despawns every entity carrying it when the next scene replaces this one.
#[derive(Component, Debug, Clone, PartialEq, Eq)]
pub struct SceneEntity {
    /// The name from the scene file (the scatter's name for scattered copies).
    pub name: String,
}

/// What the loaded scene is, for a panel and for reloading. Written by
/// [`apply_scene`](super::apply_scene); `error` also by a failed reload and by asset hot reload
/// (cleared again when the broken file is fixed).
#[derive(Resource, Debug, Clone, Default)]
pub struct SceneInfo {
    /// The scene file.
    pub path: PathBuf,
    /// The named entities, in file order.
    pub names: Vec<String>,
    /// Entities spawned (named, their submesh children and scattered copies).
    pub entity_count: usize,
    /// Warnings of the last load (missing textures and the like).
    pub warnings: Vec<String>,
    /// The last failed reload (scene or asset), shown on screen until the next good one.
    pub error: Option<String>,
    /// The sun as a panel edits it.
    pub sun: SunDesc,
}

/// One imported model file: its mesh in [`Assets<MeshData>`](crate::assets::Assets), the MTL
/// materials of its slots, and the files it was made from (watched by hot reload).
#[derive(Debug, Clone)]
pub(crate) struct CachedModel {
    pub mesh: Handle<MeshData>,
    pub materials: Vec<assets::Material>,
    /// The model file first, then the MTL files it uses.
    pub sources: Vec<PathBuf>,
    /// The import warnings of the last good load (a reload that adds MTL warnings is refused).
    pub warnings: Vec<String>,
}

/// Models already imported, by path, so each file is read once however many entities use it.
/// Written by scene loading, [`spawn_model`](super::spawn_model) and hot reload.
#[derive(Resource, Debug, Default)]
pub struct ModelCache {
    pub(crate) models: HashMap<PathBuf, CachedModel>,
}

impl ModelCache {
    /// The key a model path is stored under: canonical when the file exists.
    pub(crate) fn key(path: &Path) -> PathBuf {
        path.canonicalize()
            .unwrap_or_else(|_| std::path::absolute(path).unwrap_or_else(|_| path.to_path_buf()))
    }

    /// The mesh loaded from `path`, if it was.
    pub fn mesh(&self, path: &Path) -> Option<Handle<MeshData>> {
        self.models.get(&Self::key(path)).map(|m| m.mesh)
    }

    /// The MTL materials (one per submesh slot) of the model loaded from `path`.
    pub fn materials(&self, path: &Path) -> Option<&[assets::Material]> {
        self.models
            .get(&Self::key(path))
            .map(|m| m.materials.as_slice())
    }

    /// How many model files are loaded.
    pub fn len(&self) -> usize {
        self.models.len()
    }

    /// Whether no model is loaded.
    pub fn is_empty(&self) -> bool {
        self.models.is_empty()
    }
}

/// The largest texture side used when the device is not known (no renderer yet).
pub const FALLBACK_MAX_TEXTURE_DIMENSION: u32 = 8192;

/// The largest texture side the GPU takes (`max_texture_dimension_2d`); larger images are
/// downscaled when loaded. Inserted by the window runner (or a headless runner, with
/// [`TextureLimits::from_context`]) once the device exists; scene loading and hot reload read
/// it, and when it changes, hot reload refits the textures already loaded. Absent, the loaders
/// use [`FALLBACK_MAX_TEXTURE_DIMENSION`].
#[derive(Resource, Debug, Clone, Copy, PartialEq, Eq)]
pub struct TextureLimits {
    /// The device's `max_texture_dimension_2d`.
    pub max_dimension_2d: u32,
}

impl Default for TextureLimits {
    fn default() -> Self {
        Self {
            max_dimension_2d: FALLBACK_MAX_TEXTURE_DIMENSION,
        }
    }
}

impl TextureLimits {
    /// The limits of `ctx`'s device.
    #[cfg(feature = "render")]
    pub fn from_context(ctx: &crate::render::GpuContext) -> Self {
        Self {
            max_dimension_2d: ctx.max_texture_dimension(),
        }
    }

    /// The limit in `world`, or the fallback when no device has reported one.
    pub fn max_dimension_in(world: &World) -> u32 {
        world
            .get_resource::<TextureLimits>()
            .map_or(FALLBACK_MAX_TEXTURE_DIMENSION, |l| l.max_dimension_2d)
            .max(1)
    }
}

/// What a scene (or the caller of [`spawn_model`](super::spawn_model)) says about a part's
/// material on top of its MTL material: textures and colours that replace the MTL's, the term
/// weights and the specular exponent.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct MaterialOverrides {
    /// Diffuse texture instead of `map_Kd`.
    pub diffuse: Option<Handle<TextureData>>,
    /// Specular texture instead of `map_Ks`.
    pub specular: Option<Handle<TextureData>>,
    /// Glow texture instead of `map_Ke`.
    pub glow: Option<Handle<TextureData>>,
    /// Tangent-space normal map instead of `norm` / `map_Bump` / `bump`.
    pub normal: Option<Handle<TextureData>>,
    /// Diffuse colour instead of `Kd`.
    pub diffuse_color: Option<Vec3>,
    /// Specular colour instead of `Ks`.
    pub specular_color: Option<Vec3>,
    /// Glow colour instead of `Ke`.
    pub glow_color: Option<Vec3>,
    /// Weight of the diffuse term.
    pub c_d: f32,
    /// Weight of the specular term.
    pub c_s: f32,
    /// Weight of the ambient term.
    pub c_a: f32,
    /// Weight of the glow term.
    pub c_g: f32,
    /// Specular exponent instead of `Ns`.
    pub shininess: Option<f32>,
}

impl Default for MaterialOverrides {
    /// Nothing replaced; the engine's default weights.
    fn default() -> Self {
        let m = Material::default();
        Self {
            diffuse: None,
            specular: None,
            glow: None,
            normal: None,
            diffuse_color: None,
            specular_color: None,
            glow_color: None,
            c_d: m.c_d,
            c_s: m.c_s,
            c_a: m.c_a,
            c_g: m.c_g,
            shininess: None,
        }
    }
}

/// Which model part an entity draws, so hot reload can rebuild its [`Material`] when the MTL
/// changes. Written when the entity is spawned (scene loading, [`spawn_model`](super::spawn_model));
/// read by hot reload, which overwrites the entity's `Material` after a good MTL edit.
#[derive(Component, Debug, Clone, Copy, PartialEq)]
pub struct ModelPart {
    /// The model's mesh.
    pub mesh: Handle<MeshData>,
    /// The submesh drawn (0 when the mesh has one).
    pub submesh: usize,
    /// What the scene says on top of the MTL material.
    pub overrides: MaterialOverrides,
}
