//! First-person flight in the manner of DXUT's `CFirstPersonCamera`: WASD move, Q/E down/up,
//! mouse look from raw deltas with a pitch clamp, Shift faster, and a velocity that follows the
//! keys under frame-rate-independent drag.
//!
//! Put [`FlightSettings`] on a camera entity; [`fly_cameras`] steers it each frame in `Update`.
mod components;
mod systems;

pub use components::{FlightControl, FlightSettings, FlightState};
pub use systems::{fly_cameras, integrate, key_direction, look};

use crate::{
    app::{App, Plugin, Update},
    input::ButtonInput,
};
use bevy_ecs::schedule::{IntoScheduleConfigs, SystemSet};

/// The flight systems, for ordering game logic against.
#[derive(SystemSet, Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum FlightSystems {
    /// [`fly_cameras`]: reads this frame's input, writes camera `Transform`s.
    Fly,
}

/// Adds [`fly_cameras`] to `Update` and a [`FlightControl`] resource. Needs the
/// [`InputPlugin`](crate::input::InputPlugin)'s resources.
#[derive(Debug, Default, Clone, Copy)]
pub struct FlightPlugin;

impl Plugin for FlightPlugin {
    fn build(&self, app: &mut App) {
        app.init_resource::<FlightControl>()
            .init_resource::<ButtonInput<crate::input::KeyCode>>()
            .init_resource::<crate::input::AccumulatedMouseMotion>()
            .add_systems(Update, fly_cameras.in_set(FlightSystems::Fly));
    }
}
