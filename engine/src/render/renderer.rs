//! The frame: extract (done by [`extract_render_batches`](super::extract_render_batches) in the
//! `Render` schedule) -> prepare (uploads, grow-only instance buffer) -> encode (world pass,
//! cockpit pass) into a `&TextureView` the caller hands in, window and offscreen alike.
use super::batch::{RenderBatches, RenderLayer};
use super::components::{Material, MaterialKey};
use super::context::GpuContext;
use super::error::RenderError;
use super::gpu_mesh::GpuMesh;
use super::passes::{self, ColorTarget, DrawItem, PassInputs};
use super::pipeline::{PipelineKey, Pipelines, default_shader_dir};
use super::resources::{
    AmbientLight, ClearColor, DebugView, DirectionalLight, FrameStats, ShaderStatus,
};
use super::texture::GpuTexture;
use crate::assets::{Assets, Handle, MeshData, TextureData, TextureRole};
use bevy_ecs::world::World;
use std::collections::HashMap;
use std::path::PathBuf;
use std::time::Instant;

/// The depth buffer's format.
pub const DEPTH_FORMAT: wgpu::TextureFormat = wgpu::TextureFormat::Depth32Float;

/// Bind group 0, once per frame. Same field order as `Frame` in `shaders/phong.wgsl`.
#[repr(C)]
#[derive(Debug, Clone, Copy, bytemuck::Pod, bytemuck::Zeroable)]
pub struct FrameUniform {
    /// `clip_from_view × view_from_world`.
    pub clip_from_world: [[f32; 4]; 4],
    /// xyz: the eye; w: 0 (padding).
    pub eye: [f32; 4],
    /// xyz: unit direction towards the light; w: 0 (padding).
    pub light_direction: [f32; 4],
    /// rgb: light colour; a: 0 (padding).
    pub light_color: [f32; 4],
    /// rgb: ambient colour; a: 0 (padding).
    pub ambient_color: [f32; 4],
    /// [`DebugView::to_shader_index`].
    pub debug_view: u32,
    /// Pads the struct to a multiple of 16 bytes, as WGSL lays it out.
    pub _pad: [u32; 3],
}

const _: () = assert!(size_of::<FrameUniform>() == 144);

/// Bind group 1's constants. Same field order as `MaterialConstants` in `shaders/phong.wgsl`.
#[repr(C)]
#[derive(Debug, Clone, Copy, PartialEq, bytemuck::Pod, bytemuck::Zeroable)]
pub struct MaterialUniform {
    /// Diffuse weight.
    pub c_d: f32,
    /// Specular weight.
    pub c_s: f32,
    /// Ambient weight.
    pub c_a: f32,
    /// Glow weight.
    pub c_g: f32,
    /// Specular exponent.
    pub shininess: f32,
    /// Pads to 32 bytes (uniform structs are sized in multiples of 16).
    pub _pad: [f32; 3],
}

const _: () = assert!(size_of::<MaterialUniform>() == 32);

impl From<&Material> for MaterialUniform {
    fn from(m: &Material) -> Self {
        let finite = |v: f32| if v.is_finite() { v } else { 0.0 };
        Self {
            c_d: finite(m.c_d),
            c_s: finite(m.c_s),
            c_a: finite(m.c_a),
            c_g: finite(m.c_g),
            shininess: finite(m.shininess),
            _pad: [0.0; 3],
        }
    }
}

/// A colour target the renderer draws into: a window's surface view or an offscreen texture.
#[derive(Debug, Clone, Copy)]
pub struct RenderTarget<'a> {
    /// The view to draw into (single-sampled; the renderer resolves MSAA into it).
    pub view: &'a wgpu::TextureView,
    /// The view's format (an `*Srgb` format for correct colour).
    pub format: wgpu::TextureFormat,
    /// Width in pixels.
    pub width: u32,
    /// Height in pixels.
    pub height: u32,
}

/// Renderer settings.
#[derive(Debug, Clone, Default)]
pub struct RendererConfig {
    /// Folder of the `.wgsl` files to load and watch; `None`: [`default_shader_dir`].
    pub shader_dir: Option<PathBuf>,
    /// MSAA sample count; `None`: 4 where supported, else 1.
    pub samples: Option<u32>,
    /// Turns off polling the shader files for changes (normally at most 4 times a second).
    pub no_hot_reload: bool,
    /// Issue one draw call per instance instead of one per batch: the baseline of the
    /// instancing benchmark, not for games.
    pub one_draw_per_instance: bool,
}

#[derive(Debug)]
struct FrameTargets {
    key: (u32, u32, wgpu::TextureFormat, u32),
    depth: wgpu::TextureView,
    msaa: Option<wgpu::TextureView>,
}

#[derive(Debug)]
struct GpuMaterial {
    bind_group: wgpu::BindGroup,
}

/// Draws the extracted frame. Owns every GPU object except the target.
#[derive(Debug)]
pub struct Renderer {
    ctx: GpuContext,
    config: RendererConfig,
    frame_buffer: wgpu::Buffer,
    frame_bind_group: wgpu::BindGroup,
    material_layout: wgpu::BindGroupLayout,
    sampler: wgpu::Sampler,
    pipelines: Pipelines,
    meshes: HashMap<Handle<MeshData>, Option<GpuMesh>>,
    textures: HashMap<Handle<TextureData>, GpuTexture>,
    fallbacks: [GpuTexture; 3],
    materials: HashMap<MaterialKey, GpuMaterial>,
    instance_buffer: Option<wgpu::Buffer>,
    instance_capacity: u64,
    targets: Option<FrameTargets>,
    reported_generation: u64,
    reported_errors: usize,
}

impl Renderer {
    /// Creates the layouts, the per-frame buffer and the Phong pipelines' shader module.
    pub fn new(ctx: &GpuContext, config: RendererConfig) -> Result<Self, RenderError> {
        let device = &ctx.device;
        let frame_layout = device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
            label: Some("frame bind group layout"),
            entries: &[wgpu::BindGroupLayoutEntry {
                binding: 0,
                visibility: wgpu::ShaderStages::VERTEX_FRAGMENT,
                ty: wgpu::BindingType::Buffer {
                    ty: wgpu::BufferBindingType::Uniform,
                    has_dynamic_offset: false,
                    min_binding_size: wgpu::BufferSize::new(size_of::<FrameUniform>() as u64),
                },
                count: None,
            }],
        });
        let texture_entry = |binding| wgpu::BindGroupLayoutEntry {
            binding,
            visibility: wgpu::ShaderStages::FRAGMENT,
            ty: wgpu::BindingType::Texture {
                sample_type: wgpu::TextureSampleType::Float { filterable: true },
                view_dimension: wgpu::TextureViewDimension::D2,
                multisampled: false,
            },
            count: None,
        };
        let material_layout =
            device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
                label: Some("material bind group layout"),
                entries: &[
                    wgpu::BindGroupLayoutEntry {
                        binding: 0,
                        visibility: wgpu::ShaderStages::FRAGMENT,
                        ty: wgpu::BindingType::Buffer {
                            ty: wgpu::BufferBindingType::Uniform,
                            has_dynamic_offset: false,
                            min_binding_size: wgpu::BufferSize::new(
                                size_of::<MaterialUniform>() as u64
                            ),
                        },
                        count: None,
                    },
                    texture_entry(1),
                    texture_entry(2),
                    texture_entry(3),
                    wgpu::BindGroupLayoutEntry {
                        binding: 4,
                        visibility: wgpu::ShaderStages::FRAGMENT,
                        ty: wgpu::BindingType::Sampler(wgpu::SamplerBindingType::Filtering),
                        count: None,
                    },
                ],
            });
        let layout = device.create_pipeline_layout(&wgpu::PipelineLayoutDescriptor {
            label: Some("phong pipeline layout"),
            bind_group_layouts: &[Some(&frame_layout), Some(&material_layout)],
            immediate_size: 0,
        });
        let frame_buffer = device.create_buffer(&wgpu::BufferDescriptor {
            label: Some("frame uniform"),
            size: size_of::<FrameUniform>() as u64,
            usage: wgpu::BufferUsages::UNIFORM | wgpu::BufferUsages::COPY_DST,
            mapped_at_creation: false,
        });
        let frame_bind_group = device.create_bind_group(&wgpu::BindGroupDescriptor {
            label: Some("frame bind group"),
            layout: &frame_layout,
            entries: &[wgpu::BindGroupEntry {
                binding: 0,
                resource: frame_buffer.as_entire_binding(),
            }],
        });
        let sampler = device.create_sampler(&wgpu::SamplerDescriptor {
            label: Some("material sampler"),
            address_mode_u: wgpu::AddressMode::Repeat,
            address_mode_v: wgpu::AddressMode::Repeat,
            address_mode_w: wgpu::AddressMode::Repeat,
            mag_filter: wgpu::FilterMode::Linear,
            min_filter: wgpu::FilterMode::Linear,
            mipmap_filter: wgpu::MipmapFilterMode::Linear,
            ..Default::default()
        });
        let fallback = |role: TextureRole, label: &str| {
            GpuTexture::upload(device, &ctx.queue, &TextureData::fallback(role), label)
        };
        let fallbacks = [
            fallback(TextureRole::Diffuse, "fallback diffuse texture"),
            fallback(TextureRole::Specular, "fallback specular texture"),
            fallback(TextureRole::Glow, "fallback glow texture"),
        ];
        let dir = config.shader_dir.clone().or_else(default_shader_dir);
        let pipelines = Pipelines::new(device, layout, dir)?;
        Ok(Self {
            ctx: ctx.clone(),
            config,
            frame_buffer,
            frame_bind_group,
            material_layout,
            sampler,
            pipelines,
            meshes: HashMap::new(),
            textures: HashMap::new(),
            fallbacks,
            materials: HashMap::new(),
            instance_buffer: None,
            instance_capacity: 0,
            targets: None,
            reported_generation: 0,
            reported_errors: usize::MAX,
        })
    }

    /// The GPU context this renderer draws with.
    pub fn context(&self) -> &GpuContext {
        &self.ctx
    }

    /// Reloads the shaders from disk now (bind it to F5). On error the last good pipelines
    /// keep drawing and the error shows in [`ShaderStatus`] at the next frame. Returns `true`
    /// when the new shaders are in use.
    pub fn reload_shaders(&mut self) -> bool {
        self.pipelines.reload(&self.ctx.device)
    }

    /// The shader errors of the last (re)build, with file, line and column.
    pub fn shader_errors(&self) -> &[super::resources::ShaderError] {
        &self.pipelines.errors
    }

    /// The instance buffer's capacity, in instances (it only grows).
    pub fn instance_capacity(&self) -> u64 {
        self.instance_capacity
    }

    /// Forgets every uploaded mesh, texture and material (call after replacing assets).
    pub fn clear_gpu_assets(&mut self) {
        self.meshes.clear();
        self.textures.clear();
        self.materials.clear();
    }

    /// Records this frame into `encoder`, drawing into `target`: the world pass, then the
    /// cockpit pass. The caller submits the encoder (and may record an overlay into the same
    /// encoder first, e.g. egui into the surface's linear view). Writes [`FrameStats`] and
    /// [`ShaderStatus`].
    ///
    /// Reads [`RenderBatches`] (filled in `Render` by
    /// [`extract_render_batches`](super::extract_render_batches)), [`Assets<MeshData>`],
    /// [`Assets<TextureData>`], [`DirectionalLight`], [`AmbientLight`], [`ClearColor`],
    /// [`DebugView`].
    pub fn render(
        &mut self,
        world: &mut World,
        target: &RenderTarget<'_>,
        encoder: &mut wgpu::CommandEncoder,
    ) -> Result<(), RenderError> {
        if self.ctx.is_lost() {
            return Err(RenderError::DeviceLost);
        }
        let max = self.ctx.max_texture_dimension();
        if target.width == 0 || target.height == 0 || target.width > max || target.height > max {
            return Err(RenderError::BadTargetSize {
                width: target.width,
                height: target.height,
                max,
            });
        }
        if !self.config.no_hot_reload {
            self.pipelines.poll_changes(&self.ctx.device);
        }
        let prepare_start = Instant::now();
        let samples = self
            .config
            .samples
            .unwrap_or_else(|| self.ctx.sample_count_for(target.format));
        self.ensure_targets(target, samples);
        let keys = [wgpu::FrontFace::Cw, wgpu::FrontFace::Ccw].map(|front_face| PipelineKey {
            format: target.format,
            samples,
            front_face,
        });
        for key in keys {
            self.pipelines.get(&self.ctx.device, key);
        }
        let batches = world
            .get_resource::<RenderBatches>()
            .ok_or(RenderError::MissingRenderPlugin)?;
        let mesh_assets = world.get_resource::<Assets<MeshData>>();
        let texture_assets = world.get_resource::<Assets<TextureData>>();
        self.write_frame_uniform(world, batches);
        let camera_present = batches.camera.is_some();

        // Uploads: meshes, textures, materials, instances.
        for batch in &batches.batches {
            let mesh = batch.key.mesh;
            if !self.meshes.contains_key(&mesh) {
                let gpu = mesh_assets.and_then(|a| a.get(mesh)).and_then(|m| {
                    GpuMesh::upload(&self.ctx.device, m, &format!("mesh {}", mesh.index()))
                });
                self.meshes.insert(mesh, gpu);
            }
            self.ensure_material(&batch.material, texture_assets);
        }
        let count = batches.instances.len() as u64;
        if count > 0 {
            if count > self.instance_capacity {
                let capacity = count.next_power_of_two().max(64);
                self.instance_buffer =
                    Some(self.ctx.device.create_buffer(&wgpu::BufferDescriptor {
                        label: Some("instance buffer"),
                        size: capacity * size_of::<super::batch::InstanceData>() as u64,
                        usage: wgpu::BufferUsages::VERTEX | wgpu::BufferUsages::COPY_DST,
                        mapped_at_creation: false,
                    }));
                self.instance_capacity = capacity;
            }
            if let Some(buffer) = &self.instance_buffer {
                self.ctx
                    .queue
                    .write_buffer(buffer, 0, bytemuck::cast_slice(&batches.instances));
            }
        }
        let prepare = prepare_start.elapsed();

        // Encode.
        let encode_start = Instant::now();
        let mut world_items = Vec::new();
        let mut cockpit_items = Vec::new();
        let mut triangles = 0u64;
        if camera_present {
            for batch in &batches.batches {
                let Some(Some(mesh)) = self.meshes.get(&batch.key.mesh) else {
                    continue;
                };
                let Some(material) = self.materials.get(&batch.key.material) else {
                    continue;
                };
                let Some(pipeline) = self.pipelines.cached(keys[usize::from(batch.key.mirrored)])
                else {
                    continue;
                };
                let indices = mesh.range(batch.key.submesh);
                if indices.is_empty() {
                    continue;
                }
                triangles +=
                    u64::from(indices.len() as u32 / 3) * u64::from(batch.instances.len() as u32);
                let item = DrawItem {
                    pipeline,
                    material: &material.bind_group,
                    mesh,
                    indices,
                    instances: batch.instances.clone(),
                };
                match batch.key.layer {
                    RenderLayer::World => world_items.push(item),
                    RenderLayer::Cockpit => cockpit_items.push(item),
                }
            }
        }
        let inputs = PassInputs {
            frame: &self.frame_bind_group,
            instances: self.instance_buffer.as_ref().filter(|_| count > 0),
            one_draw_per_instance: self.config.one_draw_per_instance,
        };
        let targets = self
            .targets
            .as_ref()
            .ok_or(RenderError::MissingRenderPlugin)?;
        let color = match &targets.msaa {
            Some(msaa) => ColorTarget {
                view: msaa,
                resolve: Some(target.view),
            },
            None => ColorTarget {
                view: target.view,
                resolve: None,
            },
        };
        let clear = world
            .get_resource::<ClearColor>()
            .copied()
            .unwrap_or_default()
            .0;
        let clear = wgpu::Color {
            r: f64::from(clear.x),
            g: f64::from(clear.y),
            b: f64::from(clear.z),
            a: f64::from(clear.w),
        };
        let mut draw_calls =
            passes::world::record(encoder, color, &targets.depth, clear, inputs, &world_items);
        draw_calls +=
            passes::cockpit::record(encoder, color, &targets.depth, inputs, &cockpit_items);
        let encode = encode_start.elapsed();

        if let Some(mut stats) = world.get_resource_mut::<FrameStats>() {
            stats.draw_calls = draw_calls;
            stats.triangles = triangles;
            stats.prepare = prepare;
            stats.encode = encode;
        }
        if self.reported_generation != self.pipelines.generation
            || self.reported_errors != self.pipelines.errors.len()
        {
            self.reported_generation = self.pipelines.generation;
            self.reported_errors = self.pipelines.errors.len();
            world.insert_resource(ShaderStatus {
                errors: self.pipelines.errors.clone(),
                generation: self.pipelines.generation,
            });
        }
        Ok(())
    }

    fn write_frame_uniform(&self, world: &World, batches: &RenderBatches) {
        let light = world
            .get_resource::<DirectionalLight>()
            .copied()
            .unwrap_or_default();
        let ambient = world
            .get_resource::<AmbientLight>()
            .copied()
            .unwrap_or_default();
        let debug = world
            .get_resource::<DebugView>()
            .copied()
            .unwrap_or_default();
        let (clip_from_world, eye) = batches
            .camera
            .map_or((glam::Mat4::IDENTITY, glam::Vec3::ZERO), |c| {
                (c.clip_from_world, c.eye)
            });
        let uniform = FrameUniform {
            clip_from_world: clip_from_world.to_cols_array_2d(),
            eye: eye.extend(0.0).to_array(),
            light_direction: light.unit_direction().extend(0.0).to_array(),
            light_color: light.color.extend(0.0).to_array(),
            ambient_color: ambient.color.extend(0.0).to_array(),
            debug_view: debug.to_shader_index(),
            _pad: [0; 3],
        };
        self.ctx
            .queue
            .write_buffer(&self.frame_buffer, 0, bytemuck::bytes_of(&uniform));
    }

    fn ensure_texture(
        &mut self,
        handle: Option<Handle<TextureData>>,
        assets: Option<&Assets<TextureData>>,
    ) {
        let Some(h) = handle else { return };
        if self.textures.contains_key(&h) {
            return;
        }
        if let Some(data) = assets.and_then(|a| a.get(h)) {
            let tex = GpuTexture::upload(
                &self.ctx.device,
                &self.ctx.queue,
                data,
                &format!("texture {}", h.index()),
            );
            self.textures.insert(h, tex);
        }
    }

    fn ensure_material(&mut self, material: &Material, assets: Option<&Assets<TextureData>>) {
        let key = material.key();
        if self.materials.contains_key(&key) {
            return;
        }
        for h in [material.diffuse, material.specular, material.glow] {
            self.ensure_texture(h, assets);
        }
        let view = |h: Option<Handle<TextureData>>, fallback: usize| {
            h.and_then(|h| self.textures.get(&h))
                .map_or(&self.fallbacks[fallback].view, |t| &t.view)
        };
        let constants = MaterialUniform::from(material);
        let buffer = wgpu::util::DeviceExt::create_buffer_init(
            &self.ctx.device,
            &wgpu::util::BufferInitDescriptor {
                label: Some("material constants"),
                contents: bytemuck::bytes_of(&constants),
                usage: wgpu::BufferUsages::UNIFORM,
            },
        );
        let bind_group = self
            .ctx
            .device
            .create_bind_group(&wgpu::BindGroupDescriptor {
                label: Some("material bind group"),
                layout: &self.material_layout,
                entries: &[
                    wgpu::BindGroupEntry {
                        binding: 0,
                        resource: buffer.as_entire_binding(),
                    },
                    wgpu::BindGroupEntry {
                        binding: 1,
                        resource: wgpu::BindingResource::TextureView(view(material.diffuse, 0)),
                    },
                    wgpu::BindGroupEntry {
                        binding: 2,
                        resource: wgpu::BindingResource::TextureView(view(material.specular, 1)),
                    },
                    wgpu::BindGroupEntry {
                        binding: 3,
                        resource: wgpu::BindingResource::TextureView(view(material.glow, 2)),
                    },
                    wgpu::BindGroupEntry {
                        binding: 4,
                        resource: wgpu::BindingResource::Sampler(&self.sampler),
                    },
                ],
            });
        self.materials.insert(key, GpuMaterial { bind_group });
    }

    fn ensure_targets(&mut self, target: &RenderTarget<'_>, samples: u32) {
        let key = (target.width, target.height, target.format, samples);
        if self.targets.as_ref().is_some_and(|t| t.key == key) {
            return;
        }
        let size = wgpu::Extent3d {
            width: target.width,
            height: target.height,
            depth_or_array_layers: 1,
        };
        let make = |label: &str, format| {
            self.ctx
                .device
                .create_texture(&wgpu::TextureDescriptor {
                    label: Some(label),
                    size,
                    mip_level_count: 1,
                    sample_count: samples,
                    dimension: wgpu::TextureDimension::D2,
                    format,
                    usage: wgpu::TextureUsages::RENDER_ATTACHMENT,
                    view_formats: &[],
                })
                .create_view(&wgpu::TextureViewDescriptor {
                    label: Some(label),
                    ..Default::default()
                })
        };
        let depth = make("depth buffer", DEPTH_FORMAT);
        let msaa = (samples > 1).then(|| make("msaa colour", target.format));
        self.targets = Some(FrameTargets { key, depth, msaa });
    }
}
