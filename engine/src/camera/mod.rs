//! The camera: a perspective projection on an entity whose world matrix places the eye.
//!
//! Left-handed, DirectX-style, as in the seed: view space has the eye at the origin looking
//! along +Z with +Y up and +X right; clip depth runs 0 (near) to 1 (far). The DXUT names map
//! to [`CameraView`] fields: `GetWorldMatrix` = `world_from_view`, `GetViewMatrix` =
//! `view_from_world`, `GetProjMatrix` = `clip_from_view`, `GetEyePt` = `eye`.
mod components;
mod systems;

pub use components::{Camera, CameraView, ViewportSize};
pub use systems::{camera_aspect_follows_viewport, update_camera_views};

use crate::{
    app::{App, Plugin, PostUpdate},
    transform::TransformSystems,
};
use bevy_ecs::schedule::{IntoScheduleConfigs, SystemSet};

/// The camera systems, for ordering against.
#[derive(SystemSet, Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum CameraSystems {
    /// [`camera_aspect_follows_viewport`] then [`update_camera_views`]; after
    /// [`TransformSystems::Propagate`], so views use this frame's world matrices.
    UpdateViews,
}

/// Keeps every [`CameraView`] current in `PostUpdate`.
#[derive(Debug, Default, Clone, Copy)]
pub struct CameraPlugin;

impl Plugin for CameraPlugin {
    fn build(&self, app: &mut App) {
        app.init_resource::<ViewportSize>()
            .configure_sets(
                PostUpdate,
                CameraSystems::UpdateViews.after(TransformSystems::Propagate),
            )
            .add_systems(
                PostUpdate,
                (camera_aspect_follows_viewport, update_camera_views)
                    .chain()
                    .in_set(CameraSystems::UpdateViews),
            );
    }
}
