//! The render passes, one file each. A pass takes its targets and resources as arguments and
//! records into a `&mut CommandEncoder`.
pub mod cockpit;
pub mod hud;
pub mod skybox;
pub mod sprites;
pub mod terrain;
pub mod world;

use super::gpu_mesh::GpuMesh;
use std::ops::Range;

/// One prepared instanced draw.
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

/// What every pass binds.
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

/// The colour attachment: the MSAA texture resolving into the target, or the target itself.
#[derive(Debug, Clone, Copy)]
pub struct ColorTarget<'a> {
    /// Where the pass draws.
    pub view: &'a wgpu::TextureView,
    /// Where it resolves to (MSAA only).
    pub resolve: Option<&'a wgpu::TextureView>,
}

/// Records the draws; returns the number of draw calls.
pub(crate) fn draw(
    pass: &mut wgpu::RenderPass<'_>,
    inputs: PassInputs<'_>,
    items: &[DrawItem<'_>],
) -> u32 {
    let Some(instances) = inputs.instances else {
        return 0;
    };
    pass.set_bind_group(0, inputs.frame, &[]);
    pass.set_vertex_buffer(1, instances.slice(..));
    let mut calls = 0;
    let mut last_pipeline: Option<*const wgpu::RenderPipeline> = None;
    for item in items {
        if item.indices.is_empty() || item.instances.is_empty() {
            continue;
        }
        let p = item.pipeline as *const _;
        if last_pipeline != Some(p) {
            pass.set_pipeline(item.pipeline);
            last_pipeline = Some(p);
        }
        pass.set_bind_group(1, item.textures, &[]);
        pass.set_bind_group(2, inputs.constants, &[item.constants_offset]);
        pass.set_vertex_buffer(0, item.mesh.vertex_buffer.slice(..));
        pass.set_index_buffer(item.mesh.index_buffer.slice(..), wgpu::IndexFormat::Uint32);
        if inputs.one_draw_per_instance {
            for i in item.instances.clone() {
                pass.draw_indexed(item.indices.clone(), 0, i..i + 1);
                calls += 1;
            }
        } else {
            pass.draw_indexed(item.indices.clone(), 0, item.instances.clone());
            calls += 1;
        }
    }
    calls
}
