//! Local and world transforms, and their propagation through the `ChildOf` hierarchy.
//!
//! Parenting is bevy_ecs's own relationship: put [`ChildOf`](bevy_ecs::hierarchy::ChildOf) on
//! the child; bevy_ecs keeps [`Children`](bevy_ecs::hierarchy::Children) on the parent.
//! [`propagate_transforms`] turns every [`Transform`] into a [`GlobalTransform`]:
//! `world = parent_world × local`, roots use their own matrix.
// The only `unsafe` is in `propagate/walk.rs`, under the safety argument at its top.
#![deny(unsafe_code)]

mod components;
mod propagate;

pub use components::{GlobalTransform, Transform};
pub use propagate::propagate_transforms;

use crate::app::{App, Plugin, PostUpdate};
use bevy_ecs::schedule::{IntoScheduleConfigs, SystemSet};

/// The transform systems, for ordering against.
#[derive(SystemSet, Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum TransformSystems {
    /// [`propagate_transforms`]: after it, every [`GlobalTransform`] matches this frame's
    /// [`Transform`]s and hierarchy.
    Propagate,
}

/// Runs [`propagate_transforms`] in [`PostUpdate`], in [`TransformSystems::Propagate`].
///
/// Entities spawned in `Startup` get their world matrices in the first frame's `PostUpdate`,
/// before anything is rendered.
#[derive(Debug, Default, Clone, Copy)]
pub struct TransformPlugin;

impl Plugin for TransformPlugin {
    fn build(&self, app: &mut App) {
        app.add_systems(
            PostUpdate,
            propagate_transforms.in_set(TransformSystems::Propagate),
        );
    }
}
