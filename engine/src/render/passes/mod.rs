//! The render passes, one file each, each a [`Pass`]: it prepares its GPU data from the world
//! and records into the frame's command encoder. [`standard`] is the frame's pass list, in the
//! order the passes record; adding a pass to the engine is a file here and a line there, and a
//! game inserts its own with [`Renderer::insert_pass_after`](crate::render::Renderer::insert_pass_after).
pub mod cockpit;
pub mod hud;
pub mod skybox;
pub mod sprites;
pub mod terrain;
pub mod world;

pub use crate::render::pass::{ColorTarget, DrawItem, PassInputs};

use crate::render::error::RenderError;
use crate::render::pass::{Pass, PassStats};

/// Label of the [`world::WorldPass`].
pub const WORLD: &str = "world";
/// Label of the [`terrain::TerrainPass`].
pub const TERRAIN: &str = "terrain";
/// Label of the [`skybox::SkyboxPass`].
pub const SKYBOX: &str = "skybox";
/// Label of the [`sprites::SpritePass`].
pub const SPRITES: &str = "sprites";
/// Label of the [`cockpit::CockpitPass`].
pub const COCKPIT: &str = "cockpit";
/// Label of the [`hud::HudPass`].
pub const HUD: &str = "hud";

/// The frame's passes, in the order they record:
///
/// 1. [`world`]: clears colour and depth, draws the world layer's mesh batches;
/// 2. [`terrain`]: the [`Terrain`](crate::terrain::Terrain)'s patches, in the world's depth;
/// 3. [`skybox`]: the [`Skybox`](crate::render::Skybox) where no geometry is (at the far plane);
/// 4. [`sprites`]: sprites and particles, depth-tested against the world, writing none;
/// 5. [`cockpit`]: clears depth, draws the cockpit layer, resolves MSAA into the output;
/// 6. [`hud`]: the [`Hud`](crate::hud::Hud) over the finished frame, into the output.
pub(crate) fn standard(
    device: &wgpu::Device,
    frame_layout: &wgpu::BindGroupLayout,
) -> Result<Vec<Box<dyn Pass>>, RenderError> {
    Ok(vec![
        Box::new(world::WorldPass),
        Box::new(terrain::TerrainPass::new(device, frame_layout)?),
        Box::new(skybox::SkyboxPass::new(device)?),
        Box::new(sprites::SpritePass::new(device)?),
        Box::new(cockpit::CockpitPass),
        Box::new(hud::HudPass::new(device)),
    ])
}

/// Begins a pass that draws on over what the passes before it drew: colour and depth loaded,
/// the colour stored, the depth stored or discarded (`depth_store`).
pub(crate) fn load_pass<'e>(
    encoder: &'e mut wgpu::CommandEncoder,
    label: &str,
    color: ColorTarget<'_>,
    depth: &wgpu::TextureView,
    depth_store: wgpu::StoreOp,
) -> wgpu::RenderPass<'e> {
    encoder.begin_render_pass(&wgpu::RenderPassDescriptor {
        label: Some(label),
        color_attachments: &[Some(wgpu::RenderPassColorAttachment {
            view: color.view,
            depth_slice: None,
            resolve_target: None,
            ops: wgpu::Operations {
                load: wgpu::LoadOp::Load,
                store: wgpu::StoreOp::Store,
            },
        })],
        depth_stencil_attachment: Some(wgpu::RenderPassDepthStencilAttachment {
            view: depth,
            depth_ops: Some(wgpu::Operations {
                load: wgpu::LoadOp::Load,
                store: depth_store,
            }),
            stencil_ops: None,
        }),
        timestamp_writes: None,
        occlusion_query_set: None,
        multiview_mask: None,
    })
}

/// Records mesh draws; returns the draw calls and the triangles they rasterise.
pub(crate) fn draw(
    pass: &mut wgpu::RenderPass<'_>,
    inputs: PassInputs<'_>,
    items: &[DrawItem<'_>],
) -> PassStats {
    let mut stats = PassStats::default();
    let Some(instances) = inputs.instances else {
        return stats;
    };
    pass.set_bind_group(0, inputs.frame, &[]);
    pass.set_vertex_buffer(1, instances.slice(..));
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
        stats.triangles += item.triangles();
        if inputs.one_draw_per_instance {
            for i in item.instances.clone() {
                pass.draw_indexed(item.indices.clone(), 0, i..i + 1);
                stats.draw_calls += 1;
            }
        } else {
            pass.draw_indexed(item.indices.clone(), 0, item.instances.clone());
            stats.draw_calls += 1;
        }
    }
    stats
}

#[cfg(test)]
mod tests {
    /// The Phong pipelines are keyed by the world pass's label: no other pass can take it.
    #[test]
    fn the_phong_pipelines_are_keyed_by_the_world_pass_label() {
        assert_eq!(crate::render::pipeline::PHONG_PIPELINES, super::WORLD);
    }
}
