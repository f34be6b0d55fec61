// Camera-facing sprites and particles: each instance is expanded into a quad in the vertex
// shader (six vertices, no vertex buffer), textured, tinted, blended (alpha or additive by
// pipeline), depth-tested against the opaque world without writing depth.

struct SpriteFrame {
    clip_from_world: mat4x4<f32>,
    // xyz: the camera's right axis in world space; w: 0.
    camera_right: vec4<f32>,
    // xyz: the camera's up axis in world space; w: 0.
    camera_up: vec4<f32>,
};

@group(0) @binding(0) var<uniform> frame: SpriteFrame;
@group(1) @binding(0) var sprite_texture: texture_2d<f32>;
@group(1) @binding(1) var sprite_sampler: sampler;

// Same field order as `SpriteInstance` in engine/src/sprite/batch.rs.
struct SpriteIn {
    @location(0) position: vec3<f32>,
    @location(1) rotation: f32,
    @location(2) size: vec2<f32>,
    @location(3) uv_rect: vec4<f32>,
    @location(4) color: vec4<f32>,
};

struct VertexOut {
    @builtin(position) clip: vec4<f32>,
    @location(0) uv: vec2<f32>,
    @location(1) color: vec4<f32>,
};

@vertex
fn vs_main(@builtin(vertex_index) vertex: u32, sprite: SpriteIn) -> VertexOut {
    // Two triangles: (0,0) (1,0) (0,1), (0,1) (1,0) (1,1) in quad units.
    var corners = array<vec2<f32>, 6>(
        vec2<f32>(0.0, 0.0), vec2<f32>(1.0, 0.0), vec2<f32>(0.0, 1.0),
        vec2<f32>(0.0, 1.0), vec2<f32>(1.0, 0.0), vec2<f32>(1.0, 1.0),
    );
    let unit = corners[vertex % 6u];
    let local = (unit - vec2<f32>(0.5)) * sprite.size;
    let c = cos(sprite.rotation);
    let s = sin(sprite.rotation);
    let turned = vec2<f32>(c * local.x - s * local.y, s * local.x + c * local.y);
    let world = sprite.position + frame.camera_right.xyz * turned.x + frame.camera_up.xyz * turned.y;
    var out: VertexOut;
    out.clip = frame.clip_from_world * vec4<f32>(world, 1.0);
    // v grows downwards in the image, the quad's y upwards.
    out.uv = vec2<f32>(
        mix(sprite.uv_rect.x, sprite.uv_rect.z, unit.x),
        mix(sprite.uv_rect.w, sprite.uv_rect.y, unit.y),
    );
    out.color = sprite.color;
    return out;
}

@fragment
fn fs_main(in: VertexOut) -> @location(0) vec4<f32> {
    let texel = textureSample(sprite_texture, sprite_sampler, in.uv);
    return texel * in.color;
}
