//! The frame: extract (done by [`extract_render_batches`](super::extract_render_batches) in the
//! `Render` schedule) -> prepare (uploads, material constants, grow-only instance buffer, then
//! each pass's own [`Pass::prepare`]) -> record (each pass of the pass list, see
//! [`passes::standard`]) into a `&TextureView` the caller hands in, window and offscreen alike.
//!
//! GPU copies of assets are live: meshes and textures are keyed by handle and
//! [`Assets::generation`], so a replaced asset is uploaded again (the old copy dropped) the next
//! frame it is drawn; texture bind groups are keyed by the three textures only; the material
//! constants of every batch are rewritten each frame into one buffer read at dynamic offsets.
//! What no entity uses any more, or what was removed from its [`Assets`], is freed by a sweep
//! that runs at most every [`SWEEP_INTERVAL`] frames (or on [`Renderer::free_unused`]).
use super::components::{Material, Mesh};
use super::context::GpuContext;
use super::error::RenderError;
use super::extract::InstanceData;
use super::extract::{RenderBatches, RenderLayer};
use super::gpu_mesh::GpuMesh;
use super::grow_buffer::GrowBuffer;
use super::instance_upload::{
    InstanceBuffer, InstanceUpload, MappedRing, SharedInstances, lock, next_renderer_id,
};
use super::pass::{
    ColorTarget, DrawItem, MeshDraws, Pass, PassInputs, PrepareContext, RecordContext, TargetInfo,
};
use super::passes;
use super::pipeline::{
    DEPTH_FORMAT, FrameUniform, MaterialUniform, PHONG_PIPELINES, Pipelines, bind_group,
    default_shader_dir, phong_variant, sample_count_for,
};
use super::pipeline_cache::{PipelineCache, PipelineKey};
use super::residency::{Ensured, GpuBytes, Residency, Resident};
use super::resources::{
    AmbientLight, ClearColor, DebugView, DirectionalLight, GpuAssetStats, RetainCpuData,
    ShaderStatus,
};
use super::texture::{GpuTexture, UPLOAD_FLUSH_BYTES, submit_and_wait};
use crate::assets::{Assets, Handle, MeshData, RestoreCpuData, TextureData};
use crate::frame::FrameStats;
use crate::sprite::SpriteBatches;
use bevy_ecs::world::World;
use std::collections::{HashMap, HashSet};
use std::path::PathBuf;
use std::sync::{Arc, Mutex};
use std::time::Instant;

/// Frames between two sweeps of GPU assets that were not drawn (at most; no sweep runs while
/// everything resident is drawn every frame).
pub const SWEEP_INTERVAL: u64 = 60;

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
    /// Upload the instances through staging memory even where the GPU reads host memory
    /// ([`GpuContext::shares_host_memory`], where they are otherwise written into mapped
    /// instance buffers): the path a discrete GPU takes, for tests and comparisons.
    pub staged_instances: bool,
}

#[derive(Debug)]
struct FrameTargets {
    key: (u32, u32, wgpu::TextureFormat, u32),
    depth: wgpu::TextureView,
    msaa: Option<wgpu::TextureView>,
}

/// The textures of a texture bind group: (handle index, generation) of the diffuse, specular,
/// glow and normal maps; `NO_TEXTURE` where the material has none (the white fallback, or the
/// flat normal).
type TextureSetKey = [(u32, u32); 4];

const NO_TEXTURE: (u32, u32) = (u32::MAX, 0);

/// The material constants: one [`MaterialUniform`] slot per batch, `stride` bytes apart (the
/// device's dynamic-offset alignment), rewritten every frame; grows, never shrinks.
#[derive(Debug)]
struct MaterialSlots {
    buffer: wgpu::Buffer,
    bind_group: wgpu::BindGroup,
    capacity: u32,
    stride: u64,
    staging: Vec<u8>,
}

/// What [`Renderer::recover`] did.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct DeviceRecovery {
    /// The adapter of the new device.
    pub adapter: String,
    /// Meshes that were on the lost device (the world's uploaded again as they are drawn).
    pub meshes: usize,
    /// Textures that were on the lost device.
    pub textures: usize,
    /// Meshes and textures whose CPU copies were read again from their files.
    pub restored: usize,
}

impl std::fmt::Display for DeviceRecovery {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(
            f,
            "the GPU device was lost; drawing goes on with a new one on {}: {} meshes and {} \
             textures are uploaded again ({} meshes and textures read again from their files)",
            self.adapter, self.meshes, self.textures, self.restored
        )
    }
}

/// What [`Renderer::prepare`] wrote for one frame.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct PreparedFrame {
    /// Batches given material constants and a texture bind group.
    pub batches: u32,
    /// Instances written into the instance buffer.
    pub instances: u32,
    /// Bytes of those instances.
    pub instance_bytes: u64,
}

/// Draws the extracted frame. Owns every GPU object except the target.
#[derive(Debug)]
pub struct Renderer {
    ctx: GpuContext,
    config: RendererConfig,
    frame_buffer: wgpu::Buffer,
    frame_bind_group: wgpu::BindGroup,
    sampler: wgpu::Sampler,
    pipelines: Pipelines,
    /// Every pass's render pipelines, the Phong ones included.
    pipeline_cache: PipelineCache,
    /// The frame's passes, in the order they record (see [`passes::standard`]).
    passes: Vec<Box<dyn Pass>>,
    /// `None`: a mesh without triangles (never drawn).
    meshes: Residency<MeshData, Option<GpuMesh>>,
    textures: Residency<TextureData, GpuTexture>,
    /// What a missing map samples: 1×1 white, so the material's colour alone decides.
    white: GpuTexture,
    /// What a missing normal map samples: 1×1 (128, 128, 255), the unperturbed normal.
    flat_normal: GpuTexture,
    texture_sets: HashMap<TextureSetKey, Resident<wgpu::BindGroup>>,
    material_slots: MaterialSlots,
    /// The texture bind group of each batch this frame, in batch order (written by `prepare`).
    set_keys: Vec<TextureSetKey>,
    /// Frames drawn so far (the clock of `Resident::last_used`).
    frame: u64,
    last_sweep: u64,
    pending_meshes: Vec<Handle<MeshData>>,
    pending_textures: Vec<Handle<TextureData>>,
    /// Frames left at whose start freed heap pages go back to the system: set after uploads
    /// that released CPU copies (their staging buffers are gone by the next frame; the
    /// driver's work for the new assets frees more in the frames after).
    trim_heap: u8,
    /// The instance buffer, shared with the [`InstanceUpload`] sink this renderer gives the
    /// world's [`RenderBatches`].
    instances: SharedInstances,
    /// This renderer's identity (see [`RenderBatches::uploaded_to`]).
    id: u64,
    targets: Option<FrameTargets>,
    reported_generation: u64,
    reported_errors: usize,
}

impl MaterialSlots {
    fn new(
        device: &wgpu::Device,
        layout: &wgpu::BindGroupLayout,
        capacity: u32,
        stride: u64,
    ) -> Self {
        let buffer = device.create_buffer(&wgpu::BufferDescriptor {
            label: Some("material constants"),
            size: u64::from(capacity) * stride,
            usage: wgpu::BufferUsages::UNIFORM | wgpu::BufferUsages::COPY_DST,
            mapped_at_creation: false,
        });
        let constants = wgpu::BindingResource::Buffer(wgpu::BufferBinding {
            buffer: &buffer,
            offset: 0,
            size: wgpu::BufferSize::new(size_of::<MaterialUniform>() as u64),
        });
        let bind_group = bind_group(
            device,
            "material constants bind group",
            layout,
            &[constants],
        );
        Self {
            buffer,
            bind_group,
            capacity,
            stride,
            staging: Vec::new(),
        }
    }
}

impl Renderer {
    /// Creates the layouts, the per-frame buffer and the Phong pipelines' shader module.
    pub fn new(ctx: &GpuContext, config: RendererConfig) -> Result<Self, RenderError> {
        let mapped_instances = ctx.shares_host_memory() && !config.staged_instances;
        let device = &ctx.device;
        let dir = config.shader_dir.clone().or_else(default_shader_dir);
        let pipelines = Pipelines::new(device, dir)?;
        let layouts = pipelines.layouts();
        let frame_buffer = device.create_buffer(&wgpu::BufferDescriptor {
            label: Some("frame uniform"),
            size: size_of::<FrameUniform>() as u64,
            usage: wgpu::BufferUsages::UNIFORM | wgpu::BufferUsages::COPY_DST,
            mapped_at_creation: false,
        });
        let frame_bind_group = bind_group(
            device,
            "frame bind group",
            &layouts.frame,
            &[frame_buffer.as_entire_binding()],
        );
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
        let white = GpuTexture::solid(
            device,
            &ctx.queue,
            [255; 4],
            wgpu::TextureFormat::Rgba8UnormSrgb,
            "white fallback texture",
        );
        let flat_normal = GpuTexture::solid(
            device,
            &ctx.queue,
            crate::assets::FLAT_NORMAL_RGBA,
            wgpu::TextureFormat::Rgba8Unorm,
            "flat normal fallback texture",
        );
        let align = u64::from(device.limits().min_uniform_buffer_offset_alignment.max(1));
        let stride = (size_of::<MaterialUniform>() as u64).div_ceil(align) * align;
        let material_slots = MaterialSlots::new(device, &layouts.constants, 16, stride);
        let passes = passes::standard(device, &layouts.frame)?;
        Ok(Self {
            ctx: ctx.clone(),
            config,
            frame_buffer,
            frame_bind_group,
            sampler,
            pipelines,
            pipeline_cache: PipelineCache::default(),
            passes,
            meshes: Residency::new("mesh"),
            textures: Residency::new("texture"),
            white,
            flat_normal,
            texture_sets: HashMap::new(),
            material_slots,
            set_keys: Vec::new(),
            frame: 0,
            trim_heap: 0,
            last_sweep: 0,
            pending_meshes: Vec::new(),
            pending_textures: Vec::new(),
            instances: Arc::new(Mutex::new(InstanceBuffer {
                // COPY_SRC: `read_back_instances`.
                grow: GrowBuffer::new(
                    "instance buffer",
                    wgpu::BufferUsages::VERTEX | wgpu::BufferUsages::COPY_SRC,
                    64,
                ),
                unprepared: false,
                mapped: mapped_instances.then(MappedRing::default),
            })),
            id: next_renderer_id(),
            targets: None,
            reported_generation: 0,
            reported_errors: usize::MAX,
        })
    }

    /// The GPU context this renderer draws with.
    pub fn context(&self) -> &GpuContext {
        &self.ctx
    }

    /// Goes on after the GPU device was lost (a driver reset, a GPU removed:
    /// [`GpuContext::is_lost`], [`RenderError::DeviceLost`]): requests a new adapter and device
    /// from the same instance (`surface`: the window surface it must present to, if any),
    /// makes every GPU object again on it — the engine's passes anew, a game's passes told by
    /// [`Pass::device_replaced`], the pipelines rebuilt on first use — and runs
    /// [`RestoreCpuData`] so that loaders read again from their files the CPU copies released
    /// after upload (assets made in code kept theirs). Every asset the world still uses is
    /// then uploaded again by the next frame, from its handle. One line of the log says what
    /// happened. A caller that drew into a target of the old device (a window surface, an
    /// [`OffscreenTarget`](super::OffscreenTarget)) configures or makes it again on
    /// [`Self::context`]; the engine's window loop and capture functions do.
    pub fn recover(
        &mut self,
        world: &mut World,
        surface: Option<&wgpu::Surface<'_>>,
    ) -> Result<DeviceRecovery, RenderError> {
        let ctx = self.ctx.recreate(surface)?;
        let meshes = self.meshes.iter().filter(|(_, r)| r.gpu.is_some()).count();
        let textures = self.textures.len();
        let mut fresh = Renderer::new(&ctx, self.config.clone())?;
        // A game's passes go back after the pass they followed.
        let standard: Vec<&'static str> = fresh.pass_labels();
        let mut after: Option<&'static str> = None;
        for mut pass in std::mem::take(&mut self.passes) {
            let label = pass.label();
            if standard.contains(&label) {
                after = Some(label);
                continue;
            }
            if let Err(e) = pass.device_replaced(&ctx) {
                // Its objects are of the lost device: drawing it would fail every frame.
                log::error!(
                    "the pass `{label}` could not be made again on the new device ({e}); it is left out"
                );
                continue;
            }
            let at = after
                .and_then(|a| fresh.passes.iter().position(|p| p.label() == a))
                .map_or(0, |i| i + 1);
            fresh.passes.insert(at, pass);
            after = Some(label);
        }
        *self = fresh;
        let released = |world: &World| {
            let meshes = world
                .get_resource::<Assets<MeshData>>()
                .map_or(0, |a| a.iter().filter(|(_, m)| m.is_released()).count());
            let textures = world
                .get_resource::<Assets<TextureData>>()
                .map_or(0, |a| a.iter().filter(|(_, t)| t.is_released()).count());
            meshes + textures
        };
        let before = released(world);
        // No loader registered (no schedule): nothing was released that a file could restore.
        let _ = world.try_run_schedule(RestoreCpuData);
        let recovery = DeviceRecovery {
            adapter: ctx.adapter_name(),
            meshes,
            textures,
            restored: before.saturating_sub(released(world)),
        };
        log::warn!("{recovery}");
        Ok(recovery)
    }

    /// Reloads the shaders from disk now (bind it to F5). On error the last good pipelines
    /// keep drawing and the error shows in [`ShaderStatus`] at the next frame. Returns `true`
    /// when the new shaders are in use.
    pub fn reload_shaders(&mut self) -> bool {
        self.pipelines
            .reload(&self.ctx.device, &mut self.pipeline_cache)
    }

    /// The shader errors of the last (re)build, with file, line and column.
    pub fn shader_errors(&self) -> &[super::resources::ShaderError] {
        &self.pipelines.errors
    }

    /// The first `count` instances of the instance buffer, read back from the GPU (blocks
    /// until every submitted frame is done): what the last prepared frame drew with (until the
    /// next extraction writes the next frame's), for tests and tools. Submit the prepared
    /// frame first (its writes happen at the next submit; this call submits one of its own,
    /// which carries them).
    pub fn read_back_instances(&self, count: usize) -> Result<Vec<InstanceData>, RenderError> {
        let Some(buffer) = lock(&self.instances).drawn().cloned() else {
            return Ok(Vec::new());
        };
        let bytes = (count as u64 * size_of::<InstanceData>() as u64).min(buffer.size());
        let bytes =
            super::grow_buffer::read_back(&self.ctx.device, &self.ctx.queue, &buffer, bytes)?;
        Ok(bytemuck::pod_collect_to_vec(&bytes))
    }

    /// Whether the last prepared frame's instances (until the next extraction: that frame's)
    /// were written straight into a mapped instance buffer it draws from (where the GPU reads
    /// host memory, see [`RendererConfig::staged_instances`]) rather than through staging
    /// memory.
    pub fn instances_written_in_place(&self) -> bool {
        lock(&self.instances).in_place()
    }

    /// The instance buffer's capacity, in instances (it only grows; where the GPU reads host
    /// memory, that of the largest of the mapped ones, up to three of which are kept).
    pub fn instance_capacity(&self) -> u64 {
        lock(&self.instances).capacity()
    }

    /// The terrain's GPU bytes (heights and maps) and its patch instance buffer capacity
    /// (grow-only): both bounded however the camera moves.
    pub fn terrain_resources(&self) -> (u64, u64) {
        self.pass::<passes::terrain::TerrainPass>()
            .map_or((0, 0), |t| (t.resident_bytes(), t.instance_capacity()))
    }

    /// The HUD vertex buffer's capacity, in vertices (it only grows; 0 before the first HUD).
    pub fn hud_vertex_capacity(&self) -> u64 {
        self.pass::<passes::hud::HudPass>()
            .map_or(0, passes::hud::HudPass::vertex_capacity)
    }

    /// The sprite pass's instance buffer capacity (grow-only) and texture bind groups held:
    /// both stay bounded however the sprites change.
    pub fn sprite_resources(&self) -> (u64, usize) {
        self.pass::<passes::sprites::SpritePass>()
            .map_or((0, 0), |s| (s.instance_capacity(), s.bind_group_count()))
    }

    /// The labels of the frame's passes, in the order they record.
    pub fn pass_labels(&self) -> Vec<&'static str> {
        self.passes.iter().map(|p| p.label()).collect()
    }

    /// The pass of type `P`, if the pass list has one (the first).
    pub fn pass<P: Pass>(&self) -> Option<&P> {
        self.passes
            .iter()
            .find_map(|p| (p.as_ref() as &dyn std::any::Any).downcast_ref::<P>())
    }

    /// The pass of type `P`, if the pass list has one (the first), to change its settings.
    pub fn pass_mut<P: Pass>(&mut self) -> Option<&mut P> {
        self.passes
            .iter_mut()
            .find_map(|p| (p.as_mut() as &mut dyn std::any::Any).downcast_mut::<P>())
    }

    /// Inserts `pass` into the frame right after the pass labelled `after` (see
    /// [`Self::pass_labels`] and the labels in [`passes`]): after
    /// [`passes::COCKPIT`] it draws into the resolved output over the finished scene, before it
    /// into the frame's colour and depth with the world. Refused when no pass has that label
    /// or one already has the new pass's.
    pub fn insert_pass_after(&mut self, after: &str, pass: impl Pass) -> Result<(), RenderError> {
        let label = pass.label();
        if self.passes.iter().any(|p| p.label() == label) {
            return Err(RenderError::DuplicatePass { label });
        }
        let Some(at) = self.passes.iter().position(|p| p.label() == after) else {
            return Err(RenderError::UnknownPass {
                label: after.to_owned(),
                known: self.pass_labels().join(", "),
            });
        };
        self.passes.insert(at + 1, Box::new(pass));
        Ok(())
    }

    /// What this renderer holds on the GPU for the scene's assets now (also written to the
    /// [`GpuAssetStats`] resource after every frame).
    pub fn gpu_assets(&self) -> GpuAssetStats {
        GpuAssetStats {
            meshes: self.meshes.iter().filter(|(_, r)| r.gpu.is_some()).count() as u32,
            textures: self.textures.len() as u32,
            texture_sets: self.texture_sets.len() as u32,
            material_slots: self.material_slots.capacity,
            mesh_bytes: self.meshes.bytes(),
            texture_bytes: self.textures.bytes(),
            material_bytes: self.material_slots.buffer.size(),
            skybox_bytes: self
                .pass::<passes::skybox::SkyboxPass>()
                .map_or(0, passes::skybox::SkyboxPass::resident_bytes),
            terrain_bytes: self
                .pass::<passes::terrain::TerrainPass>()
                .map_or(0, passes::terrain::TerrainPass::resident_bytes),
        }
    }

    /// Frees now, without waiting for the next sweep, every GPU mesh, texture and texture bind
    /// group that no entity of `world` uses, whose asset was removed from its [`Assets`] or
    /// replaced since it was uploaded. A mesh or texture whose CPU data was released after
    /// upload (see [`RetainCpuData`]) stays while it is in its [`Assets`], used or not: its GPU
    /// copy is the only one left; remove the asset to free it.
    pub fn free_unused(&mut self, world: &mut World) {
        self.sweep(world);
    }

    /// Prepares this frame's GPU data: the first half of [`Self::render`], which calls it
    /// before recording the passes. Uploads the meshes and textures the batches draw that have
    /// no GPU copy of their current generation (releasing CPU copies, see [`RetainCpuData`]),
    /// writes the frame uniform, the material constants of every batch (creating texture bind
    /// groups on first use) and every instance of [`RenderBatches`] into the instance buffer
    /// (grow-only) unless extraction wrote them there already. The writes are queued on the
    /// context's queue and reach the GPU with its next `submit`. Writes
    /// [`FrameStats::prepare`]. Submit the frame's commands before preparing the next frame:
    /// where the GPU reads host memory the instance buffer a frame drew from is mapped again
    /// for later frames then (see [`RendererConfig::staged_instances`]).
    ///
    /// Reads [`RenderBatches`], [`Assets<MeshData>`], [`Assets<TextureData>`],
    /// [`DirectionalLight`], [`AmbientLight`] and [`DebugView`].
    ///
    /// Call it on its own only for a frame that is not drawn (to time or test the upload):
    /// [`Self::render`] after it would prepare the frame a second time.
    pub fn prepare(&mut self, world: &mut World) -> Result<PreparedFrame, RenderError> {
        if self.ctx.is_lost() {
            return Err(RenderError::DeviceLost);
        }
        if self.trim_heap > 0 {
            // The previous frame's uploads have been submitted and their staging buffers
            // dropped by now; with the released CPU copies they were the largest allocations,
            // and the driver frees its own work for the new assets over the next frames.
            self.trim_heap -= 1;
            super::heap::return_freed_memory();
        }
        let start = Instant::now();
        if !world.contains_resource::<RenderBatches>() {
            return Err(RenderError::MissingRenderPlugin);
        }
        self.frame += 1;
        // 1. Which meshes and textures need (re)uploading: never seen, or replaced.
        self.find_pending(world);
        // 2. Upload them, releasing CPU copies nobody asked to keep.
        self.upload_pending(world);
        let Some(batches) = world.get_resource::<RenderBatches>() else {
            return Err(RenderError::MissingRenderPlugin);
        };
        self.write_frame_uniform(world, batches);
        // 3. Texture bind groups and this frame's material constants, one slot per batch.
        self.ensure_material_slots(batches.batches.len());
        let stride = self.material_slots.stride as usize;
        self.material_slots.staging.clear();
        self.material_slots
            .staging
            .resize(batches.batches.len() * stride, 0);
        let texture_assets = world.get_resource::<Assets<TextureData>>();
        let mut set_keys = std::mem::take(&mut self.set_keys);
        set_keys.clear();
        for (i, batch) in batches.batches.iter().enumerate() {
            let constants = MaterialUniform::from(&batch.material);
            let at = i * stride;
            if let Some(dst) = self
                .material_slots
                .staging
                .get_mut(at..at + size_of::<MaterialUniform>())
            {
                dst.copy_from_slice(bytemuck::bytes_of(&constants));
            }
            set_keys.push(self.ensure_texture_set(&batch.material, texture_assets));
        }
        self.set_keys = set_keys;
        if !self.material_slots.staging.is_empty() {
            self.ctx.queue.write_buffer(
                &self.material_slots.buffer,
                0,
                &self.material_slots.staging,
            );
        }
        // 4. Instances: already in the instance buffer when extraction wrote them into it;
        //    else uploaded from `RenderBatches::instances`.
        let count = batches.instance_count() as u64;
        lock(&self.instances).unprepared = false;
        match batches.uploaded_to {
            Some(id) if id == self.id => {}
            None => {
                lock(&self.instances).upload(&self.ctx.device, &self.ctx.queue, &batches.instances);
            }
            // Into another renderer's buffer: extract again, into `instances`, for this one.
            Some(_) => self.extract_into_instances(world),
        }
        // The mapped instance buffers of earlier frames (submitted by now, or never to be)
        // are mapped again for later ones.
        if let Some(ring) = &mut lock(&self.instances).mapped {
            ring.map_used();
        }
        self.offer_instance_buffer(world);
        let Some(batches) = world.get_resource::<RenderBatches>() else {
            return Err(RenderError::MissingRenderPlugin);
        };
        let prepared = PreparedFrame {
            batches: batches.batches.len() as u32,
            instances: count as u32,
            instance_bytes: count * size_of::<InstanceData>() as u64,
        };
        let elapsed = start.elapsed();
        if let Some(mut stats) = world.get_resource_mut::<FrameStats>() {
            stats.prepare = elapsed;
        }
        Ok(prepared)
    }

    /// Offers this renderer's instance buffer to the world's [`RenderBatches`], so the next
    /// extraction computes the instances straight into its staging memory. The first renderer
    /// to offer keeps it while it lives; another renderer drawing the same world extracts
    /// again for itself (see [`Self::extract_into_instances`]).
    fn offer_instance_buffer(&self, world: &mut World) {
        let Some(mut batches) = world.get_resource_mut::<RenderBatches>() else {
            return;
        };
        if batches.sink.as_ref().is_some_and(|sink| sink.is_alive()) {
            return;
        }
        batches.sink = Some(Box::new(InstanceUpload {
            id: self.id,
            device: self.ctx.device.clone(),
            queue: self.ctx.queue.clone(),
            instances: Arc::downgrade(&self.instances),
        }));
    }

    /// This frame's instances went into another renderer's buffer: extracts them again into
    /// [`RenderBatches::instances`] (the other renderer's sink set aside) and uploads them.
    fn extract_into_instances(&mut self, world: &mut World) {
        let sink = world
            .get_resource_mut::<RenderBatches>()
            .and_then(|mut batches| batches.sink.take());
        if let Err(e) = world.run_system_cached(super::extract::extract_render_batches) {
            log::error!("extracting the frame again for a second renderer: {e}");
        }
        if let Some(mut batches) = world.get_resource_mut::<RenderBatches>() {
            batches.sink = sink;
            lock(&self.instances).upload(&self.ctx.device, &self.ctx.queue, &batches.instances);
        }
    }

    /// Prepares this frame (see [`Self::prepare`]), lets every pass of the pass list prepare,
    /// and records the passes into `encoder`, drawing into `target` (see [`passes::standard`]
    /// for the order: world, terrain, skybox, sprites, cockpit, HUD). The caller submits the
    /// encoder (and may record an overlay into the same encoder first, e.g. egui into the
    /// surface's linear view); that submit also carries out the prepared writes. Writes
    /// [`FrameStats`], [`GpuAssetStats`] and [`ShaderStatus`].
    ///
    /// Reads [`RenderBatches`] (filled in `Render` by
    /// [`extract_render_batches`](super::extract_render_batches)), [`Assets<MeshData>`],
    /// [`Assets<TextureData>`] (and releases the CPU data of what it uploads, see
    /// [`RetainCpuData`]), [`DirectionalLight`], [`AmbientLight`], [`ClearColor`],
    /// [`DebugView`], and what each pass reads (the [`Hud`](crate::hud::Hud), the
    /// [`Skybox`](super::Skybox) and its cubemap, the [`Terrain`](crate::terrain::Terrain),
    /// [`SpriteBatches`]); every [`SWEEP_INTERVAL`] frames at most, the `Mesh` and `Material`
    /// of every entity, to free what none uses.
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
            self.pipelines
                .poll_changes(&self.ctx.device, &mut self.pipeline_cache);
        }
        self.prepare(world)?;
        let samples = self
            .config
            .samples
            .unwrap_or_else(|| sample_count_for(&self.ctx.adapter, target.format));
        let info = TargetInfo {
            format: target.format,
            samples,
            width: target.width,
            height: target.height,
        };
        self.ensure_targets(target, samples);
        let keys = [wgpu::FrontFace::Cw, wgpu::FrontFace::Ccw].map(|front_face| {
            PipelineKey::new(PHONG_PIPELINES, target.format, samples)
                .with_variant(phong_variant(front_face))
        });
        for key in keys {
            let (pipelines, device) = (&mut self.pipelines, &self.ctx.device);
            self.pipeline_cache
                .get_or_build(key, |key| pipelines.build(device, key));
        }
        let camera = world
            .get_resource::<RenderBatches>()
            .ok_or(RenderError::MissingRenderPlugin)?
            .camera;
        let mut uploaded = false;
        for pass in &mut self.passes {
            let mut ctx = PrepareContext {
                gpu: &self.ctx,
                world: &mut *world,
                camera,
                target: info,
                frame_layout: &self.pipelines.layouts().frame,
                pipelines: &mut self.pipeline_cache,
                frame: self.frame,
                uploaded: false,
            };
            pass.prepare(&mut ctx)?;
            uploaded |= ctx.uploaded;
        }
        if uploaded {
            self.trim_heap = super::heap::TRIM_FRAMES;
            self.log_gpu_assets();
        }
        let Some(batches) = world.get_resource::<RenderBatches>() else {
            return Err(RenderError::MissingRenderPlugin);
        };
        let stride = self.material_slots.stride as usize;
        let count = batches.instance_count() as u64;
        let instance_buffer = lock(&self.instances).drawn().cloned();

        // Record.
        let encode_start = Instant::now();
        let mut world_items = Vec::new();
        let mut cockpit_items = Vec::new();
        if camera.is_some() {
            for (i, batch) in batches.batches.iter().enumerate() {
                let Some(Resident {
                    gpu: Some(mesh), ..
                }) = self.meshes.get(batch.key.mesh)
                else {
                    continue;
                };
                let Some(textures) = self
                    .set_keys
                    .get(i)
                    .and_then(|k| self.texture_sets.get(k))
                    .map(|r| &r.gpu)
                else {
                    continue;
                };
                let Some(pipeline) = self
                    .pipeline_cache
                    .get(keys[usize::from(batch.key.mirrored)])
                else {
                    continue;
                };
                let indices = mesh.range(batch.key.submesh);
                if indices.is_empty() {
                    continue;
                }
                let item = DrawItem {
                    pipeline,
                    textures,
                    constants_offset: (i * stride) as u32,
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
        let texture_assets = world.get_resource::<Assets<TextureData>>();
        let textures = &self.textures;
        let resolve = |h: Handle<TextureData>| {
            let r = textures.current(h, texture_assets)?;
            Some(((h.index(), r.generation), &r.gpu.view))
        };
        let mut ctx = RecordContext {
            gpu: &self.ctx,
            encoder,
            target: info,
            color,
            depth: &targets.depth,
            output: target.view,
            clear: wgpu::Color {
                r: f64::from(clear.x),
                g: f64::from(clear.y),
                b: f64::from(clear.z),
                a: f64::from(clear.w),
            },
            camera,
            meshes: MeshDraws {
                inputs: PassInputs {
                    frame: &self.frame_bind_group,
                    constants: &self.material_slots.bind_group,
                    instances: instance_buffer.as_ref().filter(|_| count > 0),
                    one_draw_per_instance: self.config.one_draw_per_instance,
                },
                world: &world_items,
                cockpit: &cockpit_items,
            },
            textures: &resolve,
            white: &self.white.view,
            pipelines: &self.pipeline_cache,
            frame: self.frame,
        };
        let (mut draw_calls, mut triangles) = (0, 0);
        for pass in &mut self.passes {
            let recorded = pass.record(&mut ctx);
            draw_calls += recorded.draw_calls;
            triangles += recorded.triangles;
        }
        let encode = encode_start.elapsed();
        let terrain_frame = self
            .pass::<passes::terrain::TerrainPass>()
            .map(passes::terrain::TerrainPass::frame)
            .unwrap_or_default();

        if let Some(mut stats) = world.get_resource_mut::<FrameStats>() {
            stats.draw_calls = draw_calls;
            stats.triangles = triangles;
            stats.terrain_triangles = terrain_frame.triangles;
            stats.terrain_nodes = terrain_frame.nodes;
            stats.encode = encode;
        }
        let mut assets = self.gpu_assets();
        match world.get_resource_mut::<GpuAssetStats>() {
            Some(mut stats) => {
                if *stats != assets {
                    *stats = assets;
                }
            }
            None => world.insert_resource(assets),
        }
        if self.frame >= self.last_sweep + SWEEP_INTERVAL && self.has_undrawn() {
            self.sweep(world);
            assets = self.gpu_assets();
            world.insert_resource(assets);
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

    /// Fills `pending_meshes` / `pending_textures` with what this frame draws that has no GPU
    /// copy of the asset's current generation; marks the rest as used this frame.
    fn find_pending(&mut self, world: &World) {
        self.pending_meshes.clear();
        self.pending_textures.clear();
        let Some(batches) = world.get_resource::<RenderBatches>() else {
            return;
        };
        let mesh_assets = world.get_resource::<Assets<MeshData>>();
        let texture_assets = world.get_resource::<Assets<TextureData>>();
        let frame = self.frame;
        for batch in &batches.batches {
            let h = batch.key.mesh;
            if let Some(generation) = mesh_assets.and_then(|a| a.generation(h))
                && !self.meshes.mark_used(h, generation, frame)
                && !self.pending_meshes.contains(&h)
            {
                self.pending_meshes.push(h);
            }
            let m = &batch.material;
            for t in m.textures().into_iter().flatten() {
                self.mark_texture(t, texture_assets);
            }
        }
        if let Some(sprites) = world.get_resource::<SpriteBatches>() {
            for t in sprites.textures() {
                self.mark_texture(t, texture_assets);
            }
        }
    }

    /// Marks texture `t` used this frame, or pending when it has no GPU copy of its current
    /// generation.
    fn mark_texture(&mut self, t: Handle<TextureData>, assets: Option<&Assets<TextureData>>) {
        if let Some(generation) = assets.and_then(|a| a.generation(t))
            && !self.textures.mark_used(t, generation, self.frame)
            && !self.pending_textures.contains(&t)
        {
            self.pending_textures.push(t);
        }
    }

    /// Uploads the pending meshes and textures (into the copies of older generations where the
    /// shapes agree, else replacing them) and releases the CPU data of those a file can give
    /// back, unless [`RetainCpuData`] keeps it.
    fn upload_pending(&mut self, world: &mut World) {
        if self.pending_meshes.is_empty() && self.pending_textures.is_empty() {
            return;
        }
        let retain = world
            .get_resource::<RetainCpuData>()
            .cloned()
            .unwrap_or_default();
        let frame = self.frame;
        let (device, queue) = (&self.ctx.device.clone(), &self.ctx.queue.clone());
        let mut staged: u64 = 0;
        let mut flush = |bytes: u64| {
            staged += bytes;
            if staged >= UPLOAD_FLUSH_BYTES as u64 {
                submit_and_wait(device, queue);
                staged = 0;
            }
        };
        if let Some(mut assets) = world.get_resource_mut::<Assets<MeshData>>() {
            for h in std::mem::take(&mut self.pending_meshes) {
                let label = format!("mesh {}", h.index());
                let ensured =
                    self.meshes
                        .ensure(&mut assets, h, frame, retain.keeps_mesh(h), |data, old| {
                            GpuMesh::update(device, queue, old.flatten(), data, &label)
                        });
                if ensured == Ensured::Uploaded {
                    flush(self.meshes.get(h).map_or(0, |r| r.gpu.gpu_bytes()));
                }
            }
        }
        if let Some(mut assets) = world.get_resource_mut::<Assets<TextureData>>() {
            for h in std::mem::take(&mut self.pending_textures) {
                let label = format!("texture {}", h.index());
                let keep = retain.keeps_texture(h);
                let ensured = self
                    .textures
                    .ensure(&mut assets, h, frame, keep, |data, old| {
                        GpuTexture::update(device, queue, old, data, &label)
                    });
                if ensured != Ensured::Uploaded {
                    continue;
                }
                flush(self.textures.get(h).map_or(0, |r| r.gpu.bytes));
                // Bind groups of the older generation: dropped (a texture that was not
                // updated in place is kept alive by them).
                let index = h.index();
                self.texture_sets
                    .retain(|key, _| key.iter().all(|&(i, _)| i != index));
                if let Some(sprites) = self.pass_mut::<passes::sprites::SpritePass>() {
                    sprites.forget_texture(index);
                }
            }
        }
        self.trim_heap = super::heap::TRIM_FRAMES;
        self.log_gpu_assets();
    }

    /// Logs what is held on the GPU (after uploads), at `info`.
    fn log_gpu_assets(&self) {
        let held = self.gpu_assets();
        log::info!(
            "GPU assets: {} meshes ({:.1} MB), {} textures ({:.1} MB), {} texture sets, {} \
             material slots, skybox {:.1} MB, terrain {:.1} MB; {:.1} MB in all",
            held.meshes,
            held.mesh_bytes as f64 / 1e6,
            held.textures,
            held.texture_bytes as f64 / 1e6,
            held.texture_sets,
            held.material_slots,
            held.skybox_bytes as f64 / 1e6,
            held.terrain_bytes as f64 / 1e6,
            held.total_bytes() as f64 / 1e6
        );
    }

    /// The texture bind group of `material`'s maps, created on first use; marks it used.
    fn ensure_texture_set(
        &mut self,
        material: &Material,
        assets: Option<&Assets<TextureData>>,
    ) -> TextureSetKey {
        let frame = self.frame;
        let resident = |h: Option<Handle<TextureData>>| {
            let h = h?;
            // A texture removed from its Assets, or replaced but not yet uploaded, is not used.
            self.textures.current(h, assets).map(|r| (h, r))
        };
        let maps = material.textures().map(resident);
        let key = maps.map(|m| m.map_or(NO_TEXTURE, |(h, r)| (h.index(), r.generation)));
        if let Some(r) = self.texture_sets.get_mut(&key) {
            r.last_used = frame;
            return key;
        }
        let fallback = |i: usize| {
            if i == 3 {
                &self.flat_normal.view
            } else {
                &self.white.view
            }
        };
        let view = |i: usize| maps[i].map_or(fallback(i), |(_, r)| &r.gpu.view);
        let texture = |i: usize| wgpu::BindingResource::TextureView(view(i));
        let bind_group = bind_group(
            &self.ctx.device,
            "material textures bind group",
            &self.pipelines.layouts().textures,
            &[
                texture(0),
                texture(1),
                texture(2),
                wgpu::BindingResource::Sampler(&self.sampler),
                texture(3),
            ],
        );
        self.texture_sets.insert(
            key,
            Resident {
                generation: 0,
                last_used: frame,
                gpu: bind_group,
            },
        );
        key
    }

    /// Grows the material constants buffer to hold `batches` slots (powers of two).
    fn ensure_material_slots(&mut self, batches: usize) {
        let needed = u32::try_from(batches).unwrap_or(u32::MAX);
        if needed <= self.material_slots.capacity {
            return;
        }
        let capacity = needed.next_power_of_two();
        let stride = self.material_slots.stride;
        self.material_slots = MaterialSlots::new(
            &self.ctx.device,
            &self.pipelines.layouts().constants,
            capacity,
            stride,
        );
    }

    /// Whether something resident was not drawn this frame (only then can a sweep free
    /// anything).
    fn has_undrawn(&self) -> bool {
        let frame = self.frame;
        self.meshes.has_undrawn(frame)
            || self.textures.has_undrawn(frame)
            || self.texture_sets.values().any(|r| r.last_used != frame)
    }

    /// Frees what no entity uses, what left its [`Assets`] and older generations; texture bind
    /// groups not drawn for [`SWEEP_INTERVAL`] frames, or holding a freed texture.
    fn sweep(&mut self, world: &mut World) {
        self.last_sweep = self.frame;
        let mut used_meshes = HashSet::new();
        let mut used_textures = HashSet::new();
        let mut query = world.query::<(&Mesh, &Material)>();
        for (mesh, material) in query.iter(world) {
            used_meshes.insert(mesh.mesh);
            for t in material.textures().into_iter().flatten() {
                used_textures.insert(t);
            }
        }
        // Every level of an entity's detail is in use: it may be drawn again next frame.
        let mut lods = world.query::<&super::MeshLods>();
        for lods in lods.iter(world) {
            used_meshes.insert(lods.base());
            used_meshes.extend(lods.levels().iter().map(|l| l.mesh));
        }
        let mut sprites = world.query::<&crate::sprite::Sprite>();
        used_textures.extend(sprites.iter(world).filter_map(|s| s.texture));
        let mut emitters = world.query::<&crate::particles::ParticleEmitter>();
        used_textures.extend(emitters.iter(world).filter_map(|e| e.texture));
        self.meshes
            .sweep(world.get_resource::<Assets<MeshData>>(), |h| {
                used_meshes.contains(&h)
            });
        self.textures
            .sweep(world.get_resource::<Assets<TextureData>>(), |h| {
                used_textures.contains(&h)
            });
        let frame = self.frame;
        let textures = &self.textures;
        self.texture_sets.retain(|key, r| {
            frame.saturating_sub(r.last_used) < SWEEP_INTERVAL
                && key.iter().all(|&(i, g)| {
                    (i, g) == NO_TEXTURE
                        || textures
                            .iter()
                            .any(|(h, t)| h.index() == i && t.generation == g)
                })
        });
        let sprites = self.passes.iter_mut().find_map(|p| {
            (p.as_mut() as &mut dyn std::any::Any).downcast_mut::<passes::sprites::SpritePass>()
        });
        if let Some(sprites) = sprites {
            sprites.retain_bind_groups(|(i, g), last_used| {
                frame.saturating_sub(last_used) < SWEEP_INTERVAL
                    && textures
                        .iter()
                        .any(|(h, t)| h.index() == i && t.generation == g)
            });
        }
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
