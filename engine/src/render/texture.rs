//! Textures on the GPU.
use crate::assets::{ColorSpace, TextureData};

/// A [`TextureData`] uploaded with its mip chain: sRGB colour as `Rgba8UnormSrgb` (decoded to
/// linear when sampled), linear data as `Rgba8Unorm`.
#[derive(Debug)]
pub struct GpuTexture {
    /// The texture.
    pub texture: wgpu::Texture,
    /// A view of every mip.
    pub view: wgpu::TextureView,
    /// Bytes of texels uploaded, every mip level included.
    pub bytes: u64,
}

impl GpuTexture {
    /// Uploads every mip level whose data has the size it claims; a texture larger than the
    /// device allows is replaced by its first mip that fits (the assets limit sizes already).
    pub fn upload(
        device: &wgpu::Device,
        queue: &wgpu::Queue,
        data: &TextureData,
        label: &str,
    ) -> Self {
        let max = device.limits().max_texture_dimension_2d;
        let mips: Vec<_> = data
            .mips
            .iter()
            .skip_while(|m| m.width > max || m.height > max)
            .take_while(|m| {
                m.width > 0
                    && m.height > 0
                    && m.data.len() == m.width as usize * m.height as usize * 4
            })
            .collect();
        let format = match data.color_space {
            ColorSpace::Srgb => wgpu::TextureFormat::Rgba8UnormSrgb,
            ColorSpace::Linear => wgpu::TextureFormat::Rgba8Unorm,
        };
        let Some(first) = mips.first() else {
            // Nothing usable: a 1x1 magenta, so the fault is visible and nothing panics.
            return Self::solid(device, queue, [255, 0, 255, 255], format, label);
        };
        // Each next mip must halve (the chain the assets build); stop where it does not.
        let mut count = 1;
        while let (Some(prev), Some(next)) = (mips.get(count - 1), mips.get(count)) {
            if next.width != (prev.width / 2).max(1) || next.height != (prev.height / 2).max(1) {
                break;
            }
            count += 1;
        }
        let texture = device.create_texture(&wgpu::TextureDescriptor {
            label: Some(label),
            size: wgpu::Extent3d {
                width: first.width,
                height: first.height,
                depth_or_array_layers: 1,
            },
            mip_level_count: count as u32,
            sample_count: 1,
            dimension: wgpu::TextureDimension::D2,
            format,
            usage: wgpu::TextureUsages::TEXTURE_BINDING | wgpu::TextureUsages::COPY_DST,
            view_formats: &[],
        });
        for (level, mip) in mips.iter().take(count).enumerate() {
            queue.write_texture(
                wgpu::TexelCopyTextureInfo {
                    texture: &texture,
                    mip_level: level as u32,
                    origin: wgpu::Origin3d::ZERO,
                    aspect: wgpu::TextureAspect::All,
                },
                &mip.data,
                wgpu::TexelCopyBufferLayout {
                    offset: 0,
                    bytes_per_row: Some(mip.width * 4),
                    rows_per_image: Some(mip.height),
                },
                wgpu::Extent3d {
                    width: mip.width,
                    height: mip.height,
                    depth_or_array_layers: 1,
                },
            );
        }
        let view = texture.create_view(&wgpu::TextureViewDescriptor {
            label: Some(label),
            ..Default::default()
        });
        let bytes = mips.iter().take(count).map(|m| m.data.len() as u64).sum();
        Self {
            texture,
            view,
            bytes,
        }
    }

    /// A 1×1 texture of one colour.
    pub fn solid(
        device: &wgpu::Device,
        queue: &wgpu::Queue,
        rgba: [u8; 4],
        format: wgpu::TextureFormat,
        label: &str,
    ) -> Self {
        let mut data = TextureData::solid(rgba, ColorSpace::Linear);
        data.color_space = if format.is_srgb() {
            ColorSpace::Srgb
        } else {
            ColorSpace::Linear
        };
        Self::upload(device, queue, &data, label)
    }
}
