//! The world pass: clears colour and depth, draws the world layer, then the terrain (if any),
//! then the skybox (if any) where no geometry is. Its depth is stored for the sprite pass that
//! follows.
use super::skybox::{self, SkyboxDraw};
use super::terrain::{self, TerrainDraw};
use super::{ColorTarget, DrawItem, PassInputs, draw};

/// Records the world pass. With MSAA the colour is stored unresolved for the cockpit pass,
/// which resolves it. The terrain follows the meshes in the same depth buffer; the sky is drawn
/// last, so only the pixels the world left at the cleared depth run its shader. Returns the
/// draw calls.
#[allow(clippy::too_many_arguments)]
pub fn record(
    encoder: &mut wgpu::CommandEncoder,
    color: ColorTarget<'_>,
    depth: &wgpu::TextureView,
    clear: wgpu::Color,
    inputs: PassInputs<'_>,
    items: &[DrawItem<'_>],
    terrain: Option<&TerrainDraw<'_>>,
    sky: Option<&SkyboxDraw<'_>>,
) -> u32 {
    let mut pass = encoder.begin_render_pass(&wgpu::RenderPassDescriptor {
        label: Some("world pass"),
        color_attachments: &[Some(wgpu::RenderPassColorAttachment {
            view: color.view,
            depth_slice: None,
            resolve_target: None,
            ops: wgpu::Operations {
                load: wgpu::LoadOp::Clear(clear),
                store: wgpu::StoreOp::Store,
            },
        })],
        depth_stencil_attachment: Some(wgpu::RenderPassDepthStencilAttachment {
            view: depth,
            depth_ops: Some(wgpu::Operations {
                load: wgpu::LoadOp::Clear(1.0),
                store: wgpu::StoreOp::Store,
            }),
            stencil_ops: None,
        }),
        timestamp_writes: None,
        occlusion_query_set: None,
        multiview_mask: None,
    });
    let calls = draw(&mut pass, inputs, items)
        + terrain.map_or(0, |t| terrain::draw(&mut pass, inputs.frame, t));
    calls + sky.map_or(0, |sky| skybox::draw(&mut pass, sky))
}
