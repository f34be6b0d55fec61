//! The windowed game: the engine's window layer plus the egui overlay and the game's requests
//! (reload shaders, reload the scene, screenshots).
use crate::{
    cli::Cli,
    controls::{Requests, UiState},
    panel::Panel,
    scene::{self, SceneInfo},
    script::InputScript,
};
use anyhow::Result;
use engine::{
    app::App,
    render::capture_world,
    window::{CursorGrab, WindowContext, WindowHooks, WindowSettings},
};
use std::{path::PathBuf, time::Instant};

/// Opens the window and flies until it closes (or `--frames` frames have run).
pub fn run(cli: &Cli, app: App, script: Option<InputScript>) -> Result<()> {
    let hooks = Game {
        scene: cli.scene.clone(),
        frames: cli.frames,
        frame: 0,
        script,
        last_screenshot_path: cli.screenshot.clone(),
        overlay: None,
        panel: Panel::default(),
        last_frame: Instant::now(),
        screenshots: 0,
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
        hooks,
    )?;
    Ok(())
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
    frame: u64,
    script: Option<InputScript>,
    last_screenshot_path: Option<PathBuf>,
    overlay: Option<Overlay>,
    panel: Panel,
    last_frame: Instant,
    screenshots: u32,
}

impl Game {
    fn take_requests(&mut self, app: &mut App, cx: WindowContext<'_>) {
        let requests = app
            .world_mut()
            .get_resource_mut::<Requests>()
            .map(|mut r| std::mem::take(&mut *r));
        let Some(requests) = requests else {
            return;
        };
        if requests.reload_shaders {
            let ok = cx.renderer.reload_shaders();
            log::info!("shaders reloaded: {ok}");
        }
        if requests.reload_scene {
            match scene::load_scene(app.world_mut(), &self.scene) {
                Ok(_) => log::info!("{}: reloaded", self.scene.display()),
                Err(e) => {
                    log::error!("{e}");
                    if let Some(mut info) = app.world_mut().get_resource_mut::<SceneInfo>() {
                        info.error = Some(e.to_string());
                    }
                }
            }
        }
        if requests.screenshot {
            self.screenshots += 1;
            let path = PathBuf::from(format!("screenshot-{}.png", self.screenshots));
            self.screenshot(app, cx, &path);
        }
    }

    fn screenshot(&self, app: &mut App, cx: WindowContext<'_>, path: &std::path::Path) {
        let size = cx.window.inner_size();
        match capture_world(cx.renderer, app.world_mut(), size.width, size.height) {
            Ok(image) => match crate::save_png(path, &image) {
                Ok(()) => log::warn!("saved {}", path.display()),
                Err(e) => log::error!("{e:#}"),
            },
            Err(e) => log::error!("screenshot: {e}"),
        }
    }
}

impl WindowHooks for Game {
    fn started(&mut self, _app: &mut App, cx: WindowContext<'_>) {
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

    fn window_event(
        &mut self,
        app: &mut App,
        window: &winit::window::Window,
        event: &winit::event::WindowEvent,
    ) -> bool {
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
        self.panel
            .push_frame_time((now - self.last_frame).as_secs_f32() * 1000.0);
        self.last_frame = now;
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
        let done = self.frames.is_some_and(|n| self.frame >= n);
        if done && let Some(path) = self.last_screenshot_path.clone() {
            self.screenshot(
                app,
                WindowContext {
                    window: cx.window,
                    renderer: cx.renderer,
                    surface_format: cx.surface_format,
                },
                &path,
            );
            return false;
        }
        self.take_requests(app, cx);
        !done
    }
}
