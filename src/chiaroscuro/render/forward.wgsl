// Forward per-pixel Blinn-Phong (the "scene" pass) and the AOV pass that
// writes world normal, world position and object id for Frame.aov().
// Inputs, overrides and shading terms: render/shaders/forward_shading.wgsl, shared with the variant of
// this pass that looks shadow maps up itself (techniques/shadows/shadow_map.wgsl).
#include "forward_shading.wgsl"

@vertex
fn vs_main(v: VertexIn) -> VertexOut {
    return forward_vertex(v);
}

@fragment
fn fs_main(in: VertexOut, @builtin(front_facing) front: bool) -> @location(0) vec4<f32> {
    let s = surface(in, front);
    return vec4<f32>(unlit_terms() + masked_lights(s, in.clip.xy), 1.0);
}

// AovOut: render/shaders/mesh_io.wgsl (shared with the CSG passes).
@fragment
fn fs_aov(in: VertexOut, @builtin(front_facing) front: bool) -> AovOut {
    var out: AovOut;
    out.normal = vec4<f32>(shading_normal(in, front), 1.0);
    out.position = vec4<f32>(in.world, 1.0);
    out.object = i32(object.ids.x);
    return out;
}

@fragment
fn fs_unlit(in: VertexOut) -> @location(0) vec4<f32> {
    let o = object;
    let kd = albedo(o, in.uv, in.color);
    return vec4<f32>(kd + o.emissive.rgb, 1.0);
}
