// The terrain: one shared grid mesh drawn once per CDLOD patch (instanced), heights fetched
// from an R32Float texture with the same bilinear formula as `TerrainData::height_at_sample`
// and vertices morphed like `terrain::lod::morphed_sample` (engine/src/terrain/), Phong lit
// with the frame's light: diffuse from the colour map, normal from the normal map.
//
// Bind groups: 0 per frame (the Phong pipeline's `Frame`), 1 per terrain (uniform, heights,
// maps, sampler). Vertex buffers: 0 the grid (integer grid coordinates), 1 the patches.
// `TerrainUniform` matches `TerrainUniform` in engine/src/render/passes/terrain.rs.

struct Frame {
    clip_from_world: mat4x4<f32>,
    eye: vec4<f32>,
    light_direction: vec4<f32>,
    light_color: vec4<f32>,
    ambient_color: vec4<f32>,
    // 0 lit, 1 normals, 2 texcoords, 3 world-position, 4 depth, 5 diffuse, 6 specular,
    // 7 ambient, 8 glow.
    debug_view: u32,
    _pad0: u32,
    _pad1: u32,
    _pad2: u32,
}

struct TerrainUniform {
    // xyz: the terrain's world translation; w: world distance between samples.
    translation: vec4<f32>,
    // x: size, y: height_scale, z: index of the last sample (side - 1), w unused.
    field: vec4<f32>,
    // xyz: the camera in terrain space (the morph distance); w unused.
    camera_local: vec4<f32>,
    // x: c_d, y: c_s, z: c_a, w: shininess.
    material: vec4<f32>,
}

@group(0) @binding(0) var<uniform> frame: Frame;

@group(1) @binding(0) var<uniform> terrain: TerrainUniform;
@group(1) @binding(1) var heights: texture_2d<f32>;
@group(1) @binding(2) var color_map: texture_2d<f32>;
@group(1) @binding(3) var normal_map: texture_2d<f32>;
@group(1) @binding(4) var map_sampler: sampler;

struct PatchIn {
    // xy: sample (column, row) of the node's corner; z: samples between vertices; w unused.
    @location(1) origin_step: vec4<f32>,
    // x: morph start distance; y: 1 / morph length.
    @location(2) morph: vec2<f32>,
}

struct VertexOut {
    @builtin(position) clip_position: vec4<f32>,
    @location(0) world_position: vec3<f32>,
    @location(1) texcoord: vec2<f32>,
}

fn sample_height(i: i32, j: i32) -> f32 {
    let last = i32(terrain.field.z);
    return textureLoad(heights, vec2<i32>(clamp(i, 0, last), clamp(j, 0, last)), 0).r;
}

// Local height at sample-space point p (column, row), bilinear, clamped to the field:
// `TerrainData::height_at_sample`, operation for operation.
fn height_at_sample(p_in: vec2<f32>) -> f32 {
    let last = terrain.field.z;
    let p = clamp(p_in, vec2<f32>(0.0), vec2<f32>(last));
    let base = min(floor(p), vec2<f32>(last - 1.0));
    let f = p - base;
    let i = i32(base.x);
    let j = i32(base.y);
    let h00 = sample_height(i, j);
    let h10 = sample_height(i + 1, j);
    let h01 = sample_height(i, j + 1);
    let h11 = sample_height(i + 1, j + 1);
    let h0 = h00 + (h10 - h00) * f.x;
    let h1 = h01 + (h11 - h01) * f.x;
    return (h0 + (h1 - h0) * f.y) * terrain.field.y;
}

// `terrain::lod::local_position`.
fn local_position(p: vec2<f32>) -> vec3<f32> {
    let half = terrain.field.x * 0.5;
    let spacing = terrain.translation.w;
    return vec3<f32>(p.x * spacing - half, height_at_sample(p), p.y * spacing - half);
}

// `terrain::lod::morph_vertex`: odd grid coordinates slide onto their lower even neighbour.
fn morph_grid(g: vec2<f32>, k: f32) -> vec2<f32> {
    let odd = fract(g * 0.5) * 2.0;
    return g - odd * k;
}

// `terrain::lod::morphed_sample`.
fn morph_sample(g: vec2<f32>, origin: vec2<f32>, step: f32, morph: vec2<f32>) -> vec2<f32> {
    let p = origin + g * step;
    let local = local_position(p);
    let k = clamp((distance(terrain.camera_local.xyz, local) - morph.x) * morph.y, 0.0, 1.0);
    return origin + morph_grid(g, k) * step;
}

@vertex
fn vs_main(@location(0) grid: vec2<f32>, node: PatchIn) -> VertexOut {
    let p = morph_sample(grid, node.origin_step.xy, node.origin_step.z, node.morph);
    let world = local_position(p) + terrain.translation.xyz;
    var out: VertexOut;
    out.clip_position = frame.clip_from_world * vec4<f32>(world, 1.0);
    out.world_position = world;
    out.texcoord = p / terrain.field.z;
    return out;
}

fn safe_normalize(v: vec3<f32>) -> vec3<f32> {
    let len2 = dot(v, v);
    if len2 > 1e-20 {
        return v * inverseSqrt(len2);
    }
    return vec3<f32>(0.0, 1.0, 0.0);
}

@fragment
fn fs_main(in: VertexOut) -> @location(0) vec4<f32> {
    let mat_diffuse = textureSample(color_map, map_sampler, in.texcoord).rgb;
    let n = safe_normalize(textureSample(normal_map, map_sampler, in.texcoord).rgb * 2.0 - 1.0);
    let l = frame.light_direction.xyz;
    let r = reflect(-l, n);
    let v = safe_normalize(frame.eye.xyz - in.world_position);
    let c_d = terrain.material.x;
    let c_s = terrain.material.y;
    let c_a = terrain.material.z;
    let shininess = terrain.material.w;
    let col_light = frame.light_color.rgb;
    let diffuse = c_d * mat_diffuse * saturate(dot(n, l)) * col_light;
    let r_dot_v = saturate(dot(r, v));
    let falloff = select(1.0, pow(r_dot_v, shininess), shininess > 0.0);
    let specular = vec3<f32>(c_s * falloff) * col_light;
    let ambient = c_a * mat_diffuse * frame.ambient_color.rgb;
    var color: vec3<f32>;
    // The terrain's only normal is its normal map's (terrain space = world space), so the
    // normals and normal-mapped views both show it.
    switch frame.debug_view {
        case 1u, 9u: { color = n * 0.5 + 0.5; }
        case 2u: { color = vec3<f32>(in.texcoord, 0.0); }
        case 3u: { color = fract(in.world_position); }
        case 4u: {
            let d = distance(frame.eye.xyz, in.world_position);
            color = vec3<f32>(d / (1.0 + d));
        }
        case 5u: { color = diffuse; }
        case 6u: { color = specular; }
        case 7u: { color = ambient; }
        case 8u: { color = vec3<f32>(0.0); }
        default: { color = diffuse + specular + ambient; }
    }
    return vec4<f32>(color, 1.0);
}

// The height query, for the GPU test that compares it with `TerrainData::height_at_sample`:
// one sample-space point in, one local height out.
@group(2) @binding(0) var<storage, read> query_points: array<vec2<f32>>;
@group(2) @binding(1) var<storage, read_write> query_heights: array<f32>;

@compute @workgroup_size(64)
fn cs_height_query(@builtin(global_invocation_id) id: vec3<u32>) {
    if id.x < arrayLength(&query_points) {
        query_heights[id.x] = height_at_sample(query_points[id.x]);
    }
}
