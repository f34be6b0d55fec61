use super::ButtonState;
use bevy_ecs::resource::Resource;
use std::{collections::HashSet, hash::Hash};

/// Which buttons are held, and which went down or up this frame.
///
/// Written by [`update_input`](super::update_input) at the start of each frame; read by game
/// logic. `just_pressed` and `just_released` last exactly one frame.
#[derive(Resource, Debug, Clone)]
pub struct ButtonInput<T: Copy + Eq + Hash + Send + Sync + 'static> {
    pressed: HashSet<T>,
    just_pressed: HashSet<T>,
    just_released: HashSet<T>,
}

impl<T: Copy + Eq + Hash + Send + Sync + 'static> Default for ButtonInput<T> {
    fn default() -> Self {
        Self {
            pressed: HashSet::new(),
            just_pressed: HashSet::new(),
            just_released: HashSet::new(),
        }
    }
}

impl<T: Copy + Eq + Hash + Send + Sync + 'static> ButtonInput<T> {
    /// Registers a press. A press of a held button (key repeat) is not a new `just_pressed`.
    pub fn press(&mut self, input: T) {
        if self.pressed.insert(input) {
            self.just_pressed.insert(input);
        }
    }

    /// Registers a release.
    pub fn release(&mut self, input: T) {
        if self.pressed.remove(&input) {
            self.just_released.insert(input);
        }
    }

    /// Applies a press or release.
    pub fn apply(&mut self, input: T, state: ButtonState) {
        match state {
            ButtonState::Pressed => self.press(input),
            ButtonState::Released => self.release(input),
        }
    }

    /// Releases everything held (focus lost).
    pub fn release_all(&mut self) {
        self.just_released.extend(self.pressed.drain());
    }

    /// Held now.
    pub fn pressed(&self, input: T) -> bool {
        self.pressed.contains(&input)
    }

    /// Any of these held now.
    pub fn any_pressed(&self, inputs: impl IntoIterator<Item = T>) -> bool {
        inputs.into_iter().any(|i| self.pressed(i))
    }

    /// Went down this frame.
    pub fn just_pressed(&self, input: T) -> bool {
        self.just_pressed.contains(&input)
    }

    /// Went up this frame.
    pub fn just_released(&self, input: T) -> bool {
        self.just_released.contains(&input)
    }

    /// Everything held now.
    pub fn get_pressed(&self) -> impl Iterator<Item = &T> {
        self.pressed.iter()
    }

    /// Forgets this frame's `just_pressed` and `just_released`; keeps what is held.
    pub fn clear(&mut self) {
        self.just_pressed.clear();
        self.just_released.clear();
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn repeat_press_is_not_just_pressed_again() {
        let mut input = ButtonInput::<u8>::default();
        input.press(1);
        input.clear();
        input.press(1);
        assert!(input.pressed(1) && !input.just_pressed(1));
    }

    #[test]
    fn press_and_release_in_one_frame_reports_both() {
        let mut input = ButtonInput::<u8>::default();
        input.press(1);
        input.release(1);
        assert!(!input.pressed(1));
        assert!(input.just_pressed(1) && input.just_released(1));
    }

    #[test]
    fn release_all_releases_held_buttons() {
        let mut input = ButtonInput::<u8>::default();
        input.press(1);
        input.press(2);
        input.clear();
        input.release_all();
        assert!(!input.any_pressed([1, 2]));
        assert!(input.just_released(1) && input.just_released(2));
    }
}
