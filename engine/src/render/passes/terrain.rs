//! The terrain pass: the [`Terrain`] entity's heightfield on the GPU, the CDLOD selection for
//! the frame's camera, and the instanced draw that follows the world pass's opaque meshes
//! (same depth buffer, same MSAA target) and comes before the sky.
//!
//! One shared grid mesh of `grid` × `grid` quads, its indices ordered by quadrant so a quarter
//! of a node is an index range, is drawn once per selected [`Patch`]: at most five instanced
//! draws a frame (whole nodes, then each quadrant). The vertex shader fetches heights from an
//! R32Float texture with the bilinear formula of [`TerrainData::height_at_sample`] and morphs
//! vertices like [`lod::morphed_sample`]; the fragment shader lights the colour map with the
//! normal map's normal (terrain space is world space: a terrain is only translated) and the
//! frame's Phong light.
//!
//! The GPU copy (heights, maps, the bind group) is kept in a [`Residency`] keyed by handle and
//! generation: a new or replaced terrain is uploaded (into the old copy's textures when the
//! shapes agree) and the previous copy dropped, no terrain drops it; the
//! colour and normal maps' CPU texels are released after upload where the terrain's files can
//! give them back (the heights stay for
//! [`Terrain::height_at`]). New LOD settings rebuild only the quadtree. Patch instances go
//! through a grow-only buffer, so a steady frame allocates nothing.
use super::super::context::GpuContext;
use super::super::error::RenderError;
use super::super::grow_buffer::GrowBuffer;
use super::super::pass::{Pass, PassStats, PrepareContext, RecordContext};
use super::super::pipeline::{
    PipelineSpec, bind_group, create_module, create_render_pipeline_checked,
};
use super::super::pipeline_cache::{PipelineCache, PipelineKey};
use super::super::residency::{Ensured, GpuBytes, Residency};
use super::super::resources::ShaderError;
use super::super::texture::{BandedUpload, GpuTexture, submit_and_wait};
use crate::assets::{Assets, Handle};
use crate::camera::CameraView;
use crate::terrain::lod::{self, FULL, LodTree, Patch};
use crate::terrain::{Terrain, TerrainData};
use crate::transform::GlobalTransform;
use bevy_ecs::entity::Entity;
use bevy_ecs::world::World;

/// The terrain shader, embedded.
pub const TERRAIN_WGSL: &str = include_str!("../../../../shaders/terrain.wgsl");

/// Bind group 1, binding 0 of `shaders/terrain.wgsl` (same field order).
#[repr(C)]
#[derive(Debug, Clone, Copy, PartialEq, bytemuck::Pod, bytemuck::Zeroable)]
pub struct TerrainUniform {
    /// xyz: world translation; w: world distance between samples.
    pub translation: [f32; 4],
    /// x: size, y: height_scale, z: side - 1, w: unused.
    pub field: [f32; 4],
    /// xyz: the camera in terrain space; w: unused.
    pub camera_local: [f32; 4],
    /// c_d, c_s, c_a, shininess.
    pub material: [f32; 4],
}

const _: () = assert!(size_of::<TerrainUniform>() == 64);

/// One patch in the instance buffer (vertex buffer 1, stepped per instance).
#[repr(C)]
#[derive(Debug, Clone, Copy, PartialEq, bytemuck::Pod, bytemuck::Zeroable)]
pub struct PatchInstance {
    /// xy: sample of the node's corner; z: samples between vertices (2^level); w: unused.
    pub origin_step: [f32; 4],
    /// x: morph start distance; y: 1 / morph length.
    pub morph: [f32; 2],
}

const _: () = assert!(size_of::<PatchInstance>() == 24);

impl PatchInstance {
    const ATTRIBUTES: [wgpu::VertexAttribute; 2] =
        wgpu::vertex_attr_array![1 => Float32x4, 2 => Float32x2];

    /// The instance of `patch` in `tree`.
    pub fn new(tree: &LodTree, patch: &Patch) -> Self {
        let morph = tree
            .morphs
            .get(patch.level as usize)
            .copied()
            .unwrap_or(lod::Morph {
                start: 3.0e38,
                scale: 1.0,
            });
        Self {
            origin_step: [
                patch.origin[0] as f32,
                patch.origin[1] as f32,
                (1u32 << patch.level) as f32,
                0.0,
            ],
            morph: [morph.start, morph.scale],
        }
    }
}

/// The shared grid mesh: `(grid + 1)²` vertices (integer grid coordinates), indices ordered by
/// quadrant (qx + 2·qz), each quadrant `grid²/4` quads.
#[derive(Debug)]
struct GridMesh {
    grid: u32,
    vertices: wgpu::Buffer,
    indices: wgpu::Buffer,
}

/// The indices of a `grid`-quad mesh, quadrant by quadrant (each quad two triangles,
/// clockwise seen from +Y in the left-handed engine... both faces drawn, see the pipeline).
pub fn grid_indices(grid: u32) -> Vec<u32> {
    let row = grid + 1;
    let h = grid / 2;
    let mut out = Vec::with_capacity((grid * grid * 6) as usize);
    for q in 0..4 {
        let (qx, qz) = (q & 1, q >> 1);
        for j in qz * h..qz * h + h {
            for i in qx * h..qx * h + h {
                let a = j * row + i;
                let b = a + 1;
                let c = a + row;
                let d = c + 1;
                out.extend_from_slice(&[a, c, b, b, c, d]);
            }
        }
    }
    out
}

/// The index range of a patch's part of the grid mesh.
fn index_range(grid: u32, quadrant: u8) -> std::ops::Range<u32> {
    let per_quadrant = grid * grid / 4 * 6;
    if quadrant == FULL {
        0..per_quadrant * 4
    } else {
        let q = u32::from(quadrant);
        q * per_quadrant..(q + 1) * per_quadrant
    }
}

#[derive(Debug)]
pub(crate) struct ResidentTerrain {
    tree: LodTree,
    uniform: wgpu::Buffer,
    bind_group: wgpu::BindGroup,
    /// Colour and normal maps; with the heights, written in place by a reload of the same
    /// shape.
    maps: [GpuTexture; 2],
    heights: wgpu::Texture,
    bytes: u64,
}

impl GpuBytes for ResidentTerrain {
    fn gpu_bytes(&self) -> u64 {
        self.bytes
    }
}

/// This frame's terrain draw.
#[derive(Debug, Clone, Copy)]
pub struct TerrainDraw<'a> {
    pipeline: &'a wgpu::RenderPipeline,
    bind_group: &'a wgpu::BindGroup,
    mesh: &'a GridMesh,
    instances: &'a wgpu::Buffer,
    /// (quadrant, instance range) of each non-empty group.
    groups: &'a [(u8, std::ops::Range<u32>)],
}

/// What the terrain drew this frame.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct TerrainFrame {
    /// Patches drawn.
    pub nodes: u32,
    /// Triangles drawn.
    pub triangles: u64,
}

/// The terrain's GPU state, owned by the renderer.
#[derive(Debug)]
pub struct TerrainPass {
    module: wgpu::ShaderModule,
    layout: wgpu::BindGroupLayout,
    pipeline_layout: wgpu::PipelineLayout,
    sampler: wgpu::Sampler,
    mesh: Option<GridMesh>,
    /// The drawn terrain's GPU copy (at most one is kept); `None` where its upload failed.
    terrains: Residency<TerrainData, Option<ResidentTerrain>>,
    instances: GrowBuffer<PatchInstance>,
    patches: Vec<Patch>,
    staging: Vec<PatchInstance>,
    groups: Vec<(u8, std::ops::Range<u32>)>,
    frame: TerrainFrame,
    /// The terrain this frame draws (patches selected), if any.
    active: Option<Handle<TerrainData>>,
    /// LOD settings that failed to build a tree (so they are not rebuilt every frame).
    rejected_lod: Option<crate::terrain::LodSettings>,
}

impl TerrainPass {
    /// Creates the shader module (the embedded `terrain.wgsl`), layouts and sampler; group 0
    /// is the renderer's per-frame layout.
    pub fn new(
        device: &wgpu::Device,
        frame_layout: &wgpu::BindGroupLayout,
    ) -> Result<Self, ShaderError> {
        let module = create_module(device, "<embedded>/terrain.wgsl", TERRAIN_WGSL)?;
        let texture = |binding, filterable| wgpu::BindGroupLayoutEntry {
            binding,
            visibility: wgpu::ShaderStages::VERTEX_FRAGMENT | wgpu::ShaderStages::COMPUTE,
            ty: wgpu::BindingType::Texture {
                sample_type: wgpu::TextureSampleType::Float { filterable },
                view_dimension: wgpu::TextureViewDimension::D2,
                multisampled: false,
            },
            count: None,
        };
        let layout = device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
            label: Some("terrain bind group layout"),
            entries: &[
                wgpu::BindGroupLayoutEntry {
                    binding: 0,
                    visibility: wgpu::ShaderStages::VERTEX_FRAGMENT | wgpu::ShaderStages::COMPUTE,
                    ty: wgpu::BindingType::Buffer {
                        ty: wgpu::BufferBindingType::Uniform,
                        has_dynamic_offset: false,
                        min_binding_size: wgpu::BufferSize::new(size_of::<TerrainUniform>() as u64),
                    },
                    count: None,
                },
                texture(1, false),
                texture(2, true),
                texture(3, true),
                wgpu::BindGroupLayoutEntry {
                    binding: 4,
                    visibility: wgpu::ShaderStages::FRAGMENT,
                    ty: wgpu::BindingType::Sampler(wgpu::SamplerBindingType::Filtering),
                    count: None,
                },
            ],
        });
        let pipeline_layout = device.create_pipeline_layout(&wgpu::PipelineLayoutDescriptor {
            label: Some("terrain pipeline layout"),
            bind_group_layouts: &[Some(frame_layout), Some(&layout)],
            immediate_size: 0,
        });
        let sampler = device.create_sampler(&wgpu::SamplerDescriptor {
            label: Some("terrain map sampler"),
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
            layout,
            pipeline_layout,
            sampler,
            mesh: None,
            terrains: Residency::new("terrain"),
            instances: GrowBuffer::new("terrain patch instances", wgpu::BufferUsages::VERTEX, 64),
            patches: Vec::new(),
            staging: Vec::new(),
            groups: Vec::new(),
            frame: TerrainFrame::default(),
            active: None,
            rejected_lod: None,
        })
    }

    /// Bytes held on the GPU for the current terrain (heights and maps; 0 without one).
    pub fn resident_bytes(&self) -> u64 {
        self.terrains.bytes()
    }

    /// The patch instance buffer's capacity (grow-only).
    pub fn instance_capacity(&self) -> u64 {
        self.instances.capacity()
    }

    /// What the last prepared frame draws.
    pub fn frame(&self) -> TerrainFrame {
        self.frame
    }

    /// Prepares this frame's terrain: follows the first entity with a [`Terrain`] (uploading
    /// its data when the handle or generation changed — into the old copy's textures where the
    /// shapes agree — and dropping copies of other terrains; dropping it when there is none),
    /// selects the patches for `camera` (culled against its frustum), writes them and the
    /// uniform, and builds `key`'s pipeline in `pipelines` on first use. Reads [`Terrain`],
    /// [`GlobalTransform`] and [`Assets<TerrainData>`]; releases the CPU maps of what it
    /// uploads when the terrain's files can give them back. Returns whether it uploaded.
    #[allow(clippy::too_many_arguments)]
    pub fn update(
        &mut self,
        ctx: &GpuContext,
        world: &mut World,
        camera: Option<&CameraView>,
        pipelines: &mut PipelineCache,
        key: PipelineKey,
        frame: u64,
    ) -> bool {
        self.active = None;
        self.frame = TerrainFrame::default();
        let mut query = world.query::<(Entity, &Terrain, Option<&GlobalTransform>)>();
        let found = query
            .iter(world)
            .min_by_key(|(e, ..)| *e)
            .map(|(_, t, g)| (*t, g.map_or(glam::Vec3::ZERO, |g| g.translation())));
        let Some(((terrain, translation), mut assets)) =
            found.zip(world.get_resource_mut::<Assets<TerrainData>>())
        else {
            self.terrains.clear();
            return false;
        };
        let pipeline_key = key;
        // Keyed by the data, not the entity: a respawned entity with the same terrain keeps
        // the GPU copy. A terrain that failed to upload is not retried until its data changes.
        let current = assets.generation(terrain.data).is_some();
        self.terrains.retain(|h, _| h == terrain.data && current);
        let (layout, sampler) = (&self.layout, &self.sampler);
        let ensured = self
            .terrains
            .ensure(&mut assets, terrain.data, frame, false, |data, old| {
                upload(ctx, (layout, sampler), data, &terrain, old.flatten())
            });
        let uploaded = ensured == Ensured::Uploaded
            && self
                .terrains
                .get(terrain.data)
                .is_some_and(|r| r.gpu.is_some());
        // New LOD settings need a new tree only (the heights on the GPU stay).
        if let Some(resident) = self
            .terrains
            .get_mut(terrain.data)
            .and_then(|r| r.gpu.as_mut())
            && resident.tree.settings != terrain.lod
            && self.rejected_lod != Some(terrain.lod)
        {
            match assets
                .get(terrain.data)
                .map(|d| LodTree::new(d, terrain.lod))
            {
                Some(Ok(tree)) => resident.tree = tree,
                Some(Err(e)) => {
                    // Logged once; not retried until the settings change again.
                    self.rejected_lod = Some(terrain.lod);
                    log::error!(
                        "terrain {}: {e}; keeping the last LOD settings",
                        terrain.data.index()
                    );
                }
                None => {}
            }
        }
        let Some(camera) = camera else {
            return uploaded;
        };
        let Some(resident) = self.terrains.get(terrain.data).and_then(|r| r.gpu.as_ref()) else {
            return uploaded;
        };
        let grid = resident.tree.grid;
        if self.mesh.as_ref().is_none_or(|m| m.grid != grid) {
            self.mesh = Some(create_grid(&ctx.device, grid));
        }
        let (device, layout, module) = (&ctx.device, &self.pipeline_layout, &self.module);
        if pipelines
            .get_or_build(pipeline_key, |key| {
                build_pipeline(device, layout, module, key)
            })
            .is_none()
        {
            return uploaded;
        }
        let Some(resident) = self.terrains.get(terrain.data).and_then(|r| r.gpu.as_ref()) else {
            return uploaded;
        };
        let tree = &resident.tree;
        let eye_local = camera.eye - translation;
        let planes =
            lod::planes_to_local(&lod::frustum_planes(camera.clip_from_world), translation);
        lod::select(tree, eye_local, Some(&planes), &mut self.patches);
        // Group by quadrant (whole nodes first): five instanced draws at most.
        self.staging.clear();
        self.groups.clear();
        for quadrant in [FULL, 0, 1, 2, 3] {
            let start = self.staging.len() as u32;
            for p in self.patches.iter().filter(|p| p.quadrant == quadrant) {
                self.staging.push(PatchInstance::new(tree, p));
            }
            let end = self.staging.len() as u32;
            if end > start {
                self.groups.push((quadrant, start..end));
            }
        }
        self.frame = TerrainFrame {
            nodes: self.patches.len() as u32,
            triangles: lod::triangles(tree, &self.patches),
        };
        // Scene values can be NaN or infinite (RON accepts them): drawn as 0, like meshes'.
        let finite = |v: f32| if v.is_finite() { v } else { 0.0 };
        let m = terrain.material;
        let material = crate::terrain::TerrainMaterial {
            c_d: finite(m.c_d),
            c_s: finite(m.c_s),
            c_a: finite(m.c_a),
            shininess: finite(m.shininess),
        };
        let uniform = TerrainUniform {
            translation: translation.extend(tree.spacing).to_array(),
            field: [tree.size, tree.height_scale, (tree.side - 1) as f32, 0.0],
            camera_local: eye_local.extend(0.0).to_array(),
            material: [material.c_d, material.c_s, material.c_a, material.shininess],
        };
        ctx.queue
            .write_buffer(&resident.uniform, 0, bytemuck::bytes_of(&uniform));
        if self.staging.is_empty() {
            return uploaded;
        }
        self.instances
            .write(&ctx.device, &ctx.queue, &self.staging, u64::MAX);
        self.active = Some(terrain.data);
        uploaded
    }

    /// The draw for this frame, with `key`'s pipeline from `pipelines`, when [`Self::update`]
    /// selected patches to draw.
    pub fn draw_item<'a>(
        &'a self,
        pipelines: &'a PipelineCache,
        key: PipelineKey,
    ) -> Option<TerrainDraw<'a>> {
        let resident = self.terrains.get(self.active?)?.gpu.as_ref()?;
        Some(TerrainDraw {
            pipeline: pipelines.get(key)?,
            bind_group: &resident.bind_group,
            mesh: self.mesh.as_ref()?,
            instances: self.instances.buffer()?,
            groups: &self.groups,
        })
    }

    /// The terrain bind group layout (group 1 of `terrain.wgsl`), for tools and tests that
    /// evaluate the shader's functions.
    pub fn bind_group_layout(&self) -> &wgpu::BindGroupLayout {
        &self.layout
    }
}

/// Uploads `data` (heights, colour and normal maps; a missing map gets a flat fallback) with
/// its LOD tree and bind group, into `old`'s textures where the shapes agree; `None` (logged)
/// when the device cannot hold it or its LOD settings do not fit it.
fn upload(
    ctx: &GpuContext,
    (layout, sampler): (&wgpu::BindGroupLayout, &wgpu::Sampler),
    data: &TerrainData,
    terrain: &Terrain,
    old: Option<ResidentTerrain>,
) -> Option<ResidentTerrain> {
    let index = terrain.data.index();
    let device = &ctx.device;
    let max = device.limits().max_texture_dimension_2d;
    if data.side > max {
        log::error!(
            "terrain {index}: side {} exceeds the device's texture limit {max}",
            data.side
        );
        return None;
    }
    let tree = match LodTree::new(data, terrain.lod) {
        Ok(t) => t,
        Err(e) => {
            log::error!("terrain {index}: {e}");
            return None;
        }
    };
    let label = format!("terrain {index} heights");
    let extent = wgpu::Extent3d {
        width: data.side,
        height: data.side,
        depth_or_array_layers: 1,
    };
    // A reload of the same shape is written into the old textures.
    let (old_heights, old_maps) = match old {
        Some(old) if old.heights.size() == extent => (Some(old.heights), Some(old.maps)),
        // Another shape: the old copy goes before anything new is made.
        _ => (None, None),
    };
    let [old_color, old_normal] = old_maps.map_or([None, None], |[c, n]| [Some(c), Some(n)]);
    let heights = old_heights.unwrap_or_else(|| {
        device.create_texture(&wgpu::TextureDescriptor {
            label: Some(&label),
            size: extent,
            mip_level_count: 1,
            sample_count: 1,
            dimension: wgpu::TextureDimension::D2,
            format: wgpu::TextureFormat::R32Float,
            usage: wgpu::TextureUsages::TEXTURE_BINDING | wgpu::TextureUsages::COPY_DST,
            view_formats: &[],
        })
    });
    // In bands, each map's staging memory freed before the next one's is allocated.
    let mut upload = BandedUpload::new(device, &ctx.queue);
    upload.write(&heights, 0, 0, bytemuck::cast_slice(&data.heights));
    upload.flush();
    let map = |map: &Option<crate::assets::TextureData>,
               old: Option<GpuTexture>,
               fallback: [u8; 4],
               srgb: bool,
               what: &str| {
        let label = format!("terrain {index} {what} map");
        match map.as_ref().filter(|m| !m.is_released()) {
            Some(m) => GpuTexture::update(device, &ctx.queue, old, m, &label),
            None => GpuTexture::solid(
                device,
                &ctx.queue,
                fallback,
                if srgb {
                    wgpu::TextureFormat::Rgba8UnormSrgb
                } else {
                    wgpu::TextureFormat::Rgba8Unorm
                },
                &label,
            ),
        }
    };
    let color = map(&data.color, old_color, [255; 4], true, "colour");
    submit_and_wait(&ctx.device, &ctx.queue);
    let normal = map(
        &data.normal,
        old_normal,
        [128, 255, 128, 255],
        false,
        "normal",
    );
    submit_and_wait(&ctx.device, &ctx.queue);
    let uniform = device.create_buffer(&wgpu::BufferDescriptor {
        label: Some("terrain uniform"),
        size: size_of::<TerrainUniform>() as u64,
        usage: wgpu::BufferUsages::UNIFORM | wgpu::BufferUsages::COPY_DST,
        mapped_at_creation: false,
    });
    let heights_view = heights.create_view(&wgpu::TextureViewDescriptor {
        label: Some(&format!("{label} view")),
        ..Default::default()
    });
    let bind_group = bind_group(
        device,
        "terrain bind group",
        layout,
        &[
            uniform.as_entire_binding(),
            wgpu::BindingResource::TextureView(&heights_view),
            wgpu::BindingResource::TextureView(&color.view),
            wgpu::BindingResource::TextureView(&normal.view),
            wgpu::BindingResource::Sampler(sampler),
        ],
    );
    let bytes = u64::from(data.side) * u64::from(data.side) * 4 + color.bytes + normal.bytes;
    Some(ResidentTerrain {
        tree,
        uniform,
        bind_group,
        maps: [color, normal],
        heights,
        bytes,
    })
}

impl Pass for TerrainPass {
    fn label(&self) -> &'static str {
        super::TERRAIN
    }

    fn prepare(&mut self, ctx: &mut PrepareContext<'_>) -> Result<(), RenderError> {
        let key = PipelineKey::new(super::TERRAIN, ctx.target.format, ctx.target.samples);
        let (camera, frame) = (ctx.camera.as_ref(), ctx.frame);
        if self.update(ctx.gpu, ctx.world, camera, ctx.pipelines, key, frame) {
            ctx.note_upload();
        }
        Ok(())
    }

    fn record(&mut self, ctx: &mut RecordContext<'_>) -> PassStats {
        let key = PipelineKey::new(super::TERRAIN, ctx.target.format, ctx.target.samples);
        let Some(t) = self.draw_item(ctx.pipelines, key) else {
            return PassStats::default();
        };
        let mut pass = super::load_pass(
            ctx.encoder,
            "terrain pass",
            ctx.color,
            ctx.depth,
            wgpu::StoreOp::Store,
        );
        PassStats {
            draw_calls: draw(&mut pass, ctx.meshes.inputs.frame, &t),
            triangles: self.frame.triangles,
        }
    }
}

/// Records the terrain into an open pass: one instanced draw per group.
pub fn draw(pass: &mut wgpu::RenderPass<'_>, frame: &wgpu::BindGroup, t: &TerrainDraw<'_>) -> u32 {
    pass.set_pipeline(t.pipeline);
    pass.set_bind_group(0, frame, &[]);
    pass.set_bind_group(1, t.bind_group, &[]);
    pass.set_vertex_buffer(0, t.mesh.vertices.slice(..));
    pass.set_vertex_buffer(1, t.instances.slice(..));
    pass.set_index_buffer(t.mesh.indices.slice(..), wgpu::IndexFormat::Uint32);
    let mut calls = 0;
    for (quadrant, instances) in t.groups {
        pass.draw_indexed(index_range(t.mesh.grid, *quadrant), 0, instances.clone());
        calls += 1;
    }
    calls
}

fn create_grid(device: &wgpu::Device, grid: u32) -> GridMesh {
    use wgpu::util::DeviceExt;
    let vertices: Vec<[f32; 2]> = (0..=grid)
        .flat_map(|j| (0..=grid).map(move |i| [i as f32, j as f32]))
        .collect();
    let indices = grid_indices(grid);
    GridMesh {
        grid,
        vertices: device.create_buffer_init(&wgpu::util::BufferInitDescriptor {
            label: Some("terrain grid vertices"),
            contents: bytemuck::cast_slice(&vertices),
            usage: wgpu::BufferUsages::VERTEX,
        }),
        indices: device.create_buffer_init(&wgpu::util::BufferInitDescriptor {
            label: Some("terrain grid indices"),
            contents: bytemuck::cast_slice(&indices),
            usage: wgpu::BufferUsages::INDEX,
        }),
    }
}

fn build_pipeline(
    device: &wgpu::Device,
    layout: &wgpu::PipelineLayout,
    module: &wgpu::ShaderModule,
    key: PipelineKey,
) -> Result<wgpu::RenderPipeline, String> {
    let (format, samples) = (key.format, key.samples);
    let label = format!("terrain pipeline ({format:?}, {samples}x)");
    create_render_pipeline_checked(
        device,
        &PipelineSpec {
            label: &label,
            layout,
            module,
            buffers: &[
                Some(wgpu::VertexBufferLayout {
                    array_stride: 8,
                    step_mode: wgpu::VertexStepMode::Vertex,
                    attributes: &wgpu::vertex_attr_array![0 => Float32x2],
                }),
                Some(wgpu::VertexBufferLayout {
                    array_stride: size_of::<PatchInstance>() as u64,
                    step_mode: wgpu::VertexStepMode::Instance,
                    attributes: &PatchInstance::ATTRIBUTES,
                }),
            ],
            front_face: wgpu::FrontFace::Ccw,
            // Morphed-away triangles are degenerate; the field is seen from both sides
            // when the camera dips under a border.
            cull_mode: None,
            depth: Some((true, wgpu::CompareFunction::Less)),
            samples,
            format,
            blend: None,
        },
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_embedded_shader_validates() {
        if let Err(e) = super::super::super::pipeline::validate_wgsl("terrain.wgsl", TERRAIN_WGSL) {
            panic!("{e}");
        }
    }

    #[test]
    fn quadrant_ranges_split_the_grid_into_its_four_quarters() {
        let grid = 8;
        let idx = grid_indices(grid);
        assert_eq!(idx.len() as u32, index_range(grid, FULL).end);
        for q in 0..4u8 {
            let r = index_range(grid, q);
            let (qx, qz) = (u32::from(q & 1), u32::from(q >> 1));
            for &v in &idx[r.start as usize..r.end as usize] {
                let (i, j) = (v % (grid + 1), v / (grid + 1));
                assert!(
                    (qx * 4..=qx * 4 + 4).contains(&i) && (qz * 4..=qz * 4 + 4).contains(&j),
                    "quadrant {q} uses vertex ({i},{j})"
                );
            }
        }
    }
}
