//! The game's own keys (everything but flight) and the state they toggle.
use bevy_ecs::prelude::*;
use engine::{
    app::{App, Plugin, Update},
    flight::{FlightControl, FlightSystems},
    input::{ButtonInput, KeyCode, MouseButton},
    render::DebugView,
};

/// Controls, as shown in the help overlay and the README.
pub const CONTROLS: &[(&str, &str)] = &[
    ("W / S", "forward / back"),
    ("A / D", "left / right"),
    ("Q / E", "down / up"),
    ("mouse", "look (raw deltas, pitch clamped)"),
    ("Shift", "fly faster"),
    ("left mouse / Space", "fire (combat scenes)"),
    ("R", "restart the round (combat scenes)"),
    (
        "Esc / Tab",
        "release the cursor to use the panel (Tab or a click grabs it again)",
    ),
    ("F1", "help on / off"),
    (
        "1 - 9",
        "debug view: lit, normals, texcoords, world position, depth, diffuse, specular, ambient, glow",
    ),
    ("F5", "reload shaders"),
    ("F6", "reload the scene (the camera stays where it is)"),
    ("F12", "save a screenshot (screenshot-N.png)"),
    ("F9", "lose the GPU device on purpose (drawing goes on)"),
];

/// What the player toggled. Written by [`game_keys`]; read by the window loop and the panel.
#[derive(Resource, Debug, Clone, PartialEq, Eq)]
pub struct UiState {
    /// Flying: cursor grabbed, keys steer. Otherwise the panel takes the mouse.
    pub flying: bool,
    /// The help overlay is showing.
    pub help: bool,
}

impl Default for UiState {
    fn default() -> Self {
        Self {
            flying: true,
            help: false,
        }
    }
}

/// One-shot requests that need more than the world (the renderer, the file system); the loop
/// that owns the renderer takes them after the frame.
#[derive(Resource, Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct Requests {
    /// F5.
    pub reload_shaders: bool,
    /// F6.
    pub reload_scene: bool,
    /// F12.
    pub screenshot: bool,
    /// F9: lose the GPU device on purpose (a driver reset's effect), to see the renderer
    /// replace it.
    pub lose_device: bool,
}

/// Reads the game keys and applies them.
///
/// **Reads** `ButtonInput<KeyCode>`, `ButtonInput<MouseButton>`. **Writes** [`UiState`],
/// [`Requests`], [`DebugView`] and [`FlightControl`]. Runs in `Update` before flight, so a key
/// that releases the cursor stops steering in the same frame.
pub fn game_keys(
    keys: Res<ButtonInput<KeyCode>>,
    buttons: Res<ButtonInput<MouseButton>>,
    mut ui: ResMut<UiState>,
    mut requests: ResMut<Requests>,
    mut view: ResMut<DebugView>,
    mut control: ResMut<FlightControl>,
) {
    if keys.just_pressed(KeyCode::Escape) {
        ui.flying = false;
    }
    if keys.just_pressed(KeyCode::Tab) {
        ui.flying = !ui.flying;
    }
    if !ui.flying && buttons.just_pressed(MouseButton::Left) {
        // Only clicks egui did not take reach the engine: a click on the world flies again.
        ui.flying = true;
    }
    if keys.just_pressed(KeyCode::F1) {
        ui.help = !ui.help;
    }
    requests.reload_shaders |= keys.just_pressed(KeyCode::F5);
    requests.reload_scene |= keys.just_pressed(KeyCode::F6);
    requests.screenshot |= keys.just_pressed(KeyCode::F12);
    requests.lose_device |= keys.just_pressed(KeyCode::F9);
    const DIGITS: [KeyCode; 10] = [
        KeyCode::Digit1,
        KeyCode::Digit2,
        KeyCode::Digit3,
        KeyCode::Digit4,
        KeyCode::Digit5,
        KeyCode::Digit6,
        KeyCode::Digit7,
        KeyCode::Digit8,
        KeyCode::Digit9,
        KeyCode::Digit0,
    ];
    for (key, v) in DIGITS.into_iter().zip(DebugView::ALL) {
        if keys.just_pressed(key) && *view != v {
            *view = v;
        }
    }
    if control.active != ui.flying {
        control.active = ui.flying;
    }
}

/// The game's resources and [`game_keys`].
#[derive(Debug, Default, Clone, Copy)]
pub struct ControlsPlugin;

impl Plugin for ControlsPlugin {
    fn build(&self, app: &mut App) {
        app.init_resource::<UiState>()
            .init_resource::<Requests>()
            .init_resource::<DebugView>()
            .init_resource::<FlightControl>()
            .add_systems(Update, game_keys.before(FlightSystems::Fly));
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use engine::input::{ButtonState, InputPlugin, KeyboardInput};

    fn press(app: &mut App, key: KeyCode) {
        app.world_mut().write_message(KeyboardInput {
            key,
            state: ButtonState::Pressed,
        });
        app.update();
        app.world_mut().write_message(KeyboardInput {
            key,
            state: ButtonState::Released,
        });
        app.update();
    }

    #[test]
    fn digits_pick_debug_views_and_escape_releases_flight() {
        let mut app = App::new();
        app.add_plugins((InputPlugin, engine::flight::FlightPlugin, ControlsPlugin));
        press(&mut app, KeyCode::Digit2);
        assert_eq!(*app.world().resource::<DebugView>(), DebugView::Normals);
        press(&mut app, KeyCode::Digit9);
        assert_eq!(*app.world().resource::<DebugView>(), DebugView::Glow);
        press(&mut app, KeyCode::Digit0);
        assert_eq!(
            *app.world().resource::<DebugView>(),
            DebugView::NormalMapped
        );
        press(&mut app, KeyCode::Escape);
        assert!(!app.world().resource::<UiState>().flying);
        assert!(
            !app.world().resource::<FlightControl>().active,
            "no steering while the panel has the mouse"
        );
        press(&mut app, KeyCode::Tab);
        assert!(app.world().resource::<UiState>().flying, "Tab grabs again");
        press(&mut app, KeyCode::F6);
        assert!(app.world().resource::<Requests>().reload_scene);
    }
}
