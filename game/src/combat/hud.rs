//! The combat HUD, drawn with the engine's HUD overlay.

/// Draws this frame's HUD.
pub fn draw_hud() {}
