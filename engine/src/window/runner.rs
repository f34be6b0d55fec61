use super::{
    CursorGrab, ExitRequested, WindowContext, WindowError, WindowHooks, WindowSettings,
    converters::{convert_key, convert_mouse_button, convert_state},
};
use crate::{
    app::App,
    camera::ViewportSize,
    input::{ButtonInput, ButtonState, KeyCode, KeyboardInput, MouseButtonInput, MouseMotion},
    render::{
        Acquired, GpuContext, Renderer, RendererConfig, acquire, render_to_surface, surface_config,
    },
};
use glam::Vec2;
use std::{
    sync::Arc,
    time::{Duration, Instant},
};
use winit::{
    application::ApplicationHandler,
    dpi::PhysicalSize,
    event::{DeviceEvent, DeviceId, WindowEvent},
    event_loop::{ActiveEventLoop, ControlFlow, EventLoop},
    window::{CursorGrabMode, Window, WindowId},
};

/// Opens a window and runs `app` in it until the window closes, a hook returns `false` or
/// [`ExitRequested`] is set; then calls [`WindowHooks::exiting`]. The hooks are borrowed, so
/// the caller reads what they gathered (frame times, errors) afterwards. Errors: no display
/// ([`WindowError::NoDisplay`], which suggests `--headless`), no adapter, or a renderer that
/// could not start.
pub fn run<H: WindowHooks>(
    app: App,
    settings: WindowSettings,
    renderer_config: RendererConfig,
    hooks: &mut H,
) -> Result<(), WindowError> {
    let event_loop = match std::panic::catch_unwind(EventLoop::new) {
        Ok(Ok(event_loop)) => event_loop,
        Ok(Err(e)) => return Err(WindowError::NoDisplay(e.to_string())),
        Err(_) => return Err(WindowError::NoDisplay("the event loop panicked".to_owned())),
    };
    event_loop.set_control_flow(ControlFlow::Poll);
    let mut runner = Runner {
        app,
        settings,
        renderer_config,
        hooks,
        state: None,
        error: None,
    };
    event_loop
        .run_app(&mut runner)
        .map_err(|e| WindowError::EventLoop(e.to_string()))?;
    match runner.error {
        Some(e) => Err(e),
        None => Ok(()),
    }
}

struct Live {
    window: Arc<Window>,
    surface: wgpu::Surface<'static>,
    config: Option<wgpu::SurfaceConfiguration>,
    renderer: Renderer,
    grabbed: bool,
}

struct Runner<'h, H> {
    app: App,
    settings: WindowSettings,
    renderer_config: RendererConfig,
    hooks: &'h mut H,
    state: Option<Live>,
    error: Option<WindowError>,
}

impl<H: WindowHooks> Runner<'_, H> {
    fn start(&mut self, event_loop: &ActiveEventLoop) -> Result<Live, WindowError> {
        let attributes = Window::default_attributes()
            .with_title(self.settings.title.clone())
            .with_inner_size(PhysicalSize::new(self.settings.width, self.settings.height));
        let window = Arc::new(
            event_loop
                .create_window(attributes)
                .map_err(|e| WindowError::NoDisplay(e.to_string()))?,
        );
        let instance =
            wgpu::Instance::new(wgpu::InstanceDescriptor::new_with_display_handle_from_env(
                Box::new(event_loop.owned_display_handle()),
            ));
        let surface = instance
            .create_surface(Arc::clone(&window))
            .map_err(|e| WindowError::Surface(e.to_string()))?;
        let ctx = GpuContext::for_surface(instance, &surface)?;
        log::info!("adapter: {}", ctx.adapter_name());
        let renderer = Renderer::new(&ctx, self.renderer_config.clone())?;
        self.app
            .insert_resource(crate::scene::TextureLimits::from_context(&ctx));
        let size = window.inner_size();
        let mut live = Live {
            window,
            surface,
            config: None,
            renderer,
            grabbed: false,
        };
        live.configure(size.width, size.height);
        self.app.insert_resource(ViewportSize {
            width: size.width,
            height: size.height,
        });
        self.app.init_resource::<CursorGrab>();
        self.app.init_resource::<ExitRequested>();
        Ok(live)
    }

    fn frame(&mut self, event_loop: &ActiveEventLoop) {
        let Some(live) = self.state.as_mut() else {
            return;
        };
        let size = live.window.inner_size();
        if size.width == 0 || size.height == 0 || live.config.is_none() {
            // Minimised: no configure, no frame; look again shortly.
            event_loop.set_control_flow(ControlFlow::WaitUntil(
                Instant::now() + Duration::from_millis(50),
            ));
            return;
        }
        event_loop.set_control_flow(ControlFlow::Poll);
        let format = live
            .config
            .as_ref()
            .map_or(wgpu::TextureFormat::Bgra8Unorm, |c| c.format);
        self.hooks.before_update(
            &mut self.app,
            WindowContext {
                window: &live.window,
                renderer: &mut live.renderer,
                surface_format: format,
            },
        );
        self.app.update();
        live.apply_grab(&self.app);
        self.hooks.prepare_overlay(
            &mut self.app,
            WindowContext {
                window: &live.window,
                renderer: &mut live.renderer,
                surface_format: format,
            },
        );
        if live.renderer.context().is_lost() {
            // A new surface for the window (the old one's swapchain belongs to the lost
            // device), a new device able to present to it, the surface configured on it, the
            // game told; this frame draws the world on it.
            let instance = live.renderer.context().instance.clone();
            let recovered = instance
                .create_surface(Arc::clone(&live.window))
                .map_err(|e| WindowError::Surface(e.to_string()))
                .and_then(|surface| {
                    live.surface = surface;
                    live.renderer
                        .recover(self.app.world_mut(), Some(&live.surface))
                        .map_err(WindowError::from)
                });
            if let Err(e) = recovered {
                self.error = Some(e);
                event_loop.exit();
                return;
            }
            self.app
                .insert_resource(crate::scene::TextureLimits::from_context(
                    live.renderer.context(),
                ));
            live.configure(size.width, size.height);
            self.hooks.device_replaced(
                &mut self.app,
                WindowContext {
                    window: &live.window,
                    renderer: &mut live.renderer,
                    surface_format: live
                        .config
                        .as_ref()
                        .map_or(wgpu::TextureFormat::Bgra8Unorm, |c| c.format),
                },
            );
        }
        if let Some(config) = live.config.clone() {
            match acquire(&live.surface, &config) {
                Acquired::Frame(frame) => {
                    let suboptimal = frame.suboptimal;
                    let ctx = live.renderer.context().clone();
                    let hooks = &mut self.hooks;
                    let result = render_to_surface(
                        &mut live.renderer,
                        self.app.world_mut(),
                        &config,
                        *frame,
                        |encoder, view| {
                            hooks.record_overlay(
                                &ctx.device,
                                &ctx.queue,
                                encoder,
                                view,
                                (config.width, config.height),
                            );
                        },
                    );
                    if let Err(e) = result
                        && !live.renderer.context().is_lost()
                    {
                        log::error!("frame: {e}");
                    }
                    if suboptimal {
                        live.configure(config.width, config.height);
                    }
                }
                Acquired::Skip => {}
                Acquired::Reconfigure => live.configure(size.width, size.height),
            }
        }
        let go_on = self.hooks.after_frame(
            &mut self.app,
            WindowContext {
                window: &live.window,
                renderer: &mut live.renderer,
                surface_format: format,
            },
        );
        let exit = self
            .app
            .world()
            .get_resource::<ExitRequested>()
            .is_some_and(|e| e.0);
        if !go_on || exit {
            event_loop.exit();
        }
    }

    fn release_held_keys(&mut self) {
        let held: Vec<KeyCode> = self
            .app
            .world()
            .get_resource::<ButtonInput<KeyCode>>()
            .map(|k| k.get_pressed().copied().collect())
            .unwrap_or_default();
        for key in held {
            self.app.world_mut().write_message(KeyboardInput {
                key,
                state: ButtonState::Released,
            });
        }
    }
}

impl Live {
    /// Configures the surface for `width × height`; a zero size (minimised) leaves it
    /// unconfigured so frames are skipped until a restore.
    fn configure(&mut self, width: u32, height: u32) {
        self.config = surface_config(self.renderer.context(), &self.surface, width, height);
        if let Some(config) = &self.config {
            self.surface
                .configure(&self.renderer.context().device, config);
        }
    }

    fn apply_grab(&mut self, app: &App) {
        let want = app
            .world()
            .get_resource::<CursorGrab>()
            .is_some_and(|g| g.grabbed);
        if want == self.grabbed {
            return;
        }
        self.grabbed = want;
        if want {
            let locked = self.window.set_cursor_grab(CursorGrabMode::Locked);
            if let Err(e) =
                locked.or_else(|_| self.window.set_cursor_grab(CursorGrabMode::Confined))
            {
                log::warn!("cannot grab the cursor ({e}); mouse look still works from raw motion");
            }
            self.window.set_cursor_visible(false);
        } else {
            let _ = self.window.set_cursor_grab(CursorGrabMode::None);
            self.window.set_cursor_visible(true);
        }
    }
}

impl<H: WindowHooks> ApplicationHandler for Runner<'_, H> {
    fn resumed(&mut self, event_loop: &ActiveEventLoop) {
        if self.state.is_some() {
            return;
        }
        match self.start(event_loop) {
            Ok(mut live) => {
                let format = live
                    .config
                    .as_ref()
                    .map_or(wgpu::TextureFormat::Bgra8Unorm, |c| c.format);
                self.hooks.started(
                    &mut self.app,
                    WindowContext {
                        window: &live.window,
                        renderer: &mut live.renderer,
                        surface_format: format,
                    },
                );
                self.state = Some(live);
            }
            Err(e) => {
                self.error = Some(e);
                event_loop.exit();
            }
        }
    }

    fn window_event(&mut self, event_loop: &ActiveEventLoop, _id: WindowId, event: WindowEvent) {
        let Some(live) = self.state.as_ref() else {
            return;
        };
        let window = Arc::clone(&live.window);
        let consumed = self.hooks.window_event(&mut self.app, &window, &event);
        match event {
            WindowEvent::CloseRequested => event_loop.exit(),
            WindowEvent::Resized(size) => {
                self.app.insert_resource(ViewportSize {
                    width: size.width,
                    height: size.height,
                });
                if let Some(live) = self.state.as_mut() {
                    live.configure(size.width, size.height);
                }
            }
            WindowEvent::RedrawRequested => self.frame(event_loop),
            WindowEvent::Focused(false) => {
                // Keys held while the focus went elsewhere would never see their release.
                self.release_held_keys();
                if let Some(mut grab) = self.app.world_mut().get_resource_mut::<CursorGrab>() {
                    grab.grabbed = false;
                }
                if let Some(live) = self.state.as_mut() {
                    live.apply_grab(&self.app);
                }
            }
            WindowEvent::KeyboardInput { event, .. } if !consumed && !event.repeat => {
                if let Some(key) = convert_key(event.physical_key) {
                    self.app.world_mut().write_message(KeyboardInput {
                        key,
                        state: convert_state(event.state),
                    });
                }
            }
            WindowEvent::MouseInput { state, button, .. } if !consumed => {
                self.app.world_mut().write_message(MouseButtonInput {
                    button: convert_mouse_button(button),
                    state: convert_state(state),
                });
            }
            _ => {}
        }
    }

    fn device_event(&mut self, _event_loop: &ActiveEventLoop, _id: DeviceId, event: DeviceEvent) {
        let grabbed = self.state.as_ref().is_some_and(|l| l.grabbed);
        if let DeviceEvent::MouseMotion { delta } = event
            && grabbed
        {
            // Raw deltas in device units; never scaled by frame time.
            self.app.world_mut().write_message(MouseMotion {
                delta: Vec2::new(delta.0 as f32, delta.1 as f32),
            });
        }
    }

    fn exiting(&mut self, _event_loop: &ActiveEventLoop) {
        let Some(live) = self.state.as_mut() else {
            return;
        };
        let format = live
            .config
            .as_ref()
            .map_or(wgpu::TextureFormat::Bgra8Unorm, |c| c.format);
        self.hooks.exiting(
            &mut self.app,
            WindowContext {
                window: &live.window,
                renderer: &mut live.renderer,
                surface_format: format,
            },
        );
    }

    fn about_to_wait(&mut self, _event_loop: &ActiveEventLoop) {
        if let Some(live) = &self.state {
            live.window.request_redraw();
        }
    }
}
