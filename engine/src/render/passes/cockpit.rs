//! The cockpit pass: keeps the world's colour, clears depth, draws the view-model layer, so
//! the cockpit is always in front of world geometry. Resolves MSAA into the target.
use super::{ColorTarget, DrawItem, PassInputs, draw};

/// Records the cockpit pass (also when it has nothing to draw: it does the MSAA resolve).
/// Returns the draw calls.
pub fn record(
    encoder: &mut wgpu::CommandEncoder,
    color: ColorTarget<'_>,
    depth: &wgpu::TextureView,
    inputs: PassInputs<'_>,
    items: &[DrawItem<'_>],
) -> u32 {
    let mut pass = encoder.begin_render_pass(&wgpu::RenderPassDescriptor {
        label: Some("cockpit pass"),
        color_attachments: &[Some(wgpu::RenderPassColorAttachment {
            view: color.view,
            depth_slice: None,
            resolve_target: color.resolve,
            ops: wgpu::Operations {
                load: wgpu::LoadOp::Load,
                store: if color.resolve.is_some() {
                    wgpu::StoreOp::Discard
                } else {
                    wgpu::StoreOp::Store
                },
            },
        })],
        depth_stencil_attachment: Some(wgpu::RenderPassDepthStencilAttachment {
            view: depth,
            depth_ops: Some(wgpu::Operations {
                load: wgpu::LoadOp::Clear(1.0),
                store: wgpu::StoreOp::Discard,
            }),
            stencil_ops: None,
        }),
        timestamp_writes: None,
        occlusion_query_set: None,
        multiview_mask: None,
    });
    draw(&mut pass, inputs, items)
}
