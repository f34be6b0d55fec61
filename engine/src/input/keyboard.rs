use super::ButtonState;
use bevy_ecs::message::Message;
use std::{fmt, str::FromStr};

macro_rules! key_codes {
    ($($key:ident),+ $(,)?) => {
        /// A physical key, named as winit's `KeyCode` without the `Key` prefix (`W`,
        /// `ShiftLeft`, `Digit1`, `F5`). The window layer maps winit's codes to these.
        #[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord)]
        pub enum KeyCode {
            $(
                #[allow(missing_docs)]
                $key,
            )+
        }

        impl KeyCode {
            /// Every key the engine knows.
            pub const ALL: &'static [KeyCode] = &[$(KeyCode::$key),+];

            /// The key's name, as [`FromStr`] accepts it.
            pub const fn name(self) -> &'static str {
                match self {
                    $(KeyCode::$key => stringify!($key),)+
                }
            }
        }
    };
}

key_codes!(
    A,
    B,
    C,
    D,
    E,
    F,
    G,
    H,
    I,
    J,
    K,
    L,
    M,
    N,
    O,
    P,
    Q,
    R,
    S,
    T,
    U,
    V,
    W,
    X,
    Y,
    Z,
    Digit0,
    Digit1,
    Digit2,
    Digit3,
    Digit4,
    Digit5,
    Digit6,
    Digit7,
    Digit8,
    Digit9,
    F1,
    F2,
    F3,
    F4,
    F5,
    F6,
    F7,
    F8,
    F9,
    F10,
    F11,
    F12,
    ShiftLeft,
    ShiftRight,
    ControlLeft,
    ControlRight,
    AltLeft,
    AltRight,
    SuperLeft,
    SuperRight,
    Space,
    Enter,
    Escape,
    Tab,
    Backspace,
    Delete,
    Insert,
    Home,
    End,
    PageUp,
    PageDown,
    ArrowUp,
    ArrowDown,
    ArrowLeft,
    ArrowRight,
    Minus,
    Equal,
    BracketLeft,
    BracketRight,
    Backslash,
    Semicolon,
    Quote,
    Backquote,
    Comma,
    Period,
    Slash,
    CapsLock,
    Numpad0,
    Numpad1,
    Numpad2,
    Numpad3,
    Numpad4,
    Numpad5,
    Numpad6,
    Numpad7,
    Numpad8,
    Numpad9,
    NumpadAdd,
    NumpadSubtract,
    NumpadMultiply,
    NumpadDivide,
    NumpadEnter,
    NumpadDecimal,
);

impl fmt::Display for KeyCode {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

/// A key name that is not a [`KeyCode`].
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[error(
    "unknown key `{0}` (keys are named as winit's KeyCode without `Key`: W, ShiftLeft, Digit1, F5)"
)]
pub struct UnknownKey(pub String);

impl FromStr for KeyCode {
    type Err = UnknownKey;

    /// Parses `W`, `ShiftLeft`, `Digit1`; winit's own `KeyW` spelling is accepted too.
    fn from_str(s: &str) -> Result<Self, Self::Err> {
        let find = |name: &str| KeyCode::ALL.iter().copied().find(|k| k.name() == name);
        find(s)
            .or_else(|| s.strip_prefix("Key").and_then(find))
            .ok_or_else(|| UnknownKey(s.to_owned()))
    }
}

/// A key went down or up. Written by the window layer or an input script.
#[derive(Message, Debug, Clone, Copy, PartialEq, Eq)]
pub struct KeyboardInput {
    /// Which key.
    pub key: KeyCode,
    /// Down or up.
    pub state: ButtonState,
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn key_names_round_trip() {
        for &key in KeyCode::ALL {
            assert_eq!(key.name().parse::<KeyCode>(), Ok(key));
        }
        assert_eq!("KeyW".parse::<KeyCode>(), Ok(KeyCode::W));
        assert!("Shift".parse::<KeyCode>().is_err());
    }
}
