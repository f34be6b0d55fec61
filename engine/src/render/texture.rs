//! Textures on the GPU.
use crate::assets::{ColorSpace, TextureData};

/// Staged upload bytes after which uploads submit what they wrote and wait (see
/// [`submit_and_wait`]) before staging more: within a texture (written in bands of this
/// size) and across a frame's meshes and textures (the renderer).
pub(crate) const UPLOAD_FLUSH_BYTES: usize = 4 << 20;

/// Submits the uploads written so far and waits until the GPU has copied them, so wgpu frees
/// their staging buffers before the next uploads allocate theirs. Staging buffers are
/// sub-allocated beside the textures in the driver's memory blocks, which outlive them; on a
/// device whose memory is process memory (lavapipe) their pages would stay resident, about
/// doubling what textures cost. With it, the next upload reuses the freed staging range.
pub(crate) fn submit_and_wait(device: &wgpu::Device, queue: &wgpu::Queue) {
    queue.submit(std::iter::empty());
    if let Err(e) = device.poll(wgpu::PollType::wait_indefinitely()) {
        log::warn!("waiting for uploads failed: {e}");
    }
}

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
    /// A texture of more than [`UPLOAD_FLUSH_BYTES`] is written in bands with a submit and a
    /// wait between them, so its staging memory stays that small.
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
        // Written in bands of at most `UPLOAD_FLUSH_BYTES`, each band's staging memory freed
        // before the next is staged (see `submit_and_wait`): a large texture never has its
        // whole size in staging buffers at once.
        let mut staged = 0usize;
        for (level, mip) in mips.iter().take(count).enumerate() {
            let row = mip.width as usize * 4;
            let band_rows = (UPLOAD_FLUSH_BYTES / row).max(1);
            let mut y = 0usize;
            while y < mip.height as usize {
                let rows = band_rows.min(mip.height as usize - y);
                if staged > 0 && staged + rows * row > UPLOAD_FLUSH_BYTES {
                    submit_and_wait(device, queue);
                    staged = 0;
                }
                let Some(band) = mip.data.get(y * row..(y + rows) * row) else {
                    break;
                };
                queue.write_texture(
                    wgpu::TexelCopyTextureInfo {
                        texture: &texture,
                        mip_level: level as u32,
                        origin: wgpu::Origin3d {
                            x: 0,
                            y: y as u32,
                            z: 0,
                        },
                        aspect: wgpu::TextureAspect::All,
                    },
                    band,
                    wgpu::TexelCopyBufferLayout {
                        offset: 0,
                        bytes_per_row: Some(mip.width * 4),
                        rows_per_image: Some(rows as u32),
                    },
                    wgpu::Extent3d {
                        width: mip.width,
                        height: rows as u32,
                        depth_or_array_layers: 1,
                    },
                );
                staged += rows * row;
                y += rows;
            }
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
