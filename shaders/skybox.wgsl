// The skybox: one full-screen triangle at the far plane (depth 1, drawn after the world with
// LessEqual against the cleared depth, never written). Each pixel looks the cubemap up along its
// view direction, rebuilt from the inverse of the view-projection WITHOUT the camera's
// translation, so the sky turns with the view and never moves with the camera's position.
// Bind group 0 is `SkyUniform` in engine/src/render/passes/skybox.rs (same field order).

struct Sky {
    // inverse(clip_from_view × view_rotation): clip space to a world-space direction.
    world_dir_from_clip: mat4x4<f32>,
};

@group(0) @binding(0) var<uniform> sky: Sky;
@group(0) @binding(1) var sky_texture: texture_cube<f32>;
@group(0) @binding(2) var sky_sampler: sampler;

struct VertexOut {
    @builtin(position) position: vec4<f32>,
    // Normalised device x and y; linear across the screen (w is 1).
    @location(0) ndc: vec2<f32>,
};

// Vertices 0, 1, 2 at (-1, -1), (3, -1), (-1, 3): one triangle that covers the screen.
@vertex
fn vs_main(@builtin(vertex_index) index: u32) -> VertexOut {
    let x = f32((index << 1u) & 2u) * 2.0 - 1.0;
    let y = f32(index & 2u) * 2.0 - 1.0;
    var out: VertexOut;
    out.position = vec4<f32>(x, y, 1.0, 1.0);
    out.ndc = vec2<f32>(x, y);
    return out;
}

@fragment
fn fs_main(in: VertexOut) -> @location(0) vec4<f32> {
    // Any depth on the pixel's ray gives the same direction; 0.5 stays finite for every
    // projection (an infinite far plane included).
    let p = sky.world_dir_from_clip * vec4<f32>(in.ndc, 0.5, 1.0);
    let direction = p.xyz / p.w;
    return vec4<f32>(textureSample(sky_texture, sky_sampler, direction).rgb, 1.0);
}
