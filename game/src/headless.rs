//! `--headless`: a fixed 1/60 s step, N frames into an offscreen target, the last one saved.
//! F5, F6, F9 and F12 from an `--input` script act as in the window (see [`crate::requests`]);
//! F12 shots go to the working directory at the `--size` resolution.
use crate::{cli::Cli, requests, script::InputScript, stats::FrameTimes};
use anyhow::{Context as _, Result};
use engine::{
    app::App,
    camera::ViewportSize,
    render::{FrameStats, GpuContext, OffscreenTarget, Renderer, RendererConfig, capture_world},
};
use std::time::Instant;

/// Runs the headless frames and returns the stats line when `--stats` asked for it.
pub fn run(cli: &Cli, mut app: App, mut script: Option<InputScript>) -> Result<Option<String>> {
    let frames = cli.frames.unwrap_or(1);
    let (width, height) = (cli.size.width, cli.size.height);
    let ctx = GpuContext::headless().context("no GPU adapter for --headless")?;
    log::info!("adapter: {}", ctx.adapter_name());
    app.insert_resource(engine::scene::TextureLimits::from_context(&ctx));
    let mut renderer = Renderer::new(
        &ctx,
        RendererConfig {
            no_hot_reload: true,
            ..RendererConfig::default()
        },
    )
    .context("cannot start the renderer")?;
    app.insert_resource(ViewportSize { width, height });
    let mut target = OffscreenTarget::new(&renderer, width, height)
        .context("cannot create the offscreen target")?;
    let mut times = FrameTimes::default();
    let mut probe = crate::stats::GroundProbe::default();
    let mut last_image = None;
    for frame in 0..frames {
        if let Some(script) = script.as_mut() {
            script.deliver(frame, app.world_mut());
        }
        let start = Instant::now();
        app.update();
        let last = frame + 1 == frames;
        if last && cli.screenshot.is_some() {
            last_image = Some(
                capture_world(&mut renderer, app.world_mut(), width, height)
                    .context("rendering the last frame failed")?,
            );
        } else {
            target
                .render_and_wait(&mut renderer, app.world_mut())
                .context("rendering failed")?;
        }
        times.push(start.elapsed());
        let drawn = app
            .world()
            .get_resource::<FrameStats>()
            .copied()
            .unwrap_or_default();
        let clearance = probe.clearance(app.world_mut());
        times.observe(&drawn, clearance);
        handle_requests(cli, &mut app, &mut renderer)?;
    }
    if let (Some(path), Some(image)) = (&cli.screenshot, last_image) {
        crate::save_png(path, &image)?;
    }
    let stats = app
        .world()
        .get_resource::<FrameStats>()
        .copied()
        .unwrap_or_default();
    let combat = crate::combat::round_state(app.world());
    Ok(cli
        .stats
        .then(|| times.json(frames, &stats, combat.as_ref())))
}

/// The keys' requests after a frame, as the window handles them. A screenshot that cannot be
/// written fails the run: a script that asked for one must not pass without it.
fn handle_requests(cli: &Cli, app: &mut App, renderer: &mut Renderer) -> Result<()> {
    let wanted = requests::take(app);
    if wanted.reload_shaders {
        requests::reload_shaders(app, renderer);
    }
    if wanted.reload_scene {
        requests::reload_scene(app, &cli.scene);
    }
    if wanted.lose_device {
        requests::lose_device(renderer);
    }
    if wanted.screenshot {
        let image = capture_world(renderer, app.world_mut(), cli.size.width, cli.size.height)
            .context("rendering the F12 screenshot failed")?;
        let path = requests::save_next_screenshot(&requests::screenshot_dir(), &image)?;
        log::info!("screenshot saved to {}", path.display());
    }
    requests::sync_shader_status(app.world_mut(), renderer.shader_errors());
    Ok(())
}
