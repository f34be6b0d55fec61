//! Drawing into a window surface: configuration (linear `Bgra8Unorm` with an sRGB view for
//! the scene, so an overlay such as egui can draw into the linear view), acquiring frames with
//! every `CurrentSurfaceTexture` outcome handled, and presenting.
use super::context::GpuContext;
use super::error::RenderError;
use super::renderer::{RenderTarget, Renderer};
use bevy_ecs::world::World;

/// A surface configuration for `width × height`: the adapter's preferred linear 8-bit format
/// (`Bgra8Unorm` where offered) with its sRGB twin as a view format. `None` for a zero size
/// (a minimised window): don't configure, skip frames.
pub fn surface_config(
    ctx: &GpuContext,
    surface: &wgpu::Surface<'_>,
    width: u32,
    height: u32,
) -> Option<wgpu::SurfaceConfiguration> {
    if width == 0 || height == 0 {
        return None;
    }
    let mut config = surface.get_default_config(&ctx.adapter, width, height)?;
    let caps = surface.get_capabilities(&ctx.adapter);
    let linear = if caps.formats.contains(&wgpu::TextureFormat::Bgra8Unorm) {
        wgpu::TextureFormat::Bgra8Unorm
    } else {
        config.format.remove_srgb_suffix()
    };
    config.format = linear;
    config.view_formats = vec![linear.add_srgb_suffix()];
    let max = ctx.max_texture_dimension();
    config.width = width.min(max);
    config.height = height.min(max);
    Some(config)
}

/// An acquired window frame with its two views.
#[derive(Debug)]
pub struct SurfaceFrame {
    /// The surface texture; hand it to [`present`].
    pub texture: wgpu::SurfaceTexture,
    /// The sRGB view the scene is drawn into.
    pub srgb_view: wgpu::TextureView,
    /// The linear view, for an overlay that wants a linear framebuffer (egui).
    pub linear_view: wgpu::TextureView,
    /// Whether the surface should be reconfigured after presenting.
    pub suboptimal: bool,
}

/// What acquiring a frame gave.
#[derive(Debug)]
pub enum Acquired {
    /// Draw this frame.
    Frame(Box<SurfaceFrame>),
    /// `Timeout` or `Occluded`: skip this frame.
    Skip,
    /// `Outdated` or `Lost`: reconfigure the surface and skip this frame.
    Reconfigure,
}

/// Acquires the next frame of a configured surface.
pub fn acquire(surface: &wgpu::Surface<'_>, config: &wgpu::SurfaceConfiguration) -> Acquired {
    let (texture, suboptimal) = match surface.get_current_texture() {
        wgpu::CurrentSurfaceTexture::Success(t) => (t, false),
        wgpu::CurrentSurfaceTexture::Suboptimal(t) => (t, true),
        wgpu::CurrentSurfaceTexture::Timeout | wgpu::CurrentSurfaceTexture::Occluded => {
            return Acquired::Skip;
        }
        wgpu::CurrentSurfaceTexture::Outdated | wgpu::CurrentSurfaceTexture::Lost => {
            return Acquired::Reconfigure;
        }
        other => {
            log::error!("surface error: {other:?}; skipping the frame");
            return Acquired::Skip;
        }
    };
    let srgb = config
        .view_formats
        .first()
        .copied()
        .unwrap_or(config.format);
    let srgb_view = texture.texture.create_view(&wgpu::TextureViewDescriptor {
        label: Some("surface srgb view"),
        format: Some(srgb),
        ..Default::default()
    });
    let linear_view = texture.texture.create_view(&wgpu::TextureViewDescriptor {
        label: Some("surface linear view"),
        format: Some(config.format),
        ..Default::default()
    });
    Acquired::Frame(Box::new(SurfaceFrame {
        texture,
        srgb_view,
        linear_view,
        suboptimal,
    }))
}

/// Draws the scene into `frame`'s sRGB view, lets `overlay` record into the same encoder
/// (given the linear view), submits and presents.
pub fn render_to_surface(
    renderer: &mut Renderer,
    world: &mut World,
    config: &wgpu::SurfaceConfiguration,
    frame: SurfaceFrame,
    overlay: impl FnOnce(&mut wgpu::CommandEncoder, &wgpu::TextureView),
) -> Result<(), RenderError> {
    let ctx = renderer.context().clone();
    let mut encoder = ctx
        .device
        .create_command_encoder(&wgpu::CommandEncoderDescriptor {
            label: Some("frame encoder"),
        });
    let srgb = config
        .view_formats
        .first()
        .copied()
        .unwrap_or(config.format);
    renderer.render(
        world,
        &RenderTarget {
            view: &frame.srgb_view,
            format: srgb,
            width: config.width,
            height: config.height,
        },
        &mut encoder,
    )?;
    overlay(&mut encoder, &frame.linear_view);
    ctx.queue.submit([encoder.finish()]);
    ctx.queue.present(frame.texture);
    Ok(())
}
