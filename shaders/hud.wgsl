// The HUD overlay: flat-coloured triangles given in target pixels (origin top-left, +y down),
// alpha-blended over the frame. Bind group 0 holds the target size (rewritten each frame the
// HUD is drawn); the vertex layout matches `HudVertex` (engine/src/hud/draw_list.rs) and the
// uniform `HudUniform` (engine/src/render/passes/hud.rs).

struct HudFrame {
    // xy: the target's width and height in pixels; zw unused.
    target_size: vec4<f32>,
}

@group(0) @binding(0) var<uniform> frame: HudFrame;

struct VertexInput {
    @location(0) position: vec2<f32>,
    // Linear RGBA, straight alpha.
    @location(1) color: vec4<f32>,
}

struct VertexOutput {
    @builtin(position) clip_position: vec4<f32>,
    @location(0) color: vec4<f32>,
}

@vertex
fn vs_main(in: VertexInput) -> VertexOutput {
    let ndc_from_pixel = 2.0 / frame.target_size.xy;
    let ndc = in.position * ndc_from_pixel - vec2<f32>(1.0, 1.0);
    var out: VertexOutput;
    // Pixels grow downwards, clip y grows upwards.
    out.clip_position = vec4<f32>(ndc.x, -ndc.y, 0.0, 1.0);
    out.color = in.color;
    return out;
}

@fragment
fn fs_main(in: VertexOutput) -> @location(0) vec4<f32> {
    return in.color;
}
