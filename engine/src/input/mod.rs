//! Keyboard and mouse state, in engine-owned types.
//!
//! The window layer (or a replay script) writes [`KeyboardInput`], [`MouseButtonInput`] and
//! [`MouseMotion`] messages; [`update_input`] turns them into [`ButtonInput`] state and
//! [`AccumulatedMouseMotion`] once per frame, in [`FrameSystems::Input`]. Game code reads only
//! the resources, so a scripted flight and a real one take the same path.
//!
//! [`FrameSystems::Input`]: crate::app::FrameSystems::Input
mod button_input;
mod keyboard;
mod mouse;

pub use button_input::ButtonInput;
pub use keyboard::{KeyCode, KeyboardInput};
pub use mouse::{AccumulatedMouseMotion, MouseButton, MouseButtonInput, MouseMotion};

use crate::app::{App, FrameSystems, Plugin, PreUpdate};
use bevy_ecs::prelude::*;

/// Whether a button went down or up.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum ButtonState {
    /// Pressed.
    Pressed,
    /// Released.
    Released,
}

/// Registers the input messages and resources and runs [`update_input`] each frame.
#[derive(Debug, Default, Clone, Copy)]
pub struct InputPlugin;

impl Plugin for InputPlugin {
    fn build(&self, app: &mut App) {
        app.add_message::<KeyboardInput>()
            .add_message::<MouseButtonInput>()
            .add_message::<MouseMotion>()
            .init_resource::<ButtonInput<KeyCode>>()
            .init_resource::<ButtonInput<MouseButton>>()
            .init_resource::<AccumulatedMouseMotion>()
            .add_systems(PreUpdate, update_input.in_set(FrameSystems::Input));
    }
}

/// Applies this frame's input messages: clears `just_pressed`/`just_released` and the motion
/// accumulated last frame, then applies every key, button and motion message in order.
///
/// **Reads** the three input messages. **Writes** [`ButtonInput<KeyCode>`],
/// [`ButtonInput<MouseButton>`] and [`AccumulatedMouseMotion`]. Runs in `PreUpdate`, after
/// the message buffers swap, before game logic.
pub fn update_input(
    mut keys: ResMut<ButtonInput<KeyCode>>,
    mut buttons: ResMut<ButtonInput<MouseButton>>,
    mut motion: ResMut<AccumulatedMouseMotion>,
    mut key_messages: MessageReader<KeyboardInput>,
    mut button_messages: MessageReader<MouseButtonInput>,
    mut motion_messages: MessageReader<MouseMotion>,
) {
    keys.clear();
    buttons.clear();
    motion.delta = glam::Vec2::ZERO;
    for message in key_messages.read() {
        keys.apply(message.key, message.state);
    }
    for message in button_messages.read() {
        buttons.apply(message.button, message.state);
    }
    for message in motion_messages.read() {
        motion.delta += message.delta;
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use glam::Vec2;

    fn app() -> App {
        let mut app = App::new();
        app.add_plugins(InputPlugin);
        app
    }

    fn key(app: &mut App, key: KeyCode, state: ButtonState) {
        app.world_mut().write_message(KeyboardInput { key, state });
    }

    #[test]
    fn key_press_is_just_pressed_for_one_frame_then_held() {
        let mut app = app();
        key(&mut app, KeyCode::W, ButtonState::Pressed);
        app.update();
        let keys = app.world().resource::<ButtonInput<KeyCode>>();
        assert!(keys.pressed(KeyCode::W) && keys.just_pressed(KeyCode::W));
        app.update();
        let keys = app.world().resource::<ButtonInput<KeyCode>>();
        assert!(keys.pressed(KeyCode::W), "still held");
        assert!(
            !keys.just_pressed(KeyCode::W),
            "just_pressed lasts one frame"
        );
        key(&mut app, KeyCode::W, ButtonState::Released);
        app.update();
        let keys = app.world().resource::<ButtonInput<KeyCode>>();
        assert!(!keys.pressed(KeyCode::W) && keys.just_released(KeyCode::W));
    }

    #[test]
    fn mouse_motion_accumulates_within_a_frame_and_resets() {
        let mut app = app();
        for d in [Vec2::new(3.0, 1.0), Vec2::new(2.0, -4.0)] {
            app.world_mut().write_message(MouseMotion { delta: d });
        }
        app.update();
        assert_eq!(
            app.world().resource::<AccumulatedMouseMotion>().delta,
            Vec2::new(5.0, -3.0)
        );
        app.update();
        assert_eq!(
            app.world().resource::<AccumulatedMouseMotion>().delta,
            Vec2::ZERO,
            "motion is per frame"
        );
    }

    #[test]
    fn mouse_buttons_track_presses() {
        let mut app = app();
        app.world_mut().write_message(MouseButtonInput {
            button: MouseButton::Left,
            state: ButtonState::Pressed,
        });
        app.update();
        let buttons = app.world().resource::<ButtonInput<MouseButton>>();
        assert!(buttons.just_pressed(MouseButton::Left));
    }
}
