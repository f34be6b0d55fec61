//! The scene layer: RON scene files ([`SceneFile`]) loaded into entities with their meshes,
//! submeshes and MTL materials, names, parents by name or the player camera, layers and
//! scatters, a cubemap skybox; all-or-nothing reloads; [`spawn_model`] for Rust code; and asset hot reload.
//!
//! Data flow: [`load_scene`] = [`prepare_scene`] (read and check the file, import every mesh
//! and texture into [`Assets`](crate::assets::Assets), touching no entity) then [`apply_scene`]
//! (despawn the previous [`SceneEntity`]s, spawn the new ones, set the lights). A broken file
//! fails in the first step, so the scene that is showing stays. [`ScenePlugin`] adds the asset
//! stores and [`hot_reload`] in `PreUpdate`, which swaps in meshes, MTL materials and textures
//! edited on disk.
mod components;
mod effects;
mod error;
mod format;
mod prefab;
mod reload;
mod skybox;
mod spawn;
mod terrain;

pub use components::{
    FALLBACK_MAX_TEXTURE_DIMENSION, MaterialOverrides, ModelCache, ModelPart, PlayerCamera,
    SceneEntity, SceneInfo, TextureLimits,
};
pub use effects::{BlendDesc, EmitterDesc, MAX_SCENE_PARTICLES, SheetDesc, SpriteDesc};
pub use error::{ModelError, ReloadError, SceneError};
pub use format::{
    CameraDesc, EntityDesc, Layer, MaterialDesc, MeshLodsDesc, ScatterDesc, SceneFile, SunDesc,
    TransformDesc, line_of,
};
pub use prefab::Prefab;
pub use reload::{
    HotReload, ReloadReport, hot_reload, reload_changed_assets, restore_released_assets,
};
pub use spawn::{PreparedScene, apply_scene, prepare_scene, spawn_model, sun_direction};
pub use terrain::TerrainDesc;

use crate::app::{App, Plugin, PreUpdate};
use crate::assets::RestoreCpuData;
use bevy_ecs::prelude::*;
use std::path::Path;

/// The scene layer's systems, for ordering against.
#[derive(SystemSet, Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum SceneSystems {
    /// [`hot_reload`], in `PreUpdate`: edited assets are swapped in before the frame's systems
    /// and its `Render` run.
    HotReload,
}

/// Adds the asset stores, the model cache and [`HotReload`], and runs [`hot_reload`] in
/// `PreUpdate`. Scenes are loaded by the game with [`load_scene`] (at start-up and on its reload
/// key); models from Rust with [`spawn_model`].
#[derive(Debug, Default, Clone, Copy)]
pub struct ScenePlugin;

impl Plugin for ScenePlugin {
    fn build(&self, app: &mut App) {
        app.init_resource::<crate::assets::Assets<crate::assets::MeshData>>()
            .init_resource::<crate::assets::Assets<crate::assets::TextureData>>()
            .init_resource::<crate::assets::Assets<crate::assets::CubemapData>>()
            .init_resource::<ModelCache>()
            .init_resource::<HotReload>()
            .add_systems(PreUpdate, hot_reload.in_set(SceneSystems::HotReload))
            .add_systems(RestoreCpuData, |world: &mut World| {
                restore_released_assets(world);
            });
    }
}

/// Loads the scene at `path` into `world`, replacing the current one, and returns the player
/// camera. Assets edited on disk since they were loaded are reloaded first (so a reload key
/// picks up edits even between polls). On error nothing changes: the current scene stays and
/// the error is returned.
pub fn load_scene(world: &mut World, path: &Path) -> Result<Entity, SceneError> {
    reload_changed_assets(world);
    let prepared = prepare_scene(world, path)?;
    Ok(apply_scene(world, prepared))
}
