//! The seam every pass of the frame goes through: the [`Pass`] trait and what a pass is handed.
//!
//! A frame is the renderer's own preparation (uploads, the frame uniform, material constants,
//! instances) followed by its passes, in the order of one list
//! ([`passes::standard`](super::passes::standard)): each pass is first asked to
//! [`prepare`](Pass::prepare) (read what it draws from the world, upload, build the pipelines
//! the target needs), then to [`record`](Pass::record) into the frame's command encoder. Passes
//! before the cockpit pass draw into the frame's colour target (multisampled when MSAA is on)
//! with the world's depth buffer; the cockpit pass resolves it into the output, and passes
//! after it (the HUD) draw into the output view directly.
//!
//! A game adds its own pass with [`Renderer::insert_pass_after`](super::Renderer::insert_pass_after)
//! (see the `custom_pass` example).
use super::context::GpuContext;
use super::error::RenderError;
use super::gpu_mesh::GpuMesh;
use super::pipeline_cache::PipelineCache;
use crate::assets::{Handle, TextureData};
use crate::camera::CameraView;
use bevy_ecs::world::World;
use std::any::Any;
use std::fmt;
use std::ops::Range;

/// One prepared instanced draw of a mesh batch.
#[derive(Debug)]
pub struct DrawItem<'a> {
    /// The pipeline (front face per winding).
    pub pipeline: &'a wgpu::RenderPipeline,
    /// Bind group 1: the material's textures.
    pub textures: &'a wgpu::BindGroup,
    /// The batch's slot in the material constants buffer (bind group 2's dynamic offset).
    pub constants_offset: u32,
    /// Vertex and index buffers.
    pub mesh: &'a GpuMesh,
    /// Index range.
    pub indices: Range<u32>,
    /// Instance range in the instance buffer.
    pub instances: Range<u32>,
}

impl DrawItem<'_> {
    /// Triangles this draw rasterises, over all its instances.
    pub fn triangles(&self) -> u64 {
        u64::from(self.indices.len() as u32 / 3) * u64::from(self.instances.len() as u32)
    }
}

/// What every mesh draw binds.
#[derive(Debug, Clone, Copy)]
pub struct PassInputs<'a> {
    /// Bind group 0 (camera, light, ambient, debug view).
    pub frame: &'a wgpu::BindGroup,
    /// Bind group 2 (material constants, read at each item's `constants_offset`).
    pub constants: &'a wgpu::BindGroup,
    /// Per-instance matrices; `None` when there are no instances (never bind an empty buffer).
    pub instances: Option<&'a wgpu::Buffer>,
    /// Split every batch into one draw per instance (benchmark baseline).
    pub one_draw_per_instance: bool,
}

/// The colour attachment: the MSAA texture resolving into the output, or the output itself.
#[derive(Debug, Clone, Copy)]
pub struct ColorTarget<'a> {
    /// Where the pass draws.
    pub view: &'a wgpu::TextureView,
    /// Where it resolves to (MSAA only).
    pub resolve: Option<&'a wgpu::TextureView>,
}

/// The target a frame is drawn for.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct TargetInfo {
    /// The output's format (an `*Srgb` format for correct colour); also the MSAA colour's.
    pub format: wgpu::TextureFormat,
    /// Samples of the colour and depth targets the passes before the cockpit draw into.
    pub samples: u32,
    /// Width in pixels.
    pub width: u32,
    /// Height in pixels.
    pub height: u32,
}

/// The frame's mesh batches, resolved against the renderer's GPU copies, by layer.
#[derive(Debug, Clone, Copy)]
pub struct MeshDraws<'a> {
    /// Bind groups and the instance buffer every item draws with.
    pub inputs: PassInputs<'a>,
    /// The world layer's draws.
    pub world: &'a [DrawItem<'a>],
    /// The cockpit layer's draws.
    pub cockpit: &'a [DrawItem<'a>],
}

/// A resident texture as passes bind it: its key (handle index, generation) and view; `None`
/// when the texture has no GPU copy of its current generation this frame.
pub type TextureLookup<'a> =
    &'a dyn Fn(Handle<TextureData>) -> Option<((u32, u32), &'a wgpu::TextureView)>;

/// What [`Pass::prepare`] is handed.
#[derive(Debug)]
pub struct PrepareContext<'a> {
    /// Device and queue; writes queued here reach the GPU with the frame's submit.
    pub gpu: &'a GpuContext,
    /// The world, after the `Render` schedule: the pass reads what it draws from it (and may
    /// release the CPU copies of what it uploads).
    pub world: &'a mut World,
    /// The frame's camera (`None`: no camera, nothing of the scene is drawn).
    pub camera: Option<CameraView>,
    /// The target the frame is drawn for.
    pub target: TargetInfo,
    /// The layout of bind group 0 (the frame uniform), for pipelines that read it.
    pub frame_layout: &'a wgpu::BindGroupLayout,
    /// The renderer's pipeline cache: build the pipelines the target needs here
    /// ([`PipelineCache::get_or_build`]), look them up in [`Pass::record`].
    pub pipelines: &'a mut PipelineCache,
    /// Frames drawn so far, this one included (a clock for caches a pass keeps).
    pub frame: u64,
    pub(crate) uploaded: bool,
}

impl PrepareContext<'_> {
    /// Says the pass uploaded assets this frame (the renderer then logs what the GPU holds and
    /// returns freed heap pages to the system over the next frames).
    pub fn note_upload(&mut self) {
        self.uploaded = true;
    }
}

/// What [`Pass::record`] is handed.
pub struct RecordContext<'a> {
    /// Device and queue.
    pub gpu: &'a GpuContext,
    /// The frame's command encoder: begin a render pass on it.
    pub encoder: &'a mut wgpu::CommandEncoder,
    /// The target the frame is drawn for.
    pub target: TargetInfo,
    /// The colour the passes before the cockpit pass draw into (multisampled with MSAA).
    pub color: ColorTarget<'a>,
    /// The depth buffer of those passes (`target.samples` samples).
    pub depth: &'a wgpu::TextureView,
    /// The single-sample output (the window's surface or an offscreen texture): what passes
    /// after the cockpit pass draw into.
    pub output: &'a wgpu::TextureView,
    /// The colour the world pass clears to.
    pub clear: wgpu::Color,
    /// The frame's camera.
    pub camera: Option<CameraView>,
    /// The frame's mesh batches.
    pub meshes: MeshDraws<'a>,
    /// The renderer's resident textures.
    pub textures: TextureLookup<'a>,
    /// What a missing map samples: 1×1 white.
    pub white: &'a wgpu::TextureView,
    /// The pipelines built in [`Pass::prepare`], by key.
    pub pipelines: &'a PipelineCache,
    /// Frames drawn so far, this one included (a clock for caches a pass keeps).
    pub frame: u64,
}

impl fmt::Debug for RecordContext<'_> {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.debug_struct("RecordContext")
            .field("target", &self.target)
            .field("camera", &self.camera)
            .field("meshes", &self.meshes)
            .field("frame", &self.frame)
            .finish_non_exhaustive()
    }
}

/// What a pass recorded.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct PassStats {
    /// Draw calls recorded.
    pub draw_calls: u32,
    /// Triangles of the scene those draws rasterise (the frame's `triangles` sums them; a
    /// full-screen or overlay pass reports 0).
    pub triangles: u64,
}

/// One pass of the frame: a type that prepares its GPU data and records into the encoder it is
/// handed. The renderer owns its passes and calls both methods once a frame, in the order of
/// its pass list.
///
/// ```
/// use engine::render::{Pass, PassStats, RecordContext};
///
/// /// The smallest pass: it records nothing (see the `custom_pass` example for one that draws).
/// #[derive(Debug)]
/// struct Nothing;
///
/// impl Pass for Nothing {
///     fn label(&self) -> &'static str {
///         "nothing"
///     }
///     fn record(&mut self, _ctx: &mut RecordContext<'_>) -> PassStats {
///         PassStats::default()
///     }
/// }
/// ```
pub trait Pass: Any + fmt::Debug {
    /// The pass's name in the pass list (unique in a renderer) and in GPU debuggers.
    fn label(&self) -> &'static str;

    /// Reads what the pass draws this frame, uploads it and builds what the target needs.
    /// Called once a frame, before any pass records. An error stops the frame (nothing of it
    /// is submitted); a pass that can go on without its data should log and return `Ok`.
    fn prepare(&mut self, ctx: &mut PrepareContext<'_>) -> Result<(), RenderError> {
        let _ = ctx;
        Ok(())
    }

    /// Records the pass into `ctx.encoder`; returns what it recorded.
    fn record(&mut self, ctx: &mut RecordContext<'_>) -> PassStats;

    /// Called when the renderer replaced a lost GPU device with `gpu`
    /// ([`Renderer::recover`](super::Renderer::recover)): drop every GPU object the pass made
    /// on the old device and make what it needs on the new one (here, or in its next
    /// [`prepare`](Pass::prepare)). Pipelines in the [`PipelineCache`] are built again by
    /// themselves: a pass that keeps its pipelines there and makes its other objects in
    /// `prepare` has nothing to do. The engine's own passes are made anew instead.
    fn device_replaced(&mut self, gpu: &GpuContext) -> Result<(), RenderError> {
        let _ = gpu;
        Ok(())
    }
}
