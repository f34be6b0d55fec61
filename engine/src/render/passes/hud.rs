//! The HUD pass: draws the [`Hud`]'s triangles over the finished frame, straight into the
//! resolved single-sample target (colour loaded, no depth), alpha-blended. Drawn after the
//! cockpit pass, so the HUD covers the world and the cockpit.
//!
//! Owns its shader (the embedded `shaders/hud.wgsl`; its pipelines, one per target format, are
//! built on first use in the renderer's [`PipelineCache`]), the target-size uniform and a grow-only vertex buffer. An empty HUD
//! records nothing: no pass, no buffer bound.
use crate::hud::{Hud, HudVertex};
use crate::render::context::GpuContext;
use crate::render::error::RenderError;
use crate::render::grow_buffer::GrowBuffer;
use crate::render::pass::{Pass, PassStats, PrepareContext, RecordContext};
use crate::render::pipeline::{
    HUD_SHADER, PipelineSpec, bind_group, create_module, create_render_pipeline_checked,
};
use crate::render::pipeline_cache::{PipelineCache, PipelineKey};

/// Bind group 0 of the HUD shader. Same field order as `HudFrame` in `shaders/hud.wgsl`.
#[repr(C)]
#[derive(Debug, Clone, Copy, PartialEq, bytemuck::Pod, bytemuck::Zeroable)]
pub struct HudUniform {
    /// xy: the target's width and height in pixels; zw: 0 (padding to 16 bytes).
    pub target_size: [f32; 4],
}

const _: () = assert!(size_of::<HudUniform>() == 16);

/// Vertex attributes of [`HudVertex`]: position at 0, colour at 1.
pub const HUD_VERTEX_ATTRIBUTES: [wgpu::VertexAttribute; 2] =
    wgpu::vertex_attr_array![0 => Float32x2, 1 => Float32x4];

/// Fewest vertices the vertex buffer is made for (it grows in powers of two).
const MIN_VERTEX_CAPACITY: u64 = 1024;

/// The HUD's GPU side: shader, layout, uniform and vertex buffer. Lives in the renderer.
#[derive(Debug)]
pub struct HudPass {
    /// `None` when the embedded shader failed to compile (logged once; the HUD is not drawn).
    module: Option<wgpu::ShaderModule>,
    layout: wgpu::PipelineLayout,
    uniform: wgpu::Buffer,
    bind_group: wgpu::BindGroup,
    vertices: GrowBuffer<HudVertex>,
    /// Vertices written by the last `update` (0: nothing to draw).
    count: u64,
}

impl HudPass {
    /// Creates the shader module, the layouts and the uniform.
    pub fn new(device: &wgpu::Device) -> Self {
        let (file, source) = HUD_SHADER;
        let module = match create_module(device, &format!("<embedded>/{file}"), source) {
            Ok(m) => Some(m),
            Err(e) => {
                log::error!("{e}; the HUD is not drawn");
                None
            }
        };
        let bind_group_layout = device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
            label: Some("hud bind group layout"),
            entries: &[wgpu::BindGroupLayoutEntry {
                binding: 0,
                visibility: wgpu::ShaderStages::VERTEX,
                ty: wgpu::BindingType::Buffer {
                    ty: wgpu::BufferBindingType::Uniform,
                    has_dynamic_offset: false,
                    min_binding_size: wgpu::BufferSize::new(size_of::<HudUniform>() as u64),
                },
                count: None,
            }],
        });
        let layout = device.create_pipeline_layout(&wgpu::PipelineLayoutDescriptor {
            label: Some("hud pipeline layout"),
            bind_group_layouts: &[Some(&bind_group_layout)],
            immediate_size: 0,
        });
        let uniform = device.create_buffer(&wgpu::BufferDescriptor {
            label: Some("hud uniform"),
            size: size_of::<HudUniform>() as u64,
            usage: wgpu::BufferUsages::UNIFORM | wgpu::BufferUsages::COPY_DST,
            mapped_at_creation: false,
        });
        let bind_group = bind_group(
            device,
            "hud bind group",
            &bind_group_layout,
            &[uniform.as_entire_binding()],
        );
        Self {
            module,
            layout,
            uniform,
            bind_group,
            vertices: GrowBuffer::new(
                "hud vertex buffer",
                wgpu::BufferUsages::VERTEX,
                MIN_VERTEX_CAPACITY,
            ),
            count: 0,
        }
    }

    /// The vertex buffer's capacity, in vertices (it only grows; 0 before the first HUD).
    pub fn vertex_capacity(&self) -> u64 {
        self.vertices.capacity()
    }

    /// Writes `hud`'s vertices and the target size (queued on the context's queue, so they
    /// reach the GPU with the caller's next submit) for [`Pass::record`] to draw into a
    /// `format` target of `size` (width and height in pixels), building the pipeline for
    /// `format` in `pipelines` on first use. An empty HUD draws nothing.
    pub fn update(
        &mut self,
        ctx: &GpuContext,
        pipelines: &mut PipelineCache,
        format: wgpu::TextureFormat,
        size: [u32; 2],
        hud: Option<&Hud>,
    ) {
        self.count = 0;
        let Some(vertices) = hud.map(Hud::vertices).filter(|v| !v.is_empty()) else {
            return;
        };
        let device = &ctx.device;
        // A HUD larger than the device's biggest buffer draws what fits, whole triangles.
        let stride = size_of::<HudVertex>() as u64;
        let fits = (device.limits().max_buffer_size / stride).min(u64::from(u32::MAX)) / 3 * 3;
        let count = (vertices.len() as u64).min(fits);
        if count < vertices.len() as u64 {
            log::warn!(
                "HUD of {} vertices is larger than the device allows; drawing {count}",
                vertices.len()
            );
        }
        if count == 0 || !self.ensure_pipeline(device, pipelines, format) {
            return;
        }
        if self
            .vertices
            .write(device, &ctx.queue, &vertices[..count as usize], fits)
            .is_none()
        {
            return;
        }
        let uniform = HudUniform {
            target_size: [size[0] as f32, size[1] as f32, 0.0, 0.0],
        };
        ctx.queue
            .write_buffer(&self.uniform, 0, bytemuck::bytes_of(&uniform));
        self.count = count;
    }

    /// Builds the pipeline for `format` on first use; `false` if that failed (now or before).
    fn ensure_pipeline(
        &self,
        device: &wgpu::Device,
        pipelines: &mut PipelineCache,
        format: wgpu::TextureFormat,
    ) -> bool {
        let Some(module) = self.module.as_ref() else {
            return false;
        };
        pipelines
            .get_or_build(pipeline_key(format), |_| {
                build_pipeline(device, &self.layout, module, format)
                    .map_err(|e| format!("{e}; the HUD is not drawn into {format:?} targets"))
            })
            .is_some()
    }
}

impl Pass for HudPass {
    fn label(&self) -> &'static str {
        super::HUD
    }

    fn prepare(&mut self, ctx: &mut PrepareContext<'_>) -> Result<(), RenderError> {
        let size = [ctx.target.width, ctx.target.height];
        self.update(
            ctx.gpu,
            ctx.pipelines,
            ctx.target.format,
            size,
            ctx.world.get_resource::<Hud>(),
        );
        Ok(())
    }

    fn record(&mut self, ctx: &mut RecordContext<'_>) -> PassStats {
        let Some(buffer) = self.vertices.buffer() else {
            return PassStats::default();
        };
        let pipeline = ctx
            .pipelines
            .get(pipeline_key(ctx.target.format))
            .filter(|_| self.count > 0);
        let Some(pipeline) = pipeline else {
            return PassStats::default();
        };
        let mut pass = ctx.encoder.begin_render_pass(&wgpu::RenderPassDescriptor {
            label: Some("hud pass"),
            color_attachments: &[Some(wgpu::RenderPassColorAttachment {
                view: ctx.output,
                depth_slice: None,
                resolve_target: None,
                ops: wgpu::Operations {
                    load: wgpu::LoadOp::Load,
                    store: wgpu::StoreOp::Store,
                },
            })],
            depth_stencil_attachment: None,
            timestamp_writes: None,
            occlusion_query_set: None,
            multiview_mask: None,
        });
        pass.set_pipeline(pipeline);
        pass.set_bind_group(0, &self.bind_group, &[]);
        let stride = size_of::<HudVertex>() as u64;
        pass.set_vertex_buffer(0, buffer.slice(..self.count * stride));
        pass.draw(0..self.count as u32, 0..1);
        PassStats {
            draw_calls: 1,
            triangles: 0,
        }
    }
}

/// Straight-alpha blending: colour `src × a + dst × (1 − a)`; alpha `a + dst × (1 − a)`, so an
/// opaque target stays opaque.
pub const HUD_BLEND: wgpu::BlendState = wgpu::BlendState {
    color: wgpu::BlendComponent {
        src_factor: wgpu::BlendFactor::SrcAlpha,
        dst_factor: wgpu::BlendFactor::OneMinusSrcAlpha,
        operation: wgpu::BlendOperation::Add,
    },
    alpha: wgpu::BlendComponent {
        src_factor: wgpu::BlendFactor::One,
        dst_factor: wgpu::BlendFactor::OneMinusSrcAlpha,
        operation: wgpu::BlendOperation::Add,
    },
};

/// The HUD pipeline's key: single-sampled, into the output's format.
fn pipeline_key(format: wgpu::TextureFormat) -> PipelineKey {
    PipelineKey::new(super::HUD, format, 1)
}

fn build_pipeline(
    device: &wgpu::Device,
    layout: &wgpu::PipelineLayout,
    module: &wgpu::ShaderModule,
    format: wgpu::TextureFormat,
) -> Result<wgpu::RenderPipeline, String> {
    let label = format!("hud pipeline ({format:?})");
    create_render_pipeline_checked(
        device,
        &PipelineSpec {
            label: &label,
            layout,
            module,
            buffers: &[Some(wgpu::VertexBufferLayout {
                array_stride: size_of::<HudVertex>() as wgpu::BufferAddress,
                step_mode: wgpu::VertexStepMode::Vertex,
                attributes: &HUD_VERTEX_ATTRIBUTES,
            })],
            front_face: wgpu::FrontFace::Ccw,
            // Rings, lines and text come in either winding.
            cull_mode: None,
            depth: None,
            samples: 1,
            format,
            blend: Some(HUD_BLEND),
        },
    )
}
