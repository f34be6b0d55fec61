//! The renderer: world-space Phong (the seed's shader) on wgpu, batched into one instanced draw
//! per (mesh, material), with a directional light, a cockpit layer, debug views, shader hot
//! reload and headless capture.
//!
//! Frame flow: `Render` schedule → [`select_mesh_lods`] picks each [`MeshLods`] entity's mesh for
//! its distance, [`extract_render_batches`] fills [`RenderBatches`]; then the
//! caller (window layer, capture, tests) calls [`Renderer::render`] with a target view and a
//! command encoder — [`Renderer::prepare`] (uploads, grow-only instance buffer), then each
//! [`Pass`] of the frame's pass list ([`passes::standard`]: world, terrain, skybox, sprites,
//! cockpit, HUD) prepares and records — and submits. A game adds passes of its own with
//! [`Renderer::insert_pass_after`]. Components, resources and batching build without the
//! `render` feature; everything that touches wgpu needs it.
//!
//! Where each concern lives. Without the `render` feature the CPU side builds on its own:
//! `components.rs` (what game code puts on drawables), `resources.rs` (lights, settings),
//! `lod.rs` (mesh level of detail), `skybox.rs` (which cubemap to draw) and `extract/`
//! (extraction and batching). Their one part that names wgpu is in `extract/staging.rs`: the
//! seam where extraction writes the instances straight into a renderer's instance buffer
//! (`InstanceSink`, `InstanceStaging`), compiled only with the feature. With it: `pass.rs` (the
//! [`Pass`] trait and what a pass is handed), `passes/` (one file per pass and the pass list),
//! `renderer.rs` (material constants, the frame's preparation, the loop over the passes and
//! recovery from a lost device), `residency.rs` (the one cache of GPU copies of assets: meshes,
//! textures, cubemaps, terrain maps), `pipeline_cache.rs` (every pass's pipelines, by
//! [`PipelineKey`]), `pipeline.rs` (layouts, uniforms, the Phong shader and its hot reload), `instance_upload.rs` (the instance buffer behind the seam), `capture.rs` and
//! `surface.rs` (offscreen and window targets), `context.rs` (adapter, device, queue).
mod components;
mod extract;
mod lod;
mod resources;
mod skybox;

#[cfg(feature = "render")]
mod capture;
#[cfg(feature = "render")]
mod context;
#[cfg(feature = "render")]
mod error;
#[cfg(feature = "render")]
mod gpu_mesh;
#[cfg(feature = "render")]
mod grow_buffer;
#[cfg(feature = "render")]
mod heap;
#[cfg(feature = "render")]
mod instance_upload;
#[cfg(feature = "render")]
mod pass;
#[cfg(feature = "render")]
pub mod passes;
#[cfg(feature = "render")]
mod pipeline;
#[cfg(feature = "render")]
mod pipeline_cache;
#[cfg(feature = "render")]
mod renderer;
#[cfg(feature = "render")]
mod residency;
#[cfg(feature = "render")]
mod surface;
#[cfg(feature = "render")]
mod texture;

pub use crate::frame::{FrameStats, RenderSystems, Visibility};
pub use components::{CockpitLayer, DrawGroupCache, Material, MaterialKey, Mesh};
pub use extract::{
    Batch, BatchKey, DrawableQuery, InstanceData, RenderBatches, RenderLayer,
    extract_render_batches,
};
pub use lod::{LOD_HYSTERESIS, MeshLod, MeshLodError, MeshLods, select_mesh_lods};
pub use resources::{
    AmbientLight, ClearColor, DebugView, DirectionalLight, GpuAssetStats, RetainCpuData,
    ShaderError, ShaderStatus, UnknownDebugView,
};
pub use skybox::Skybox;

#[cfg(feature = "render")]
pub use capture::{
    CAPTURE_FORMAT, OffscreenTarget, capture_app_frame, capture_world, read_back_rgba8,
};
#[cfg(feature = "render")]
pub use context::GpuContext;
#[cfg(feature = "render")]
pub use error::RenderError;
#[cfg(feature = "render")]
pub use gpu_mesh::{GpuMesh, vertex_layout};
#[cfg(feature = "render")]
pub use pass::{
    ColorTarget, DrawItem, MeshDraws, Pass, PassInputs, PassStats, PrepareContext, RecordContext,
    TargetInfo, TextureLookup,
};
#[cfg(feature = "render")]
pub use pipeline::{
    BindGroupLayouts, DEPTH_FORMAT, FrameUniform, MaterialUniform, PHONG_PIPELINES, SHADERS,
    default_shader_dir, phong_variant, sample_count_for, validate_wgsl,
};
#[cfg(feature = "render")]
pub use pipeline_cache::{PipelineCache, PipelineKey};
#[cfg(feature = "render")]
pub use renderer::{
    DeviceRecovery, PreparedFrame, RenderTarget, Renderer, RendererConfig, SWEEP_INTERVAL,
};
#[cfg(feature = "render")]
pub use surface::{Acquired, SurfaceFrame, acquire, render_to_surface, surface_config};
#[cfg(feature = "render")]
pub use texture::GpuTexture;
/// The wgpu the renderer is built on, for passes of a game's own (see [`Pass`]): the same
/// version, whatever a game's own `Cargo.toml` says.
#[cfg(feature = "render")]
pub use wgpu;

use crate::app::{App, Plugin, Render};
use crate::assets::{Assets, CubemapData, MeshData, TextureData};
use bevy_ecs::schedule::IntoScheduleConfigs;

/// Adds the render resources (lights, clear colour, debug view, stats, shader status, mesh and
/// texture assets), the level-of-detail and extraction systems, with the sprite and particle plugins
/// ([`SpritePlugin`](crate::sprite::SpritePlugin),
/// [`ParticlePlugin`](crate::particles::ParticlePlugin)) whose draw list the renderer's sprite
/// pass draws. The GPU side is the [`Renderer`] the caller owns.
#[derive(Debug, Default, Clone, Copy)]
pub struct RenderPlugin;

impl Plugin for RenderPlugin {
    fn build(&self, app: &mut App) {
        app.init_resource::<DirectionalLight>()
            .init_resource::<AmbientLight>()
            .init_resource::<ClearColor>()
            .init_resource::<DebugView>()
            .init_resource::<FrameStats>()
            .init_resource::<ShaderStatus>()
            .init_resource::<GpuAssetStats>()
            .init_resource::<RetainCpuData>()
            .init_resource::<RenderBatches>()
            .init_resource::<Assets<MeshData>>()
            .init_resource::<Assets<TextureData>>()
            .init_resource::<Assets<CubemapData>>()
            .add_systems(
                Render,
                (
                    select_mesh_lods.before(RenderSystems::Extract),
                    extract_render_batches.in_set(RenderSystems::Extract),
                ),
            )
            .add_plugins((
                crate::sprite::SpritePlugin,
                crate::particles::ParticlePlugin,
            ));
    }
}
