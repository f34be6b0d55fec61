//! The frame's schedule labels and the engine's own system sets in them.
use bevy_ecs::schedule::{ScheduleLabel, SystemSet};

/// Runs once, before the first frame.
#[derive(ScheduleLabel, Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub struct Startup;

/// Frame step 1: time, message buffers and input state.
#[derive(ScheduleLabel, Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub struct PreUpdate;

/// Frame step 2: game logic. Anything that moves a `Transform` belongs here.
#[derive(ScheduleLabel, Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub struct Update;

/// Frame step 3: transform propagation, then camera matrices.
#[derive(ScheduleLabel, Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub struct PostUpdate;

/// Frame step 4: extraction and batching (CPU only). Drawing happens after `App::update`, by
/// whoever owns the renderer; see "Who draws" in the [`app`](super) module docs.
#[derive(ScheduleLabel, Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub struct Render;

/// The engine's sets in [`PreUpdate`], chained in this order.
#[derive(SystemSet, Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum FrameSystems {
    /// [`Time`](super::Time) advances.
    Time,
    /// Message buffers swap.
    Messages,
    /// Input messages are applied to the input resources.
    Input,
}
