//! The wgpu-free vocabulary that every drawing feature shares: whether an entity is drawn
//! ([`Visibility`]), the system sets the `Render` schedule is ordered by ([`RenderSystems`]),
//! and what the last frame cost ([`FrameStats`]).
//!
//! It sits below `sprite`, `particles` and `render`, which all read or write these, so none of
//! them has to import another for them. `engine::render` re-exports the three under their old
//! paths.
mod stats;
mod visibility;

pub use stats::FrameStats;
pub use visibility::Visibility;

use bevy_ecs::schedule::SystemSet;

/// The renderer's systems, for ordering against.
#[derive(SystemSet, Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum RenderSystems {
    /// [`extract_render_batches`](crate::render::extract_render_batches), in `Render`. Game
    /// systems that hide or show entities for this frame run before it.
    Extract,
}
