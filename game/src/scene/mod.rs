//! Scene files are the engine's ([`engine::scene`]); the game loads its scene with them at
//! start-up and on F6, together with the combat rules of the file's `game:` section.
//! Re-exported here so the game's modules name them in one place.
pub use engine::scene::{SceneEntity, SceneInfo, ScenePlugin, load_scene, sun_direction};

use bevy_ecs::{entity::Entity, world::World};
use std::path::Path;

/// When a scene loads, where the camera goes.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum CameraPlacement {
    /// At the file's start (the first load).
    Start,
    /// Where it is (F6).
    Keep,
}

/// Loads the scene at `path` and the combat round of its `game:` section, all or nothing: a
/// mistake in either leaves the current scene and round as they are. Starts a new round.
pub fn load_world(
    world: &mut World,
    path: &Path,
    camera: CameraPlacement,
) -> anyhow::Result<Entity> {
    let rules = crate::combat::prepare(world, path)?;
    let entity = load_scene(world, path)?;
    crate::combat::apply(world, rules, camera == CameraPlacement::Start);
    Ok(entity)
}
