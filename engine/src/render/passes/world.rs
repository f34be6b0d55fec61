//! The world pass: clears colour and depth and draws the world layer's mesh batches. Its
//! colour and depth are stored for the terrain, skybox and sprite passes that follow.
use super::draw;
use crate::render::pass::{Pass, PassStats, RecordContext};

/// The world layer's batches, first in the frame: clears colour (to the [`ClearColor`]) and
/// depth.
///
/// [`ClearColor`]: crate::render::ClearColor
#[derive(Debug, Default)]
pub struct WorldPass;

impl Pass for WorldPass {
    fn label(&self) -> &'static str {
        super::WORLD
    }

    fn record(&mut self, ctx: &mut RecordContext<'_>) -> PassStats {
        let mut pass = ctx.encoder.begin_render_pass(&wgpu::RenderPassDescriptor {
            label: Some("world pass"),
            color_attachments: &[Some(wgpu::RenderPassColorAttachment {
                view: ctx.color.view,
                depth_slice: None,
                resolve_target: None,
                ops: wgpu::Operations {
                    load: wgpu::LoadOp::Clear(ctx.clear),
                    store: wgpu::StoreOp::Store,
                },
            })],
            depth_stencil_attachment: Some(wgpu::RenderPassDepthStencilAttachment {
                view: ctx.depth,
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
        draw(&mut pass, ctx.meshes.inputs, ctx.meshes.world)
    }
}
