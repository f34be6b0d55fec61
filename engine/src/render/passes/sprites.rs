//! The sprite pass: after the opaque world pass, before the cockpit pass. Draws the
//! [`SpriteBatches`] of the frame as camera-facing quads expanded in the vertex shader from
//! one [`SpriteInstance`] each, depth-tested against the world's depth without writing it;
//! one instanced draw per [`SpriteDraw`] (alpha runs back to front, then additive per
//! texture). With MSAA it keeps the colour unresolved for the cockpit pass, which resolves.
//!
//! GPU state kept between frames, all bounded: the pipelines (in the renderer's
//! [`PipelineCache`], one per target format, sample count and blend mode), a grow-only
//! instance buffer, and one texture bind group per
//! resident texture generation drawn recently (textures themselves are the renderer's, shared
//! with materials). [`SpritePass::retain_bind_groups`] drops bind groups of textures the
//! renderer freed or replaced.
use super::ColorTarget;
use crate::camera::CameraView;
use crate::render::error::RenderError;
use crate::render::grow_buffer::GrowBuffer;
use crate::render::pass::{Pass, PassStats, PrepareContext, RecordContext};
use crate::render::pipeline::{
    PipelineSpec, bind_group, create_module, create_render_pipeline_checked,
};
use crate::render::pipeline_cache::{PipelineCache, PipelineKey};
use crate::render::resources::ShaderError;
use crate::sprite::{SpriteBatches, SpriteBlend, SpriteDraw, SpriteInstance};
use std::collections::HashMap;

/// The sprite shader, embedded.
pub const SPRITE_WGSL: &str = include_str!("../../../../shaders/sprite.wgsl");

/// Bind group 0 of the sprite shader. Same field order as `SpriteFrame` in
/// `shaders/sprite.wgsl`.
#[repr(C)]
#[derive(Debug, Clone, Copy, bytemuck::Pod, bytemuck::Zeroable)]
pub struct SpriteFrameUniform {
    /// `clip_from_view × view_from_world`.
    pub clip_from_world: [[f32; 4]; 4],
    /// xyz: the camera's right axis (world); w: 0 (padding).
    pub camera_right: [f32; 4],
    /// xyz: the camera's up axis (world); w: 0 (padding).
    pub camera_up: [f32; 4],
}

const _: () = assert!(size_of::<SpriteFrameUniform>() == 96);

/// Vertex attributes of [`SpriteInstance`], locations 0..=4.
pub const SPRITE_ATTRIBUTES: [wgpu::VertexAttribute; 5] = wgpu::vertex_attr_array![
    0 => Float32x3, 1 => Float32, 2 => Float32x2, 3 => Float32x4, 4 => Float32x4
];

/// A texture as the pass binds it: the renderer's (handle index, generation), or the white
/// fallback for untextured sprites.
pub type SpriteTextureKey = (u32, u32);

/// The key of the white fallback.
pub const WHITE_KEY: SpriteTextureKey = (u32::MAX, 0);

#[derive(Debug)]
struct CachedBindGroup {
    bind_group: wgpu::BindGroup,
    last_used: u64,
}

/// The sprite pass's pipelines and buffers. Owned by the renderer.
#[derive(Debug)]
pub struct SpritePass {
    module: wgpu::ShaderModule,
    texture_layout: wgpu::BindGroupLayout,
    layout: wgpu::PipelineLayout,
    uniform: wgpu::Buffer,
    frame_bind_group: wgpu::BindGroup,
    sampler: wgpu::Sampler,
    instances: GrowBuffer<SpriteInstance>,
    /// Instances written by the last `prepare`.
    count: u32,
    bind_groups: HashMap<SpriteTextureKey, CachedBindGroup>,
    /// This frame's draws (copied from [`SpriteBatches`] by [`Pass::prepare`]).
    draws: Vec<SpriteDraw>,
}

impl SpritePass {
    /// Creates the shader module, layouts, uniform and sampler.
    pub fn new(device: &wgpu::Device) -> Result<Self, ShaderError> {
        let module = create_module(device, "<embedded>/sprite.wgsl", SPRITE_WGSL)?;
        let frame_layout = device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
            label: Some("sprite frame bind group layout"),
            entries: &[wgpu::BindGroupLayoutEntry {
                binding: 0,
                visibility: wgpu::ShaderStages::VERTEX,
                ty: wgpu::BindingType::Buffer {
                    ty: wgpu::BufferBindingType::Uniform,
                    has_dynamic_offset: false,
                    min_binding_size: wgpu::BufferSize::new(size_of::<SpriteFrameUniform>() as u64),
                },
                count: None,
            }],
        });
        let texture_layout = device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
            label: Some("sprite texture bind group layout"),
            entries: &[
                wgpu::BindGroupLayoutEntry {
                    binding: 0,
                    visibility: wgpu::ShaderStages::FRAGMENT,
                    ty: wgpu::BindingType::Texture {
                        sample_type: wgpu::TextureSampleType::Float { filterable: true },
                        view_dimension: wgpu::TextureViewDimension::D2,
                        multisampled: false,
                    },
                    count: None,
                },
                wgpu::BindGroupLayoutEntry {
                    binding: 1,
                    visibility: wgpu::ShaderStages::FRAGMENT,
                    ty: wgpu::BindingType::Sampler(wgpu::SamplerBindingType::Filtering),
                    count: None,
                },
            ],
        });
        let layout = device.create_pipeline_layout(&wgpu::PipelineLayoutDescriptor {
            label: Some("sprite pipeline layout"),
            bind_group_layouts: &[Some(&frame_layout), Some(&texture_layout)],
            immediate_size: 0,
        });
        let uniform = device.create_buffer(&wgpu::BufferDescriptor {
            label: Some("sprite frame uniform"),
            size: size_of::<SpriteFrameUniform>() as u64,
            usage: wgpu::BufferUsages::UNIFORM | wgpu::BufferUsages::COPY_DST,
            mapped_at_creation: false,
        });
        let frame_bind_group = bind_group(
            device,
            "sprite frame bind group",
            &frame_layout,
            &[uniform.as_entire_binding()],
        );
        // Clamped: a sheet cell at the edge must not bleed in the opposite edge's texels.
        let sampler = device.create_sampler(&wgpu::SamplerDescriptor {
            label: Some("sprite sampler"),
            address_mode_u: wgpu::AddressMode::ClampToEdge,
            address_mode_v: wgpu::AddressMode::ClampToEdge,
            address_mode_w: wgpu::AddressMode::ClampToEdge,
            mag_filter: wgpu::FilterMode::Linear,
            min_filter: wgpu::FilterMode::Linear,
            mipmap_filter: wgpu::MipmapFilterMode::Linear,
            ..Default::default()
        });
        Ok(Self {
            module,
            texture_layout,
            layout,
            uniform,
            frame_bind_group,
            sampler,
            instances: GrowBuffer::new("sprite instance buffer", wgpu::BufferUsages::VERTEX, 256),
            count: 0,
            bind_groups: HashMap::new(),
            draws: Vec::new(),
        })
    }

    /// The instance buffer's capacity, in instances (it only grows).
    pub fn instance_capacity(&self) -> u64 {
        self.instances.capacity()
    }

    /// Texture bind groups held.
    pub fn bind_group_count(&self) -> usize {
        self.bind_groups.len()
    }

    /// Queues this frame's camera axes and instances (growing the instance buffer to the
    /// next power of two when they do not fit). Nothing is written without a camera.
    pub fn update(
        &mut self,
        device: &wgpu::Device,
        queue: &wgpu::Queue,
        batches: Option<&SpriteBatches>,
        camera: Option<&CameraView>,
    ) {
        self.count = 0;
        let (Some(batches), Some(camera)) = (batches, camera) else {
            return;
        };
        let count = batches.instances.len() as u64;
        if count == 0 {
            return;
        }
        let uniform = SpriteFrameUniform {
            clip_from_world: camera.clip_from_world.to_cols_array_2d(),
            camera_right: camera.world_from_view.x_axis.to_array(),
            camera_up: camera.world_from_view.y_axis.to_array(),
        };
        queue.write_buffer(&self.uniform, 0, bytemuck::bytes_of(&uniform));
        if self
            .instances
            .write(device, queue, &batches.instances, u64::MAX)
            .is_some()
        {
            self.count = count as u32;
        }
    }

    /// Builds, in `pipelines`, the pipeline of every blend mode `draws` use for a `target`
    /// (format, samples) frame.
    pub fn build_pipelines(
        &self,
        device: &wgpu::Device,
        pipelines: &mut PipelineCache,
        target: (wgpu::TextureFormat, u32),
        draws: &[SpriteDraw],
    ) {
        for blend in [SpriteBlend::Alpha, SpriteBlend::Additive] {
            if draws.iter().any(|d| d.blend == blend) {
                let key = pipeline_key(target, blend);
                pipelines.get_or_build(key, |key| {
                    build_pipeline(device, &self.layout, &self.module, key, blend)
                });
            }
        }
    }

    /// Records the sprite pass into `encoder` (nothing when there is nothing prepared):
    /// loads `color` and `depth` (the world pass's), draws every [`SpriteDraw`] whose pipeline
    /// [`Self::build_pipelines`] built in `pipelines` and whose texture
    /// `resolve` finds (a texture not resident this frame is skipped; `None` draws with
    /// `white`). `frame` is the renderer's frame counter (for the bind group sweep). Returns
    /// the draw calls.
    #[allow(clippy::too_many_arguments)]
    pub fn record_draws<'t>(
        &mut self,
        device: &wgpu::Device,
        encoder: &mut wgpu::CommandEncoder,
        color: ColorTarget<'_>,
        depth: &wgpu::TextureView,
        target: (wgpu::TextureFormat, u32),
        pipelines: &PipelineCache,
        draws: &[SpriteDraw],
        resolve: &dyn Fn(
            crate::assets::Handle<crate::assets::TextureData>,
        ) -> Option<(SpriteTextureKey, &'t wgpu::TextureView)>,
        white: &wgpu::TextureView,
        frame: u64,
    ) -> u32 {
        if self.count == 0 || draws.is_empty() {
            return 0;
        }
        // 1. Bind groups, before the pass borrows them.
        let mut keys: Vec<Option<SpriteTextureKey>> = Vec::with_capacity(draws.len());
        for draw in draws {
            let found = match draw.texture {
                None => Some((WHITE_KEY, white)),
                Some(h) => resolve(h),
            };
            let Some((key, view)) = found else {
                keys.push(None);
                continue;
            };
            let entry = self
                .bind_groups
                .entry(key)
                .or_insert_with(|| CachedBindGroup {
                    bind_group: bind_group(
                        device,
                        "sprite texture bind group",
                        &self.texture_layout,
                        &[
                            wgpu::BindingResource::TextureView(view),
                            wgpu::BindingResource::Sampler(&self.sampler),
                        ],
                    ),
                    last_used: frame,
                });
            entry.last_used = frame;
            keys.push(Some(key));
        }
        let Some(instances) = self.instances.buffer() else {
            return 0;
        };
        // 2. The pass.
        let mut pass =
            super::load_pass(encoder, "sprite pass", color, depth, wgpu::StoreOp::Discard);
        pass.set_bind_group(0, &self.frame_bind_group, &[]);
        pass.set_vertex_buffer(0, instances.slice(..));
        let mut calls = 0;
        let mut last_blend = None;
        for (draw, key) in draws.iter().zip(&keys) {
            let range = draw.instances.start..draw.instances.end.min(self.count);
            let (Some(key), false) = (key, range.is_empty()) else {
                continue;
            };
            let (Some(pipeline), Some(group)) = (
                pipelines.get(pipeline_key(target, draw.blend)),
                self.bind_groups.get(key),
            ) else {
                continue;
            };
            if last_blend != Some(draw.blend) {
                pass.set_pipeline(pipeline);
                last_blend = Some(draw.blend);
            }
            pass.set_bind_group(1, &group.bind_group, &[]);
            pass.draw(0..6, range);
            calls += 1;
        }
        calls
    }

    /// Keeps the texture bind groups for which `keep(key, last_used)` holds (the renderer
    /// keeps those of textures still resident at the same generation, drawn recently).
    pub fn retain_bind_groups(&mut self, keep: impl Fn(SpriteTextureKey, u64) -> bool) {
        self.bind_groups
            .retain(|&key, cached| key == WHITE_KEY || keep(key, cached.last_used));
    }

    /// Drops the bind groups of every generation of the texture at handle index `index`
    /// (it was replaced or freed).
    pub fn forget_texture(&mut self, index: u32) {
        self.bind_groups.retain(|&(i, _), _| i != index);
    }
}

impl Pass for SpritePass {
    fn label(&self) -> &'static str {
        super::SPRITES
    }

    fn prepare(&mut self, ctx: &mut PrepareContext<'_>) -> Result<(), RenderError> {
        let batches = ctx.world.get_resource::<SpriteBatches>();
        self.update(
            &ctx.gpu.device,
            &ctx.gpu.queue,
            batches,
            ctx.camera.as_ref(),
        );
        self.draws.clear();
        if let Some(batches) = batches.filter(|_| self.count > 0) {
            self.draws.extend_from_slice(&batches.draws);
        }
        let target = (ctx.target.format, ctx.target.samples);
        self.build_pipelines(&ctx.gpu.device, ctx.pipelines, target, &self.draws);
        Ok(())
    }

    fn record(&mut self, ctx: &mut RecordContext<'_>) -> PassStats {
        let draws = std::mem::take(&mut self.draws);
        let draw_calls = self.record_draws(
            &ctx.gpu.device,
            ctx.encoder,
            ctx.color,
            ctx.depth,
            (ctx.target.format, ctx.target.samples),
            ctx.pipelines,
            &draws,
            ctx.textures,
            ctx.white,
            ctx.frame,
        );
        self.draws = draws;
        PassStats {
            draw_calls,
            triangles: 0,
        }
    }
}

/// The key of the sprite pipeline for a `target` (format, samples) frame and `blend`.
fn pipeline_key(target: (wgpu::TextureFormat, u32), blend: SpriteBlend) -> PipelineKey {
    PipelineKey::new(super::SPRITES, target.0, target.1).with_variant(match blend {
        SpriteBlend::Alpha => 0,
        SpriteBlend::Additive => 1,
    })
}

fn build_pipeline(
    device: &wgpu::Device,
    layout: &wgpu::PipelineLayout,
    module: &wgpu::ShaderModule,
    key: PipelineKey,
    blend: SpriteBlend,
) -> Result<wgpu::RenderPipeline, String> {
    let (format, samples) = (key.format, key.samples);
    let label = format!("sprite pipeline ({format:?}, {samples}x, {blend:?})");
    let blend_state = match blend {
        SpriteBlend::Alpha => wgpu::BlendState::ALPHA_BLENDING,
        SpriteBlend::Additive => wgpu::BlendState {
            color: wgpu::BlendComponent {
                src_factor: wgpu::BlendFactor::SrcAlpha,
                dst_factor: wgpu::BlendFactor::One,
                operation: wgpu::BlendOperation::Add,
            },
            alpha: wgpu::BlendComponent {
                src_factor: wgpu::BlendFactor::Zero,
                dst_factor: wgpu::BlendFactor::One,
                operation: wgpu::BlendOperation::Add,
            },
        },
    };
    create_render_pipeline_checked(
        device,
        &PipelineSpec {
            label: &label,
            layout,
            module,
            buffers: &[Some(wgpu::VertexBufferLayout {
                array_stride: size_of::<SpriteInstance>() as wgpu::BufferAddress,
                step_mode: wgpu::VertexStepMode::Instance,
                attributes: &SPRITE_ATTRIBUTES,
            })],
            front_face: wgpu::FrontFace::Ccw,
            // Quads face the camera either way round after rotation: draw both faces.
            cull_mode: None,
            depth: Some((false, wgpu::CompareFunction::Less)),
            samples,
            format,
            blend: Some(blend_state),
        },
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_embedded_sprite_shader_validates() {
        if let Err(e) = crate::render::validate_wgsl("sprite.wgsl", SPRITE_WGSL) {
            panic!("{e}");
        }
    }
}
