use super::ButtonState;
use bevy_ecs::{message::Message, resource::Resource};
use glam::Vec2;

/// A mouse button.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum MouseButton {
    /// Primary.
    Left,
    /// Secondary.
    Right,
    /// Wheel button.
    Middle,
    /// Browser back.
    Back,
    /// Browser forward.
    Forward,
    /// Any other, by number.
    Other(u16),
}

/// A mouse button went down or up.
#[derive(Message, Debug, Clone, Copy, PartialEq, Eq)]
pub struct MouseButtonInput {
    /// Which button.
    pub button: MouseButton,
    /// Down or up.
    pub state: ButtonState,
}

/// Raw mouse motion in device units (not pixels; not scaled by frame time).
#[derive(Message, Debug, Clone, Copy, PartialEq)]
pub struct MouseMotion {
    /// Motion since the previous message. +x right, +y down.
    pub delta: Vec2,
}

/// The sum of this frame's [`MouseMotion`]. Written by
/// [`update_input`](super::update_input); read by mouse look. Never multiply it by frame
/// time: it is already a distance, not a speed.
#[derive(Resource, Debug, Clone, Copy, Default, PartialEq)]
pub struct AccumulatedMouseMotion {
    /// Total motion this frame.
    pub delta: Vec2,
}
