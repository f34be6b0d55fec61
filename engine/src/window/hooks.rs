use crate::render::Renderer;
use bevy_ecs::resource::Resource;
use std::sync::Arc;
use winit::{event::WindowEvent, window::Window};

/// The window to open.
#[derive(Debug, Clone)]
pub struct WindowSettings {
    /// Title bar text.
    pub title: String,
    /// Initial inner width in physical pixels.
    pub width: u32,
    /// Initial inner height in physical pixels.
    pub height: u32,
}

impl Default for WindowSettings {
    fn default() -> Self {
        Self {
            title: "engine".to_owned(),
            width: 1280,
            height: 720,
        }
    }
}

/// Whether the cursor should be grabbed (hidden and held in the window, raw mouse motion
/// turned into [`MouseMotion`](crate::input::MouseMotion)). Written by game code; the window
/// layer applies a change after each frame, trying `Locked` and falling back to `Confined`
/// where the platform (X11) has no lock. The window layer itself writes `false` when the
/// window loses focus and never sets it back: the game decides when to grab again (a click
/// into the world), so a lost focus does not steal the cursor back a frame later.
#[derive(Resource, Debug, Clone, Copy, PartialEq, Eq)]
pub struct CursorGrab {
    /// Grab the cursor.
    pub grabbed: bool,
}

impl Default for CursorGrab {
    fn default() -> Self {
        Self { grabbed: true }
    }
}

/// Asks the window layer to close the window and return from [`run`](super::run) after this
/// frame. Written by game code.
#[derive(Resource, Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct ExitRequested(pub bool);

/// What the window layer hands the game at each hook: the window and the renderer that draws
/// into it.
#[derive(Debug)]
pub struct WindowContext<'a> {
    /// The window.
    pub window: &'a Arc<Window>,
    /// The renderer (its [`GpuContext`](crate::render::GpuContext) owns device and queue).
    pub renderer: &'a mut Renderer,
    /// The surface's format (linear; its sRGB twin is what the scene is drawn into).
    pub surface_format: wgpu::TextureFormat,
}

/// The game's part of the window loop. Every method has a default that does nothing.
///
/// Order in a frame: [`window_event`](Self::window_event) for each event, then on a redraw
/// [`before_update`](Self::before_update), `App::update`, [`prepare_overlay`](Self::prepare_overlay),
/// the scene is drawn, [`record_overlay`](Self::record_overlay) into the same encoder, present,
/// [`after_frame`](Self::after_frame). When the loop ends, however it ends (the window closed,
/// a hook returned `false`, [`ExitRequested`]), [`exiting`](Self::exiting) runs once while the
/// window and the renderer still exist.
pub trait WindowHooks {
    /// The window, device and renderer exist.
    fn started(&mut self, _app: &mut crate::app::App, _cx: WindowContext<'_>) {}
    /// A window event, before the engine converts it. Return `true` when the game consumed it
    /// (an overlay under the pointer, a text field): the engine then does not see it.
    fn window_event(
        &mut self,
        _app: &mut crate::app::App,
        _window: &Window,
        _event: &WindowEvent,
    ) -> bool {
        false
    }
    /// Before the frame's update (reloads, anything that needs the renderer).
    fn before_update(&mut self, _app: &mut crate::app::App, _cx: WindowContext<'_>) {}
    /// After the update, before drawing: build the overlay's UI from the world.
    fn prepare_overlay(&mut self, _app: &mut crate::app::App, _cx: WindowContext<'_>) {}
    /// Record the overlay into `encoder`, drawing into the surface's linear `view`.
    fn record_overlay(
        &mut self,
        _device: &wgpu::Device,
        _queue: &wgpu::Queue,
        _encoder: &mut wgpu::CommandEncoder,
        _view: &wgpu::TextureView,
        _size: (u32, u32),
    ) {
    }
    /// The renderer replaced a lost GPU device ([`Renderer::recover`](crate::render::Renderer::recover)):
    /// make again, on `cx.renderer.context()`, whatever the game made on the old device (an
    /// overlay's renderer and its textures). Called before the next frame draws.
    fn device_replaced(&mut self, _app: &mut crate::app::App, _cx: WindowContext<'_>) {}
    /// After presenting (or skipping) the frame. Return `false` to close the window.
    fn after_frame(&mut self, _app: &mut crate::app::App, _cx: WindowContext<'_>) -> bool {
        true
    }
    /// The loop is ending: the last chance to use the window and the renderer (a final
    /// screenshot). Not called when the window never opened.
    fn exiting(&mut self, _app: &mut crate::app::App, _cx: WindowContext<'_>) {}
}
