// The seed's mesh shaders (assignment 6): transformation in the vertex stage, Phong lighting in
// world space in the fragment stage, plus the debug views.
//
// Bind groups by update frequency: 0 per frame, 1 per texture set (the four maps and the
// sampler), 2 the material constants (one slot per batch, at a dynamic offset); per-instance
// matrices come in as a vertex buffer stepped per instance. Struct field order matches the
// `#[repr(C)]` Rust structs: `FrameUniform`/`MaterialUniform` (engine/src/render/pipeline.rs)
// and `Vertex` / `InstanceData` (engine/src/assets/mesh.rs, engine/src/render/batch.rs).

struct Frame {
    clip_from_world: mat4x4<f32>,
    // xyz: the eye in world space; w unused.
    eye: vec4<f32>,
    // xyz: unit direction towards the light, world space; w unused.
    light_direction: vec4<f32>,
    // rgb: col_Light (linear); a unused.
    light_color: vec4<f32>,
    // rgb: col_LightAmbient (linear); a unused.
    ambient_color: vec4<f32>,
    // Index of the DebugView: 0 lit, 1 normals, 2 texcoords, 3 world-position, 4 depth,
    // 5 diffuse, 6 specular, 7 ambient, 8 glow, 9 normal-mapped.
    debug_view: u32,
    _pad0: u32,
    _pad1: u32,
    _pad2: u32,
}

struct MaterialConstants {
    c_d: f32,
    c_s: f32,
    c_a: f32,
    c_g: f32,
    shininess: f32,
    // Scale of the normal map's tangential part (the MTL's -bm); 0 is flat.
    normal_strength: f32,
    _pad1: f32,
    _pad2: f32,
    // rgb: the factors of the maps (the MTL's Kd, Ks, Ke), linear; a unused. A missing map
    // samples white, so the factor alone decides.
    diffuse_color: vec4<f32>,
    specular_color: vec4<f32>,
    glow_color: vec4<f32>,
}

@group(0) @binding(0) var<uniform> frame: Frame;

@group(1) @binding(0) var diffuse_texture: texture_2d<f32>;
@group(1) @binding(1) var specular_texture: texture_2d<f32>;
@group(1) @binding(2) var glow_texture: texture_2d<f32>;
@group(1) @binding(3) var material_sampler: sampler;
// Tangent-space normal map, linear: byte = n × 127 + 128 (x along +u, y towards the top of the
// image, z out of the surface). A material without one samples (128, 128, 255): flat.
@group(1) @binding(4) var normal_texture: texture_2d<f32>;

@group(2) @binding(0) var<uniform> material: MaterialConstants;

struct VertexIn {
    @location(0) position: vec3<f32>,
    @location(1) texcoord: vec2<f32>,
    @location(2) normal: vec3<f32>,
    @location(3) tangent: vec3<f32>,
}

struct InstanceIn {
    @location(4) world_from_local_0: vec4<f32>,
    @location(5) world_from_local_1: vec4<f32>,
    @location(6) world_from_local_2: vec4<f32>,
    @location(7) world_from_local_3: vec4<f32>,
}

struct VertexOut {
    @builtin(position) clip_position: vec4<f32>,
    @location(0) world_position: vec3<f32>,
    @location(1) texcoord: vec2<f32>,
    @location(2) world_normal: vec3<f32>,
    @location(3) world_tangent: vec3<f32>,
}

// normalize() of a zero vector is NaN; degenerate tangents stay zero instead.
fn safe_normalize(v: vec3<f32>) -> vec3<f32> {
    let len = length(v);
    return select(vec3<f32>(0.0), v / len, len > 1e-20);
}

// The normal-mapped normal. The frame: T = the tangent made orthogonal to N (Gram-Schmidt;
// it points along +u), B = T × N. In this left-handed space, and with the importer flipping V
// so that texture rows go down, T × N points towards the top of the image (decreasing
// texcoord.y), which is where a map's green channel points. Where the tangent is degenerate
// the geometric normal is kept.
fn perturbed_normal(n: vec3<f32>, tangent: vec3<f32>, texel: vec3<f32>) -> vec3<f32> {
    let t = safe_normalize(tangent - n * dot(n, tangent));
    let b = cross(t, n);
    let m = (texel * 255.0 - 128.0) / 127.0;
    let bent = t * (m.x * material.normal_strength) + b * (m.y * material.normal_strength) + n * m.z;
    let usable = dot(t, t) > 0.5 && dot(bent, bent) > 1e-12;
    return select(n, normalize(bent), usable);
}

// The normal matrix of a world matrix up to a positive factor (the normal is normalised
// after): the cofactor matrix of its upper 3×3 — the inverse-transpose times the determinant —
// negated when the determinant is negative (a mirroring transform). The axes are first scaled
// by the longest one's length so the products stay in range for very large and very small
// scales; a squashed (singular) axis still gives the faces that keep an area their normal.
fn normal_matrix(m: mat4x4<f32>) -> mat3x3<f32> {
    let longest = max(length(m[0].xyz), max(length(m[1].xyz), length(m[2].xyz)));
    let s = select(1.0, 1.0 / longest, longest > 0.0 && longest < 3.0e38);
    let x = m[0].xyz * s;
    let y = m[1].xyz * s;
    let z = m[2].xyz * s;
    let cofactor = mat3x3<f32>(cross(y, z), cross(z, x), cross(x, y));
    return cofactor * select(1.0, -1.0, dot(x, cofactor[0]) < 0.0);
}

@vertex
fn vs_main(vertex: VertexIn, instance: InstanceIn) -> VertexOut {
    let world_from_local = mat4x4<f32>(
        instance.world_from_local_0,
        instance.world_from_local_1,
        instance.world_from_local_2,
        instance.world_from_local_3,
    );
    let normal_from_local = normal_matrix(world_from_local);
    // dehom_1 without the division: world_from_local has no projective part (w = 1).
    let world = world_from_local * vec4<f32>(vertex.position, 1.0);
    var out: VertexOut;
    out.clip_position = frame.clip_from_world * world;
    out.world_position = world.xyz;
    out.texcoord = vertex.texcoord;
    out.world_normal = safe_normalize(normal_from_local * vertex.normal);
    out.world_tangent = safe_normalize((world_from_local * vec4<f32>(vertex.tangent, 0.0)).xyz);
    return out;
}

@fragment
fn fs_main(in: VertexOut) -> @location(0) vec4<f32> {
    // Sampled before any branch: implicit derivatives need uniform control flow.
    // mat_d = Kd·map_Kd, mat_s = Ks·map_Ks, mat_glow = Ke·map_Ke.
    let mat_diffuse = material.diffuse_color.rgb
        * textureSample(diffuse_texture, material_sampler, in.texcoord).rgb;
    let mat_specular = material.specular_color.rgb
        * textureSample(specular_texture, material_sampler, in.texcoord).rgb;
    let mat_glow = material.glow_color.rgb
        * textureSample(glow_texture, material_sampler, in.texcoord).rgb;
    let normal_texel = textureSample(normal_texture, material_sampler, in.texcoord).rgb;
    let col_light = frame.light_color.rgb;
    let col_light_ambient = frame.ambient_color.rgb;

    let n_geometric = safe_normalize(in.world_normal);
    let n = perturbed_normal(n_geometric, in.world_tangent, normal_texel);
    let l = frame.light_direction.xyz;
    let r = reflect(-l, n);
    let v = safe_normalize(frame.eye.xyz - in.world_position);

    let diffuse = material.c_d * mat_diffuse * saturate(dot(n, l)) * col_light;
    // pow(0, 0) is undefined: an exponent of 0 or less means "no falloff".
    let r_dot_v = saturate(dot(r, v));
    let falloff = select(1.0, pow(r_dot_v, material.shininess), material.shininess > 0.0);
    let specular = material.c_s * mat_specular * falloff * col_light;
    let ambient = material.c_a * mat_diffuse * col_light_ambient;
    let glow = material.c_g * mat_glow;

    var color: vec3<f32>;
    switch frame.debug_view {
        case 1u: { color = n_geometric * 0.5 + 0.5; }
        case 2u: { color = vec3<f32>(in.texcoord, 0.0); }
        case 3u: { color = fract(in.world_position); }
        case 4u: {
            let d = distance(frame.eye.xyz, in.world_position);
            color = vec3<f32>(d / (1.0 + d));
        }
        case 5u: { color = diffuse; }
        case 6u: { color = specular; }
        case 7u: { color = ambient; }
        case 8u: { color = glow; }
        case 9u: { color = n * 0.5 + 0.5; }
        default: { color = diffuse + specular + ambient + glow; }
    }
    return vec4<f32>(color, 1.0);
}
