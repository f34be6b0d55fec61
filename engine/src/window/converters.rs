//! winit events to engine input types. The only place that knows both.
use crate::input::{ButtonState, KeyCode, MouseButton};
use winit::{event::ElementState, keyboard::KeyCode as WinitKey, keyboard::PhysicalKey};

macro_rules! same_names {
    ($code:expr; $($engine:ident = $winit:ident),+ $(,)?) => {
        match $code {
            $(WinitKey::$winit => Some(KeyCode::$engine),)+
            _ => None,
        }
    };
}

/// The engine key for a physical key, or `None` for keys the engine does not name.
pub fn convert_key(key: PhysicalKey) -> Option<KeyCode> {
    let PhysicalKey::Code(code) = key else {
        return None;
    };
    same_names!(code;
        A = KeyA, B = KeyB, C = KeyC, D = KeyD, E = KeyE, F = KeyF, G = KeyG, H = KeyH, I = KeyI,
        J = KeyJ, K = KeyK, L = KeyL, M = KeyM, N = KeyN, O = KeyO, P = KeyP, Q = KeyQ, R = KeyR,
        S = KeyS, T = KeyT, U = KeyU, V = KeyV, W = KeyW, X = KeyX, Y = KeyY, Z = KeyZ,
        Digit0 = Digit0, Digit1 = Digit1, Digit2 = Digit2, Digit3 = Digit3, Digit4 = Digit4,
        Digit5 = Digit5, Digit6 = Digit6, Digit7 = Digit7, Digit8 = Digit8, Digit9 = Digit9,
        F1 = F1, F2 = F2, F3 = F3, F4 = F4, F5 = F5, F6 = F6, F7 = F7, F8 = F8, F9 = F9,
        F10 = F10, F11 = F11, F12 = F12,
        ShiftLeft = ShiftLeft, ShiftRight = ShiftRight, ControlLeft = ControlLeft,
        ControlRight = ControlRight, AltLeft = AltLeft, AltRight = AltRight,
        SuperLeft = SuperLeft, SuperRight = SuperRight, Space = Space, Enter = Enter,
        Escape = Escape, Tab = Tab, Backspace = Backspace, Delete = Delete, Insert = Insert,
        Home = Home, End = End, PageUp = PageUp, PageDown = PageDown, ArrowUp = ArrowUp,
        ArrowDown = ArrowDown, ArrowLeft = ArrowLeft, ArrowRight = ArrowRight, Minus = Minus,
        Equal = Equal, BracketLeft = BracketLeft, BracketRight = BracketRight,
        Backslash = Backslash, Semicolon = Semicolon, Quote = Quote, Backquote = Backquote,
        Comma = Comma, Period = Period, Slash = Slash, CapsLock = CapsLock,
        Numpad0 = Numpad0, Numpad1 = Numpad1, Numpad2 = Numpad2, Numpad3 = Numpad3,
        Numpad4 = Numpad4, Numpad5 = Numpad5, Numpad6 = Numpad6, Numpad7 = Numpad7,
        Numpad8 = Numpad8, Numpad9 = Numpad9, NumpadAdd = NumpadAdd,
        NumpadSubtract = NumpadSubtract, NumpadMultiply = NumpadMultiply,
        NumpadDivide = NumpadDivide, NumpadEnter = NumpadEnter, NumpadDecimal = NumpadDecimal,
    )
}

/// Pressed or released.
pub fn convert_state(state: ElementState) -> ButtonState {
    match state {
        ElementState::Pressed => ButtonState::Pressed,
        ElementState::Released => ButtonState::Released,
    }
}

/// The engine mouse button.
pub fn convert_mouse_button(button: winit::event::MouseButton) -> MouseButton {
    use winit::event::MouseButton as W;
    match button {
        W::Left => MouseButton::Left,
        W::Right => MouseButton::Right,
        W::Middle => MouseButton::Middle,
        W::Back => MouseButton::Back,
        W::Forward => MouseButton::Forward,
        W::Other(n) => MouseButton::Other(n),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_engine_key_has_a_winit_key_of_the_same_name() {
        // The engine names keys as winit does, without `Key`; the converter covers them all.
        let covered: Vec<KeyCode> = [
            WinitKey::KeyW,
            WinitKey::ShiftLeft,
            WinitKey::Digit1,
            WinitKey::F12,
            WinitKey::Escape,
            WinitKey::NumpadDecimal,
        ]
        .into_iter()
        .filter_map(|k| convert_key(PhysicalKey::Code(k)))
        .collect();
        assert_eq!(
            covered,
            [
                KeyCode::W,
                KeyCode::ShiftLeft,
                KeyCode::Digit1,
                KeyCode::F12,
                KeyCode::Escape,
                KeyCode::NumpadDecimal
            ]
        );
        assert_eq!(
            convert_key(PhysicalKey::Code(WinitKey::MediaPlayPause)),
            None
        );
    }

    #[test]
    fn names_match_winit_debug_names() {
        // Every engine key maps back from the winit key whose Debug name is `Key` + name or name.
        for &key in KeyCode::ALL {
            let found = WINIT_KEYS
                .iter()
                .copied()
                .find(|w| convert_key(PhysicalKey::Code(*w)) == Some(key));
            let found = found.map(|w| format!("{w:?}"));
            assert!(
                found
                    .as_deref()
                    .is_some_and(|n| n == key.name() || n == format!("Key{}", key.name())),
                "{key} must convert from winit's {key} or Key{key}, found {found:?}"
            );
        }
    }

    const WINIT_KEYS: &[WinitKey] = &[
        WinitKey::KeyA,
        WinitKey::KeyB,
        WinitKey::KeyC,
        WinitKey::KeyD,
        WinitKey::KeyE,
        WinitKey::KeyF,
        WinitKey::KeyG,
        WinitKey::KeyH,
        WinitKey::KeyI,
        WinitKey::KeyJ,
        WinitKey::KeyK,
        WinitKey::KeyL,
        WinitKey::KeyM,
        WinitKey::KeyN,
        WinitKey::KeyO,
        WinitKey::KeyP,
        WinitKey::KeyQ,
        WinitKey::KeyR,
        WinitKey::KeyS,
        WinitKey::KeyT,
        WinitKey::KeyU,
        WinitKey::KeyV,
        WinitKey::KeyW,
        WinitKey::KeyX,
        WinitKey::KeyY,
        WinitKey::KeyZ,
        WinitKey::Digit0,
        WinitKey::Digit1,
        WinitKey::Digit2,
        WinitKey::Digit3,
        WinitKey::Digit4,
        WinitKey::Digit5,
        WinitKey::Digit6,
        WinitKey::Digit7,
        WinitKey::Digit8,
        WinitKey::Digit9,
        WinitKey::F1,
        WinitKey::F2,
        WinitKey::F3,
        WinitKey::F4,
        WinitKey::F5,
        WinitKey::F6,
        WinitKey::F7,
        WinitKey::F8,
        WinitKey::F9,
        WinitKey::F10,
        WinitKey::F11,
        WinitKey::F12,
        WinitKey::ShiftLeft,
        WinitKey::ShiftRight,
        WinitKey::ControlLeft,
        WinitKey::ControlRight,
        WinitKey::AltLeft,
        WinitKey::AltRight,
        WinitKey::SuperLeft,
        WinitKey::SuperRight,
        WinitKey::Space,
        WinitKey::Enter,
        WinitKey::Escape,
        WinitKey::Tab,
        WinitKey::Backspace,
        WinitKey::Delete,
        WinitKey::Insert,
        WinitKey::Home,
        WinitKey::End,
        WinitKey::PageUp,
        WinitKey::PageDown,
        WinitKey::ArrowUp,
        WinitKey::ArrowDown,
        WinitKey::ArrowLeft,
        WinitKey::ArrowRight,
        WinitKey::Minus,
        WinitKey::Equal,
        WinitKey::BracketLeft,
        WinitKey::BracketRight,
        WinitKey::Backslash,
        WinitKey::Semicolon,
        WinitKey::Quote,
        WinitKey::Backquote,
        WinitKey::Comma,
        WinitKey::Period,
        WinitKey::Slash,
        WinitKey::CapsLock,
        WinitKey::Numpad0,
        WinitKey::Numpad1,
        WinitKey::Numpad2,
        WinitKey::Numpad3,
        WinitKey::Numpad4,
        WinitKey::Numpad5,
        WinitKey::Numpad6,
        WinitKey::Numpad7,
        WinitKey::Numpad8,
        WinitKey::Numpad9,
        WinitKey::NumpadAdd,
        WinitKey::NumpadSubtract,
        WinitKey::NumpadMultiply,
        WinitKey::NumpadDivide,
        WinitKey::NumpadEnter,
        WinitKey::NumpadDecimal,
    ];
}
