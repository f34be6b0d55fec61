//! The sky behind everything: which cubemap to draw. The GPU side is
//! [`passes::skybox`](super::passes::skybox).
use crate::assets::{CubemapData, Handle};
use bevy_ecs::resource::Resource;

/// The cubemap drawn behind the world, where no geometry is. Absent: the [`ClearColor`]
/// shows, as without a sky.
///
/// Written by [`apply_scene`](crate::scene::apply_scene) from the scene file's `skybox` field
/// (removed when the scene has none) or by game code; read each frame by the renderer, which
/// uploads the cubemap from [`Assets<CubemapData>`](crate::assets::Assets) when the handle or
/// its generation changes (dropping the previous GPU copy) and releases its CPU texels.
///
/// A resource rather than a camera component: the renderer draws one camera's view, and the
/// sky belongs to the scene's environment like [`ClearColor`] and
/// [`DirectionalLight`](super::DirectionalLight), which a scene load replaces together.
///
/// [`ClearColor`]: super::ClearColor
#[derive(Resource, Debug, Clone, Copy, PartialEq, Eq)]
pub struct Skybox {
    /// The cubemap, in `Assets<CubemapData>`.
    pub cubemap: Handle<CubemapData>,
}
