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

/// Writes texture levels in bands of whole rows, so that no more than
/// [`UPLOAD_FLUSH_BYTES`] are staged at once: before a band would take the staged bytes past
/// it, what was written so far is submitted and waited for ([`submit_and_wait`]). Shared by
/// every texture upload (colour maps, terrain heights, skybox faces), so a large texture of
/// any format costs its band, not its size, in staging memory. A level smaller than one band
/// is one write; levels and layers written in a row share the budget.
pub(crate) struct BandedUpload<'a> {
    device: &'a wgpu::Device,
    queue: &'a wgpu::Queue,
    /// Bytes staged since the last flush.
    staged: usize,
    /// Flushes so far.
    flushes: u32,
}

impl<'a> BandedUpload<'a> {
    /// A writer with nothing staged.
    pub(crate) fn new(device: &'a wgpu::Device, queue: &'a wgpu::Queue) -> Self {
        Self {
            device,
            queue,
            staged: 0,
            flushes: 0,
        }
    }

    /// Writes one level of one layer of `texture`: `data` holds the level's rows, top first,
    /// tightly packed (the level's size and the bytes of a texel come from the texture).
    /// Returns the bytes written: fewer than the level's (the whole rows that fit) when `data`
    /// is shorter, nothing for a level the texture does not have or a format without a
    /// single copy size (depth-stencil).
    pub(crate) fn write(
        &mut self,
        texture: &wgpu::Texture,
        mip_level: u32,
        layer: u32,
        data: &[u8],
    ) -> usize {
        let texel = texture
            .format()
            .block_copy_size(Some(wgpu::TextureAspect::All));
        let (Some(texel), true) = (texel, mip_level < texture.mip_level_count()) else {
            return 0;
        };
        let size = texture
            .size()
            .mip_level_size(mip_level, texture.dimension());
        let (width, height) = (size.width, size.height);
        let row = width as usize * texel as usize;
        if row == 0 {
            return 0;
        }
        let height = (height as usize).min(data.len() / row);
        let band_rows = (UPLOAD_FLUSH_BYTES / row).max(1);
        let mut y = 0usize;
        while y < height {
            let rows = band_rows.min(height - y);
            if self.staged > 0 && self.staged + rows * row > UPLOAD_FLUSH_BYTES {
                self.flush();
            }
            let Some(band) = data.get(y * row..(y + rows) * row) else {
                break;
            };
            self.queue.write_texture(
                wgpu::TexelCopyTextureInfo {
                    texture,
                    mip_level,
                    origin: wgpu::Origin3d {
                        x: 0,
                        y: y as u32,
                        z: layer,
                    },
                    aspect: wgpu::TextureAspect::All,
                },
                band,
                wgpu::TexelCopyBufferLayout {
                    offset: 0,
                    bytes_per_row: Some(row as u32),
                    rows_per_image: Some(rows as u32),
                },
                wgpu::Extent3d {
                    width,
                    height: rows as u32,
                    depth_or_array_layers: 1,
                },
            );
            self.staged += rows * row;
            y += rows;
        }
        y * row
    }

    /// Submits and waits for what was staged, if anything: the next writes start from an
    /// empty budget.
    pub(crate) fn flush(&mut self) {
        if self.staged > 0 {
            submit_and_wait(self.device, self.queue);
            self.staged = 0;
            self.flushes += 1;
        }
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
        Self::update(device, queue, None, data, label)
    }

    /// Uploads `data` like [`Self::upload`], into `old`'s texture when it has the same size,
    /// format and number of mip levels (a reload of the same shape: the texture, its view and
    /// every bind group holding them stay valid), else into a new one.
    pub fn update(
        device: &wgpu::Device,
        queue: &wgpu::Queue,
        old: Option<Self>,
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
        let size = wgpu::Extent3d {
            width: first.width,
            height: first.height,
            depth_or_array_layers: 1,
        };
        let reusable = old.filter(|old| {
            old.texture.size() == size
                && old.texture.format() == format
                && old.texture.mip_level_count() == count as u32
        });
        let (texture, view) = match reusable {
            Some(old) => (old.texture, old.view),
            None => {
                let texture = device.create_texture(&wgpu::TextureDescriptor {
                    label: Some(label),
                    size,
                    mip_level_count: count as u32,
                    sample_count: 1,
                    dimension: wgpu::TextureDimension::D2,
                    format,
                    usage: wgpu::TextureUsages::TEXTURE_BINDING | wgpu::TextureUsages::COPY_DST,
                    view_formats: &[],
                });
                let view = texture.create_view(&wgpu::TextureViewDescriptor {
                    label: Some(label),
                    ..Default::default()
                });
                (texture, view)
            }
        };
        // Written in bands of at most `UPLOAD_FLUSH_BYTES` (see `BandedUpload`): a large
        // texture never has its whole size in staging buffers at once.
        let mut upload = BandedUpload::new(device, queue);
        for (level, mip) in mips.iter().take(count).enumerate() {
            upload.write(&texture, level as u32, 0, &mip.data);
        }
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

impl super::residency::GpuBytes for GpuTexture {
    fn gpu_bytes(&self) -> u64 {
        self.bytes
    }
}

#[cfg(test)]
mod tests {
    #![allow(clippy::unwrap_used)]
    use super::*;
    use crate::render::context::test_gpu as gpu;

    #[test]
    fn a_level_larger_than_the_budget_arrives_whole_in_bands() {
        let Some(ctx) = gpu("a_level_larger_than_the_budget_arrives_whole_in_bands") else {
            return;
        };
        // 600 × 4000 four-byte texels (R32Float, as terrain heights): 9.6 MB, three bands.
        let (width, height) = (600u32, 4000u32);
        let values: Vec<f32> = (0..width * height).map(|i| i as f32).collect();
        let texture = ctx.device.create_texture(&wgpu::TextureDescriptor {
            label: Some("banded upload test"),
            size: wgpu::Extent3d {
                width,
                height,
                depth_or_array_layers: 1,
            },
            mip_level_count: 1,
            sample_count: 1,
            dimension: wgpu::TextureDimension::D2,
            format: wgpu::TextureFormat::R32Float,
            usage: wgpu::TextureUsages::COPY_DST | wgpu::TextureUsages::COPY_SRC,
            view_formats: &[],
        });
        let mut upload = BandedUpload::new(&ctx.device, &ctx.queue);
        let written = upload.write(&texture, 0, 0, bytemuck::cast_slice(&values));
        upload.flush();
        assert_eq!(written, values.len() * 4);
        // A flush before the second and the third band, and the last one.
        assert_eq!(upload.flushes, 3);
        let encoder = ctx
            .device
            .create_command_encoder(&wgpu::CommandEncoderDescriptor {
                label: Some("banded upload test readback"),
            });
        let back = crate::render::capture::read_back_rgba8(&ctx, encoder, &texture, width, height)
            .unwrap();
        let back: &[f32] = bytemuck::cast_slice(&back);
        let first_wrong = back.iter().zip(&values).position(|(a, b)| a != b);
        assert_eq!(
            first_wrong, None,
            "texels differ from the first wrong one on"
        );
        assert_eq!(back.len(), values.len());
    }

    #[test]
    fn a_short_level_writes_the_rows_it_has() {
        let Some(ctx) = gpu("a_short_level_writes_the_rows_it_has") else {
            return;
        };
        let texture = ctx.device.create_texture(&wgpu::TextureDescriptor {
            label: Some("short upload test"),
            size: wgpu::Extent3d {
                width: 4,
                height: 4,
                depth_or_array_layers: 1,
            },
            mip_level_count: 1,
            sample_count: 1,
            dimension: wgpu::TextureDimension::D2,
            format: wgpu::TextureFormat::Rgba8Unorm,
            usage: wgpu::TextureUsages::COPY_DST,
            view_formats: &[],
        });
        let mut upload = BandedUpload::new(&ctx.device, &ctx.queue);
        // Two and a half rows of four texels: the two whole rows are written, nothing panics.
        assert_eq!(upload.write(&texture, 0, 0, &[7u8; 40]), 32);
        // A level the texture does not have: nothing written, nothing panics.
        assert_eq!(upload.write(&texture, 1, 0, &[7u8; 64]), 0);
        upload.flush();
        assert_eq!(upload.flushes, 1);
    }
}
