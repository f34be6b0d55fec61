//! The cockpit pass: keeps the world's colour, clears depth, draws the view-model layer, so
//! the cockpit is always in front of world geometry. Resolves MSAA into the output.
use super::draw;
use crate::render::pass::{Pass, PassStats, RecordContext};

/// The cockpit layer's batches ([`CockpitLayer`](crate::render::CockpitLayer)), with a depth
/// buffer of their own. Recorded also when it has nothing to draw: it does the MSAA resolve,
/// so every pass after it draws into the output.
#[derive(Debug, Default)]
pub struct CockpitPass;

impl Pass for CockpitPass {
    fn label(&self) -> &'static str {
        super::COCKPIT
    }

    fn record(&mut self, ctx: &mut RecordContext<'_>) -> PassStats {
        let color = ctx.color;
        let mut pass = ctx.encoder.begin_render_pass(&wgpu::RenderPassDescriptor {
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
                view: ctx.depth,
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
        draw(&mut pass, ctx.meshes.inputs, ctx.meshes.cockpit)
    }
}
