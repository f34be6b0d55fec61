//! Scene files: the RON format, loading it into entities, and reloading it in place.
mod format;
mod spawn;

pub use format::SceneError;
pub use spawn::{ModelCache, SceneEntity, SceneInfo, apply_scene, prepare_scene, sun_direction};

use bevy_ecs::prelude::*;
use std::path::Path;

/// Loads the scene at `path` into `world`, replacing the current one. On error nothing changes
/// (the current scene stays) and the error is returned.
pub fn load_scene(world: &mut World, path: &Path) -> Result<Entity, SceneError> {
    world.init_resource::<ModelCache>();
    let prepared = prepare_scene(world, path)?;
    Ok(apply_scene(world, prepared))
}
