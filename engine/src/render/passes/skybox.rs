//! The skybox pass: the [`Skybox`] resource's cubemap on the GPU, its pipeline, and the draw
//! that follows the world's geometry and the terrain.
//!
//! One full-screen triangle at the far plane (depth 1) is tested `LessEqual` against the
//! cleared depth without writing it, so it fills exactly the pixels no geometry covered. Each
//! pixel samples the cube along its view direction, rebuilt in `shaders/skybox.wgsl` from the
//! inverse of `clip_from_view × view rotation`: the camera's translation never enters, so the
//! sky turns with the view and does not move with the camera. Without a [`Skybox`] nothing is
//! drawn and the clear colour shows.
//!
//! The cubemap's GPU copy is keyed by (handle, generation): a new handle or a replaced asset
//! is uploaded and the previous copy dropped; a removed [`Skybox`] drops it too. The CPU texels
//! are released after the upload where its face files can give them back (the GPU copy is the
//! only one the renderer needs; a lost device reads them again).
use super::super::context::GpuContext;
use super::super::error::RenderError;
use super::super::pass::{Pass, PassStats, PrepareContext, RecordContext};
use super::super::pipeline::create_module;
use super::super::resources::ShaderError;
use super::super::skybox::Skybox;
use super::super::texture::BandedUpload;
use crate::assets::{Assets, CubemapData, Handle};
use crate::camera::CameraView;
use crate::render::pipeline::{PipelineSpec, bind_group, create_render_pipeline_checked};
use crate::render::pipeline_cache::{PipelineCache, PipelineKey};
use crate::render::residency::{Ensured, GpuBytes, Residency};
use bevy_ecs::world::World;
use glam::{Mat3, Mat4};

/// The skybox shader, embedded.
pub const SKYBOX_WGSL: &str = include_str!("../../../../shaders/skybox.wgsl");

/// Bind group 0 of `shaders/skybox.wgsl` (`Sky`, same field order).
#[repr(C)]
#[derive(Debug, Clone, Copy, PartialEq, bytemuck::Pod, bytemuck::Zeroable)]
pub struct SkyUniform {
    /// `inverse(clip_from_view × view rotation)`: clip space to a world direction.
    pub world_dir_from_clip: [[f32; 4]; 4],
}

const _: () = assert!(size_of::<SkyUniform>() == 64);

impl SkyUniform {
    /// The uniform for `view`: its projection and the rotation of its world matrix only (the
    /// columns normalised, so a scaled camera still gives directions), never its translation.
    pub fn from_view(view: &CameraView) -> Self {
        let m = Mat3::from_mat4(view.world_from_view);
        let unit = |v: glam::Vec3| v.try_normalize().unwrap_or(v);
        let world_from_view_rotation = Mat4::from_mat3(Mat3::from_cols(
            unit(m.x_axis),
            unit(m.y_axis),
            unit(m.z_axis),
        ));
        let world_dir_from_clip = world_from_view_rotation * view.clip_from_view.inverse();
        Self {
            world_dir_from_clip: world_dir_from_clip.to_cols_array_2d(),
        }
    }
}

/// The skybox's draw for one frame.
#[derive(Debug, Clone, Copy)]
pub struct SkyboxDraw<'a> {
    /// The pipeline for the frame's colour format and sample count.
    pub pipeline: &'a wgpu::RenderPipeline,
    /// Uniform, cube texture and sampler.
    pub bind_group: &'a wgpu::BindGroup,
}

/// Records the skybox into an open pass whose depth was cleared to 1 and holds the world's
/// geometry: one triangle, three vertices, no buffers.
pub fn draw(pass: &mut wgpu::RenderPass<'_>, sky: &SkyboxDraw<'_>) -> u32 {
    pass.set_pipeline(sky.pipeline);
    pass.set_bind_group(0, sky.bind_group, &[]);
    pass.draw(0..3, 0..1);
    1
}

impl Pass for SkyboxPass {
    fn label(&self) -> &'static str {
        super::SKYBOX
    }

    fn prepare(&mut self, ctx: &mut PrepareContext<'_>) -> Result<(), RenderError> {
        let (format, samples) = (ctx.target.format, ctx.target.samples);
        let key = PipelineKey::new(super::SKYBOX, format, samples);
        let (camera, frame) = (ctx.camera.as_ref(), ctx.frame);
        if self.update(ctx.gpu, ctx.world, camera, ctx.pipelines, key, frame) {
            ctx.note_upload();
        }
        Ok(())
    }

    fn record(&mut self, ctx: &mut RecordContext<'_>) -> PassStats {
        let key = PipelineKey::new(super::SKYBOX, ctx.target.format, ctx.target.samples);
        let Some(sky) = self.draw_item(ctx.pipelines, key) else {
            return PassStats::default();
        };
        let mut pass = super::load_pass(
            ctx.encoder,
            "skybox pass",
            ctx.color,
            ctx.depth,
            wgpu::StoreOp::Store,
        );
        PassStats {
            draw_calls: draw(&mut pass, &sky),
            triangles: 0,
        }
    }
}

/// The uploaded cubemap of the current [`Skybox`].
#[derive(Debug)]
pub(crate) struct ResidentCubemap {
    bind_group: wgpu::BindGroup,
    /// Written in place by a reload of the same size; the bind group's view holds it too.
    texture: wgpu::Texture,
    bytes: u64,
}

impl GpuBytes for ResidentCubemap {
    fn gpu_bytes(&self) -> u64 {
        self.bytes
    }
}

/// The skybox's GPU state, owned by the renderer: its shader and layouts (its pipelines are in
/// the renderer's [`PipelineCache`]), the uniform, the sampler and the current cubemap's GPU
/// copy.
#[derive(Debug)]
pub struct SkyboxPass {
    module: wgpu::ShaderModule,
    layout: wgpu::BindGroupLayout,
    pipeline_layout: wgpu::PipelineLayout,
    uniform: wgpu::Buffer,
    sampler: wgpu::Sampler,
    /// The current sky's cubemap (at most one is kept); `None` where its upload failed.
    cubemaps: Residency<CubemapData, Option<ResidentCubemap>>,
    /// The cubemap this frame draws (a camera, a skybox and its GPU copy), if any.
    drawn: Option<Handle<CubemapData>>,
}

impl SkyboxPass {
    /// Creates the shader module (from the embedded `skybox.wgsl`), layouts, uniform buffer
    /// and sampler.
    pub fn new(device: &wgpu::Device) -> Result<Self, ShaderError> {
        let module = create_module(device, "<embedded>/skybox.wgsl", SKYBOX_WGSL)?;
        let layout = device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
            label: Some("skybox bind group layout"),
            entries: &[
                wgpu::BindGroupLayoutEntry {
                    binding: 0,
                    visibility: wgpu::ShaderStages::FRAGMENT,
                    ty: wgpu::BindingType::Buffer {
                        ty: wgpu::BufferBindingType::Uniform,
                        has_dynamic_offset: false,
                        min_binding_size: wgpu::BufferSize::new(size_of::<SkyUniform>() as u64),
                    },
                    count: None,
                },
                wgpu::BindGroupLayoutEntry {
                    binding: 1,
                    visibility: wgpu::ShaderStages::FRAGMENT,
                    ty: wgpu::BindingType::Texture {
                        sample_type: wgpu::TextureSampleType::Float { filterable: true },
                        view_dimension: wgpu::TextureViewDimension::Cube,
                        multisampled: false,
                    },
                    count: None,
                },
                wgpu::BindGroupLayoutEntry {
                    binding: 2,
                    visibility: wgpu::ShaderStages::FRAGMENT,
                    ty: wgpu::BindingType::Sampler(wgpu::SamplerBindingType::Filtering),
                    count: None,
                },
            ],
        });
        let pipeline_layout = device.create_pipeline_layout(&wgpu::PipelineLayoutDescriptor {
            label: Some("skybox pipeline layout"),
            bind_group_layouts: &[Some(&layout)],
            immediate_size: 0,
        });
        let uniform = device.create_buffer(&wgpu::BufferDescriptor {
            label: Some("skybox uniform"),
            size: size_of::<SkyUniform>() as u64,
            usage: wgpu::BufferUsages::UNIFORM | wgpu::BufferUsages::COPY_DST,
            mapped_at_creation: false,
        });
        let sampler = device.create_sampler(&wgpu::SamplerDescriptor {
            label: Some("skybox sampler"),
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
            uniform,
            sampler,
            cubemaps: Residency::new("skybox cubemap"),
            drawn: None,
        })
    }

    /// Bytes of the resident cubemap (0 without one).
    pub fn resident_bytes(&self) -> u64 {
        self.cubemaps.bytes()
    }

    /// Prepares this frame's sky: follows the [`Skybox`] resource (uploading its cubemap when
    /// the handle or generation changed — into the old copy when the size is the same — and
    /// dropping copies of other cubemaps; dropping it when the resource is gone), builds the
    /// pipeline for `key` (the target's format and samples) in `pipelines` on first use and
    /// writes the uniform for `camera`. Reads [`Skybox`] and [`Assets<CubemapData>`];
    /// releases the CPU texels of what it uploads when its face files can give them back.
    /// Returns whether it uploaded a cubemap.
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
        self.drawn = None;
        let sky = world.get_resource::<Skybox>().copied();
        let Some((sky, mut assets)) = sky.zip(world.get_resource_mut::<Assets<CubemapData>>())
        else {
            self.cubemaps.clear();
            return false;
        };
        // Only the current sky's cubemap is kept: a new sky frees the old one first.
        let current = assets.generation(sky.cubemap).is_some();
        self.cubemaps.retain(|h, _| h == sky.cubemap && current);
        let (layout, uniform, sampler) = (&self.layout, &self.uniform, &self.sampler);
        let ensured = self
            .cubemaps
            .ensure(&mut assets, sky.cubemap, frame, false, |cube, old| {
                upload_cube(
                    ctx,
                    (layout, uniform, sampler),
                    cube,
                    sky.cubemap,
                    old.flatten(),
                )
            });
        let resident = self
            .cubemaps
            .get(sky.cubemap)
            .is_some_and(|r| r.gpu.is_some() && ensured != Ensured::Unavailable);
        let uploaded = ensured == Ensured::Uploaded && resident;
        let Some(camera) = camera else {
            return uploaded;
        };
        let (device, layout, module) = (&ctx.device, &self.pipeline_layout, &self.module);
        let built = pipelines.get_or_build(key, |key| build_pipeline(device, layout, module, key));
        if !resident || built.is_none() {
            return uploaded;
        }
        let uniform = SkyUniform::from_view(camera);
        ctx.queue
            .write_buffer(&self.uniform, 0, bytemuck::bytes_of(&uniform));
        self.drawn = Some(sky.cubemap);
        uploaded
    }

    /// The draw for this frame, with `key`'s pipeline from `pipelines`, when [`Self::update`]
    /// found a sky to draw.
    pub fn draw_item<'a>(
        &'a self,
        pipelines: &'a PipelineCache,
        key: PipelineKey,
    ) -> Option<SkyboxDraw<'a>> {
        let resident = self.cubemaps.get(self.drawn?)?.gpu.as_ref()?;
        Some(SkyboxDraw {
            pipeline: pipelines.get(key)?,
            bind_group: &resident.bind_group,
        })
    }
}

/// Uploads `cube` (every mip level all six faces have at the expected size) with its bind
/// group, into `old`'s texture when it has the same size and levels; `None` (logged) when the
/// device cannot hold it or no level is usable.
fn upload_cube(
    ctx: &GpuContext,
    (layout, uniform, sampler): (&wgpu::BindGroupLayout, &wgpu::Buffer, &wgpu::Sampler),
    cube: &CubemapData,
    handle: Handle<CubemapData>,
    old: Option<ResidentCubemap>,
) -> Option<ResidentCubemap> {
    let device = &ctx.device;
    let max = device.limits().max_texture_dimension_2d;
    let size = cube.size;
    if size == 0 || size > max {
        log::error!("skybox cubemap {size}x{size} exceeds the device limit {max}");
        return None;
    }
    // Mip levels every face has at the expected size.
    let mut levels = 0usize;
    loop {
        let (w, expected_len) = {
            let w = (size >> levels).max(1);
            (w, w as usize * w as usize * 4)
        };
        let complete = cube.faces.iter().all(|f| {
            f.mips
                .get(levels)
                .is_some_and(|m| m.width == w && m.height == w && m.data.len() == expected_len)
        });
        if !complete {
            break;
        }
        levels += 1;
        if w == 1 {
            break;
        }
    }
    if levels == 0 {
        log::error!(
            "skybox cubemap {}: faces have no usable texels",
            handle.index()
        );
        return None;
    }
    let label = format!("skybox cubemap {}", handle.index());
    let extent = wgpu::Extent3d {
        width: size,
        height: size,
        depth_or_array_layers: 6,
    };
    // A reload of the same size is written into the old texture: its bind group stays.
    let reusable = old.filter(|old| {
        old.texture.size() == extent && old.texture.mip_level_count() == levels as u32
    });
    if let Some(old) = reusable {
        let mut upload = BandedUpload::new(device, &ctx.queue);
        let bytes = write_faces(&mut upload, &old.texture, cube, levels);
        upload.flush();
        return Some(ResidentCubemap { bytes, ..old });
    }
    let texture = device.create_texture(&wgpu::TextureDescriptor {
        label: Some(&label),
        size: wgpu::Extent3d {
            width: size,
            height: size,
            depth_or_array_layers: 6,
        },
        mip_level_count: levels as u32,
        sample_count: 1,
        dimension: wgpu::TextureDimension::D2,
        format: wgpu::TextureFormat::Rgba8UnormSrgb,
        usage: wgpu::TextureUsages::TEXTURE_BINDING | wgpu::TextureUsages::COPY_DST,
        view_formats: &[],
    });
    let mut upload = BandedUpload::new(device, &ctx.queue);
    let bytes = write_faces(&mut upload, &texture, cube, levels);
    upload.flush();
    let view = texture.create_view(&wgpu::TextureViewDescriptor {
        label: Some(&format!("{label} cube view")),
        dimension: Some(wgpu::TextureViewDimension::Cube),
        ..Default::default()
    });
    let bind_group = bind_group(
        device,
        "skybox bind group",
        layout,
        &[
            uniform.as_entire_binding(),
            wgpu::BindingResource::TextureView(&view),
            wgpu::BindingResource::Sampler(sampler),
        ],
    );
    Some(ResidentCubemap {
        bind_group,
        texture,
        bytes,
    })
}

/// Writes the first `levels` mip levels of every face of `cube` into `texture`, in bands over
/// all faces and levels (at most one band's staging memory at once); returns the bytes.
fn write_faces(
    upload: &mut BandedUpload<'_>,
    texture: &wgpu::Texture,
    cube: &CubemapData,
    levels: usize,
) -> u64 {
    let mut bytes = 0u64;
    for (layer, face) in cube.faces.iter().enumerate() {
        for (level, mip) in face.mips.iter().take(levels).enumerate() {
            bytes += upload.write(texture, level as u32, layer as u32, &mip.data) as u64;
        }
    }
    bytes
}

fn build_pipeline(
    device: &wgpu::Device,
    layout: &wgpu::PipelineLayout,
    module: &wgpu::ShaderModule,
    key: PipelineKey,
) -> Result<wgpu::RenderPipeline, String> {
    let (format, samples) = (key.format, key.samples);
    let label = format!("skybox pipeline ({format:?}, {samples}x)");
    create_render_pipeline_checked(
        device,
        &PipelineSpec {
            label: &label,
            layout,
            module,
            buffers: &[],
            front_face: wgpu::FrontFace::Ccw,
            cull_mode: None,
            depth: Some((false, wgpu::CompareFunction::LessEqual)),
            samples,
            format,
            blend: None,
        },
    )
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::assets::{CubeFace, face_uv_from_direction};
    use glam::{Quat, Vec3, Vec4};

    fn view_at(eye: Vec3, rotation: Quat) -> CameraView {
        let world_from_view = Mat4::from_rotation_translation(rotation, eye);
        let clip_from_view = crate::camera::Camera::default().clip_from_view();
        let view_from_world = world_from_view.inverse();
        CameraView {
            world_from_view,
            view_from_world,
            clip_from_view,
            clip_from_world: clip_from_view * view_from_world,
            eye,
        }
    }

    fn direction_at(u: &SkyUniform, ndc_x: f32, ndc_y: f32) -> Vec3 {
        let p =
            Mat4::from_cols_array_2d(&u.world_dir_from_clip) * Vec4::new(ndc_x, ndc_y, 0.5, 1.0);
        p.truncate() / p.w
    }

    #[test]
    fn the_skybox_uniform_ignores_the_camera_position() {
        let r = Quat::from_rotation_y(0.7) * Quat::from_rotation_x(-0.3);
        let a = SkyUniform::from_view(&view_at(Vec3::ZERO, r));
        let b = SkyUniform::from_view(&view_at(Vec3::new(1e4, -300.0, 42.0), r));
        assert_eq!(a, b, "translation must not enter the sky");
    }

    #[test]
    fn the_screen_centre_looks_along_the_view_and_up_is_up() {
        // A camera turned 90° right (about +Y) looks along +X in the left-handed engine.
        let u = SkyUniform::from_view(&view_at(
            Vec3::ZERO,
            Quat::from_rotation_y(90f32.to_radians()),
        ));
        let centre = direction_at(&u, 0.0, 0.0).normalize();
        assert!(centre.abs_diff_eq(Vec3::X, 1e-5), "centre {centre}");
        assert_eq!(
            face_uv_from_direction(centre).map(|f| f.0),
            Some(CubeFace::PosX)
        );
        let top = direction_at(&u, 0.0, 0.9);
        assert!(top.y > 0.0, "the top of the screen looks up: {top}");
        let right = direction_at(&u, 0.9, 0.0);
        assert!(right.z < 0.0, "looking +X, right is -Z: {right}");
    }

    #[test]
    fn the_embedded_shader_validates() {
        if let Err(e) = super::super::super::pipeline::validate_wgsl("skybox.wgsl", SKYBOX_WGSL) {
            panic!("{e}");
        }
    }
}
