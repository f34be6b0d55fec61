//! What the last frame cost.
use bevy_ecs::resource::Resource;
use std::time::Duration;

/// What the last frame cost. `batches`, `instances` and the extract time are written by
/// [`extract_render_batches`](crate::render::extract_render_batches); draw calls, triangles, prepare
/// and encode times by the renderer when it records the frame.
#[derive(Resource, Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct FrameStats {
    /// Draw calls recorded (one per batch whose mesh is on the GPU).
    pub draw_calls: u32,
    /// Distinct (layer, winding, mesh, submesh, material) groups extracted.
    pub batches: u32,
    /// Instances extracted.
    pub instances: u32,
    /// Triangles drawn, over all instances (the terrain's included).
    pub triangles: u64,
    /// Triangles of the terrain's patches (part of `triangles`).
    pub terrain_triangles: u64,
    /// Terrain patches (CDLOD nodes or quarters) drawn.
    pub terrain_nodes: u32,
    /// Sprite and particle instances laid out for the sprite pass (written by
    /// `sprite::finish_sprites`).
    pub sprites: u32,
    /// CPU time of extraction and batching.
    pub extract: Duration,
    /// CPU time of uploads (meshes, textures, materials, instances, uniforms).
    pub prepare: Duration,
    /// CPU time of recording the passes.
    pub encode: Duration,
}
