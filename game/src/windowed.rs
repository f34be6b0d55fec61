//! The windowed game: the engine's window layer plus the egui overlay and the game's requests
//! (reload shaders, reload the scene, screenshots). It keeps the headless mode's promises:
//! `--stats` prints its line at exit, `--screenshot` writes the last frame however the window
//! closed, and a screenshot that cannot be written is an error.
use crate::{
    cli::Cli, controls::UiState, panel::Panel, requests, script::InputScript, stats::FrameTimes,
};
use anyhow::{Context as _, Result};
use engine::{
    app::App,
    render::{FrameStats, RenderTarget},
    window::{CursorGrab, WindowContext, WindowHooks, WindowSettings},
};
use std::{path::PathBuf, time::Instant};

/// Opens the window and flies until it closes (or `--frames` frames have run), then writes
/// `--screenshot` and returns the `--stats` line when asked for.
pub fn run(cli: &Cli, app: App, script: Option<InputScript>) -> Result<Option<String>> {
    let mut game = Game {
        scene: cli.scene.clone(),
        frames: cli.frames,
        frame: 0,
        script,
        exit_screenshot: cli.screenshot.clone(),
        overlay: None,
        panel: Panel::default(),
        last_frame: None,
        times: FrameTimes::default(),
        probe: crate::stats::GroundProbe::default(),
        exit_error: None,
        stats: FrameStats::default(),
        combat: None,
        focused: false,
    };
    let settings = WindowSettings {
        title: "cockpit".to_owned(),
        width: cli.size.width,
        height: cli.size.height,
    };
    engine::window::run(
        app,
        settings,
        engine::render::RendererConfig::default(),
        &mut game,
    )?;
    if let Some(e) = game.exit_error {
        return Err(e);
    }
    Ok(cli.stats.then(|| {
        game.times
            .json(game.frame, &game.stats, game.combat.as_ref())
    }))
}

struct Overlay {
    ctx: egui::Context,
    state: egui_winit::State,
    renderer: egui_wgpu::Renderer,
    jobs: Vec<egui::ClippedPrimitive>,
    textures: egui::TexturesDelta,
    pixels_per_point: f32,
}

impl Drop for Overlay {
    fn drop(&mut self) {
        // Deltas of a frame that was never drawn (closing, minimised): nothing left to apply.
        self.textures.clear();
    }
}

struct Game {
    scene: PathBuf,
    frames: Option<u64>,
    /// Frames drawn so far.
    frame: u64,
    script: Option<InputScript>,
    /// `--screenshot`: written when the loop ends.
    exit_screenshot: Option<PathBuf>,
    overlay: Option<Overlay>,
    panel: Panel,
    /// Start of the previous frame; frame time is the interval between frame starts.
    last_frame: Option<Instant>,
    times: FrameTimes,
    /// Measures the camera's height above the terrain for `--stats`.
    probe: crate::stats::GroundProbe,
    /// What went wrong at exit (the final screenshot), reported after the window closed.
    exit_error: Option<anyhow::Error>,
    /// The last frame's statistics, for `--stats`.
    stats: FrameStats,
    /// The round's state after the last frame, for `--stats`.
    combat: Option<crate::combat::CombatState>,
    /// The window has the keyboard focus (from `Focused` events).
    focused: bool,
}

impl Game {
    fn take_requests(&mut self, app: &mut App, cx: WindowContext<'_>) {
        let wanted = requests::take(app);
        if wanted.reload_shaders {
            requests::reload_shaders(app, cx.renderer);
        }
        if wanted.reload_scene {
            requests::reload_scene(app, &self.scene);
        }
        if wanted.lose_device {
            requests::lose_device(cx.renderer);
        }
        if wanted.screenshot {
            let saved = self.capture(app, cx).and_then(|image| {
                requests::save_next_screenshot(&requests::screenshot_dir(), &image)
            });
            match saved {
                Ok(path) => {
                    log::info!("screenshot saved to {}", path.display());
                    self.panel.notify(format!("saved {}", path.display()));
                }
                Err(e) => {
                    log::error!("{e:#}");
                    self.panel.notify(format!("screenshot failed: {e:#}"));
                }
            }
        }
    }

    /// What the window shows (the scene and the overlay) at the window's size, rendered again
    /// into a texture of the surface's format and read back as RGBA8.
    fn capture(&mut self, app: &mut App, cx: WindowContext<'_>) -> Result<image::RgbaImage> {
        let ctx = cx.renderer.context().clone();
        let size = cx.window.inner_size();
        let max = ctx.max_texture_dimension();
        let (width, height) = (size.width.min(max), size.height.min(max));
        anyhow::ensure!(
            width > 0 && height > 0,
            "the window is minimised: nothing to capture"
        );
        let linear = cx.surface_format;
        let swap_red_blue = match linear {
            wgpu::TextureFormat::Bgra8Unorm => true,
            wgpu::TextureFormat::Rgba8Unorm => false,
            other => anyhow::bail!("cannot capture a {other:?} window surface"),
        };
        let srgb = linear.add_srgb_suffix();
        let extent = wgpu::Extent3d {
            width,
            height,
            depth_or_array_layers: 1,
        };
        let texture = ctx.device.create_texture(&wgpu::TextureDescriptor {
            label: Some("window screenshot"),
            size: extent,
            mip_level_count: 1,
            sample_count: 1,
            dimension: wgpu::TextureDimension::D2,
            format: linear,
            usage: wgpu::TextureUsages::RENDER_ATTACHMENT | wgpu::TextureUsages::COPY_SRC,
            view_formats: &[srgb],
        });
        let srgb_view = texture.create_view(&wgpu::TextureViewDescriptor {
            label: Some("window screenshot srgb view"),
            format: Some(srgb),
            ..Default::default()
        });
        let linear_view = texture.create_view(&wgpu::TextureViewDescriptor {
            label: Some("window screenshot linear view"),
            format: Some(linear),
            ..Default::default()
        });
        let mut encoder = ctx
            .device
            .create_command_encoder(&wgpu::CommandEncoderDescriptor {
                label: Some("window screenshot encoder"),
            });
        cx.renderer
            .render(
                app.world_mut(),
                &RenderTarget {
                    view: &srgb_view,
                    format: srgb,
                    width,
                    height,
                },
                &mut encoder,
            )
            .context("rendering the screenshot failed")?;
        self.record_overlay(
            &ctx.device,
            &ctx.queue,
            &mut encoder,
            &linear_view,
            (width, height),
        );
        let mut pixels = engine::render::read_back_rgba8(&ctx, encoder, &texture, width, height)
            .context("reading the screenshot back")?;
        if swap_red_blue {
            for pixel in pixels.chunks_exact_mut(4) {
                pixel.swap(0, 2);
            }
        }
        // What a window shows is opaque, whatever alpha the overlay left behind.
        for pixel in pixels.chunks_exact_mut(4) {
            pixel[3] = 255;
        }
        image::RgbaImage::from_raw(width, height, pixels).context("short screenshot readback")
    }
}

impl Game {
    /// The egui overlay on the renderer's device: at start, and again on a new device after
    /// the old one was lost (its pipeline and font texture lived on the old one).
    fn make_overlay(&mut self, cx: &WindowContext<'_>) {
        let ctx = egui::Context::default();
        let max = cx.renderer.context().max_texture_dimension() as usize;
        let state = egui_winit::State::new(
            ctx.clone(),
            egui::ViewportId::ROOT,
            cx.window.as_ref(),
            Some(cx.window.scale_factor() as f32),
            None,
            Some(max),
        );
        let renderer = egui_wgpu::Renderer::new(
            &cx.renderer.context().device,
            cx.surface_format,
            egui_wgpu::RendererOptions::default(),
        );
        self.overlay = Some(Overlay {
            ctx,
            state,
            renderer,
            jobs: Vec::new(),
            textures: egui::TexturesDelta::default(),
            pixels_per_point: cx.window.scale_factor() as f32,
        });
    }
}

impl WindowHooks for Game {
    fn started(&mut self, _app: &mut App, cx: WindowContext<'_>) {
        self.last_frame = Some(Instant::now());
        self.make_overlay(&cx);
    }

    fn device_replaced(&mut self, _app: &mut App, cx: WindowContext<'_>) {
        self.make_overlay(&cx);
    }

    fn window_event(
        &mut self,
        app: &mut App,
        window: &winit::window::Window,
        event: &winit::event::WindowEvent,
    ) -> bool {
        if let winit::event::WindowEvent::Focused(focused) = event {
            // Only a focus the window had can be lost: a window that never had it (a new
            // window under a bare X server) reports "unfocused" once at start.
            let lost = self.focused && !focused;
            self.focused = *focused;
            if lost && let Some(mut ui) = app.world_mut().get_resource_mut::<UiState>() {
                // The window layer released the cursor; it stays released (panel open) until the
                // player clicks back into the world.
                if ui.flying {
                    log::info!("focus lost at frame {}: cursor released", self.frame);
                }
                ui.flying = false;
            }
        }
        let flying = app
            .world()
            .get_resource::<UiState>()
            .is_none_or(|u| u.flying);
        let Some(overlay) = self.overlay.as_mut() else {
            return false;
        };
        let response = overlay.state.on_window_event(window, event);
        // While flying the panel is closed: every key and click belongs to the game.
        !flying && response.consumed
    }

    fn before_update(&mut self, app: &mut App, cx: WindowContext<'_>) {
        if let Some(script) = self.script.as_mut() {
            script.deliver(self.frame, app.world_mut());
        }
        let now = Instant::now();
        if let Some(last) = self.last_frame {
            let interval = now - last;
            self.panel.push_frame_time(interval.as_secs_f32() * 1000.0);
            self.times.push(interval);
        }
        self.last_frame = Some(now);
        let _ = cx;
    }

    fn prepare_overlay(&mut self, app: &mut App, cx: WindowContext<'_>) {
        let flying = app
            .world()
            .get_resource::<UiState>()
            .is_none_or(|u| u.flying);
        if let Some(mut grab) = app.world_mut().get_resource_mut::<CursorGrab>()
            && grab.grabbed != flying
        {
            grab.grabbed = flying;
        }
        let Some(overlay) = self.overlay.as_mut() else {
            return;
        };
        let raw = overlay.state.take_egui_input(cx.window);
        let panel = &mut self.panel;
        let world = app.world_mut();
        let output = overlay
            .ctx
            .run_ui(raw, |ui| panel.ui(&ui.ctx().clone(), world));
        overlay
            .state
            .handle_platform_output(cx.window, output.platform_output);
        overlay.pixels_per_point = output.pixels_per_point;
        overlay.jobs = overlay
            .ctx
            .tessellate(output.shapes, output.pixels_per_point);
        overlay.textures.append(output.textures_delta);
    }

    fn record_overlay(
        &mut self,
        device: &wgpu::Device,
        queue: &wgpu::Queue,
        encoder: &mut wgpu::CommandEncoder,
        view: &wgpu::TextureView,
        size: (u32, u32),
    ) {
        let Some(overlay) = self.overlay.as_mut() else {
            return;
        };
        let textures = std::mem::take(&mut overlay.textures);
        for (id, deltas) in &textures.set {
            for delta in deltas {
                overlay.renderer.update_texture(device, queue, *id, delta);
            }
        }
        let screen = egui_wgpu::ScreenDescriptor {
            size_in_pixels: [size.0, size.1],
            pixels_per_point: overlay.pixels_per_point,
        };
        let extra = overlay
            .renderer
            .update_buffers(device, queue, encoder, &overlay.jobs, &screen);
        if !extra.is_empty() {
            queue.submit(extra);
        }
        {
            let mut pass = encoder
                .begin_render_pass(&wgpu::RenderPassDescriptor {
                    label: Some("egui"),
                    color_attachments: &[Some(wgpu::RenderPassColorAttachment {
                        view,
                        resolve_target: None,
                        depth_slice: None,
                        ops: wgpu::Operations {
                            load: wgpu::LoadOp::Load,
                            store: wgpu::StoreOp::Store,
                        },
                    })],
                    depth_stencil_attachment: None,
                    timestamp_writes: None,
                    occlusion_query_set: None,
                    multiview_mask: None,
                })
                .forget_lifetime();
            overlay.renderer.render(&mut pass, &overlay.jobs, &screen);
        }
        for id in &textures.free {
            overlay.renderer.free_texture(id);
        }
        // Handled: egui panics when an unapplied delta is dropped.
        let mut textures = textures;
        textures.clear();
    }

    fn after_frame(&mut self, app: &mut App, cx: WindowContext<'_>) -> bool {
        self.frame += 1;
        if let Some(stats) = app.world().get_resource::<FrameStats>() {
            self.stats = *stats;
        }
        let clearance = self.probe.clearance(app.world_mut());
        self.times.observe(&self.stats, clearance);
        self.combat = crate::combat::round_state(app.world());
        requests::sync_shader_status(app.world_mut(), cx.renderer.shader_errors());
        let done = self.frames.is_some_and(|n| self.frame >= n);
        self.take_requests(app, cx);
        !done
    }

    fn exiting(&mut self, app: &mut App, cx: WindowContext<'_>) {
        let Some(path) = self.exit_screenshot.clone() else {
            return;
        };
        let saved = self
            .capture(app, cx)
            .and_then(|image| crate::save_png(&path, &image));
        match saved {
            Ok(()) => log::info!("screenshot saved to {}", path.display()),
            Err(e) => self.exit_error = Some(e),
        }
    }
}
