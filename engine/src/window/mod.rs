//! The winit window layer: the only engine module that touches winit.
//!
//! [`run`] opens a window in `resumed` (winit 0.30's [`ApplicationHandler`](winit::application::ApplicationHandler)),
//! keeps it in an `Arc`, creates the wgpu surface and a [`Renderer`](crate::render::Renderer)
//! for it, and then, per redraw: game hook → `App::update` → draw → overlay → present.
//!
//! - Keys and mouse buttons become [`KeyboardInput`](crate::input::KeyboardInput) and
//!   [`MouseButtonInput`](crate::input::MouseButtonInput) messages (via [`converters`]); raw
//!   `DeviceEvent::MouseMotion` becomes [`MouseMotion`](crate::input::MouseMotion) while the
//!   cursor is grabbed. These are the same messages a scripted input file writes.
//! - Resizes write [`ViewportSize`](crate::camera::ViewportSize) and reconfigure the surface; a
//!   minimised (0×0) window is never configured and its frames are skipped.
//! - `Outdated`/`Lost` surfaces are reconfigured and `Timeout`/`Occluded` frames skipped.
//! - [`CursorGrab`] grabs the cursor: `Locked`, else `Confined` (X11), and hides it. Losing
//!   the focus releases it (and every held key) until game code grabs it again.
//! - However the loop ends, [`WindowHooks::exiting`] runs while the window and renderer exist.
//! - No display gives [`WindowError::NoDisplay`], whose message suggests `--headless`.
pub mod converters;
mod hooks;
mod runner;

pub use hooks::{CursorGrab, ExitRequested, WindowContext, WindowHooks, WindowSettings};
pub use runner::run;

/// Why the window could not run.
#[derive(Debug, thiserror::Error)]
pub enum WindowError {
    /// No display to open a window on.
    #[error(
        "cannot open a window ({0}); is a display available? Run with --headless to render offscreen"
    )]
    NoDisplay(String),
    /// The surface could not be created.
    #[error("cannot create the window surface: {0}")]
    Surface(String),
    /// The event loop failed.
    #[error("the window's event loop failed: {0}")]
    EventLoop(String),
    /// The renderer could not start or the device was lost.
    #[error(transparent)]
    Render(#[from] crate::render::RenderError),
}
