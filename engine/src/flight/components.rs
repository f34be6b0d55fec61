use bevy_ecs::{component::Component, resource::Resource};
use glam::Vec3;

/// How a first-person flying camera responds to the keyboard and mouse, in the manner of DXUT's
/// `CFirstPersonCamera`: WASD move, Q/E down/up, mouse look, Shift faster.
///
/// Written by game code (scene files, the tweak panel); read by
/// [`fly_cameras`](super::fly_cameras). Requires [`FlightState`], the runtime half.
#[derive(Component, Debug, Clone, Copy, PartialEq)]
#[require(FlightState, crate::transform::Transform)]
pub struct FlightSettings {
    /// Cruise speed in units per second.
    pub speed: f32,
    /// Speed multiplier while Shift is held.
    pub boost: f32,
    /// Radians of rotation per pixel of raw mouse motion. Never scaled by frame time: a mouse
    /// movement turns the camera by the same angle whatever the frame rate.
    pub radians_per_pixel: f32,
    /// Pitch is clamped to ±this, so the camera never flips over the pole.
    pub pitch_limit_radians: f32,
    /// How fast the velocity follows the keys, in 1/s: after `t` seconds the velocity has
    /// closed `1 - exp(-drag·t)` of the gap to the target velocity.
    pub drag: f32,
}

impl Default for FlightSettings {
    fn default() -> Self {
        Self {
            speed: 20.0,
            boost: 5.0,
            radians_per_pixel: 0.0025,
            pitch_limit_radians: 89f32.to_radians(),
            drag: 6.0,
        }
    }
}

/// A flying camera's runtime state.
///
/// Written only by [`fly_cameras`](super::fly_cameras) (in `Update`), except that game code may
/// reset it (for example after placing the camera). When `synced` is false, the next run takes yaw
/// and pitch from the entity's current `Transform` rotation.
#[derive(Component, Debug, Clone, Copy, PartialEq, Default)]
pub struct FlightState {
    /// Rotation about world +Y, radians; positive turns right.
    pub yaw_radians: f32,
    /// Rotation about the camera's +X, radians; positive looks down.
    pub pitch_radians: f32,
    /// World-space velocity in units per second.
    pub velocity: Vec3,
    /// Whether yaw and pitch have been read from the `Transform` yet.
    pub synced: bool,
}

/// Whether flight takes input this frame. The game clears `active` while the cursor is released
/// to use a panel: keys and mouse then do nothing and the ship coasts to a stop under drag.
#[derive(Resource, Debug, Clone, Copy, PartialEq, Eq)]
pub struct FlightControl {
    /// Keys and mouse steer the camera.
    pub active: bool,
}

impl Default for FlightControl {
    fn default() -> Self {
        Self { active: true }
    }
}
