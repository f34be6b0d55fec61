//! Scripted input (`--input FILE`): one event a line, replayed through the same input messages
//! the window writes, so a flight replays identically.
//!
//! ```text
//! # frame  event       arguments
//! 0        key_down    W
//! 60       key_up      W
//! 61       mouse_move  120 -8
//! 90       mouse_down  Left
//! 99       mouse_up    Left
//! ```
use bevy_ecs::world::World;
use engine::input::{
    ButtonState, KeyCode, KeyboardInput, MouseButton, MouseButtonInput, MouseMotion,
};
use glam::Vec2;
use std::path::{Path, PathBuf};

/// One scripted event.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum ScriptAction {
    /// A key goes down.
    KeyDown(KeyCode),
    /// A key goes up.
    KeyUp(KeyCode),
    /// Raw mouse motion in pixels.
    MouseMove(Vec2),
    /// A mouse button goes down.
    MouseDown(MouseButton),
    /// A mouse button goes up.
    MouseUp(MouseButton),
}

/// An event and the frame (from 0) before which it is delivered.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ScriptEvent {
    /// The frame whose input it is.
    pub frame: u64,
    /// What happens.
    pub action: ScriptAction,
}

/// A bad line in an input script.
#[derive(Debug, thiserror::Error)]
pub enum ScriptError {
    /// The file could not be read (missing, not a regular file, too large, not UTF-8).
    #[error("cannot read the input script: {source}")]
    Read {
        /// Why; names the file.
        #[source]
        source: engine::assets::io::FileReadError,
    },
    /// A line does not parse.
    #[error("{}:{line}: {message}", path.display())]
    Line {
        /// The script.
        path: PathBuf,
        /// 1-based line.
        line: usize,
        /// What is wrong.
        message: String,
    },
}

/// A parsed script, sorted by frame (stable: events of one frame keep their order).
#[derive(Debug, Clone, Default, PartialEq)]
pub struct InputScript {
    events: Vec<ScriptEvent>,
    next: usize,
}

impl InputScript {
    /// Reads and parses the script at `path`.
    pub fn load(path: &Path) -> Result<Self, ScriptError> {
        let text = engine::assets::io::read_regular_text_file(
            path,
            engine::assets::io::MAX_TEXT_FILE_BYTES,
        )
        .map_err(|source| ScriptError::Read { source })?;
        Self::parse(path, &text)
    }

    /// Parses script text; `path` names the file in errors.
    pub fn parse(path: &Path, text: &str) -> Result<Self, ScriptError> {
        let mut events = Vec::new();
        for (index, raw) in text.lines().enumerate() {
            let line = raw.split('#').next().unwrap_or("").trim();
            if line.is_empty() {
                continue;
            }
            let err = |message: String| ScriptError::Line {
                path: path.to_path_buf(),
                line: index + 1,
                message,
            };
            events.push(parse_line(line).map_err(err)?);
        }
        events.sort_by_key(|e| e.frame);
        Ok(Self { events, next: 0 })
    }

    /// Every event, by frame.
    #[cfg(test)]
    pub fn events(&self) -> &[ScriptEvent] {
        &self.events
    }

    /// Writes the input messages of `frame` (and of any earlier frame not yet delivered) into
    /// `world`, exactly as the window layer writes them: call it before `App::update`.
    pub fn deliver(&mut self, frame: u64, world: &mut World) {
        while let Some(event) = self.events.get(self.next) {
            if event.frame > frame {
                break;
            }
            match event.action {
                ScriptAction::KeyDown(key) => {
                    world.write_message(KeyboardInput {
                        key,
                        state: ButtonState::Pressed,
                    });
                }
                ScriptAction::KeyUp(key) => {
                    world.write_message(KeyboardInput {
                        key,
                        state: ButtonState::Released,
                    });
                }
                ScriptAction::MouseMove(delta) => {
                    world.write_message(MouseMotion { delta });
                }
                ScriptAction::MouseDown(button) => {
                    world.write_message(MouseButtonInput {
                        button,
                        state: ButtonState::Pressed,
                    });
                }
                ScriptAction::MouseUp(button) => {
                    world.write_message(MouseButtonInput {
                        button,
                        state: ButtonState::Released,
                    });
                }
            }
            self.next += 1;
        }
    }
}

fn parse_line(line: &str) -> Result<ScriptEvent, String> {
    let words: Vec<&str> = line.split_whitespace().collect();
    let (frame, rest) = words.split_first().ok_or_else(|| "empty line".to_owned())?;
    let frame: u64 = frame
        .parse()
        .map_err(|_| format!("`{frame}` is not a frame number (a whole number from 0)"))?;
    let (event, args) = rest.split_first().ok_or_else(|| {
        "missing event after the frame: key_down, key_up, mouse_move, mouse_down or mouse_up"
            .to_owned()
    })?;
    let key = |args: &[&str]| -> Result<KeyCode, String> {
        match args {
            [key] => key.parse::<KeyCode>().map_err(|e| e.to_string()),
            _ => Err(format!("`{event}` takes one key name, got {}", args.len())),
        }
    };
    let button = |args: &[&str]| -> Result<MouseButton, String> {
        match args {
            [name] => match name.to_ascii_lowercase().as_str() {
                "left" => Ok(MouseButton::Left),
                "right" => Ok(MouseButton::Right),
                "middle" => Ok(MouseButton::Middle),
                _ => Err(format!(
                    "unknown mouse button `{name}`; expected Left, Right or Middle"
                )),
            },
            _ => Err(format!(
                "`{event}` takes one button (Left, Right or Middle), got {}",
                args.len()
            )),
        }
    };
    let action = match *event {
        "key_down" => ScriptAction::KeyDown(key(args)?),
        "mouse_down" => ScriptAction::MouseDown(button(args)?),
        "mouse_up" => ScriptAction::MouseUp(button(args)?),
        "key_up" => ScriptAction::KeyUp(key(args)?),
        "mouse_move" => match args {
            [dx, dy] => {
                let number = |v: &str| -> Result<f32, String> {
                    v.parse::<f32>()
                        .ok()
                        .filter(|n| n.is_finite())
                        .ok_or_else(|| format!("`{v}` is not a finite number of pixels"))
                };
                ScriptAction::MouseMove(Vec2::new(number(dx)?, number(dy)?))
            }
            _ => {
                return Err(format!(
                    "`mouse_move` takes <dx> <dy>, got {} values",
                    args.len()
                ));
            }
        },
        other => {
            return Err(format!(
                "unknown event `{other}`; expected key_down, key_up, mouse_move, mouse_down or mouse_up"
            ));
        }
    };
    Ok(ScriptEvent { frame, action })
}

#[cfg(test)]
mod tests {
    use super::*;

    fn parse(text: &str) -> Result<InputScript, ScriptError> {
        InputScript::parse(Path::new("fly.txt"), text)
    }

    #[test]
    fn events_parse_with_comments_and_sort_by_frame() {
        let script = parse(
            "# a flight\n10 key_up W\n0 key_down KeyW # Key prefix accepted\n\n5 mouse_move 3 -2.5\n12 mouse_down Left\n13 mouse_up right\n",
        );
        let events = script
            .map(|s| s.events().to_vec())
            .map_err(|e| e.to_string());
        assert_eq!(
            events,
            Ok(vec![
                ScriptEvent {
                    frame: 0,
                    action: ScriptAction::KeyDown(KeyCode::W)
                },
                ScriptEvent {
                    frame: 5,
                    action: ScriptAction::MouseMove(Vec2::new(3.0, -2.5))
                },
                ScriptEvent {
                    frame: 10,
                    action: ScriptAction::KeyUp(KeyCode::W)
                },
                ScriptEvent {
                    frame: 12,
                    action: ScriptAction::MouseDown(MouseButton::Left)
                },
                ScriptEvent {
                    frame: 13,
                    action: ScriptAction::MouseUp(MouseButton::Right)
                },
            ])
        );
    }

    #[test]
    fn errors_name_the_file_and_line() {
        let cases = [
            (
                "0 key_down W\nx key_down W\n",
                "fly.txt:2: `x` is not a frame number",
            ),
            ("0 key_down Shift\n", "fly.txt:1: unknown key `Shift`"),
            ("\n\n3 jump\n", "fly.txt:3: unknown event `jump`"),
            (
                "1 mouse_move 1\n",
                "fly.txt:1: `mouse_move` takes <dx> <dy>",
            ),
            (
                "1 mouse_move nan 0\n",
                "fly.txt:1: `nan` is not a finite number",
            ),
            ("-1 key_down W\n", "fly.txt:1: `-1` is not a frame number"),
            ("7\n", "fly.txt:1: missing event"),
            (
                "2 mouse_down Thumb\n",
                "fly.txt:1: unknown mouse button `Thumb`",
            ),
            ("2 mouse_up\n", "fly.txt:1: `mouse_up` takes one button"),
        ];
        for (text, want) in cases {
            let got = parse(text).map(|_| ()).map_err(|e| e.to_string());
            assert!(
                got.as_ref().is_err_and(|e| e.starts_with(want)),
                "{text:?}: expected an error starting {want:?}, got {got:?}"
            );
        }
    }

    #[test]
    fn delivery_writes_each_event_once_in_its_frame() {
        use bevy_ecs::message::Messages;
        let mut world = World::new();
        world.init_resource::<Messages<KeyboardInput>>();
        world.init_resource::<Messages<MouseMotion>>();
        let mut script = parse("0 key_down W\n2 key_up W\n").unwrap_or_default();
        script.deliver(0, &mut world);
        script.deliver(1, &mut world);
        assert_eq!(world.resource::<Messages<KeyboardInput>>().len(), 1);
        script.deliver(2, &mut world);
        script.deliver(2, &mut world);
        assert_eq!(
            world.resource::<Messages<KeyboardInput>>().len(),
            2,
            "once each"
        );
    }
}
