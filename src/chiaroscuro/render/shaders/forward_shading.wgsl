// The forward pass's core: its bindings, vertex stage, per-term material parameters and the slot
// interface (slot_interface.wgsl). render/forward.wgsl composes the fragment from the slot files the
// renderer assembles with it (render/shading.py); shadow_map.wgsl's light pass reads `object` from here.
// Bindings: group 0 the frame, group 1 the object (dynamic offset), its per-term textures and its mesh's
// vertex colours, group 2 the visibility masks (visibility.wgsl, with LIGHT_COUNT and SHADOWED_LIGHTS;
// shared with the CSG passes), group 3 the chosen slots' own bindings (a range of 8 per slot kind).
#include "lighting.wgsl"
#include "visibility.wgsl"
#include "mesh_io.wgsl"
#include "slot_interface.wgsl"

// Bit i set: light i is a point light / a spot light (else directional). Known per pipeline, so the
// unrolled light loop carries no branch on the kind.
override POINT_LIGHTS: u32 = 0u;
override SPOT_LIGHTS: u32 = 0u;
// Bits of the material's per-term textures (render/scene_gpu.py TEXTURE_TERMS): 1 diffuse, 2 specular,
// 4 shininess, 8 emissive. Per-pipeline constants rather than uniform flags: software rasterisers run
// both sides of uniform-but-unknown branches. Test the bits inline (`(TEXTURES & 2u) != 0u`): behind a
// helper function taking the bit, lavapipe kept the texture reads (unlit shading measured 1.17× slower).
override TEXTURES: u32 = 0u;
// 1 when this object's mesh has per-vertex colours (multiplying the diffuse colour); 0 never reads them.
override HAS_VERTEX_COLORS: u32 = 0u;

@group(0) @binding(0) var<uniform> frame: FrameUniforms;
// One object's record, bound per draw with a dynamic offset: a uniform (not a
// per-fragment storage gather), which software rasterisers load once per draw.
@group(1) @binding(0) var<uniform> object: ObjectData;
@group(1) @binding(1) var diffuse_texture: texture_2d<f32>;
@group(1) @binding(2) var material_sampler: sampler;
// Linear RGB (alpha 1) per render vertex (render/scene_gpu.GpuMesh.color_buffer); a stand-in without them.
@group(1) @binding(3) var<storage, read> vertex_colors: array<vec4<f32>>;
@group(1) @binding(4) var specular_texture: texture_2d<f32>;   // sRGB: × specular colour
@group(1) @binding(5) var shininess_texture: texture_2d<f32>;  // linear: red × shininess
@group(1) @binding(6) var emissive_texture: texture_2d<f32>;   // sRGB: × emissive colour

// The vertex outputs: VertexOut, and with the slots' per-vertex data (forward_io.wgsl).
#include "forward_io.wgsl"

// Every pass drawing the forward pass's objects computes its position here, so depth `equal` holds
// between them (the depth pre-pass, the shading pass, the AOV pass).
fn forward_vertex(v: VertexIn) -> VertexOut {
    let o = object;
    let world = o.model * vec4<f32>(v.position, 1.0);
    var out: VertexOut;
    out.clip = frame.view_proj * world;
    out.world = world.xyz / world.w;
    out.normal = (o.normal_matrix * vec4<f32>(v.normal, 0.0)).xyz;
    out.uv = v.uv;
    out.color = vec3<f32>(1.0);
    if (HAS_VERTEX_COLORS == 1u) {
        out.color = vertex_colors[v.index].rgb;
    }
    return out;
}

// Unit direction from a world point towards the viewer: frame.eye is homogeneous, w = 1 the viewer's
// position, w = 0 the direction towards a viewer at infinity (a directional light's view, whose shadow map
// draws the surfaces that trace their own depth).
fn toward_eye(position: vec3<f32>) -> vec3<f32> {
    return normalize(frame.eye.xyz - position * frame.eye.w);
}

// Mesh uvs follow OpenGL (v = 0 at the bottom of the image); WebGPU's texture origin is the top-left.
fn texture_uv(uv: vec2<f32>) -> vec2<f32> {
    return vec2<f32>(uv.x, 1.0 - uv.y);
}

// Diffuse colour × texture × vertex colour (each factor only where the object has it).
fn albedo(uv: vec2<f32>, vertex_color: vec3<f32>) -> vec3<f32> {
    var kd = object.diffuse.rgb;
    if (HAS_VERTEX_COLORS == 1u) {
        kd *= vertex_color;
    }
    if ((TEXTURES & 1u) != 0u) {
        kd *= textureSample(diffuse_texture, material_sampler, texture_uv(uv)).rgb;
    }
    return kd;
}

// The material's parameters at the surface point: each term × its texture where it has one
// (spatially varying parameters).
fn material_params(s: Surface, vertex_color: vec3<f32>) -> Params {
    var p: Params;
    p.albedo = albedo(s.uv, vertex_color);
    p.ambient = object.ambient.rgb;
    p.specular = object.specular.rgb;
    p.exponent = object.specular.w;
    p.emissive = object.emissive.rgb;
    let uv = texture_uv(s.uv);
    if ((TEXTURES & 2u) != 0u) {
        p.specular *= textureSample(specular_texture, material_sampler, uv).rgb;
    }
    if ((TEXTURES & 4u) != 0u) {
        p.exponent *= textureSample(shininess_texture, material_sampler, uv).r;
    }
    if ((TEXTURES & 8u) != 0u) {
        p.emissive *= textureSample(emissive_texture, material_sampler, uv).rgb;
    }
    return p;
}

fn kind_of_light(i: u32) -> u32 {
    if ((SPOT_LIGHTS & (1u << i)) != 0u) {
        return 2u;
    }
    if ((POINT_LIGHTS & (1u << i)) != 0u) {
        return 1u;
    }
    return 0u;
}

// Light i at the surface point: direction towards it and radiance arriving (attenuation, cone).
fn light_at(i: u32, position: vec3<f32>) -> LightSample {
    return sample_light_of_kind(frame.lights[i], position, kind_of_light(i));
}
