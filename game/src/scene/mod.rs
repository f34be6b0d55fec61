//! Scene files are the engine's ([`engine::scene`]); the game loads its scene with them at
//! start-up and on F6. Re-exported here so the game's modules name them in one place.
pub use engine::scene::{SceneEntity, SceneInfo, ScenePlugin, load_scene, sun_direction};
