//! Headless capture: render a frame into an offscreen texture and read it back as RGBA8.
use super::context::GpuContext;
use super::error::RenderError;
use super::renderer::{RenderTarget, Renderer};
use crate::app::App;
use crate::camera::ViewportSize;
use bevy_ecs::world::World;

/// The format of captured frames: sRGB-encoded RGBA8, as a PNG stores it.
pub const CAPTURE_FORMAT: wgpu::TextureFormat = wgpu::TextureFormat::Rgba8UnormSrgb;

/// Sets [`ViewportSize`] to `width × height`, runs one frame of `app` (so cameras take the
/// aspect and the `Render` schedule extracts) and captures it.
pub fn capture_app_frame(
    renderer: &mut Renderer,
    app: &mut App,
    width: u32,
    height: u32,
) -> Result<image::RgbaImage, RenderError> {
    let size = ViewportSize { width, height };
    if app.world().get_resource::<ViewportSize>() != Some(&size) {
        app.insert_resource(size);
    }
    app.update();
    capture_world(renderer, app.world_mut(), width, height)
}

/// An offscreen colour target in [`CAPTURE_FORMAT`], for rendering frames nobody reads back
/// (headless runs, benchmarks); [`capture_world`] is the one that reads pixels.
#[derive(Debug)]
pub struct OffscreenTarget {
    view: wgpu::TextureView,
    /// The device the target was made on (a renderer that replaced a lost device draws into
    /// a new one).
    device: wgpu::Device,
    width: u32,
    height: u32,
}

impl OffscreenTarget {
    /// A `width × height` target; sizes of zero or over the device's limit are errors.
    pub fn new(renderer: &Renderer, width: u32, height: u32) -> Result<Self, RenderError> {
        let ctx = renderer.context();
        let max = ctx.max_texture_dimension();
        if width == 0 || height == 0 || width > max || height > max {
            return Err(RenderError::BadTargetSize { width, height, max });
        }
        let texture = ctx.device.create_texture(&wgpu::TextureDescriptor {
            label: Some("offscreen target"),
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
        let view = texture.create_view(&wgpu::TextureViewDescriptor {
            label: Some("offscreen target view"),
            ..Default::default()
        });
        Ok(Self {
            view,
            device: ctx.device.clone(),
            width,
            height,
        })
    }

    /// Renders what the last `Render` schedule extracted from `world`, submits it and waits
    /// for the GPU to finish, so the time taken is the frame's. When the device is lost the
    /// renderer replaces it ([`Renderer::recover`]), the target is made again on the new one
    /// and the frame drawn again.
    pub fn render_and_wait(
        &mut self,
        renderer: &mut Renderer,
        world: &mut World,
    ) -> Result<(), RenderError> {
        match self.render_once(renderer, world) {
            Err(_) if renderer.context().is_lost() => {
                renderer.recover(world, None)?;
                self.render_once(renderer, world)
            }
            done => done,
        }
    }

    fn render_once(
        &mut self,
        renderer: &mut Renderer,
        world: &mut World,
    ) -> Result<(), RenderError> {
        if renderer.context().device != self.device {
            *self = Self::new(renderer, self.width, self.height)?;
        }
        let ctx = renderer.context().clone();
        let mut encoder = ctx
            .device
            .create_command_encoder(&wgpu::CommandEncoderDescriptor {
                label: Some("offscreen frame"),
            });
        renderer.render(
            world,
            &RenderTarget {
                view: &self.view,
                format: CAPTURE_FORMAT,
                width: self.width,
                height: self.height,
            },
            &mut encoder,
        )?;
        ctx.queue.submit([encoder.finish()]);
        ctx.device
            .poll(wgpu::PollType::wait_indefinitely())
            .map_err(|e| RenderError::Readback(e.to_string()))?;
        if ctx.is_lost() {
            return Err(RenderError::DeviceLost);
        }
        Ok(())
    }
}

/// Renders what the last `Render` schedule extracted from `world` into a `width × height`
/// offscreen texture and reads it back (rows unpadded, top row first). When the device is
/// lost the renderer replaces it ([`Renderer::recover`]) and the frame is drawn again on the
/// new one.
pub fn capture_world(
    renderer: &mut Renderer,
    world: &mut World,
    width: u32,
    height: u32,
) -> Result<image::RgbaImage, RenderError> {
    match capture_once(renderer, world, width, height) {
        Err(_) if renderer.context().is_lost() => {
            renderer.recover(world, None)?;
            capture_once(renderer, world, width, height)
        }
        done => done,
    }
}

fn capture_once(
    renderer: &mut Renderer,
    world: &mut World,
    width: u32,
    height: u32,
) -> Result<image::RgbaImage, RenderError> {
    let ctx = renderer.context().clone();
    let max = ctx.max_texture_dimension();
    if width == 0 || height == 0 || width > max || height > max {
        return Err(RenderError::BadTargetSize { width, height, max });
    }
    let device = &ctx.device;
    let size = wgpu::Extent3d {
        width,
        height,
        depth_or_array_layers: 1,
    };
    let texture = device.create_texture(&wgpu::TextureDescriptor {
        label: Some("capture target"),
        size,
        mip_level_count: 1,
        sample_count: 1,
        dimension: wgpu::TextureDimension::D2,
        format: CAPTURE_FORMAT,
        usage: wgpu::TextureUsages::RENDER_ATTACHMENT | wgpu::TextureUsages::COPY_SRC,
        view_formats: &[],
    });
    let view = texture.create_view(&wgpu::TextureViewDescriptor {
        label: Some("capture target view"),
        ..Default::default()
    });
    let mut encoder = device.create_command_encoder(&wgpu::CommandEncoderDescriptor {
        label: Some("capture encoder"),
    });
    renderer.render(
        world,
        &RenderTarget {
            view: &view,
            format: CAPTURE_FORMAT,
            width,
            height,
        },
        &mut encoder,
    )?;
    let pixels = read_back_rgba8(&ctx, encoder, &texture, width, height)?;
    image::RgbaImage::from_raw(width, height, pixels)
        .ok_or_else(|| RenderError::Readback("short readback".to_owned()))
}

/// Copies mip 0 of `texture` (four bytes a texel, `width × height`) into a readback buffer at
/// the end of `encoder`, submits it, waits for the GPU and returns the texels with the rows
/// unpadded, top row first. Both the offscreen capture and a window's screenshot end with it.
pub fn read_back_rgba8(
    ctx: &GpuContext,
    mut encoder: wgpu::CommandEncoder,
    texture: &wgpu::Texture,
    width: u32,
    height: u32,
) -> Result<Vec<u8>, RenderError> {
    let unpadded = width * 4;
    let padded =
        unpadded.div_ceil(wgpu::COPY_BYTES_PER_ROW_ALIGNMENT) * wgpu::COPY_BYTES_PER_ROW_ALIGNMENT;
    let buffer = ctx.device.create_buffer(&wgpu::BufferDescriptor {
        label: Some("capture readback"),
        size: u64::from(padded) * u64::from(height),
        usage: wgpu::BufferUsages::COPY_DST | wgpu::BufferUsages::MAP_READ,
        mapped_at_creation: false,
    });
    encoder.copy_texture_to_buffer(
        wgpu::TexelCopyTextureInfo {
            texture,
            mip_level: 0,
            origin: wgpu::Origin3d::ZERO,
            aspect: wgpu::TextureAspect::All,
        },
        wgpu::TexelCopyBufferInfo {
            buffer: &buffer,
            layout: wgpu::TexelCopyBufferLayout {
                offset: 0,
                bytes_per_row: Some(padded),
                rows_per_image: Some(height),
            },
        },
        wgpu::Extent3d {
            width,
            height,
            depth_or_array_layers: 1,
        },
    );
    ctx.queue.submit([encoder.finish()]);
    let slice = buffer.slice(..);
    let (tx, rx) = std::sync::mpsc::channel();
    slice.map_async(wgpu::MapMode::Read, move |r| {
        let _ = tx.send(r);
    });
    ctx.device
        .poll(wgpu::PollType::wait_indefinitely())
        .map_err(|e| RenderError::Readback(e.to_string()))?;
    rx.recv()
        .map_err(|e| RenderError::Readback(e.to_string()))?
        .map_err(|e| RenderError::Readback(e.to_string()))?;
    if ctx.is_lost() {
        return Err(RenderError::DeviceLost);
    }
    let mapped = slice
        .get_mapped_range()
        .map_err(|e| RenderError::Readback(e.to_string()))?;
    let mut pixels = Vec::with_capacity((unpadded * height) as usize);
    for row in mapped.chunks(padded as usize).take(height as usize) {
        pixels.extend_from_slice(&row[..unpadded as usize]);
    }
    drop(mapped);
    buffer.unmap();
    Ok(pixels)
}
