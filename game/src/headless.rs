//! `--headless`: a fixed 1/60 s step, N frames into an offscreen target, the last one saved.
use crate::{cli::Cli, script::InputScript, stats::FrameTimes};
use anyhow::{Context as _, Result};
use engine::{
    app::App,
    camera::ViewportSize,
    render::{
        CAPTURE_FORMAT, FrameStats, GpuContext, RenderTarget, Renderer, RendererConfig,
        capture_world,
    },
};
use std::time::Instant;

/// Runs the headless frames and returns the stats line when `--stats` asked for it.
pub fn run(cli: &Cli, mut app: App, mut script: Option<InputScript>) -> Result<Option<String>> {
    let frames = cli.frames.unwrap_or(1).max(1);
    let (width, height) = (cli.size.width, cli.size.height);
    let ctx = GpuContext::headless().context("no GPU adapter for --headless")?;
    log::info!("adapter: {}", ctx.adapter_name());
    let mut renderer = Renderer::new(
        &ctx,
        RendererConfig {
            no_hot_reload: true,
            ..RendererConfig::default()
        },
    )
    .context("cannot start the renderer")?;
    app.insert_resource(ViewportSize { width, height });
    let target = ctx.device.create_texture(&wgpu::TextureDescriptor {
        label: Some("headless target"),
        size: wgpu::Extent3d {
            width,
            height,
            depth_or_array_layers: 1,
        },
        mip_level_count: 1,
        sample_count: 1,
        dimension: wgpu::TextureDimension::D2,
        format: CAPTURE_FORMAT,
        usage: wgpu::TextureUsages::RENDER_ATTACHMENT,
        view_formats: &[],
    });
    let view = target.create_view(&wgpu::TextureViewDescriptor::default());
    let mut times = FrameTimes::default();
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
            let mut encoder = ctx
                .device
                .create_command_encoder(&wgpu::CommandEncoderDescriptor {
                    label: Some("headless frame"),
                });
            renderer
                .render(
                    app.world_mut(),
                    &RenderTarget {
                        view: &view,
                        format: CAPTURE_FORMAT,
                        width,
                        height,
                    },
                    &mut encoder,
                )
                .context("rendering failed")?;
            ctx.queue.submit([encoder.finish()]);
            ctx.device
                .poll(wgpu::PollType::wait_indefinitely())
                .map_err(|e| anyhow::anyhow!("waiting for the GPU failed: {e}"))?;
        }
        times.push(start.elapsed());
    }
    if let (Some(path), Some(image)) = (&cli.screenshot, last_image) {
        crate::save_png(path, &image)?;
    }
    let stats = app
        .world()
        .get_resource::<FrameStats>()
        .copied()
        .unwrap_or_default();
    Ok(cli.stats.then(|| times.json(frames, &stats)))
}
