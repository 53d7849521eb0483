// Ambient occlusion in the forward pass (Pharr & Green, GPU Gems 1 ch. 17): the ambient term of each
// fragment is scaled by the accessibility A baked per render vertex (chiaroscuro.bake.ambient),
// interpolated across the triangle.  A shading variant of render/forward.wgsl: same vertex math
// (forward_vertex, so depth `equal` against the pre-pass holds), same light loop.
#include "forward_shading.wgsl"

// Per render vertex of every object, in object order: (A, bent normal xyz).
@group(3) @binding(0) var<storage, read> occlusion: array<vec4<f32>>;
// Per object (by object id): the index of its first vertex record in `occlusion`.
@group(3) @binding(1) var<storage, read> first_record: array<u32>;

struct OccludedVertexOut {
    @invariant @builtin(position) clip: vec4<f32>,
    @location(0) world: vec3<f32>,
    @location(1) normal: vec3<f32>,
    @location(2) uv: vec2<f32>,
    @location(3) color: vec3<f32>,
    @location(4) accessibility: f32,
};

@vertex
fn vs_main(v: VertexIn) -> OccludedVertexOut {
    let f = forward_vertex(v);
    var out: OccludedVertexOut;
    out.clip = f.clip;
    out.world = f.world;
    out.normal = f.normal;
    out.uv = f.uv;
    out.color = f.color;
    out.accessibility = occlusion[first_record[object.ids.x] + v.index].x;
    return out;
}

@fragment
fn fs_occluded(in: OccludedVertexOut, @builtin(front_facing) front: bool) -> @location(0) vec4<f32> {
    let s = surface(VertexOut(in.clip, in.world, in.normal, in.uv, in.color), front);
    let ambient = in.accessibility * object.ambient.rgb * frame.ambient.rgb;
    return vec4<f32>(object.emissive.rgb + ambient + masked_lights(s, in.clip.xy), 1.0);
}
